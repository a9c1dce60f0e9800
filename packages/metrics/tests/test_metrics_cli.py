"""The ``troupe-metrics`` console script on awkward input: its own reports, duplicate runs, SB3 logs without
evaluations, refused input; and the figures' layout."""

import json
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from troupe_metrics import DuplicateRunWarning, LogFormatError, load_runs
from troupe_metrics.writers import REPORT_MARKER

LOGS = Path(__file__).parent / "data" / "logs"
QMIX = LOGS / "epymarl" / "qmix" / "lbforaging:Foraging-8x8-2p-3f-v3"
TABLES = ("max_returns.csv", "average_returns.csv", "normalised_returns.csv", "runs.csv", "aggregates.csv")


def troupe_metrics(*args: str | Path) -> subprocess.CompletedProcess:
    """The installed console script (``python -m troupe_metrics.cli`` where it is not installed)."""
    script = Path(sys.executable).with_name("troupe-metrics")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "troupe_metrics.cli"]
    return subprocess.run([*command, *map(str, args)], capture_output=True, text=True, timeout=120)


def tables_of(folder: Path) -> dict[str, str]:
    return {name: (folder / name).read_text() for name in TABLES}


# ------------------------------------------------------- its own output folder
def test_a_second_report_into_the_logs_folder_gives_the_same_tables(tmp_path):
    runs = tmp_path / "runs"
    shutil.copytree(LOGS / "epymarl", runs)
    out = runs / "report"
    out.mkdir()
    (out / "aggregates.csv").write_text("algorithm,median\nqmix,0.1\n")  # left by a version without the marker
    first = troupe_metrics("report", runs, "--out", out, "--bootstrap", "20")
    assert first.returncode == 0, first.stderr
    assert (out / REPORT_MARKER).is_file()
    written = tables_of(out)
    second = troupe_metrics("report", runs, "--out", out, "--bootstrap", "20")
    assert second.returncode == 0, second.stderr
    assert second.stdout == first.stdout and second.stderr == first.stderr == ""
    assert tables_of(out) == written
    assert "4 runs: 2 algorithms x 1 tasks" in second.stdout


def test_report_folders_are_skipped_wherever_they_are(tmp_path):
    shutil.copytree(LOGS / "epymarl", tmp_path / "runs")
    old = tmp_path / "runs" / "old"
    assert troupe_metrics("report", tmp_path / "runs", "--out", old, "--no-figures").returncode == 0
    assert len(load_runs(tmp_path / "runs")) == 4  # without exclude=: the marker alone
    with pytest.raises(LogFormatError, match=r"is a troupe-metrics report.*give its runs\.csv"):
        load_runs(old)
    assert len(load_runs(old / "runs.csv")) == 4  # the report's runs, read back on request


# ------------------------------------------------------------- duplicate runs
def _truncate(run_folder: Path, keep: int) -> None:
    """Cut every metric of a sacred run to its first ``keep`` points (a run stopped early)."""
    path = run_folder / "metrics.json"
    metrics = json.loads(path.read_text())
    for entry in metrics.values():
        for key in ("steps", "values", "timestamps"):
            if key in entry:
                entry[key] = entry[key][:keep]
    path.write_text(json.dumps(metrics))


def test_a_copied_run_is_counted_once_with_a_warning_naming_both(tmp_path):
    shutil.copytree(LOGS / "epymarl", tmp_path / "runs")
    task = tmp_path / "runs" / "qmix" / QMIX.name
    _truncate(task / "1", keep=5)  # the original stopped early ...
    shutil.copytree(QMIX / "1", task / "1-resumed")  # ... and its resumed copy ran to the end
    with pytest.warns(DuplicateRunWarning) as caught:
        runs = load_runs(tmp_path / "runs")
    assert len(runs) == 4
    [kept] = runs.filter(algorithm="qmix", seed=1)
    assert kept.source == str(task / "1-resumed")
    [message] = [str(w.message) for w in caught]
    assert str(task / "1") + " and " in message and f"using {task / '1-resumed'}" in message
    assert f"leaving out {task / '1'}" in message

    result = troupe_metrics("report", tmp_path / "runs", "--no-figures", "--bootstrap", "20")
    assert result.returncode == 0, result.stderr
    [line] = result.stderr.splitlines()
    assert line.startswith("troupe-metrics: warning: ") and str(task / "1-resumed") in line
    assert "4 runs" in result.stdout
    reference = troupe_metrics("report", LOGS / "epymarl", "--no-figures", "--bootstrap", "20")
    assert result.stdout == reference.stdout  # the full run, once: the same tables as the untouched logs


def test_seeds_of_different_configurations_are_not_duplicates(tmp_path):
    shutil.copytree(QMIX / "1", tmp_path / "lr-a")
    shutil.copytree(QMIX / "1", tmp_path / "lr-b")
    config = json.loads((tmp_path / "lr-b" / "config.json").read_text())
    config["lr"] = config["lr"] * 2
    (tmp_path / "lr-b" / "config.json").write_text(json.dumps(config))
    with warnings.catch_warnings():
        warnings.simplefilter("error", DuplicateRunWarning)
        assert len(load_runs(tmp_path)) == 2


# ------------------------------------------------- SB3 without an EvalCallback
def test_sb3_without_evaluations_falls_back_to_the_training_return(tmp_path):
    shutil.copytree(LOGS / "sb3", tmp_path / "sb3")
    result = troupe_metrics("report", tmp_path / "sb3", "--out", tmp_path / "report", "--no-figures")
    assert result.returncode == 0, result.stderr
    assert "the report uses 'train_return'" in result.stdout and "curve 'train_return'" in result.stdout
    assert result.stderr == ""  # no warnings from the Monitor episodes' uneven steps
    asked = troupe_metrics("report", tmp_path / "sb3", "--metric", "train_return", "--no-figures")
    assert asked.returncode == 0 and "the report uses" not in asked.stdout  # asked for: nothing to announce
    assert (
        result.stdout.split("## Maximum returns")[1].split("wrote tables")[0]
        == asked.stdout.split("## Maximum returns")[1]
    )
    refused = troupe_metrics("report", tmp_path / "sb3", "--metric", "return")
    assert refused.returncode == 2 and "no run has a 'return' curve" in refused.stderr  # no fallback when asked


def test_sb3_progress_csv_alone_gives_rollout_ep_rew_mean(tmp_path):
    for seed in (0, 1):
        folder = tmp_path / "ppo" / f"seed_{seed}"
        folder.mkdir(parents=True)
        rows = [f"{512 * k},{10.0 * k + seed},0.5" for k in range(1, 7)]
        (folder / "progress.csv").write_text("time/total_timesteps,rollout/ep_rew_mean,train/loss\n" + "\n".join(rows))
    result = troupe_metrics("report", tmp_path / "ppo", "--task", "CartPole-v1", "--out", tmp_path / "report")
    assert result.returncode == 0, result.stderr
    assert "'train_return'" in result.stdout and "rollout/ep_rew_mean" in result.stdout
    written = np.genfromtxt(tmp_path / "report" / "runs.csv", delimiter=",", names=True, dtype=None, encoding=None)
    assert set(written["metric"]) == {"train_return"}
    np.testing.assert_array_equal(written["value"][written["seed"] == 1], [11.0, 21.0, 31.0, 41.0, 51.0, 61.0])


# ------------------------------------------------------------- refused input
BAD_INPUT = [
    "missing folder",
    "no run",
    "unknown metric",
    "no bootstrap",
    "negative bootstrap",
    "negative decimals",
    "text seed",
    "negative seed",
    "unknown format",
    "out is a file",
    "out is the logs",
    "a report as input",
    "no path",
]


def _bad_input_cases(tmp_path: Path) -> dict[str, tuple[list, str]]:
    (tmp_path / "empty").mkdir()
    (tmp_path / "a_file").write_text("x")
    report = tmp_path / "report"
    report.mkdir()
    (report / REPORT_MARKER).write_text("")
    logs = str(shutil.copytree(LOGS / "epymarl", tmp_path / "logs"))  # a copy: a regression must not write there
    return {
        "missing folder": ([tmp_path / "nope"], "does not exist; check the path"),
        "no run": ([tmp_path / "empty"], "holds no logs in a known format"),
        "unknown metric": ([logs, "--metric", "nope"], "no run has a 'nope' curve; give --metric one the runs have"),
        "no bootstrap": ([logs, "--bootstrap", "0"], "argument --bootstrap: give a whole number >= 1, not '0'"),
        "negative bootstrap": ([logs, "--bootstrap", "-5"], "argument --bootstrap: give a whole number >= 1"),
        "negative decimals": ([logs, "--decimals", "-1"], "argument --decimals: give a whole number >= 0"),
        "text seed": ([logs, "--seed", "one"], "argument --seed: give a whole number >= 0, not 'one'"),
        "negative seed": ([logs, "--seed", "-1"], "argument --seed: give a whole number >= 0"),
        "unknown format": ([logs, "--format", "wandb"], "argument --format: invalid choice: 'wandb'"),
        "out is a file": ([logs, "--out", tmp_path / "a_file"], "is a file; give a folder for the report"),
        "out is the logs": ([logs, "--out", logs], "would mix the report with the logs"),
        "a report as input": ([report], "is a troupe-metrics report"),
        "no path": ([], "the following arguments are required: PATH"),
    }


@pytest.mark.parametrize("case", BAD_INPUT)
def test_refused_input_is_one_line_naming_problem_and_fix(tmp_path, case):
    args, expected = _bad_input_cases(tmp_path)[case]
    result = troupe_metrics("report", *args)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    [line] = result.stderr.splitlines()
    assert line.startswith("troupe-metrics") and ": error: " in line and expected in line
    assert result.stdout == ""


# -------------------------------------------------------------------- figures
def test_the_normalised_returns_legend_covers_no_bar():
    pytest.importorskip("matplotlib")
    from troupe_metrics import figures
    from troupe_metrics.paper import Estimate

    algos = ["iql", "ia2c", "ippo", "maddpg", "coma", "maa2c", "mappo", "vdn", "qmix"]
    estimates = {(e, a): Estimate(0.1 * (i + 1), 0.05, (0.1,)) for e in ("lbf", "rware") for i, a in enumerate(algos)}
    for subset in (algos[:2], algos):
        fig = figures.normalised_returns_bars({k: v for k, v in estimates.items() if k[1] in subset})
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        [ax] = fig.axes
        legend = ax.get_legend().get_window_extent(renderer)
        bars = [patch.get_window_extent(renderer) for patch in ax.patches]
        assert len(bars) == 2 * len(subset)
        assert not any(legend.overlaps(bar) for bar in bars)
        assert not legend.overlaps(ax.get_window_extent(renderer))  # outside the axes altogether
        assert fig.bbox.contains(legend.x1 - 1, legend.y0 + 1)  # and inside the figure
        assert ax.get_ylabel() and ax.get_xlabel()


def test_the_aggregates_panels_name_their_x_axis():
    pytest.importorskip("matplotlib")
    from troupe_metrics import figures

    points = {"a": np.array([0.2, 0.3]), "b": np.array([0.6, 0.5])}
    intervals = {"a": np.array([[0.1, 0.2], [0.3, 0.4]]), "b": np.array([[0.5, 0.4], [0.7, 0.6]])}
    fig = figures.interval_plot(points, intervals, ["median", "iqm"])
    assert [ax.get_xlabel() for ax in fig.axes] == ["normalised score"] * 2
    fig = figures.interval_plot(points, intervals, ["median", "iqm"], xlabel="normalised max return")
    assert {ax.get_xlabel() for ax in fig.axes} == {"normalised max return"}


# ---------------------------------------------------------- honest reports
def test_logs_left_out_are_warned_about_and_counted_in_the_report(tmp_path):
    shutil.copytree(LOGS / "epymarl", tmp_path / "runs")
    orphan = tmp_path / "runs" / "qmix" / QMIX.name / "1"
    (orphan / "config.json").unlink()
    result = troupe_metrics("report", tmp_path / "runs", "--no-figures", "--bootstrap", "20")
    assert result.returncode == 0, result.stderr
    [line] = result.stderr.splitlines()
    assert line.startswith(f"troupe-metrics: warning: {orphan}: ") and "without config.json" in line
    assert "3 runs: 2 algorithms" in result.stdout and "* 1 log(s) left out" in result.stdout
    # qmix has one seed left, ia2c two: the cells give n, and qmix's shows no spread
    table = result.stdout.split("## Maximum returns (Table 3)")[1].split("##")[0]
    assert "(n = 2)" in table and " (n = 1)" in table and "± 0.00 (n = 1)" not in table


def test_aggregates_csv_holds_plain_numbers_also_without_figures(tmp_path):
    out = tmp_path / "report"
    result = troupe_metrics("report", LOGS / "epymarl", "--out", out, "--no-figures", "--bootstrap", "20")
    assert result.returncode == 0, result.stderr
    text = (out / "aggregates.csv").read_text()
    assert "np.float64" not in text and not list(out.glob("*.png"))
    header, *rows = [line.split(",") for line in text.splitlines()]
    assert header[:4] == ["algorithm", "median", "median_low", "median_high"] and len(rows) == 2
    for row in rows:
        low, point, high = float(row[2]), float(row[1]), float(row[3])
        assert 0.0 <= low <= point <= high <= 1.0
    assert (out / "index.html").is_file()


def test_sb3_names_given_per_folder_on_the_command_line(tmp_path):
    shutil.copytree(LOGS / "sb3", tmp_path / "sb3")
    guessed = troupe_metrics("report", tmp_path / "sb3", "--no-figures", "--bootstrap", "20")
    assert "guessed the algorithm 'ppo_cartpole'" in guessed.stdout
    named = troupe_metrics("report", tmp_path / "sb3", "--algorithm", "ppo_cartpole=ppo", "--no-figures")
    assert named.returncode == 0, named.stderr
    assert "| ppo |" in named.stdout.replace("**", "") and "guessed" not in named.stdout
    refused = troupe_metrics("report", tmp_path / "sb3", "--algorithm", "ppo_cartpol=ppo")
    assert refused.returncode == 2 and "no run lies in a folder named 'ppo_cartpol'" in refused.stderr
