"""envs -> baselines -> metrics: train a few thousand steps and report on the run folder."""

from troupe_baselines.cli import train_main
from troupe_metrics.cli import main as metrics_main


def test_train_then_report(tmp_path, capsys):
    assert (
        train_main(
            [
                "--algo",
                "qmix",
                "--env",
                "lbf/8x8-2p-3f-v0",
                "--timesteps",
                "1500",
                "--eval-freq",
                "500",
                "--eval-episodes",
                "5",
                "--out",
                str(tmp_path / "runs"),
                "--no-progress",
                "--set",
                "batch_size=4",
            ]
        )
        == 0
    )
    capsys.readouterr()
    assert metrics_main(["report", str(tmp_path / "runs"), "--out", str(tmp_path / "report"), "--no-figures"]) == 0
    out = capsys.readouterr().out
    assert "| lbf/8x8-2p-3f-v0 | **" in out and "qmix" in out
    assert (tmp_path / "report" / "max_returns.md").exists()


def test_tensorboard_logs_of_a_run_read_back_without_tensorflow(tmp_path, capsys):
    """SB3's TensorBoard output (through troupe-train) is what troupe-metrics' own parser reads."""
    import numpy as np

    from troupe_metrics.readers.tensorboard import read_events

    args = ["--algo", "vdn", "--env", "lbf/8x8-2p-3f-v0", "--timesteps", "1200", "--eval-freq", "400"]
    args += ["--eval-episodes", "3", "--out", str(tmp_path), "--no-progress", "--set", "batch_size=4"]
    assert train_main([*args, "--log-formats", "csv,tensorboard"]) == 0
    capsys.readouterr()
    events = list(tmp_path.glob("vdn-*/**/events.out.tfevents.*"))
    assert len(events) == 1
    scalars = read_events(events[0])
    steps, values = scalars["eval/mean_reward"]
    assert len(steps) >= 2 and steps == sorted(steps) and np.all(np.isfinite(values))
    assert "time/fps" in scalars
