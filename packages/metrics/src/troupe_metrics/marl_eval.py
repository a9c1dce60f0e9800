"""marl-eval's normalisation, score matrices and per-step aggregation (Gorsane et al. 2022), on a RunSet.

* **Normalisation** (``data_process_pipeline``): per task, every value is
  mapped to ``(x - min) / (max - min + 1e-6)``, with ``min`` and ``max`` over
  all algorithms, runs and steps of the task, the absolute metrics included,
  and over the per-episode values where a run has them (marl-eval normalises
  each episode's value, then averages: the same number).  marl-eval updates
  the two with ``if ... elif``, so at a step that brings a new minimum it does
  not look for a new maximum; we take the true minimum and maximum.
* **Score matrices** (``create_matrices_for_rliable``): ``{algorithm: (runs,
  tasks)}`` of the (normalised) absolute metric, and ``{algorithm: (runs,
  tasks, steps)}`` of the (normalised) value at each step, for the
  aggregates and sample-efficiency curves of :mod:`troupe_metrics.aggregates`.
* **Per-step aggregation** (``get_and_aggregate_data_single_task``): the mean
  over runs at each step and ``1.96 std / sqrt(n)`` (population std).
  marl-eval divides by ``sqrt(10)`` whatever the number of runs; we divide by
  the square root of the number of runs.
"""

from __future__ import annotations

import numpy as np

from troupe_metrics.runs import Run, RunSet

EPSILON = 1e-6  # marl-eval's guard in the normalisation's denominator


def _values_of(run: Run, metric: str) -> list[np.ndarray]:
    """Every value of ``metric`` the run logged: per episode where known, plus its absolute metric."""
    out = []
    if metric in run.curves:
        episodes = run.episodes.get(metric)
        out += list(episodes.returns) if episodes is not None else [run.curves[metric].values]
    if metric in run.absolute:
        out.append(np.asarray(run.absolute[metric], dtype=np.float64).reshape(-1))
    return out


def bounds(runs: RunSet, metric: str = "return") -> dict[str, tuple[float, float]]:
    """``{task: (min, max)}`` of ``metric`` over every algorithm, run, step and absolute metric of the task."""
    out = {}
    for task, group in runs.group_by("task").items():
        values = [v for run in group for v in _values_of(run, metric) if v.size]
        if not values:
            raise ValueError(f"no run of task {task!r} logged {metric!r}; marl-eval normalises per task")
        everything = np.concatenate(values)
        out[task] = (float(everything.min()), float(everything.max()))
    return out


def _scale(values: np.ndarray, bound: tuple[float, float] | None) -> np.ndarray:
    if bound is None:
        return values
    lo, hi = bound
    return (values - lo) / (hi - lo + EPSILON)


def _layout(runs: RunSet) -> tuple[list[str], list[str], dict[tuple[str, str], RunSet]]:
    """Tasks, algorithms and the runs of each (task, algorithm), which must all hold as many runs."""
    cells = runs.group_by("task", "algorithm")
    tasks, algos = runs.tasks, runs.algorithms
    missing = [f"{a} on {t}" for t in tasks for a in algos if (t, a) not in cells]
    if missing:
        raise ValueError(f"marl-eval's matrices need every algorithm on every task; missing: {', '.join(missing)}")
    counts = {key: len(group) for key, group in cells.items()}
    if len(set(counts.values())) > 1:
        listed = ", ".join(f"{a} on {t}: {n}" for (t, a), n in counts.items())
        raise ValueError(f"marl-eval's matrices need as many runs everywhere, got {listed}")
    return tasks, algos, cells


def score_matrices(
    runs: RunSet, metric: str = "return", normalise: bool = True
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """``(absolute, per_step)``: ``{algorithm: (runs, tasks)}`` and ``{algorithm: (runs, tasks, steps)}``.

    ``absolute`` holds the mean of each run's absolute metric (marl-eval's
    ``absolute_metrics``, the best policy re-evaluated); ``per_step`` the mean
    at each evaluation step, which every run must share in number.
    """
    tasks, algos, cells = _layout(runs)
    scale = bounds(runs, metric) if normalise else {}
    lengths = {len(run.curve(metric)) for group in cells.values() for run in group}
    if len(lengths) > 1:
        raise ValueError(f"marl-eval's per-step matrix needs as many steps in every run, got {sorted(lengths)}")
    n_runs, n_steps = len(next(iter(cells.values()))), lengths.pop()
    absolute = {a: np.empty((n_runs, len(tasks))) for a in algos}
    per_step = {a: np.empty((n_runs, len(tasks), n_steps)) for a in algos}
    for j, task in enumerate(tasks):
        for a in algos:
            for i, run in enumerate(cells[(task, a)]):
                if metric not in run.absolute:
                    raise ValueError(
                        f"run {run.algorithm}/{run.task}/seed {run.seed} ({run.source}) has no absolute {metric!r} "
                        "(marl-eval's absolute_metrics); its per-step scores are in the second matrix"
                    )
                absolute[a][i, j] = _scale(np.mean(run.absolute[metric]), scale.get(task))
                per_step[a][i, j] = _scale(run.curve(metric).values, scale.get(task))
    return absolute, per_step


def per_step_aggregate(
    runs: RunSet, task: str, metric: str = "return", normalise: bool = True
) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``{algorithm: (steps, mean, ci)}`` over the runs of ``task`` at each step; ``ci = 1.96 std / sqrt(n)``."""
    group = runs.filter(task=task)
    if not len(group):
        raise ValueError(f"no run of task {task!r}; tasks are {runs.tasks}")
    bound = bounds(group, metric)[task] if normalise else None
    out = {}
    for algorithm, algo_runs in group.group_by("algorithm").items():
        curves = [r.curve(metric) for r in algo_runs]
        steps = curves[0].steps
        if any(len(c) != len(steps) for c in curves):
            raise ValueError(f"{algorithm} on {task}: the runs hold different numbers of steps; align them first")
        values = np.stack([_scale(c.values, bound) for c in curves])
        out[algorithm] = (steps, values.mean(axis=0), 1.96 * values.std(axis=0) / np.sqrt(values.shape[0]))
    return out
