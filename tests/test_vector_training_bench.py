"""benchmarks/vector_training.py runs and prints a row per task and algorithm (its numbers are measured, not tested)."""


def test_the_benchmark_prints_each_setting_beside_the_single_envs(load_script, capsys):
    module = load_script("benchmarks/vector_training.py")
    module.main(["--tasks", "matrix/climbing-v0", "--algos", "ia2c", "vdn", "--copies", "2", "--steps", "300"])
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| `matrix")]
    assert [row.split(" | ")[1] for row in rows] == ["ia2c", "vdn"]
    assert all(row.endswith("x |") and len(row.split(" | ")) == 5 for row in rows)
