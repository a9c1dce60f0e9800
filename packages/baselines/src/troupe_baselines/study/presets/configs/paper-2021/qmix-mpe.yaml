# QMIX with parameter sharing, MPE: Table 28 of the 2021 paper (arXiv 2006.07869v4)
hidden_dim: 64
learning_rate: 0.0005
standardise_rewards: true
use_rnn: true
evaluation_epsilon: 0.0
epsilon_anneal_time: 200000
target_update_interval: 0.01
