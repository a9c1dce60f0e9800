"""The examples run (tiny budgets) and report what they promise."""


def test_train_smaclite_reports_a_win_rate(load_script, capsys):
    module = load_script("examples/train_smaclite.py")
    result = module.main(["--steps", "200", "--eval-episodes", "2"])
    assert 0.0 <= result["win_rate"] <= 1.0 and 0.0 <= result["mean_return"] <= 20.0
    assert "win rate" in capsys.readouterr().out


def test_sb3_ppo_trains_both_algorithms_on_both_tasks(load_script, capsys):
    module = load_script("examples/sb3_ppo.py")
    results = module.main(["--steps", "200", "--copies", "4", "--eval-episodes", "4"])
    assert [(r["task"], r["algo"]) for r in results] == [(t, a) for t in module.TASKS for a in module.ALGOS]
    smaclite = [r for r in results if r["task"].startswith("smaclite")]
    assert all(0.0 <= r["won_after"] <= 1.0 for r in smaclite) and all(r["after"] <= 20.0 for r in smaclite)
    assert capsys.readouterr().out.count("mean return") == 4
