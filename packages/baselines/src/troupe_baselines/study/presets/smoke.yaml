# The CI test of troupe-study: two tasks, two algorithms, two seeds, two configurations, tiny budgets.
name: smoke
tasks: [lbf/8x8-2p-3f-v0, lbf/8x8-2p-2f-coop-v0]
algorithms: [vdn, ia2c]
seeds: 2
budget: {off_policy: 1200, on_policy: 2400}
evaluation: {evaluations: 3, episodes: 4}
checkpoints: 3
configs:
  vdn:
    small: {batch_size: 8, buffer_size: 200}
    small-fast: {batch_size: 8, buffer_size: 200, learning_rate: 1.0e-3}
  ia2c:
    default: {n_envs: 2}
    entropy: {n_envs: 2, entropy_coef: 0.01}
reevaluation: {episodes: 6}
models: all
retries: 1
report: {interval: std, paper: paper-2020, bootstrap: 100}
