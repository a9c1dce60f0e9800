# QMIX with parameter sharing, SMAC: Table 28 of the 2021 paper (arXiv 2006.07869v4)
# learning rate printed 0.005 (Table 11 allows only 0.0005 on SMAC): kept as printed
hidden_dim: 128
learning_rate: 0.005
standardise_rewards: true
use_rnn: true
evaluation_epsilon: 0.05
epsilon_anneal_time: 50000
target_update_interval: 200
