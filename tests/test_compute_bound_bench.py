"""benchmarks/compute_bound.py: FLOPs per env step and the bound they put on the steps/s, on a short run."""

import pytest


@pytest.fixture
def bench(load_script):
    return load_script("benchmarks/compute_bound.py")


def test_the_table_gives_each_algorithm_its_flops_and_bound(bench, capsys):
    assert bench.main(["--algos", "vdn", "ia2c", "--steps", "2000", "--copies", "4", "--gemm", "128"]) == 0
    rows = [line.split(" | ") for line in capsys.readouterr().out.splitlines() if line.startswith("| ")][1:]
    assert [row[0][2:] for row in rows] == ["vdn", "ia2c"]
    for row in rows:
        mflops, rate, bound = float(row[1]), float(row[2].replace(",", "")), float(row[4][:-2].replace(",", ""))
        assert mflops > 0.01 and rate > 0 and bound > 0  # the updates' matrix products were counted


def test_the_count_follows_the_network_size(bench):
    """IA2C's GRU layers cost about 6 h^2 FLOPs an agent step each way: twice the width, about four times the FLOPs."""
    narrow, _ = bench.measure("ia2c", "lbf/8x8-2p-3f-v0", 400, n_envs=4, hidden_dim=64)
    wide, _ = bench.measure("ia2c", "lbf/8x8-2p-3f-v0", 400, n_envs=4, hidden_dim=128)
    assert 2.5 < wide / narrow < 4.5


def test_too_few_steps_for_an_update_say_so(bench, capsys):
    assert bench.main(["--algos", "qmix", "--steps", "100", "--copies", "2", "--gemm", "64"]) == 0
    assert "no update in 100 steps: give more --steps" in capsys.readouterr().out


def test_unknown_algorithms_are_refused_by_name(bench):
    with pytest.raises(SystemExit):
        bench.main(["--algos", "qmx"])
