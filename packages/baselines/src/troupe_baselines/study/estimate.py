"""How long a study takes: steps per second per algorithm and family, measured, and the CPU-hours they give.

``presets/data/speeds.yaml`` holds speeds measured on the development machine with
:func:`measure` (the command is in its header); ``troupe-study run --dry-run
--measure STEPS`` measures them on yours.  A run's CPU time is its steps over
its speed plus its evaluations' episodes (timed the same way), on one core.
Speeds fall as replay buffers fill and policies learn longer episodes, so the
estimate of short-run speeds is a lower bound of the real cost, within a
factor that the README reports against a measured study.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from typing import Any

from troupe_baselines.study.presets import data_file
from troupe_baselines.study.yaml_lines import load_yaml

SPEED_TASKS = {
    "lbf": "lbf/8x8-2p-3f-v0",
    "mpe": "mpe/spread-v0",
    "rware": "rware/tiny-4ag-v0",
    "smaclite": "smaclite/3s5z-v0",
}


def shipped_speeds() -> dict[tuple[str, str], float]:
    """``{(algorithm, family): steps/s}`` of ``presets/data/speeds.yaml``."""
    data = load_yaml(data_file("speeds.yaml")) or {}
    return {(algo, family): float(v) for algo, per in data["speeds"].items() for family, v in per.items()}


def measure(
    algorithm: str, task: str, steps: int, hyperparameters: dict[str, Any] | None = None, seeds: int = 1
) -> float:
    """Training steps per second of ``algorithm`` on ``task`` over ``steps`` steps from scratch, one thread, on the
    envs a study's run trains on; with ``seeds`` > 1 (and an algorithm that stacks) a seed group's steps of all its
    runs per second, the speed that a grouped study's runs get each."""
    from troupe_baselines import ALGORITHMS
    from troupe_baselines.cli_input import training_envs
    from troupe_baselines.seed_group import STACKABLE, SeedGroup

    cls = ALGORITHMS[algorithm]
    hyper = dict(hyperparameters or {})
    n_envs = cls.config_class(**hyper).n_envs
    if seeds > 1 and issubclass(cls, STACKABLE):
        group = SeedGroup(cls, training_envs(task, n_envs * seeds), list(range(seeds)), n_threads=1, **hyper)
        start = time.perf_counter()
        group.learn(steps)
        return sum(run.num_timesteps for run in group.runs) / (time.perf_counter() - start)
    model = cls(training_envs(task, n_envs), seed=0, n_threads=1, **hyper)
    start = time.perf_counter()
    model.learn(steps)
    return model.num_timesteps / (time.perf_counter() - start)


def speed_of(speeds: dict[tuple[str, str], float], algorithm: str, family: str) -> float:
    """The speed of ``(algorithm, family)``; a family not measured takes the algorithm's slowest family."""
    if (algorithm, family) in speeds:
        return speeds[(algorithm, family)]
    known = [v for (a, _), v in speeds.items() if a == algorithm]
    return min(known) if known else 1_000.0


def cpu_seconds(run: Any, speeds: dict[tuple[str, str], float]) -> float:
    """One run's CPU seconds: training steps plus evaluation episodes (each as long as a training episode)."""
    from troupe_baselines.study.spec import family_of

    speed = speed_of(speeds, run.algorithm, family_of(run.task))
    n_evaluations = run.timesteps // max(run.eval_freq, 1) + 1
    eval_steps = n_evaluations * run.eval_episodes * EPISODE_STEPS.get(family_of(run.task), 50)
    return (run.timesteps + 0.5 * eval_steps) / speed  # acting alone costs about half a training step


# the episode limits of the families (evaluations of trained policies are often shorter: an upper bound)
EPISODE_STEPS = {"lbf": 50, "mpe": 25, "rware": 500, "smaclite": 120}


def summary(runs: Iterable[Any], speeds: dict[tuple[str, str], float]) -> dict[str, Any]:
    """Runs, environment steps and CPU-hours of ``runs``, in all and per (stage, family, algorithm)."""
    rows: dict[tuple[str, str, str], list[float]] = {}
    from troupe_baselines.study.spec import family_of

    for run in runs:
        key = (run.stage, family_of(run.task), run.label)
        row = rows.setdefault(key, [0, 0, 0.0])
        row[0] += 1
        row[1] += run.timesteps
        row[2] += cpu_seconds(run, speeds) / 3600
    total = [sum(r[i] for r in rows.values()) for i in range(3)]
    return {"rows": rows, "runs": int(total[0]), "steps": int(total[1]), "cpu_hours": total[2]}
