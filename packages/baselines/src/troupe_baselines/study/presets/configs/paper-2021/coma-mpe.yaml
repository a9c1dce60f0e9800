# COMA with parameter sharing, MPE: Table 20 of the 2021 paper (arXiv 2006.07869v4)
hidden_dim: 64
learning_rate: 0.0003
standardise_rewards: true
use_rnn: true
target_update_interval: 200
entropy_coef: 0.001
q_nstep: 10
td_lambda: null  # the 2021 paper tuned COMA's n-step targets
