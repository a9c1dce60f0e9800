"""The Python API, equal to the study file: ``Study(**keys)``, ``Study.from_file``, ``Study.preset``.

>>> from troupe_baselines.study import Study
>>> study = Study.preset("smoke", tasks=["lbf/8x8-2p-3f-v0"])
>>> study.run("studies/smoke")          # trains, selects, re-evaluates, writes the report
>>> print(study.status("studies/smoke"))
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from troupe_baselines.common.io import atomic_write_json
from troupe_baselines.study.configs import resolve
from troupe_baselines.study.driver import State, check_study_file, execute_stage, is_locked, study_lock
from troupe_baselines.study.plan import PlannedRun, final_runs, search_runs
from troupe_baselines.study.spec import StudySpec, narrow, parse_study
from troupe_baselines.study.worker import is_finished
from troupe_baselines.study.yaml_lines import StudyError, load_yaml


class Study:
    """A study: what to train and how to select and report (see :mod:`troupe_baselines.study.spec`)."""

    def __init__(self, spec: StudySpec | None = None, **keys: Any) -> None:
        self.spec = spec if spec is not None else parse_study(keys, "Study(...)")

    @classmethod
    def from_file(cls, path: str | Path, **narrowing: Any) -> Study:
        return cls(narrow(parse_study(load_yaml(path), str(path)), **narrowing))

    @classmethod
    def preset(cls, name: str, **narrowing: Any) -> Study:
        """A shipped preset (``troupe-study presets``), narrowed with ``tasks=``/``algorithms=``/``seeds=``."""
        from troupe_baselines.study.presets import preset_path

        return cls(narrow(parse_study(load_yaml(preset_path(name)), f"preset {name}"), **narrowing))

    @classmethod
    def in_folder(cls, study_dir: str | Path) -> Study:
        """The study that a study folder holds (its ``study.json``)."""
        path = Path(study_dir) / "study.json"
        if not path.is_file():
            raise StudyError(f"{study_dir} is not a study folder (no study.json); give the --out of troupe-study run")
        return cls(StudySpec.from_json(json.loads(path.read_text())))

    def plan(self, study_dir: str | Path | None = None) -> list[PlannedRun]:
        """Every run: the search's, then the final ones (with the search's selection once it is made)."""
        return search_runs(self.spec) + final_runs(self.spec, selection(self.spec, study_dir))

    def run(
        self,
        study_dir: str | Path,
        backend: str = "local",
        workers: int | None = None,
        address: str | None = None,
        retry_failed: bool = False,
        report: bool = True,
        log: TextIO = sys.stdout,
    ) -> Path:
        """Train every run not yet finished, select, re-evaluate and write the report; resumable."""
        study_dir = Path(study_dir)
        with study_lock(study_dir):
            check_study_file(study_dir, self.spec)
            executor = make_backend(backend, study_dir, workers, address)
            try:
                options = (self.spec.retries, retry_failed, log, self.spec.seed_groups)
                searching = search_runs(self.spec)
                if searching:
                    execute_stage(study_dir, searching, executor, *options)
                    select_search(self.spec, study_dir)
                final = final_runs(self.spec, selection(self.spec, study_dir))
                execute_stage(study_dir, final, executor, *options)
            finally:
                executor.close()
            return self.report(study_dir, workers or executor.slots, locked=True) if report else study_dir

    def report(self, study_dir: str | Path, workers: int = 1, locked: bool = False) -> Path:
        """Select, re-evaluate the selected models (once) and write ``report/``; returns its folder."""
        from troupe_baselines.study.report import write_study_report
        from troupe_baselines.study.selection import prune_models, reevaluate, study_runs

        study_dir = Path(study_dir)
        if not locked:
            with study_lock(study_dir):
                return self.report(study_dir, workers, locked=True)
        done = {}
        if self.spec.reevaluation_episodes:
            done = reevaluate(study_dir, study_runs(study_dir), self.spec.reevaluation_episodes, workers)
        final = [r for r in self.plan(study_dir) if r.stage == "final"]
        if self.spec.models == "selected" and all(is_finished(study_dir / r.run_id) for r in final):
            prune_models(study_dir, done)  # only once every run is in: a later run could change the selection
        return write_study_report(study_dir, self.spec, self.plan(study_dir), done)

    def status(self, study_dir: str | Path) -> str:
        from troupe_baselines.study.status import describe

        return describe(self, Path(study_dir))


def make_backend(name: str, study_dir: Path, workers: int | None, address: str | None) -> Any:
    if name == "local":
        from troupe_baselines.study.backends import LocalBackend

        return LocalBackend(study_dir, workers)
    if name == "ray":
        from troupe_baselines.study.ray_backend import RayBackend

        return RayBackend(study_dir, address=address, workers=workers)
    raise StudyError(f"unknown backend {name!r}; give local or ray")


def selection(spec: StudySpec, study_dir: str | Path | None) -> dict[tuple[str, str], tuple[str, dict]] | None:
    """The search's selected ``(config, hyperparameters)`` per (label, family), once ``search.json`` holds it."""
    if spec.search is None or study_dir is None or not (Path(study_dir) / "search.json").exists():
        return None
    chosen = json.loads((Path(study_dir) / "search.json").read_text())["selected"]
    out = {}
    for key, config in chosen.items():
        label, family = key.split("|")
        out[(label, family)] = next(c for c in resolve(spec, label, family) if c[0] == config)
    return out


def select_search(spec: StudySpec, study_dir: Path) -> None:
    """Pick the best configuration per (label, family) from the finished search runs; write ``search.json``."""
    from troupe_baselines.study.selection import select_configs, study_runs

    runs = study_runs(study_dir, "search")
    chosen, table = select_configs(runs) if len(runs) else ({}, [])
    failed = State(study_dir).failed()
    atomic_write_json(
        study_dir / "search.json",
        {
            "selected": {f"{label}|{family}": config for (label, family), config in sorted(chosen.items())},
            "table": table,
            "failed": sorted(failed),
            "rule": "the configuration with the best mean over seeds at one evaluation step on the tuning task",
        },
    )


def steps_done(folder: Path) -> int:
    """The last evaluated step of a run folder (0 if none yet)."""
    try:
        with np.load(folder / "evaluations.npz") as data:
            return int(data["timesteps"][-1]) if len(data["timesteps"]) else 0
    except (OSError, ValueError, KeyError):
        return 0


__all__ = ["Study", "is_locked"]
