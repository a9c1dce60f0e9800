# MAPPO without parameter sharing, LBF: Table 25 of the 2021 paper (arXiv 2006.07869v4)
hidden_dim: 128
learning_rate: 0.0001
standardise_rewards: false
use_rnn: false
target_update_interval: 200
entropy_coef: 0.001
q_nstep: 10
share_parameters: false
