"""benchmarks/gpu_check.py: the device path of every algorithm family, run here on the CPU."""

import importlib.util
from pathlib import Path

import torch as th

ROOT = Path(__file__).resolve().parents[1]


def load():
    spec = importlib.util.spec_from_file_location("gpu_check", ROOT / "benchmarks" / "gpu_check.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_check_trains_each_family_on_the_device_and_reports(capsys):
    module = load()
    assert module.main(["--device", "cpu", "--steps", "400", "--copies", "4", "--algos", "qmix", "ia2c", "maddpg"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ") and "FAILED" not in line]
    assert [r.split(" | ")[0][2:] for r in rows[1:]] == ["qmix", "ia2c", "maddpg"]


def test_the_check_trains_seed_groups_on_the_device(capsys):
    args = ["--device", "cpu", "--steps", "200", "--copies", "2", "--algos", "vdn", "ippo", "--seeds", "2"]
    assert load().main(args) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ") and "FAILED" not in line]
    assert [r.split(" | ")[0][2:] for r in rows[1:]] == ["vdn", "ippo"]


def test_without_the_device_it_says_so():
    if not th.cuda.is_available():
        assert load().main(["--device", "cuda", "--algos", "qmix"]) == 2
