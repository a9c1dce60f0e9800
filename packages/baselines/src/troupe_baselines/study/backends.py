"""Where a study's runs execute: a local process pool (default) or a Ray cluster (:mod:`.ray_backend`).

A backend takes work units (:meth:`submit`: a run, or a seed group's runs) and
hands back finished ones with a result per run (:meth:`wait`); the driver
decides what runs next.  Each unit trains on one core: one torch and one
BLAS thread.  A worker process that dies (a kill, the out-of-memory killer)
fails the runs it held; the driver retries them, and they resume from their
last checkpoint.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any, Protocol

from troupe_baselines.study.plan import Unit
from troupe_baselines.study.worker import execute_in_study

Finished = tuple[Unit, list[dict[str, Any]]]  # a unit and a result per run of it


class Backend(Protocol):
    slots: int  # how many units it trains at once

    def submit(self, unit: Unit) -> None: ...

    def wait(self) -> list[Finished]: ...

    def close(self) -> None: ...


def failed(unit: Unit, error: str) -> list[dict[str, Any]]:
    """The result of each run of a unit that did not come back."""
    return [{"status": "failed", "error": error, "seconds": 0.0} for _ in unit]


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def worker_init() -> None:
    """A pool worker: one BLAS thread, and it dies with the driver (a killed driver leaves no run writing)."""
    os.environ.update({"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"})
    if sys.platform.startswith("linux"):
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


class LocalBackend:
    """A pool of ``workers`` processes (spawned: no state shared with the driver) in this machine."""

    def __init__(self, study_dir: Path, workers: int | None = None) -> None:
        self.study_dir, self.slots = str(study_dir), workers or default_workers()
        self._pool = self._new_pool()
        self._running: dict[Future, Unit] = {}

    def _new_pool(self) -> ProcessPoolExecutor:
        context = multiprocessing.get_context("spawn")
        return ProcessPoolExecutor(self.slots, mp_context=context, initializer=worker_init)

    def submit(self, unit: Unit) -> None:
        runs = [run.to_json() for run in unit]
        try:
            future = self._pool.submit(execute_in_study, runs, self.study_dir)
        except BrokenProcessPool:  # a worker died since the last wait: start a new pool
            self._pool = self._new_pool()
            future = self._pool.submit(execute_in_study, runs, self.study_dir)
        self._running[future] = unit

    def wait(self) -> list[Finished]:
        done, _ = wait(list(self._running), return_when=FIRST_COMPLETED)
        out = []
        broken = False
        for future in done:
            unit = self._running.pop(future)
            try:
                out.append((unit, future.result()))
            except BrokenProcessPool as err:
                broken = True
                out.append((unit, failed(unit, f"its worker process died ({err})")))
        if broken:  # the pool is gone: every unit it still held failed with it
            for future, unit in list(self._running.items()):
                future.exception()  # set at once for a broken pool
                out.append((unit, failed(unit, "its worker pool broke")))
            self._running.clear()
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new_pool()
        return out

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
