# Training steps per second from scratch, one torch/BLAS thread, default hyperparameters, measured on the
# 2-core development machine while other work shared it (2026-12-15; so slower than the idle figures of the
# README's Speed table): off-policy 10,000 steps, on-policy 40,000 steps, on lbf/8x8-2p-3f-v0, mpe/spread-v0,
# rware/tiny-4ag-v0, smaclite/3s5z-v0 (troupe_baselines.study.estimate.measure; --dry-run --measure re-times).
# MADDPG on SMAC-lite is missing: its default 50,000-episode replay buffer of 3s5z needs 28.8 GiB (not measured).
speeds:
  iql: {lbf: 255, mpe: 839, rware: 440, smaclite: 33}
  vdn: {lbf: 1529, mpe: 4256, rware: 476, smaclite: 116}
  qmix: {lbf: 423, mpe: 1174, rware: 428, smaclite: 53}
  maddpg: {lbf: 887, mpe: 1363, rware: 355}
  ia2c: {lbf: 4615, mpe: 4284, rware: 1442, smaclite: 214}
  central_v: {lbf: 4945, mpe: 4323, rware: 1884, smaclite: 144}
  coma: {lbf: 6372, mpe: 5361, rware: 3478, smaclite: 73}
  ippo: {lbf: 1546, mpe: 1366, rware: 1074, smaclite: 65}
  mappo: {lbf: 2198, mpe: 1604, rware: 1224, smaclite: 111}
