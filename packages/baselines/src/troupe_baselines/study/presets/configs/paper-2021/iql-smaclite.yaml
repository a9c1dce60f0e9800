# IQL with parameter sharing, SMAC: Table 12 of the 2021 paper (arXiv 2006.07869v4)
hidden_dim: 128
learning_rate: 0.0005
standardise_rewards: false
use_rnn: true
evaluation_epsilon: 0.05
epsilon_anneal_time: 50000
target_update_interval: 200
