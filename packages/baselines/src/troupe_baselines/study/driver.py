"""The study driver: one per study folder (a lock), runs the stages, retries failures, keeps the state.

The study folder holds ``study.json`` (the checked study; a different study in
the same folder is refused), ``state.json`` (attempts, errors and failures,
written atomically), ``.lock`` (held by the running driver; the kernel frees it
when the driver dies, so a killed study needs no clean-up) and the run folders.
A run is done when its ``run.json`` says ``finished``: the same command after a
kill skips those, and the others resume from their checkpoints.
"""

from __future__ import annotations

import fcntl
import json
import os
import sys
import time
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TextIO

from troupe_baselines.common.io import atomic_write_json
from troupe_baselines.study.backends import Backend
from troupe_baselines.study.estimate import cpu_seconds, shipped_speeds
from troupe_baselines.study.plan import PlannedRun, longest_first, units
from troupe_baselines.study.spec import StudySpec
from troupe_baselines.study.worker import is_finished
from troupe_baselines.study.yaml_lines import StudyError


@contextmanager
def study_lock(study_dir: Path) -> Iterator[None]:
    """Hold the study folder's lock, or refuse: two drivers on one folder would corrupt it."""
    study_dir.mkdir(parents=True, exist_ok=True)
    fh = open(study_dir / ".lock", "a+")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.seek(0)
        holder = fh.read().strip() or "another process"
        fh.close()
        raise StudyError(
            f"{study_dir} is in use by another troupe-study driver ({holder}); wait for it to end or stop it, "
            "then run the same command again"
        ) from None
    fh.truncate(0)
    fh.write(f"pid {os.getpid()}, since {time.strftime('%Y-%m-%d %H:%M:%S')}")
    fh.flush()
    try:
        yield
    finally:
        fcntl.flock(fh, fcntl.LOCK_UN)
        fh.close()


def is_locked(study_dir: Path) -> bool:
    """Whether a driver holds the study folder now."""
    path = study_dir / ".lock"
    if not path.exists():
        return False
    with open(path, "a+") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(fh, fcntl.LOCK_UN)
    return False


def check_study_file(study_dir: Path, spec: StudySpec) -> None:
    """Write ``study.json``, or refuse if the folder holds a different study."""
    path = study_dir / "study.json"
    wanted = spec.to_json()
    if path.exists():
        held = StudySpec.from_json(json.loads(path.read_text())).to_json()  # a key added since: its default
        if held != wanted:
            keys = sorted(k for k in set(held) | set(wanted) if held.get(k) != wanted.get(k))
            raise StudyError(
                f"{study_dir} holds another study (its study.json differs in {', '.join(keys)}); "
                "run the same study file and options to continue it, or give a new --out"
            )
        return
    atomic_write_json(path, wanted)


class State:
    """``state.json``: per run its attempts, errors, and whether it failed for good; written atomically."""

    def __init__(self, study_dir: Path) -> None:
        self.path = study_dir / "state.json"
        self.data: dict[str, Any] = json.loads(self.path.read_text()) if self.path.exists() else {"runs": {}}

    def run(self, run_id: str) -> dict[str, Any]:
        return self.data["runs"].setdefault(run_id, {"attempts": 0, "errors": [], "status": "left"})

    def set(self, run_id: str, **values: Any) -> None:
        self.run(run_id).update(values)
        self.save()

    def save(self) -> None:
        atomic_write_json(self.path, self.data)

    def failed(self) -> dict[str, dict[str, Any]]:
        return {k: v for k, v in self.data["runs"].items() if v["status"] == "failed"}


def execute_stage(
    study_dir: Path,
    runs: list[PlannedRun],
    backend: Backend,
    retries: int,
    retry_failed: bool = False,
    log: TextIO = sys.stdout,
    seed_groups: bool = False,
) -> None:
    """Train every run of ``runs`` not yet finished, ``backend.slots`` units at a time, longest first.

    A unit is a run, or with ``seed_groups`` the seeds of a configuration as
    one seed group (:func:`~troupe_baselines.study.plan.units`).  A failed run
    is tried again at once, up to ``retries`` more times (resuming from its
    checkpoint; a group's failed runs as a group), then recorded as failed; the
    others go on.  Runs recorded as failed by an earlier driver are left so
    unless ``retry_failed``.
    """
    state = State(study_dir)
    state.data["slots"] = backend.slots  # for the ETA of troupe-study status
    todo = []
    for run in runs:
        if is_finished(study_dir / run.run_id):
            if state.run(run.run_id)["status"] != "done":
                state.run(run.run_id)["status"] = "done"
            continue
        record = state.run(run.run_id)
        if record["status"] == "failed" and not retry_failed:
            continue
        if record["status"] == "running":  # its driver was killed: that attempt does not count
            record["attempts"] = max(record["attempts"] - 1, 0)
        record.update(status="left", attempts=0 if record["status"] == "failed" else record["attempts"])
        todo.append(run)
    state.save()
    speeds = shipped_speeds()
    queue = deque(units(longest_first(todo, speeds), seed_groups))
    progress = Progress(len(runs), len(runs) - len(todo), sum(cpu_seconds(r, speeds) for r in todo), log, speeds)
    running = 0
    while queue or running:
        while queue and running < backend.slots:
            unit = queue.popleft()
            backend.submit(unit)
            running += 1
            for run in unit:
                state.set(run.run_id, status="running", attempts=state.run(run.run_id)["attempts"] + 1)
        for unit, results in backend.wait():
            running -= 1
            progress.running = running
            again = [run for run, result in zip(unit, results) if not _record(state, progress, run, result, retries)]
            if again:
                queue.appendleft(tuple(again))


def _record(state: State, progress: Progress, run: PlannedRun, result: dict[str, Any], retries: int) -> bool:
    """Record a run's result; ``False`` if it failed and is to be tried again."""
    speeds = progress.speeds
    record = state.run(run.run_id)
    if result["status"] == "done":
        where = {k: result[k] for k in ("node", "fetched") if k in result}  # Ray: where it ran, what it resumed
        state.set(run.run_id, status="done", seconds=record.get("seconds", 0.0) + result["seconds"], **where)
        progress.finished(run, result, len(state.failed()), cpu_seconds(run, speeds))
        return True
    record["errors"].append(result["error"])
    if record["attempts"] <= retries:
        state.set(run.run_id, status="left")
        progress.say(f"{run.run_id} failed ({result['error']}); trying again (attempt {record['attempts'] + 1})")
        return False
    progress.left -= cpu_seconds(run, speeds)
    state.set(run.run_id, status="failed", error=result["error"], traceback=result.get("traceback", ""))
    progress.say(f"{run.run_id} FAILED after {record['attempts']} attempt(s): {result['error']}")
    return True


class Progress:
    """One line per finished run: runs done / running / failed, env steps, steps/s and the ETA.

    The ETA scales the estimated time of the runs left (``presets/data/speeds.yaml``)
    by how long the runs finished so far took against their estimate.
    """

    def __init__(
        self, total: int, done: int, estimated: float, log: TextIO, speeds: dict[tuple[str, str], float]
    ) -> None:
        self.total, self.done, self.left, self.log = total, done, estimated, log
        self.start, self.steps, self.estimated_done = time.monotonic(), 0, 0.0
        self.running = 0  # units training now
        self.speeds = speeds  # the estimate's, for each run's share of it

    def say(self, text: str) -> None:
        print(f"troupe-study: {text}", file=self.log, flush=True)

    def finished(self, run: PlannedRun, result: dict[str, Any], failed: int, estimate: float) -> None:
        self.done += 1
        self.steps += result["steps"]
        self.estimated_done += estimate
        self.left -= estimate
        elapsed = time.monotonic() - self.start
        eta = elapsed / max(self.estimated_done, 1e-9) * max(self.left, 0.0)
        self.say(
            f"[{self.done}/{self.total} done, {self.running} running, {failed} failed] {run.run_id}: "
            f"{result['steps']:,} steps in {result['seconds']:.0f} s; study {self.steps / max(elapsed, 1e-9):,.0f} "
            f"steps/s, ETA {format_duration(eta) if self.done + failed < self.total else 'done'}"
        )


def format_duration(seconds: float) -> str:
    if seconds != seconds:  # NaN
        return "unknown"
    minutes, secs = divmod(int(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min" if hours else f"{minutes} min {secs:02d} s"
