"""Refused input through the real console scripts: one line on stderr, exit status 2, no traceback, nothing written."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

TASK = "lbf/8x8-2p-3f-v0"
NEW = ["--algo", "qmix", "--env", TASK, "--timesteps", "100", "--no-progress"]


def refused(command: str, args: list[str], env: dict[str, str] | None = None) -> str:
    """Run ``command`` (troupe-train or troupe-eval) and return its one-line refusal."""
    done = subprocess.run(
        [str(Path(sys.executable).with_name(command)), *args],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, **(env or {})},
    )
    assert done.returncode == 2, (done.returncode, done.stdout, done.stderr)
    assert "Traceback" not in done.stderr, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{command}: "), done.stderr
    return lines[0]


@pytest.mark.parametrize(
    ("args", "problem"),
    [
        (["--algo", "qmix", "--env", "lbf/nope-v0"], "unknown task 'lbf/nope-v0'"),
        ([*NEW, "--set", "learning_rate=fast"], "learning_rate must be a number > 0, got 'fast'"),
        ([*NEW, "--set", "gamma=2"], "gamma must be a number in (0, 1], got 2"),
        ([*NEW, "--set", "batch_size=-4"], "batch_size must be an integer >= 1, got -4"),
        ([*NEW, "--set", "hidden_dim=0"], "hidden_dim must be an integer >= 1, got 0"),
        ([*NEW, "--config", "missing.yaml"], "--config missing.yaml: cannot read it"),
        ([*NEW, "--threads", "0"], "--threads: must be an integer >= 1, got '0'"),
        (["--algo", "qmix", "--env", TASK, "--timesteps", "-100"], "--timesteps: must be an integer >= 1, got '-100'"),
        ([*NEW, "--eval-episodes", "0"], "--eval-episodes: must be an integer >= 1"),
        ([*NEW, "--eval-freq", "-1"], "--eval-freq: must be an integer >= 0"),
        ([*NEW, "--checkpoint-freq", "-5"], "--checkpoint-freq: must be an integer >= 0"),
        ([*NEW, "--log-formats", "csv,bogus"], "unknown log format(s) 'bogus'; the formats are stdout, csv, json"),
    ],
)
def test_train_refuses_bad_input_before_making_the_run_folder(args, problem, tmp_path):
    out = tmp_path / "runs"
    assert problem in refused("troupe-train", [*args, "--out", str(out)])
    assert not out.exists()


def test_train_without_tensorboard_refuses_its_log_format_before_writing(tmp_path):
    missing = tmp_path / "site" / "tensorboard"  # an importable tensorboard that fails as a missing one
    missing.mkdir(parents=True)
    (missing / "__init__.py").write_text("raise ImportError('No module named tensorboard')\n")
    path = os.pathsep.join(p for p in [str(tmp_path / "site"), os.environ.get("PYTHONPATH")] if p)
    out = tmp_path / "runs"
    args = [*NEW, "--log-formats", "csv,tensorboard", "--out", str(out)]
    assert "pip install tensorboard" in refused("troupe-train", args, env={"PYTHONPATH": path})
    assert not out.exists()


@pytest.fixture
def run_folder(tmp_path) -> Path:
    """A run folder as troupe-train leaves it (resuming stops at the flags, before its checkpoint is read)."""
    run = tmp_path / "vdn-run"
    run.mkdir()
    info = {
        "algorithm": "vdn",
        "env": TASK,
        "seed": 0,
        "timesteps": 1000,
        "eval_freq": 500,
        "eval_episodes": 5,
        "checkpoint_freq": 500,
        "log_formats": ["csv"],
        "hyperparameters": {"batch_size": 8, "n_envs": 1},
    }
    (run / "run.json").write_text(json.dumps(info))
    return run


@pytest.mark.parametrize(
    ("args", "problem"),
    [
        (["--algo", "qmix"], "--algo qmix differs from the run's vdn"),
        (["--env", "lbf/8x8-3p-1f-coop-v0"], f"--env lbf/8x8-3p-1f-coop-v0 differs from the run's {TASK}"),
        (["--seed", "3"], "--seed 3 differs from the run's 0"),
        (["--set", "batch_size=16"], "--config/--set would change batch_size=16 (the run has 8)"),
    ],
)
def test_resume_refuses_flags_that_change_the_run(run_folder, args, problem):
    before = (run_folder / "run.json").read_bytes()
    assert problem in refused("troupe-train", ["--resume", str(run_folder), *args])
    assert (run_folder / "run.json").read_bytes() == before and sorted(os.listdir(run_folder)) == ["run.json"]


@pytest.mark.parametrize(
    ("args", "problem"),
    [
        (["{tmp}/missing/folder"], "missing/folder does not exist; give a run folder of troupe-train"),
        (["{tmp}"], "is not a run folder (no run.json"),
        (["{tmp}", "--episodes", "-3"], "--episodes: must be an integer >= 1, got '-3'"),
        (["{tmp}/model.zip", "--env", TASK], "model.zip: is not a zip file"),
    ],
)
def test_eval_refuses_bad_input(args, problem, tmp_path):
    (tmp_path / "model.zip").write_bytes(b"not a zip file")
    assert problem in refused("troupe-eval", [a.format(tmp=tmp_path) for a in args])
