# VDN without parameter sharing, Matrix: Table 27 of the 2021 paper (arXiv 2006.07869v4)
hidden_dim: 128
learning_rate: 0.0005
standardise_rewards: true
use_rnn: false
evaluation_epsilon: 0.0
epsilon_anneal_time: 50000
target_update_interval: 0.01
share_parameters: false
