# The 2020 paper's comparative evaluation (shared protocol of its section 4): 17 tasks, 7 algorithms, 10 seeds,
# 2M steps off-policy / 20M on-policy, 40 evaluations after the one at step 0, maximum returns from the step with
# the best mean over seeds, whose saved models are re-evaluated over 1,000 episodes.  The paper gives ranges of
# hyperparameters, not values: the runs take troupe-baselines' defaults, with reward standardisation per batch
# for COMA and Central-V on MPE (its appendix B), SMAC-lite's team reward counted once (reward_scalarisation
# mean: every agent receives the whole team reward there), each agent's own reward on RWARE for the algorithms
# that the paper did not train on the team reward there (it names COMA, VDN and QMIX as those that were), and
# IA2C and Central-V on RWARE as its text describes them (updates on 5-step batches of their 10 envs, no reward
# standardisation; MLP agents of 64 units, in its range): with the defaults (whole episodes, the team reward)
# IA2C stays near 0 there for millions of steps (troupe-baselines README, "Learning").
name: paper-2020
tasks:
  - mpe/speaker-listener-v0
  - mpe/spread-v0
  - mpe/adversary-pt-v0
  - mpe/predator-prey-pt-v0
  - smaclite/3m-v0
  - smaclite/8m-v0
  - smaclite/2s3z-v0
  - smaclite/3s5z-v0
  - smaclite/1c3s5z-v0
  - lbf/8x8-2p-3f-v0
  - lbf/8x8-2p-2f-coop-v0
  - lbf/8x8-3p-1f-coop-v0
  - lbf/10x10-2p-8f-v0
  - lbf/2s-8x8-2p-3f-v0
  - rware/tiny-2ag-v0
  - rware/tiny-4ag-v0
  - rware/small-2ag-v0
algorithms: [iql, ia2c, maddpg, coma, central_v, vdn, qmix]
seeds: 10
budget: {off_policy: 2000000, on_policy: 20000000}
evaluation: {evaluations: 40, episodes: 100}
checkpoints: 20
configs:
  iql: {paper: {family: {smaclite: {set: {reward_scalarisation: mean}}, rware: {set: {common_reward: false}}}}}
  ia2c:
    paper:
      family:
        smaclite: {set: {reward_scalarisation: mean}}
        rware: &paper_text_rware {set: {rollout_steps: 5, common_reward: false, standardise_rewards: false, use_rnn: false, hidden_dim: 64}}
  maddpg: {paper: {family: {smaclite: {set: {reward_scalarisation: mean}}, rware: {set: {common_reward: false}}}}}
  coma: {paper: {family: {smaclite: {set: {reward_scalarisation: mean}}, mpe: {set: {standardise_rewards: batch}}}}}
  central_v:
    paper:
      family:
        smaclite: {set: {reward_scalarisation: mean}}
        mpe: {set: {standardise_rewards: batch}}
        rware: *paper_text_rware  # IA2C's protocol above
  vdn: {paper: {family: {smaclite: {set: {reward_scalarisation: mean}}}}}
  qmix: {paper: {family: {smaclite: {set: {reward_scalarisation: mean}}}}}
reevaluation: {episodes: 1000}
models: selected
retries: 1
report: {interval: std, paper: paper-2020}
