# MADDPG with parameter sharing, LBF: Table 18 of the 2021 paper (arXiv 2006.07869v4)
hidden_dim: 64
learning_rate: 0.0003
standardise_rewards: true
use_rnn: false
target_update_interval: 200
actor_reg: 0.001
