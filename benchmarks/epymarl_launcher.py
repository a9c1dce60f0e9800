"""Runs EPyMARL's own ``src/main.py`` and times its training from the first training rollout.

Used by ``benchmarks/training_speed.py``, in the environment where EPyMARL's requirements are
installed (``make bench-training`` creates ``.venv-epymarl``); it imports nothing of troupe's and
copies none of EPyMARL's code: it runs EPyMARL's ``main.py`` unchanged (``runpy``, as
``__main__``, with EPyMARL's ``src/`` first on ``sys.path``), after three things:

* an empty stand-in module ``smaclite`` when SMAClite is not installed (EPyMARL's
  ``envs/__init__.py`` imports it unconditionally; LBF and RWARE never use it);
* its sacred ``FileStorageObserver`` writes into a temporary folder, removed afterwards,
  instead of EPyMARL's ``results/``;
* its runners' ``run`` and ``close_env`` and its learners' ``train`` are wrapped to take the
  time: the clock starts when the first training rollout starts (``runner.run(test_mode=False)``)
  and stops when ``run_sequential`` closes the envs after its training loop; the greedy test
  episodes that EPyMARL always plays once after its first rollout (its ``last_test_T`` starts
  at ``-test_interval - 1``) are timed apart and taken out, so a huge ``test_interval`` leaves
  training alone.  ``learner.train`` calls are counted.

    python benchmarks/epymarl_launcher.py --epymarl DIR --out result.json -- \\
        --config=qmix --env-config=gymma with env_args.key=... t_max=20000 ...

The result file holds ``t_env`` (env steps of training, EPyMARL's count), ``seconds`` (wall
time of training, tests taken out), ``test_seconds``, ``updates`` and ``steps_per_second``.
"""

from __future__ import annotations

import argparse
import functools
import importlib.util
import json
import os
import runpy
import shutil
import sys
import tempfile
import time
import types


class Clock:
    def __init__(self) -> None:
        self.start: float | None = None
        self.end: float | None = None
        self.t_env = 0
        self.test_seconds = 0.0
        self.updates = 0


def _wrap_runner(cls: type, clock: Clock) -> None:
    run, close_env = cls.run, cls.close_env

    @functools.wraps(run)
    def timed_run(self, test_mode: bool = False, **kwargs):
        t0 = time.perf_counter()
        if not test_mode and clock.start is None:
            clock.start = t0
        out = run(self, test_mode=test_mode, **kwargs)
        if test_mode and clock.start is not None and clock.end is None:
            clock.test_seconds += time.perf_counter() - t0
        return out

    @functools.wraps(close_env)
    def timed_close_env(self, *args, **kwargs):
        if clock.start is not None and clock.end is None:
            clock.end = time.perf_counter()
            clock.t_env = int(self.t_env)
        return close_env(self, *args, **kwargs)

    cls.run, cls.close_env = timed_run, timed_close_env


def _wrap_learner(cls: type, clock: Clock) -> None:
    train = cls.train

    @functools.wraps(train)
    def counted_train(self, *args, **kwargs):
        clock.updates += 1
        return train(self, *args, **kwargs)

    cls.train = counted_train


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if "--" in argv:
        i = argv.index("--")
        own, epymarl_args = argv[:i], argv[i + 1 :]
    else:
        own, epymarl_args = argv, []
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--epymarl", required=True, help="EPyMARL's checkout (holds src/main.py)")
    parser.add_argument("--out", required=True, help="JSON file for the timing")
    args = parser.parse_args(own)
    src = os.path.join(os.path.abspath(args.epymarl), "src")
    main_py = os.path.join(src, "main.py")
    if not os.path.isfile(main_py):
        parser.error(f"no EPyMARL at {args.epymarl} ({main_py} missing)")

    sys.path.insert(0, src)
    if importlib.util.find_spec("smaclite") is None:
        sys.modules["smaclite"] = types.ModuleType("smaclite")  # stand-in: only SMAClite's wrapper uses it

    import learners
    import runners
    from sacred.observers import FileStorageObserver

    clock = Clock()
    for cls in set(runners.REGISTRY.values()):
        _wrap_runner(cls, clock)
    for cls in set(learners.REGISTRY.values()):
        _wrap_learner(cls, clock)
    results = tempfile.mkdtemp(prefix="epymarl_results_")
    FileStorageObserver.create = classmethod(lambda cls, basedir, *a, **k: cls(results, *a, **k))

    sys.argv = [main_py, *epymarl_args]
    try:
        runpy.run_path(main_py, run_name="__main__")
    except SystemExit as exc:  # sacred exits on a failed run
        if exc.code not in (None, 0):
            raise
    finally:
        shutil.rmtree(results, ignore_errors=True)
    if clock.start is None or clock.end is None:
        print("epymarl_launcher: EPyMARL finished without a timed training loop", file=sys.stderr)
        return 1
    seconds = clock.end - clock.start - clock.test_seconds
    record = {
        "t_env": clock.t_env,
        "seconds": seconds,
        "test_seconds": clock.test_seconds,
        "updates": clock.updates,
        "steps_per_second": clock.t_env / seconds,
    }
    with open(args.out, "w") as fh:
        json.dump(record, fh)
    return 0


if __name__ == "__main__":
    sys.exit(main())
