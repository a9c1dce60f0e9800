"""Resuming with troupe-train: a new budget, the run's log formats, and finished runs left as they are."""

import json

import pytest

from troupe_baselines.cli import train_main

TINY = ["--no-progress", "--eval-freq", "0", "--eval-episodes", "2", "--checkpoint-freq", "0"]


@pytest.fixture
def finished_run(tmp_path):
    args = ["--algo", "vdn", "--env", "lbf/8x8-2p-3f-v0", "--timesteps", "300", "--set", "batch_size=4", *TINY]
    assert train_main([*args, "--log-formats", "csv,tensorboard", "--out", str(tmp_path)]) == 0
    run = tmp_path / "vdn-lbf_8x8-2p-3f-v0-seed0"
    info = json.loads((run / "run.json").read_text())
    assert info["finished"] and info["num_timesteps"] >= 300 and info["log_formats"] == ["csv", "tensorboard"]
    return run


def snapshot(run):
    return {p.relative_to(run): p.read_bytes() for p in sorted(run.rglob("*")) if p.is_file()}


def test_resuming_a_finished_run_changes_nothing(finished_run, capsys):
    before = snapshot(finished_run)
    steps = json.loads((finished_run / "run.json").read_text())["num_timesteps"]
    capsys.readouterr()
    assert train_main(["--resume", str(finished_run), "--no-progress"]) == 0
    assert capsys.readouterr().err == (
        f"troupe-train: {finished_run} already finished at {steps} steps; give --timesteps M to train further\n"
    )
    assert train_main(["--resume", str(finished_run), "--timesteps", str(steps)]) == 0  # no step more to train
    assert snapshot(finished_run) == before


def test_timesteps_extend_a_run_and_its_log_formats_carry_on(finished_run, capsys):
    events = sorted(finished_run.glob("events.out.tfevents.*"))
    assert events
    size = sum(e.stat().st_size for e in events)
    capsys.readouterr()
    assert train_main(["--resume", str(finished_run), "--timesteps", "600", *TINY[:1]]) == 0
    assert f"troupe-train: training {finished_run} to 600 steps (its budget was 300)" in capsys.readouterr().err
    info = json.loads((finished_run / "run.json").read_text())
    assert info["timesteps"] == 600 and info["finished"] and info["num_timesteps"] >= 600
    assert sum(e.stat().st_size for e in finished_run.glob("events.out.tfevents.*")) > size  # TensorBoard goes on
    # a budget not above what was trained is refused, and --log-formats on resume replaces the run's
    info["finished"] = False  # as if killed after its last checkpoint
    (finished_run / "run.json").write_text(json.dumps(info))
    assert train_main(["--resume", str(finished_run), "--timesteps", "100"]) == 2
    assert "--timesteps 100 is not above the" in capsys.readouterr().err
    assert train_main(["--resume", str(finished_run), "--log-formats", "csv", *TINY[:1]]) == 0
    assert "logging to csv (the run logged to csv,tensorboard)" in capsys.readouterr().err
    assert json.loads((finished_run / "run.json").read_text())["log_formats"] == ["csv"]
