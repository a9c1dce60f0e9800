"""``--backend ray``: each work unit (a run, or a seed group's runs) is a Ray task on an existing cluster
(``pip install "troupe-baselines[ray]"``).

Every task asks for one CPU (``num_cpus=1``; one torch and one BLAS thread).
No shared filesystem is needed: a task trains in a temporary folder on its
node and, after every checkpoint and at the end, sends the files that changed
to a :class:`FolderSink` actor pinned to the driver's node, which writes them
atomically into the study folder.  A task whose worker or node is lost is
rescheduled by Ray (``max_retries``); the new attempt fetches the run's folder
from the sink and resumes from its last checkpoint, exactly.  With a folder
that every node mounts at the same path (``shared_filesystem=True``), tasks
write the study folder directly and nothing is copied: faster for big models
and many evaluations.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from troupe_baselines.study.backends import Finished, failed
from troupe_baselines.study.plan import PlannedRun, Unit
from troupe_baselines.study.yaml_lines import StudyError

SYSTEM_RETRIES = 3  # rescheduling of a task whose worker process or node died


def _ray():
    try:
        import ray
    except ImportError:
        raise StudyError('--backend ray needs Ray: pip install "troupe-baselines[ray]"') from None
    return ray


class FolderSink:
    """The study folder on the driver's node, for tasks on other nodes: files by run, read and written whole."""

    def __init__(self, study_dir: str) -> None:
        self.study_dir = Path(study_dir)

    def files(self, run_id: str) -> dict[str, bytes]:
        folder = self.study_dir / run_id
        if not folder.is_dir():
            return {}
        return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}

    def put(self, run_id: str, files: dict[str, bytes]) -> int:
        from troupe_baselines.common.io import atomic_write_bytes

        for name, data in sorted(files.items(), key=lambda item: item[0] == "run.json"):  # run.json last
            atomic_write_bytes(self.study_dir / run_id / name, data)
        return len(files)


class _Mirror:
    """A run folder on a worker node, sending what changed to the sink."""

    def __init__(self, sink: Any, run_id: str, folder: Path) -> None:
        self.sink, self.run_id, self.folder = sink, run_id, folder
        self.sent: dict[str, tuple[int, int]] = {}

    def fetch(self) -> int:
        """Copy the run's folder from the sink (a rescheduled task resumes from it); returns the files fetched."""
        ray = _ray()
        files = ray.get(self.sink.files.remote(self.run_id))
        for name, data in files.items():
            path = self.folder / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        self.sent = self._stamps()
        return len(files)

    def _stamps(self) -> dict[str, tuple[int, int]]:
        out = {}
        for p in self.folder.rglob("*"):
            if p.is_file() and not p.name.endswith(".tmp"):
                stat = p.stat()
                out[p.relative_to(self.folder).as_posix()] = (stat.st_size, stat.st_mtime_ns)
        return out

    def push(self, _checkpoint: Path | None = None) -> None:
        ray = _ray()
        now = self._stamps()
        changed = {
            name: (self.folder / name).read_bytes() for name, stamp in now.items() if self.sent.get(name) != stamp
        }
        if changed:
            ray.get(self.sink.put.remote(self.run_id, changed))
        self.sent = now


def train_task(unit_json: list[dict[str, Any]], sink: Any, shared_dir: str | None) -> list[dict[str, Any]]:
    """The Ray task: a unit's runs, in the shared study folder or in mirrored temporary folders (one per run)."""
    import ray

    from troupe_baselines.study.worker import execute_unit

    unit = [PlannedRun.from_json(r) for r in unit_json]
    node = ray.get_runtime_context().get_node_id()
    if shared_dir is not None:
        results = execute_unit(unit, [Path(shared_dir) / run.run_id for run in unit])
        return [{**result, "node": node} for result in results]
    scratch = Path(tempfile.mkdtemp(prefix="troupe-study-"))
    try:
        folders = [scratch / run.run_id for run in unit]  # a group's folders stay siblings, as run.json names them
        mirrors = [_Mirror(sink, run.run_id, folder) for run, folder in zip(unit, folders)]
        fetched = []
        for folder, mirror in zip(folders, mirrors):
            folder.mkdir(parents=True)
            fetched.append(mirror.fetch())

        def push(_checkpoint: Path | None = None) -> None:
            for mirror in mirrors:
                mirror.push()

        results = execute_unit(unit, folders, on_checkpoint=push)
        push()  # the end of the unit (or the state it failed in)
        return [{**result, "node": node, "fetched": n} for result, n in zip(results, fetched)]
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


class RayBackend:
    """Runs on a Ray cluster: ``address`` (or ``RAY_ADDRESS``), else the one this process is connected to, else a
    local Ray with ``workers`` CPUs."""

    def __init__(
        self, study_dir: Path, address: str | None = None, workers: int | None = None, shared_filesystem: bool = False
    ) -> None:
        ray = _ray()
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

        self._started = not ray.is_initialized()
        if self._started:
            address = address or os.environ.get("RAY_ADDRESS")
            kwargs = {"address": address} if address else {"num_cpus": workers}
            ray.init(**kwargs, include_dashboard=False, log_to_driver=False)
        self.slots = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        here = ray.get_runtime_context().get_node_id()
        pinned = NodeAffinitySchedulingStrategy(node_id=here, soft=False)
        self.sink = (
            ray.remote(num_cpus=0)(FolderSink).options(scheduling_strategy=pinned).remote(str(study_dir.resolve()))
        )
        self.shared = str(study_dir.resolve()) if shared_filesystem else None
        self._task = ray.remote(num_cpus=1, max_retries=SYSTEM_RETRIES)(train_task)
        self._running: dict[Any, Unit] = {}
        self.nodes: list[str] = []  # the node of each finished run, in order (tests read it)

    def submit(self, unit: Unit) -> None:
        self._running[self._task.remote([run.to_json() for run in unit], self.sink, self.shared)] = unit

    def wait(self) -> list[Finished]:
        ray = _ray()
        ready, _ = ray.wait(list(self._running), num_returns=1)
        out = []
        for ref in ready:
            unit = self._running.pop(ref)
            try:
                results = ray.get(ref)
                self.nodes.extend(result.get("node", "") for result in results)
            except Exception as err:  # the task's node died more often than Ray retries, or Ray failed
                results = failed(unit, f"Ray: {type(err).__name__}: {err}".split("\n")[0])
            out.append((unit, results))
        return out

    def close(self) -> None:
        ray = _ray()
        ray.kill(self.sink)
        if self._started:
            ray.shutdown()
