"""kill -9 at any point, then resume: every file of the run folder that holds results equals the uninterrupted run's.

Through the real ``troupe-train`` (a subprocess killed with SIGKILL at a random
moment after its first checkpoint, and one killed in the middle of writing a
checkpoint), and through the Python API (``load_checkpoint`` then ``learn``).
Compared: ``evaluations.npz``, ``progress.csv`` and ``progress.json`` rows (but
their wall-clock ``time/fps``), ``best_model.zip``, ``final_model.zip``, the last
checkpoint, and the TensorBoard scalars as TensorBoard reads them.
"""

from __future__ import annotations

import csv
import json
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from troupe_baselines import IA2C, VDN
from troupe_baselines.common.callbacks import CheckpointCallback, EvalCallback
from troupe_baselines.common.logger import configure_logger
from troupe_baselines.common.save_util import load_model

TRAIN = str(Path(sys.executable).with_name("troupe-train"))
TIMING = "time/fps"  # wall clock: differs between any two runs
RUN_ARGS = {
    "vdn": ["--set", "batch_size=8", "--set", "buffer_size=200"],
    "ia2c": [],
}


def _args(algo: str, out: Path, formats: str = "csv,json,tensorboard") -> list[str]:
    return [
        "--algo", algo, "--env", "lbf/8x8-2p-3f-v0", "--timesteps", "16000", "--seed", "3",
        "--eval-freq", "2000", "--eval-episodes", "5", "--checkpoint-freq", "2000",
        "--out", str(out), "--no-progress", "--log-formats", formats, *RUN_ARGS[algo],
    ]  # fmt: skip


def _run(args: list[str], **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(args, capture_output=True, text=True, timeout=300, **kwargs)


def _rows(path: Path) -> list[dict]:
    if path.suffix == ".csv":
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
    else:
        rows = [json.loads(line) for line in path.read_text().splitlines()]
    return [{k: v for k, v in row.items() if k != TIMING} for row in rows]


def _scalars(run: Path) -> dict[str, list[tuple[int, float]]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run))
    acc.Reload()
    return {
        tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"] if not tag.endswith("fps")
    }


def assert_same_results(run: Path, reference: Path, tensorboard: bool = True) -> None:
    with np.load(run / "evaluations.npz") as got, np.load(reference / "evaluations.npz") as want:
        assert sorted(got.files) == sorted(want.files)
        for name in want.files:
            np.testing.assert_array_equal(got[name], want[name], err_msg=name)
    for name in ("progress.csv", "progress.json"):
        if (reference / name).exists():
            assert _rows(run / name) == _rows(reference / name), name
    for name in ("best_model.zip", "final_model.zip", "checkpoints/last.zip"):
        assert (run / name).read_bytes() == (reference / name).read_bytes(), name
    if tensorboard:
        got, want = _scalars(run), _scalars(reference)
        assert want and got == want


@pytest.fixture(scope="module")
def references(tmp_path_factory) -> dict[str, tuple[Path, float]]:
    """The uninterrupted run of each algorithm, and how long it took."""
    out = {}
    for algo in RUN_ARGS:
        folder = tmp_path_factory.mktemp(f"straight-{algo}")
        start = time.perf_counter()
        done = _run([TRAIN, *_args(algo, folder)])
        assert done.returncode == 0, done.stderr
        out[algo] = (next(folder.iterdir()), time.perf_counter() - start)
    return out


@pytest.mark.parametrize("algo", sorted(RUN_ARGS))
@pytest.mark.parametrize("trial", [0, 1])
def test_kill_anywhere_then_resume_gives_the_uninterrupted_files(algo, trial, references, tmp_path):
    reference, duration = references[algo]
    delay = random.Random(f"{algo}{trial}").uniform(0.0, 0.8 * duration)
    proc = subprocess.Popen([TRAIN, *_args(algo, tmp_path)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    run = tmp_path / reference.name
    deadline = time.monotonic() + 120
    while not (run / "checkpoints" / "last.zip").exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(delay)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    resumed = _run([TRAIN, "--resume", str(run), "--no-progress"])
    assert resumed.returncode == 0, resumed.stderr
    assert_same_results(run, reference)
    again = _run([TRAIN, "--resume", str(run), "--no-progress"])  # a finished run: nothing changes, and it says so
    assert again.returncode == 0 and "already finished" in again.stdout + again.stderr
    assert_same_results(run, reference)


# troupe-train, killed in the middle of writing its second checkpoint
KILL_IN_CHECKPOINT = """
import io, os, signal, sys
from troupe_baselines.common import save_util
real, calls = save_util.atomic_write, []
def atomic_write(path, write):
    if path.name == "last.zip":
        calls.append(path)
        if len(calls) == 2:
            def half_then_die(fh):
                whole = io.BytesIO()
                write(whole)
                fh.write(whole.getvalue()[: len(whole.getvalue()) // 2])
                fh.flush()
                os.kill(os.getpid(), signal.SIGKILL)
            return real(path, half_then_die)
    return real(path, write)
save_util.atomic_write = atomic_write
from troupe_baselines.cli import train_main
sys.exit(train_main(sys.argv[1:]))
"""


def test_a_kill_during_a_checkpoint_write_leaves_the_previous_one(references, tmp_path):
    reference, _ = references["vdn"]
    killed = _run([sys.executable, "-c", KILL_IN_CHECKPOINT, *_args("vdn", tmp_path)])
    assert killed.returncode == -signal.SIGKILL
    run = tmp_path / reference.name
    checkpoints = run / "checkpoints"
    assert [p.name for p in checkpoints.glob(".last.zip.*.tmp")]  # the interrupted write
    metadata = load_model(checkpoints / "last.zip", extra=("resume.json",))[0]  # the first checkpoint, whole
    assert metadata["num_timesteps"] < 4000
    resumed = _run([TRAIN, "--resume", str(run), "--no-progress"])
    assert resumed.returncode == 0, resumed.stderr
    assert not list(checkpoints.glob(".*.tmp"))
    assert_same_results(run, reference)


def lbf():
    import troupe_envs

    return troupe_envs.make("lbf/8x8-2p-3f-v0")


def _learn(model, folder: Path, steps: int, resume_step: int | None = None, keep_all: bool = False):
    model.set_logger(configure_logger(folder, ["csv"], resume_step=resume_step))
    callbacks = [
        EvalCallback(lbf(), 1000, 4, log_path=folder, best_model_save_path=folder),
        CheckpointCallback(1000, folder / "checkpoints", keep_all=keep_all),
    ]
    model.learn(steps - model.num_timesteps, callback=callbacks, reset_num_timesteps=False, log_interval=3)
    model.save(folder / "final_model.zip")


@pytest.mark.parametrize("cls, hyper", [(VDN, {"batch_size": 8}), (IA2C, {"rollout_steps": 5, "n_envs": 2})])
def test_learn_resumed_from_load_checkpoint_writes_the_uninterrupted_files(cls, hyper, tmp_path):
    straight, killed = tmp_path / "straight", tmp_path / "killed"
    _learn(cls(lbf, seed=1, **hyper), straight, 5000)
    _learn(cls(lbf, seed=1, **hyper), killed, 5000, keep_all=True)  # then "killed" after its third checkpoint:
    step = sorted(int(p.stem.split("_")[1]) for p in (killed / "checkpoints").glob("model_*.zip"))[2]
    resumed = cls.load_checkpoint(killed / "checkpoints" / f"model_{step}.zip", env=lbf)
    assert resumed.num_timesteps == step
    _learn(resumed, killed, 5000, resume_step=step)
    assert_same_results(killed, straight, tensorboard=False)
