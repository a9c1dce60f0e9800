"""benchmarks/seed_groups.py runs both sides and prints a row per task and algorithm (its numbers are measured)."""


def test_the_benchmark_prints_a_group_beside_separate_processes(load_script, capsys):
    module = load_script("benchmarks/seed_groups.py")
    args = ["--tasks", "matrix/climbing-v0", "--algos", "ia2c", "--seeds", "2", "--steps", "200", "--rounds", "1"]
    module.main([*args, "--group-threads", "1"])
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| `matrix")]
    assert len(rows) == 1 and rows[0].split(" | ")[1] == "ia2c"
    assert rows[0].endswith("x |") and len(rows[0].split(" | ")) == 5
