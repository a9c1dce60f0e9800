# MAA2C without parameter sharing, MPE: Table 23 of the 2021 paper (arXiv 2006.07869v4)
hidden_dim: 128
learning_rate: 0.0003
standardise_rewards: true
use_rnn: true
target_update_interval: 0.01
entropy_coef: 0.01
q_nstep: 5
share_parameters: false
