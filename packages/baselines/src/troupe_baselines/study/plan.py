"""The run plan: every (task, algorithm, configuration, seed) of a study, with its budget and schedule.

A study with ``search`` has two stages: the search runs every configuration of
each family's grid on that family's tuning task, then the final stage runs the
configuration selected per (algorithm, family) on every task of the family.
Without ``search`` there is the final stage only, over every configuration.
Each run's folder is ``<stage>/<task>/<algorithm>/<config>/seed<n>`` in the
study folder (``runs/`` for the final stage, ``search/`` for the search).
"""

from __future__ import annotations

import dataclasses
import functools
import json
from typing import Any

from troupe_baselines.study.configs import resolve
from troupe_baselines.study.spec import StudySpec, family_of


@dataclasses.dataclass(frozen=True)
class PlannedRun:
    """One training run of the study."""

    stage: str  # "search" or "final"
    task: str
    label: str  # the algorithm's label in the study (qmix, qmix-ns, ...)
    algorithm: str  # its troupe_baselines name
    config: str
    hyperparameters: dict[str, Any]
    seed: int
    timesteps: int
    eval_freq: int
    eval_episodes: int
    checkpoint_freq: int
    keep_models: bool

    @property
    def run_id(self) -> str:
        stage = "search" if self.stage == "search" else "runs"
        task = self.task.replace("/", "_").replace(":", "_")
        return f"{stage}/{task}/{self.label}/{self.config}/seed{self.seed}"

    def to_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> PlannedRun:
        return cls(**data)


def budget(spec: StudySpec, label: str, task: str) -> int:
    """The training steps of ``label`` on ``task``: its kind's budget, or its family's where given."""
    kind = "off_policy" if spec.algorithm(label).off_policy else "on_policy"
    return spec.budget["family"].get(family_of(task), {}).get(kind, spec.budget[kind])


def _run(spec: StudySpec, stage: str, task: str, label: str, config: str, hyper: dict, seed: int) -> PlannedRun:
    steps = budget(spec, label, task)
    return PlannedRun(
        stage=stage,
        task=task,
        label=label,
        algorithm=spec.algorithm(label).algorithm,
        config=config,
        hyperparameters=hyper,
        seed=seed,
        timesteps=steps,
        eval_freq=max(steps // spec.evaluations, 1),
        eval_episodes=spec.eval_episodes,
        checkpoint_freq=max(steps // spec.checkpoints, 1),
        keep_models=spec.reevaluation_episodes > 0,
    )


def search_runs(spec: StudySpec) -> list[PlannedRun]:
    """The search stage: every configuration on each family's tuning task (none without ``search``)."""
    if spec.search is None:
        return []
    families = {family_of(t) for t in spec.tasks}
    out = []
    for family, task in spec.search["tasks"].items():
        if family not in families:
            continue
        for algo in spec.algorithms:
            for name, hyper in resolve(spec, algo.label, family):
                out += [_run(spec, "search", task, algo.label, name, hyper, s) for s in spec.search["seeds"]]
    return out


def final_runs(spec: StudySpec, selected: dict[tuple[str, str], tuple[str, dict]] | None = None) -> list[PlannedRun]:
    """The final stage: each task with every configuration, or with ``selected[(label, family)]`` after a search.

    Before the search has selected (``selected`` None in a study with a
    search), a family's runs are counted with its first configuration, for the
    dry run's totals.
    """
    out = []
    for task in spec.tasks:
        family = family_of(task)
        for algo in spec.algorithms:
            configs = resolve(spec, algo.label, family)
            if spec.search is not None and family in spec.search["tasks"]:
                if selected is None:
                    configs = configs[:1]
                else:  # a pair whose search runs all failed has nothing selected, and no final runs
                    configs = [selected[(algo.label, family)]] if (algo.label, family) in selected else []
            for name, hyper in configs:
                out += [_run(spec, "final", task, algo.label, name, hyper, s) for s in spec.seeds]
    return out


Unit = tuple[PlannedRun, ...]  # what one worker trains: one run, or the seeds of a seed group


#: at most this much replay memory per seed group (its runs' buffers at capacity, as float32): a group of ten
#: QMIX seeds on SMAC-lite 3s5z would hold 37 GB, so its seeds train in groups of two
GROUP_MEMORY = 8 * 2**30


def units(runs: list[PlannedRun], seed_groups: bool) -> list[Unit]:
    """``runs`` as work units in their order: with ``seed_groups`` the seeds of a (stage, task, algorithm,
    config) whose algorithm stacks (:class:`~troupe_baselines.SeedGroup`) as one unit, at its first run's place,
    in as many units as keep each under :data:`GROUP_MEMORY` of replay buffers (seeds in order)."""
    from troupe_baselines import ALGORITHMS
    from troupe_baselines.seed_group import STACKABLE

    out: dict[tuple, list[PlannedRun]] = {}
    for run in runs:
        together = seed_groups and issubclass(ALGORITHMS[run.algorithm], STACKABLE)
        key = (run.stage, run.task, run.label, run.config) if together else (run.run_id,)
        out.setdefault(key, []).append(run)
    result: list[Unit] = []
    for group in out.values():
        per_run = replay_bytes(group[0]) if len(group) > 1 else 0
        size = max(1, GROUP_MEMORY // per_run) if per_run else len(group)
        result += [tuple(group[i : i + size]) for i in range(0, len(group), size)]
    return result


def replay_bytes(run: PlannedRun) -> int:
    """An off-policy run's replay buffer at its capacity, observations and states as float32 (the most it
    takes; LBF's and RWARE's small integers take a quarter); 0 for the algorithms without one."""
    return _replay_bytes(run.task, run.algorithm, json.dumps(run.hyperparameters, sort_keys=True))


@functools.cache
def _replay_bytes(task: str, algorithm: str, hyperparameters_json: str) -> int:
    from troupe_baselines import ALGORITHMS
    from troupe_baselines.cli_input import make_env_factory
    from troupe_baselines.common.buffers import EpisodeReplayBuffer
    from troupe_baselines.common.env_adapter import MultiAgentEnvAdapter
    from troupe_baselines.common.off_policy import OffPolicyConfig

    config = ALGORITHMS[algorithm].config_class(**json.loads(hyperparameters_json))
    if not isinstance(config, OffPolicyConfig):
        return 0
    env = MultiAgentEnvAdapter(make_env_factory(task)(), with_state=False)
    row = EpisodeReplayBuffer.widest_episode_bytes(
        env.episode_limit, env.n_agents, env.obs_dim, env.state_dim, env.n_actions
    )
    return config.buffer_size * row


def longest_first(runs: list[PlannedRun], speeds: dict[tuple[str, str], float]) -> list[PlannedRun]:
    """``runs`` ordered by their estimated CPU time, longest first (ties in plan order)."""
    from troupe_baselines.study.estimate import cpu_seconds

    return sorted(runs, key=lambda r: -cpu_seconds(r, speeds))
