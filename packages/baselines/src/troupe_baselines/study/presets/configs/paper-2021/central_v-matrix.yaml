# MAA2C with parameter sharing, Matrix: Table 22 of the 2021 paper (arXiv 2006.07869v4)
# learning rate printed 0.003 (outside Table 11's range) and target update printed 0.01 (soft assumed): kept as printed
hidden_dim: 128
learning_rate: 0.003
standardise_rewards: true
use_rnn: false
target_update_interval: 0.01
entropy_coef: 0.001
q_nstep: 10
