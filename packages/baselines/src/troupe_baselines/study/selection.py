"""Selection and re-evaluation: the paper's protocol on a study's finished runs.

* The search selects, per (algorithm, family), the configuration with the best
  mean over seeds at one evaluation step on the family's tuning task
  (:func:`select_configs`, with the table of every configuration's best mean).
* Per (task, algorithm), the configuration and step with the best mean over
  seeds is selected (``troupe_metrics.paper.best_configuration``), and each
  seed's model saved at that step is re-evaluated over ``episodes`` episodes
  (:func:`reevaluate`); Table 3 takes the mean of those returns per seed.
"""

from __future__ import annotations

import dataclasses
import json
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from troupe_baselines.common.io import atomic_write_json
from troupe_baselines.study.spec import family_of

REEVALUATION_SEED = 7_000_003  # plus the run's seed: the episodes of a re-evaluation repeat exactly


def study_runs(study_dir: Path, stage: str = "runs") -> Any:
    """The finished runs of a stage (``runs`` or ``search``) as a troupe_metrics ``RunSet``.

    Each run carries its study label as ``algorithm`` and its configuration's
    name as ``config_id``; ``source`` is its folder.
    """
    import warnings

    from troupe_metrics import RunSet, load_runs

    folder = Path(study_dir) / stage
    if not folder.is_dir():
        return RunSet()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a run in progress may have an empty evaluations file
        found = load_runs(folder)
    out = []
    for run in found:
        info = json.loads((Path(run.source) / "run.json").read_text())
        if info.get("finished") and "study" in info:
            out.append(dataclasses.replace(run, algorithm=info["study"]["label"], config_id=info["study"]["config"]))
    return RunSet(out)


def run_id(study_dir: Path, run: Any) -> str:
    return Path(run.source).resolve().relative_to(Path(study_dir).resolve()).as_posix()


def best_mean(group: Any, metric: str = "return") -> tuple[float, float]:
    """The best mean over seeds of one configuration's runs, and its step."""
    from troupe_metrics.align import align

    grid, values = align([r.curve(metric) for r in group])
    means = np.nanmean(values, axis=0)
    k = int(np.nanargmax(means))
    return float(means[k]), float(grid[k])


def select_configs(search: Any, metric: str = "return") -> tuple[dict[tuple[str, str], str], list[dict[str, Any]]]:
    """``({(label, family): config}, table)``: the search's best configuration per algorithm and family."""
    from troupe_metrics.paper import best_configuration

    chosen, table = {}, []
    for (task, label), group in search.group_by("task", "algorithm").items():
        cid, _, _ = best_configuration(group, metric)
        chosen[(label, family_of(task))] = cid
        for config, runs in group.group_by("config_id").items():
            mean, step = best_mean(runs, metric)
            row = {"family": family_of(task), "task": task, "algorithm": label, "config": config}
            table.append({**row, "seeds": len(runs), "best_mean": mean, "step": step, "selected": config == cid})
    return chosen, table


def selected_steps(runs: Any, metric: str = "return") -> dict[tuple[str, str], tuple[str, float, Any]]:
    """Per (task, label): the configuration, the step with the best mean over seeds, and its runs."""
    from troupe_metrics.paper import best_configuration

    return {key: best_configuration(group, metric) for key, group in runs.group_by("task", "algorithm").items()}


def _nearest_step(run: Any, step: float, metric: str = "return") -> int:
    steps = run.curve(metric).steps
    return int(steps[int(np.argmin(np.abs(steps - step)))])


def _reevaluate_one(folder: str, step: int, episodes: int) -> list[float]:
    import torch as th

    from troupe_baselines import ALGORITHMS
    from troupe_baselines.cli_input import make_env_factory

    th.set_num_threads(1)
    info = json.loads((Path(folder) / "run.json").read_text())
    factory = make_env_factory(info["env"])
    model = ALGORITHMS[info["algorithm"]].load(Path(folder) / "models" / f"model_{step}.zip", env=factory())
    env = factory()
    result = model.evaluate(env, episodes, seed=REEVALUATION_SEED + int(info["seed"]))
    return [float(r) for r in result["returns"]]


def reevaluate(study_dir: Path, runs: Any, episodes: int, workers: int) -> dict[str, dict[str, Any]]:
    """Re-evaluate each selected run's model at the selected step; ``reevaluation.json`` keeps them.

    Entries already there for the same step and number of episodes are kept,
    so a resumed study does not repeat them.
    """
    path = Path(study_dir) / "reevaluation.json"
    done = json.loads(path.read_text()) if path.exists() else {}
    jobs = {}
    for _config, step, group in selected_steps(runs).values():
        for run in group:
            rid, own = run_id(study_dir, run), _nearest_step(run, step)
            have = done.get(rid)
            if have is None or have["step"] != own or len(have["returns"]) != episodes:
                jobs[rid] = (run.source, own)
    if jobs:
        from troupe_baselines.study.backends import worker_init

        size = max(1, min(workers, len(jobs)))
        with ProcessPoolExecutor(size, mp_context=get_context("spawn"), initializer=worker_init) as pool:
            futures = {rid: pool.submit(_reevaluate_one, src, step, episodes) for rid, (src, step) in jobs.items()}
            for rid, future in futures.items():
                done[rid] = {"step": jobs[rid][1], "returns": future.result()}
        atomic_write_json(path, dict(sorted(done.items())))
    return done


def with_reevaluations(study_dir: Path, runs: Any, done: dict[str, dict[str, Any]], metric: str = "return") -> Any:
    """``runs`` whose per-episode returns at the re-evaluated step are the re-evaluation's."""
    from troupe_metrics import EpisodeReturns, RunSet

    out = []
    for run in runs:
        entry = done.get(run_id(study_dir, run))
        if entry is None:
            out.append(run)
            continue
        steps = run.curve(metric).steps
        old = run.episodes.get(metric)
        returns = [old.at(s) if old is not None and old.at(s) is not None else np.array([]) for s in steps]
        returns[int(np.flatnonzero(steps == entry["step"])[0])] = np.asarray(entry["returns"])
        episodes = {**run.episodes, metric: EpisodeReturns(steps, tuple(returns))}
        out.append(dataclasses.replace(run, episodes=episodes))
    return RunSet(out)


def prune_models(study_dir: Path, done: dict[str, dict[str, Any]]) -> int:
    """``models: selected``: delete every kept model but the re-evaluated step's; returns how many."""
    removed = 0
    for models in sorted(Path(study_dir).glob("*/*/*/*/seed*/models")):
        keep = done.get(models.parent.resolve().relative_to(Path(study_dir).resolve()).as_posix(), {}).get("step")
        for path in models.glob("model_*.zip"):
            if path.name != f"model_{keep}.zip":
                path.unlink()
                removed += 1
    return removed
