# MAPPO with parameter sharing, LBF: Table 24 of the 2021 paper (arXiv 2006.07869v4)
hidden_dim: 128
learning_rate: 0.0003
standardise_rewards: false
use_rnn: false
target_update_interval: 0.01
entropy_coef: 0.001
q_nstep: 5
