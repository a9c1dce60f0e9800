"""The examples run (tiny budgets) and report what they promise."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_train_smaclite_reports_a_win_rate(capsys):
    spec = importlib.util.spec_from_file_location("train_smaclite", ROOT / "examples" / "train_smaclite.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    result = module.main(["--steps", "200", "--eval-episodes", "2"])
    assert 0.0 <= result["win_rate"] <= 1.0 and 0.0 <= result["mean_return"] <= 20.0
    assert "win rate" in capsys.readouterr().out
