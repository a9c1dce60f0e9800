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
