# The 2021 paper's benchmark (arXiv 2006.07869v4; Tables 12-29's selected hyperparameters, the named configs paper-2021/...): its tasks that troupe_envs has (19: no matrix games),
# nine algorithms with (PS) and without (NS, `-ns`) parameter sharing, 5 seeds, 2M / 20M steps on MPE and LBF and
# 4M / 40M on SMAC-lite and RWARE, 41 evaluations of 100 episodes, maximum returns with 95 % intervals and t-tests.
# Central-V is the paper's MAA2C.  SMAC-lite counts its team reward once (reward_scalarisation: mean).
name: paper-2021
tasks:
  - mpe/speaker-listener-v0
  - mpe/spread-v0
  - mpe/adversary-pt-v0
  - mpe/predator-prey-pt-v0
  - smaclite/2s_vs_1sc-v0
  - smaclite/3s5z-v0
  - smaclite/corridor-v0
  - smaclite/MMM2-v0
  - smaclite/3s_vs_5z-v0
  - lbf/8x8-2p-2f-coop-v0
  - lbf/2s-8x8-2p-2f-coop-v0
  - lbf/10x10-3p-3f-v0
  - lbf/2s-10x10-3p-3f-v0
  - lbf/15x15-3p-5f-v0
  - lbf/15x15-4p-3f-v0
  - lbf/15x15-4p-5f-v0
  - rware/tiny-2ag-v0
  - rware/tiny-4ag-v0
  - rware/small-4ag-v0
algorithms:
  - iql
  - {name: iql-ns, algorithm: iql, set: {share_parameters: false}}
  - ia2c
  - {name: ia2c-ns, algorithm: ia2c, set: {share_parameters: false}}
  - ippo
  - {name: ippo-ns, algorithm: ippo, set: {share_parameters: false}}
  - maddpg
  - {name: maddpg-ns, algorithm: maddpg, set: {share_parameters: false}}
  - coma
  - {name: coma-ns, algorithm: coma, set: {share_parameters: false}}
  - central_v
  - {name: central_v-ns, algorithm: central_v, set: {share_parameters: false}}
  - mappo
  - {name: mappo-ns, algorithm: mappo, set: {share_parameters: false}}
  - vdn
  - {name: vdn-ns, algorithm: vdn, set: {share_parameters: false}}
  - qmix
  - {name: qmix-ns, algorithm: qmix, set: {share_parameters: false}}
seeds: 5
budget: {off_policy: 2000000, on_policy: 20000000, family: {smaclite: {off_policy: 4000000, on_policy: 40000000}, rware: {off_policy: 4000000, on_policy: 40000000}}}
evaluation: {evaluations: 40, episodes: 100}
checkpoints: 20
configs:
  iql: {tables-12-29: {family: {mpe: {use: paper-2021/iql-mpe}, smaclite: {use: paper-2021/iql-smaclite, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/iql-lbf}, rware: {use: paper-2021/iql-rware}}}}
  iql-ns: {tables-12-29: {family: {mpe: {use: paper-2021/iql-mpe-ns}, smaclite: {use: paper-2021/iql-smaclite-ns, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/iql-lbf-ns}, rware: {use: paper-2021/iql-rware-ns}}}}
  ia2c: {tables-12-29: {family: {mpe: {use: paper-2021/ia2c-mpe}, smaclite: {use: paper-2021/ia2c-smaclite, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/ia2c-lbf}, rware: {use: paper-2021/ia2c-rware}}}}
  ia2c-ns: {tables-12-29: {family: {mpe: {use: paper-2021/ia2c-mpe-ns}, smaclite: {use: paper-2021/ia2c-smaclite-ns, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/ia2c-lbf-ns}, rware: {use: paper-2021/ia2c-rware-ns}}}}
  ippo: {tables-12-29: {family: {mpe: {use: paper-2021/ippo-mpe}, smaclite: {use: paper-2021/ippo-smaclite, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/ippo-lbf}, rware: {use: paper-2021/ippo-rware}}}}
  ippo-ns: {tables-12-29: {family: {mpe: {use: paper-2021/ippo-mpe-ns}, smaclite: {use: paper-2021/ippo-smaclite-ns, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/ippo-lbf-ns}, rware: {use: paper-2021/ippo-rware-ns}}}}
  maddpg: {tables-12-29: {family: {mpe: {use: paper-2021/maddpg-mpe}, smaclite: {use: paper-2021/maddpg-smaclite, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/maddpg-lbf}, rware: {use: paper-2021/maddpg-rware}}}}
  maddpg-ns: {tables-12-29: {family: {mpe: {use: paper-2021/maddpg-mpe-ns}, smaclite: {use: paper-2021/maddpg-smaclite-ns, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/maddpg-lbf-ns}, rware: {use: paper-2021/maddpg-rware-ns}}}}
  coma: {tables-12-29: {family: {mpe: {use: paper-2021/coma-mpe}, smaclite: {use: paper-2021/coma-smaclite, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/coma-lbf}, rware: {use: paper-2021/coma-rware}}}}
  coma-ns: {tables-12-29: {family: {mpe: {use: paper-2021/coma-mpe-ns}, smaclite: {use: paper-2021/coma-smaclite-ns, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/coma-lbf-ns}, rware: {use: paper-2021/coma-rware-ns}}}}
  central_v: {tables-12-29: {family: {mpe: {use: paper-2021/central_v-mpe}, smaclite: {use: paper-2021/central_v-smaclite, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/central_v-lbf}, rware: {use: paper-2021/central_v-rware}}}}
  central_v-ns: {tables-12-29: {family: {mpe: {use: paper-2021/central_v-mpe-ns}, smaclite: {use: paper-2021/central_v-smaclite-ns, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/central_v-lbf-ns}, rware: {use: paper-2021/central_v-rware-ns}}}}
  mappo: {tables-12-29: {family: {mpe: {use: paper-2021/mappo-mpe}, smaclite: {use: paper-2021/mappo-smaclite, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/mappo-lbf}, rware: {use: paper-2021/mappo-rware}}}}
  mappo-ns: {tables-12-29: {family: {mpe: {use: paper-2021/mappo-mpe-ns}, smaclite: {use: paper-2021/mappo-smaclite-ns, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/mappo-lbf-ns}, rware: {use: paper-2021/mappo-rware-ns}}}}
  vdn: {tables-12-29: {family: {mpe: {use: paper-2021/vdn-mpe}, smaclite: {use: paper-2021/vdn-smaclite, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/vdn-lbf}, rware: {use: paper-2021/vdn-rware}}}}
  vdn-ns: {tables-12-29: {family: {mpe: {use: paper-2021/vdn-mpe-ns}, smaclite: {use: paper-2021/vdn-smaclite-ns, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/vdn-lbf-ns}, rware: {use: paper-2021/vdn-rware-ns}}}}
  qmix: {tables-12-29: {family: {mpe: {use: paper-2021/qmix-mpe}, smaclite: {use: paper-2021/qmix-smaclite, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/qmix-lbf}, rware: {use: paper-2021/qmix-rware}}}}
  qmix-ns: {tables-12-29: {family: {mpe: {use: paper-2021/qmix-mpe-ns}, smaclite: {use: paper-2021/qmix-smaclite-ns, set: {reward_scalarisation: mean}}, lbf: {use: paper-2021/qmix-lbf-ns}, rware: {use: paper-2021/qmix-rware-ns}}}}
retries: 1
report: {interval: ci95}
