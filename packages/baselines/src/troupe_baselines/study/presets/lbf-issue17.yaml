# Issue 17's measured study: LBF 8x8-2p-3f and 8x8-2p-2f-coop, IQL, VDN, QMIX, IA2C, Central-V, 3 seeds,
# a quarter of the paper's budgets (500k off-policy / 5M on-policy), 40 evaluations of 100 episodes + step 0,
# the selected step's models re-evaluated over 1,000 episodes; the 2020 paper's Table 3 beside ours.
name: lbf-issue17
tasks: [lbf/8x8-2p-3f-v0, lbf/8x8-2p-2f-coop-v0]
algorithms: [iql, vdn, qmix, ia2c, central_v]
seeds: 3
budget: {off_policy: 500000, on_policy: 5000000}
evaluation: {evaluations: 40, episodes: 100}
checkpoints: 10
reevaluation: {episodes: 1000}
models: all
retries: 1
report: {interval: std, paper: paper-2020}
