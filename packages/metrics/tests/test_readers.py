"""Readers on real logs of other tools, writers' round trips, and clear errors for broken files."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from event_files import write_events

from troupe_metrics import Curve, DroppedInputWarning, LogFormatError, Run, load_runs
from troupe_metrics.readers.tensorboard import read_events
from troupe_metrics.writers import write_csv, write_marl_eval

LOGS = Path(__file__).parent / "data" / "logs"
QMIX_1 = LOGS / "epymarl" / "qmix" / "lbforaging:Foraging-8x8-2p-3f-v3" / "1"


# ------------------------------------------------------------------ sacred
def test_epymarl_sacred_runs():
    runs = load_runs(LOGS / "epymarl")
    assert len(runs) == 4
    assert sorted(runs.algorithms) == ["ia2c", "qmix"]
    assert runs.tasks == ["lbforaging:Foraging-8x8-2p-3f-v3"]
    assert sorted(r.seed for r in runs.filter(algorithm="qmix")) == [1, 2]
    qmix = runs.filter(algorithm="qmix", seed=1)[0]
    metrics = json.loads((QMIX_1 / "metrics.json").read_text())
    np.testing.assert_array_equal(qmix.curve("return").steps, metrics["test_return_mean"]["steps"])
    np.testing.assert_array_equal(qmix.curve("return").values, metrics["test_return_mean"]["values"])
    assert qmix.curve("train_return") is qmix.curve("return_mean")
    assert qmix.env == "lbf" and qmix.config["mixer"] == "qmix"
    # the two seeds of one algorithm share a configuration id; the algorithms do not
    assert len({r.config_id for r in runs.filter(algorithm="qmix")}) == 1
    assert len({r.config_id for r in runs}) == 2


def test_sacred_without_metrics_json_reads_info_json(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(QMIX_1, run)
    (run / "metrics.json").unlink()
    [only] = load_runs(run)
    info = json.loads((QMIX_1 / "info.json").read_text())
    # EPyMARL's info.json holds jsonpickled numpy scalars: {"py/object": "numpy.float64", "value": ...}
    assert isinstance(info["test_return_mean"][0], dict)
    expected = [v["value"] if isinstance(v, dict) else v for v in info["test_return_mean"]]
    np.testing.assert_array_equal(only.curve("return").values, expected)


def test_sacred_accepts_jsonpickled_numbers(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(QMIX_1, run)
    (run / "metrics.json").write_text(
        json.dumps(
            {
                "test_return_mean": {
                    "steps": [0, 100],
                    "values": [{"py/object": "numpy.float64", "dtype": "float64", "value": 0.5}, 0.75],
                }
            }
        )
    )
    [only] = load_runs(run)
    np.testing.assert_array_equal(only.curve("return").values, [0.5, 0.75])


# --------------------------------------------------------------------- SB3
def test_sb3_run_folders():
    runs = load_runs(LOGS / "sb3")
    assert len(runs) == 2 and sorted(r.seed for r in runs) == [0, 1]
    run = runs.filter(seed=0)[0]
    assert run.task == "CartPole-v1" and run.algorithm == "ppo_cartpole"
    monitor = np.genfromtxt(
        LOGS / "sb3" / "ppo_cartpole" / "seed_0" / "monitor.monitor.csv", delimiter=",", skip_header=2
    )
    np.testing.assert_array_equal(run.curve("train_return").values, monitor[:, 0])
    np.testing.assert_array_equal(run.curve("train_return").steps, np.cumsum(monitor[:, 1]))
    progress = run.curve("rollout/ep_rew_mean")
    assert progress.steps[0] == 512 and progress.values[0] == pytest.approx(25.55)


def test_tensorboard_events_match_the_progress_csv():
    folder = LOGS / "sb3" / "ppo_cartpole" / "seed_1"
    [tb] = load_runs(folder, format="tensorboard", algorithm="ppo", task="CartPole-v1")
    [csv_run] = load_runs(folder / "progress.csv")
    for tag in ("rollout/ep_rew_mean", "train/value_loss", "time/fps"):
        np.testing.assert_array_equal(tb.curve(tag).steps, csv_run.curve(tag).steps)
        np.testing.assert_allclose(tb.curve(tag).values, csv_run.curve(tag).values, rtol=1e-6)  # float32 in events
    assert (tb.algorithm, tb.task) == ("ppo", "CartPole-v1")


def test_sb3_evaluations_npz_gives_return_and_episodes(tmp_path):
    folder = tmp_path / "dqn" / "seed_3"
    folder.mkdir(parents=True)
    results = np.array([[1.0, 3.0], [5.0, 7.0], [2.0, 2.0]])
    np.savez(
        folder / "evaluations.npz", timesteps=np.array([100, 200, 300]), results=results, ep_lengths=np.ones((3, 2))
    )
    [run] = load_runs(tmp_path)
    assert run.seed == 3 and run.algorithm == "dqn"
    np.testing.assert_array_equal(run.curve("return").values, [2.0, 6.0, 2.0])
    np.testing.assert_array_equal(run.episodes["return"].at(200), [5.0, 7.0])


def test_event_writer_round_trip(tmp_path):
    path = tmp_path / "events.out.tfevents.1.host"
    write_events(path, {"eval/mean_reward": (np.array([10, 20]), np.array([1.5, 2.5]))})
    assert read_events(path) == {"eval/mean_reward": ([10.0, 20.0], [1.5, 2.5])}
    [run] = load_runs(path)
    np.testing.assert_array_equal(run.curve("return").values, [1.5, 2.5])


# --------------------------------------------------------- marl-eval and CSV
MARL_EVAL = {
    "LBF": {
        "8x8": {
            "IQL": {
                "seed_0": {
                    "step_0": {"step_count": 1000, "return": [0.1, 0.3], "win_rate": [0.0]},
                    "STEP_1": {"step_count": 2000, "return": [0.5, 0.7], "win_rate": [0.5]},
                    "absolute_metrics": {"return": [0.8, 0.9, 1.0]},
                },
                "43289": {
                    "step_0": {"step_count": 1000, "return": [0.0]},
                    "step_1": {"step_count": 2000, "return": [1.0]},
                },
            }
        }
    }
}


def test_marl_eval_json(tmp_path):
    path = tmp_path / "results.json"
    path.write_text(json.dumps(MARL_EVAL))
    runs = load_runs(path)
    assert [(r.env, r.task, r.algorithm, r.seed) for r in runs] == [
        ("lbf", "8x8", "iql", 0),
        ("lbf", "8x8", "iql", 43289),
    ]
    np.testing.assert_allclose(runs[0].curve("return").values, [0.2, 0.6])
    np.testing.assert_array_equal(runs[0].episodes["return"].at(2000), [0.5, 0.7])
    np.testing.assert_array_equal(runs[0].absolute["return"], [0.8, 0.9, 1.0])
    np.testing.assert_array_equal(runs[0].curve("win_rate").values, [0.0, 0.5])


def test_csv_long_and_wide(tmp_path):
    long = tmp_path / "long.csv"
    long.write_text(
        "Algorithm,Task,Seed,t_env,metric,value\nqmix,3m,0,10,return,1\nqmix,3m,0,20,return,2\nqmix,3m,0,10,win_rate,0.5\n"
    )
    wide = tmp_path / "wide.csv"
    wide.write_text("algorithm,task,seed,step,return,win_rate\nvdn,3m,1,10,3,\nvdn,3m,1,20,4,1\n")
    runs = load_runs([long, wide])
    assert [r.algorithm for r in runs] == ["qmix", "vdn"]
    np.testing.assert_array_equal(runs[0].curve("return").values, [1, 2])
    np.testing.assert_array_equal(runs[1].curve("win_rate").steps, [20])  # the empty cell is "not logged"


def test_writers_round_trip(tmp_path):
    runs = load_runs(LOGS / "epymarl")
    back = load_runs(write_csv(runs, tmp_path / "runs.csv", metrics=["return"]))
    for a, b in zip(runs, back):
        assert (a.algorithm, a.task, a.seed) == (b.algorithm, b.task, b.seed)
        np.testing.assert_array_equal(a.curve("return").values, b.curve("return").values)
    again = load_runs(write_marl_eval(runs, tmp_path / "marl_eval.json"))
    assert sorted((r.algorithm, r.seed) for r in again) == sorted((r.algorithm, r.seed) for r in runs)
    np.testing.assert_allclose(again[0].curve("return").values, runs[0].curve("return").values)


def test_restarted_logs_discard_the_overwritten_tail():
    curve = Curve.from_log([1, 2, 3, 4, 2, 3, 5], [10, 20, 30, 40, 21, 31, 50])
    np.testing.assert_array_equal(curve.steps, [1, 2, 3, 5])
    np.testing.assert_array_equal(curve.values, [10, 21, 31, 50])


def test_filter_and_group():
    runs = load_runs(LOGS)
    assert len(runs.filter(algorithm=["qmix", "ia2c"], seed=1)) == 2
    groups = runs.group_by("env", "algorithm")
    assert set(groups) == {("lbf", "ia2c"), ("lbf", "qmix"), ("cartpole", "ppo_cartpole")}
    with pytest.raises(ValueError, match="unknown run key 'algo'"):
        runs.filter(algo="qmix")
    with pytest.raises(KeyError, match="has no curve 'score'"):
        runs[0].curve("score")


# ------------------------------------------------------------------ errors
def test_truncated_json_is_named(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(QMIX_1, run)
    text = (run / "metrics.json").read_text()
    (run / "metrics.json").write_text(text[: len(text) // 2])
    with pytest.raises(LogFormatError, match=r"metrics.json: is not valid JSON .*truncated"):
        load_runs(run)


def test_csv_with_a_missing_column(tmp_path):
    path = tmp_path / "runs.csv"
    path.write_text("algorithm,seed,step,return\nqmix,0,1,2\n")
    with pytest.raises(LogFormatError, match=r"runs.csv: misses the column\(s\) \['task'\]"):
        load_runs(path)
    path.write_text("algorithm,task,seed,step,return\nqmix,3m,0,1,abc\n")
    with pytest.raises(LogFormatError, match="line 2, column 'return': 'abc' is not a number"):
        load_runs(path)


def test_event_file_that_is_not_one(tmp_path):
    path = tmp_path / "events.out.tfevents.123.host"
    path.write_bytes(b"this is not a tfrecord file at all, just text")
    with pytest.raises(LogFormatError, match="is not a TensorBoard event file"):
        load_runs(path)
    good = LOGS / "sb3" / "ppo_cartpole" / "seed_0"
    event = next(good.glob("events.out.tfevents*")).read_bytes()
    path.write_bytes(event[: len(event) - 7])
    with pytest.raises(LogFormatError, match=r"truncated|corrupt"):
        load_runs(path)


def test_empty_run_and_missing_paths(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(QMIX_1, run)
    (run / "metrics.json").write_text("{}")
    with pytest.raises(LogFormatError, match="is an empty run"):
        load_runs(run)
    with pytest.raises(LogFormatError, match="does not exist"):
        load_runs(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(LogFormatError, match="holds no logs in a known format"):
        load_runs(tmp_path / "empty")
    with pytest.raises(ValueError, match="unknown format 'wandb'"):
        load_runs(tmp_path, format="wandb")


def test_monitor_without_its_header(tmp_path):
    path = tmp_path / "0.monitor.csv"
    path.write_text("r,l,t\n1,2,3\n")
    with pytest.raises(LogFormatError, match="first line must be a '#"):
        load_runs(path)


def test_run_keeps_its_source_and_repr():
    run = Run("a", "lbf/8x8-2p-3f-v0", 0, {"return": Curve([1, 2], [3, 4])})
    assert run.env == "lbf" and "seed=0" in repr(run)


def test_importing_troupe_metrics_needs_neither_torch_nor_matplotlib():
    code = "import sys, troupe_metrics; print(sorted(m for m in ('torch', 'matplotlib') if m in sys.modules))"
    assert (
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "[]"
    )


def test_troupe_baselines_run_folder(tmp_path):
    run = tmp_path / "qmix-lbf_8x8-2p-3f-v0-seed3"
    run.mkdir()
    (run / "run.json").write_text(
        json.dumps(
            {
                "troupe_baselines_version": "0.1.0",
                "algorithm": "qmix",
                "task": "lbf/8x8-2p-3f-v0",
                "seed": 3,
                "hyperparameters": {"learning_rate": 0.0005},
            }
        )
    )
    np.savez(
        run / "evaluations.npz",
        timesteps=np.array([0, 50]),
        results=np.array([[0.0, 0.2], [0.5, 0.7]]),
        ep_lengths=np.zeros((2, 2)),
        win_rates=np.array([0.0, 0.5]),
    )
    (run / "progress.csv").write_text("time/total_timesteps,train/loss\n50,1.5\n")
    [r] = load_runs(tmp_path)
    assert (r.algorithm, r.task, r.seed, r.env) == ("qmix", "lbf/8x8-2p-3f-v0", 3, "lbf")
    assert r.config == {"learning_rate": 0.0005}
    np.testing.assert_allclose(r.curve("return").values, [0.1, 0.6])
    np.testing.assert_allclose(r.curve("win_rate").values, [0.0, 0.5])


# ------------------------------------------------- logs left out, names guessed
def test_a_sacred_run_folder_without_config_json_is_left_out_with_a_warning(tmp_path):
    shutil.copytree(LOGS / "epymarl", tmp_path / "runs")
    orphan = tmp_path / "runs" / "qmix" / "lbforaging:Foraging-8x8-2p-3f-v3" / "1"
    (orphan / "config.json").unlink()
    with pytest.warns(DroppedInputWarning, match="without config.json") as caught:
        runs = load_runs(tmp_path / "runs")
    assert len(runs) == 3 and str(orphan) in str(caught[0].message)


def test_a_test_return_of_nulls_only_is_warned_about(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(QMIX_1, run)
    metrics = json.loads((run / "metrics.json").read_text())
    metrics["test_return_mean"]["values"] = [None] * len(metrics["test_return_mean"]["values"])
    (run / "metrics.json").write_text(json.dumps(metrics))
    with pytest.warns(DroppedInputWarning, match=r"metrics.json: 'test_return_mean' holds \d+ entries and not one"):
        [only] = load_runs(run)
    assert "return" not in only.curves and "train_return" in only.curves  # the run stays, without that curve


def _sb3_eval_run(folder: Path, env_id: str | None = None) -> None:
    folder.mkdir(parents=True)
    np.savez(
        folder / "evaluations.npz",
        timesteps=np.array([100, 200]),
        results=np.array([[1.0, 3.0], [5.0, 7.0]]),
        ep_lengths=np.array([[10, 20], [30, 50]]),
    )
    if env_id:
        (folder / "0.monitor.csv").write_text(f'#{{"t_start": 1.0, "env_id": "{env_id}"}}\nr,l,t\n1.0,10,0.1\n')


def test_sb3_names_come_from_what_sb3_writes_else_they_are_guessed_and_said(tmp_path):
    _sb3_eval_run(tmp_path / "a2c_eval" / "seed_0")
    _sb3_eval_run(tmp_path / "a2c_eval" / "seed_1", env_id="CartPole-v1")
    _sb3_eval_run(tmp_path / "tb" / "PPO_1", env_id="CartPole-v1")  # SB3's TensorBoard folder names the class
    runs = load_runs(tmp_path)
    guessed = {str(r.seed): (r.algorithm, r.task, r.guessed) for r in runs}
    algorithm, task, notes = guessed["0"]
    assert (algorithm, task) == ("a2c_eval", "a2c_eval") and len(notes) == 2
    assert notes[0].startswith("algorithm 'a2c_eval'") and notes[1].startswith("task 'a2c_eval'")
    algorithm, task, notes = guessed["1"]
    assert (algorithm, task) == ("a2c_eval", "CartPole-v1") and len(notes) == 1  # the Monitor names the task
    algorithm, task, notes = guessed["PPO_1"]
    assert (algorithm, task, notes) == ("ppo", "CartPole-v1", ())
    named = load_runs(tmp_path / "a2c_eval", algorithm={"a2c_eval": "a2c"}, task="CartPole-v1")
    assert {(r.algorithm, r.task, r.guessed) for r in named} == {("a2c", "CartPole-v1", ())}
    with pytest.raises(ValueError, match="no run lies in a folder named 'a2c_evl'"):
        load_runs(tmp_path, algorithm={"a2c_evl": "a2c"})


def test_sb3_evaluations_keep_the_episode_lengths(tmp_path):
    _sb3_eval_run(tmp_path / "dqn" / "seed_0")
    [run] = load_runs(tmp_path)
    np.testing.assert_array_equal(run.curve("ep_length").values, [15.0, 40.0])
    np.testing.assert_array_equal(run.episodes["ep_length"].at(200), [30.0, 50.0])
    np.testing.assert_array_equal(run.episodes["return"].at(200), [5.0, 7.0])


# ---------------------------------------------------------- clearer errors
def test_a_json_file_that_is_not_json_is_not_called_truncated(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(QMIX_1, run)
    (run / "metrics.json").write_text("this is not JSON at all }")
    with pytest.raises(LogFormatError, match=r"metrics.json: is not valid JSON \(Expecting value at line 1") as err:
        load_runs(run)
    assert "truncated" not in str(err.value)
    text = (QMIX_1 / "metrics.json").read_text()
    (run / "metrics.json").write_text(text[: text.index('"values"') + 15])  # cut inside a list
    with pytest.raises(LogFormatError, match="looks truncated"):
        load_runs(run)


def test_npz_errors_name_the_array_and_the_fix(tmp_path):
    folder = tmp_path / "ppo" / "seed_0"
    folder.mkdir(parents=True)
    path = folder / "evaluations.npz"
    np.savez(path, timesteps=np.array([1, 2]))
    with pytest.raises(LogFormatError, match=r"has no 'results' array \(it holds \['timesteps'\]\); SB3's") as err:
        load_runs(tmp_path)
    assert "is not a file in the archive" not in str(err.value) and "damaged" not in str(err.value)
    path.write_bytes(b"garbage, not a zip archive at all")
    with pytest.raises(LogFormatError, match=r"is not an \.npz archive") as err:
        load_runs(tmp_path)
    assert "allow_pickle" not in str(err.value)
    np.savez(path, timesteps=np.array([1, 2, 3]), results=np.ones((2, 4)))
    with pytest.raises(LogFormatError, match=r"timesteps has 3 entries but results has shape \(2, 4\)"):
        load_runs(tmp_path)


def test_a_long_csv_without_its_value_column_says_so(tmp_path):
    path = tmp_path / "runs.csv"
    path.write_text("algorithm,task,seed,step,metric\nqmix,3m,0,10,return\n")
    with pytest.raises(LogFormatError, match="has a 'metric' column but no 'value' column; a long CSV needs both"):
        load_runs(path)


def test_the_package_docstring_example_runs():
    import troupe_metrics

    example = [line[4:] for line in troupe_metrics.__doc__.splitlines() if line.startswith(">>> ")]
    logs = str(LOGS / "epymarl")
    namespace: dict = {}
    for line in example:
        exec(line.replace('"results/sacred"', repr(logs)), namespace)  # the example, on the test logs
    assert namespace["table"] and all(len(key) == 2 for key in namespace["table"])
