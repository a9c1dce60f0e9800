"""The main job of ``make demo`` and the benchmark scripts run end to end."""

import pytest


def test_demo_plays_every_benchmark_task_and_writes_frames(load_script, tmp_path, capsys):
    demo = load_script("examples/demo.py")
    demo.main(["--seconds", "0.02", "--out", str(tmp_path)])
    table = capsys.readouterr().out
    expected = demo.benchmark_tasks()
    # LBF, MPE (two with pretrained opponents), RWARE (tiny-2ag, tiny-4ag, small-2ag, small-4ag), SMAC-lite,
    # the 2021 version's matrix games (climbing, five penalty games)
    assert len(expected) == 11 + 4 + 4 + 9 + 6
    assert "matrix/climbing-v0" in expected
    assert "mpe/adversary-pt-v0" in expected and "smaclite/3m-v0" in expected
    assert len(list(tmp_path.glob("*.png"))) == len(expected)
    for task_id in expected:
        assert f"| {task_id} |" in table
        frame = tmp_path / f"{task_id.replace('/', '_')}.png"
        assert frame.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_benchmark_runs_without_the_anchor(load_script, capsys):
    load_script("benchmarks/envs.py").main(["--tasks", "lbf/8x8-2p-3f-v0", "--seconds", "0.05", "--repeats", "1"])
    line = next(x for x in capsys.readouterr().out.splitlines() if "lbf/8x8-2p-3f-v0" in x)
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert float(cells[1].replace(",", "")) > 0


def test_learning_benchmark_re_evaluates_each_seeds_best_model(load_script, tmp_path, capsys):
    learning = load_script("benchmarks/learning.py")
    args = ["--algo", "maddpg", "--task", "mpe/spread-v0", "--steps", "400", "--seeds", "0", "--eval-freq", "200"]
    learning.main([*args, "--eval-episodes", "2", "--best-episodes", "3", "--log-dir", str(tmp_path)])
    out = capsys.readouterr().out
    assert (tmp_path / "maddpg-seed0" / "best_model.zip").is_file()
    row = next(x for x in out.splitlines() if x.startswith("| 0 |"))
    assert len(row.strip("|").split("|")) == 5  # seed, final, max, wall, the best model over 3 episodes
    assert "best models over 3 episodes, each seed at its own best step" in out
    with pytest.raises(SystemExit):
        learning.main([*args, "--best-episodes", "3"])  # nowhere to keep the best models


def test_learning_benchmark_trains_the_seeds_together(load_script, tmp_path, capsys):
    learning = load_script("benchmarks/learning.py")
    args = ["--algo", "ia2c", "--task", "matrix/climbing-v0", "--steps", "500", "--seeds", "0", "1"]
    learning.main([*args, "--eval-freq", "250", "--eval-episodes", "2", "--together", "--log-dir", str(tmp_path)])
    out = capsys.readouterr().out
    assert [x.split("|")[1].strip() for x in out.splitlines() if x.startswith("| 0 |") or x.startswith("| 1 |")] == [
        "0",
        "1",
    ]
    assert "the 2 seeds trained together in one process" in out
    assert (tmp_path / "ia2c-seed1" / "evaluations.npz").is_file()
