"""benchmarks/gpu_check.py: the device path of every algorithm family, run here on the CPU."""

import pytest
import torch as th


@pytest.fixture
def bench(load_script):
    return load_script("benchmarks/gpu_check.py")


def test_the_check_trains_each_family_on_the_device_and_reports(bench, capsys):
    assert bench.main(["--device", "cpu", "--steps", "400", "--copies", "4", "--algos", "qmix", "ia2c", "maddpg"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ") and "FAILED" not in line]
    assert [r.split(" | ")[0][2:] for r in rows[1:]] == ["qmix", "ia2c", "maddpg"]


def test_the_check_trains_seed_groups_on_the_device(bench, capsys):
    args = ["--device", "cpu", "--steps", "200", "--copies", "2", "--algos", "vdn", "ippo", "--seeds", "2"]
    assert bench.main(args) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ") and "FAILED" not in line]
    assert [r.split(" | ")[0][2:] for r in rows[1:]] == ["vdn", "ippo"]


def test_without_the_device_it_says_so(bench):
    if not th.cuda.is_available():
        assert bench.main(["--device", "cuda", "--algos", "qmix"]) == 2
