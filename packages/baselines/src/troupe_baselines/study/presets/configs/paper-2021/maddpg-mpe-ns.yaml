# MADDPG without parameter sharing, MPE: Table 19 of the 2021 paper (arXiv 2006.07869v4)
hidden_dim: 128
learning_rate: 0.0005
standardise_rewards: true
use_rnn: true
target_update_interval: 0.01
actor_reg: 0.01
share_parameters: false
