"""benchmarks/training_speed.py: without EPyMARL it says so and times ours alone (tiny budget);
the EPyMARL command names its shipped config and only changes the cadence."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def speed(monkeypatch, load_script):
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))  # its table module, as when run as a script
    return load_script("benchmarks/training_speed.py")


def test_without_epymarl_it_says_so_and_times_ours_alone(speed, tmp_path, capsys):
    args = ["--tasks", "lbf", "--algos", "vdn", "--steps", "300", "--rounds", "1"]
    results = speed.main([*args, "--epymarl", str(tmp_path / "no-epymarl"), "--json", str(tmp_path / "runs.json")])
    out = capsys.readouterr().out
    assert "EPyMARL not installed" in out and "timing ours alone" in out
    (row,) = [line for line in out.splitlines() if line.startswith("| lbf |")]
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1] == "VDN (MLP 64)" and float(cells[2].replace(",", "")) > 0  # ours steps/s
    assert cells[3:6] == ["- (not installed)", "-", "-"]
    assert cells[6].endswith("%)")  # the replay buffer's memory per episode
    (runs,) = results.values()
    assert [r["side"] for r in runs] == ["ours"] and runs[0]["t_env"] >= 300
    speed.main(["--table-from", str(tmp_path / "runs.json")])  # the recorded runs give the same row
    assert row in capsys.readouterr().out


def test_epymarl_command_runs_its_shipped_config_with_only_the_cadence_changed(speed, tmp_path):
    command = speed.epymarl_command(tmp_path, "central_v", "rware", 20_000, 3, "out.json")
    assert command[1].endswith("epymarl_launcher.py")
    epymarl = command[command.index("--") + 1 :]
    assert epymarl[:3] == ["--config=maa2c", "--env-config=gymma", "with"]
    settings = dict(arg.split("=", 1) for arg in epymarl[3:])
    assert settings["env_args.key"] == "rware:rware-tiny-4ag-v2" and settings["env_args.time_limit"] == "500"
    assert settings["t_max"] == "20000" and settings["seed"] == "3"
    assert int(settings["test_interval"]) > 20_000 and int(settings["learner_log_interval"]) > 20_000
    # a task's override is set on both sides and named in the table
    maddpg = speed.epymarl_command(tmp_path, "maddpg", "rware", 20_000, 0, "out.json")
    assert "buffer_size=5000" in maddpg
    assert speed.label("rware", "maddpg") == "MADDPG (GRU 128, batch 32, buffer_size 5000)"
    assert speed.label("lbf", "maddpg") == "MADDPG (GRU 128, batch 32)"
