"""troupe-train and troupe-eval end to end on a small task."""

import json

import numpy as np
import pytest

from troupe_baselines.cli import eval_main, parse_value, train_main

SMALL = ["--env", "lbf/8x8-2p-3f-v0", "--no-progress", "--eval-episodes", "5", "--set", "batch_size=8"]


def test_train_resume_and_evaluate(tmp_path, capsys):
    assert (
        train_main(
            [
                "--algo",
                "vdn",
                "--timesteps",
                "2000",
                "--eval-freq",
                "1000",
                "--checkpoint-freq",
                "1000",
                "--out",
                str(tmp_path),
                *SMALL,
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    run = tmp_path / "vdn-lbf_8x8-2p-3f-v0-seed0"
    assert f"run folder: {run}" in out and "best evaluation return" in out
    for name in (
        "run.json",
        "progress.csv",
        "evaluations.npz",
        "best_model.zip",
        "final_model.zip",
        "checkpoints/last.zip",
    ):
        assert (run / name).exists(), name
    info = json.loads((run / "run.json").read_text())
    assert info["algorithm"] == "vdn" and info["hyperparameters"]["batch_size"] == 8
    # a killed run resumes from its last checkpoint; here: extend the budget and resume
    info["timesteps"] = 3500
    (run / "run.json").write_text(json.dumps(info))
    assert train_main(["--resume", str(run), "--no-progress"]) == 0
    with np.load(run / "evaluations.npz") as data:
        assert data["timesteps"][-1] >= 3500 and len(data["timesteps"]) >= 4
    assert eval_main([str(run), "--episodes", "5", "--render", str(tmp_path / "episode.gif")]) == 0
    assert "team return" in capsys.readouterr().out
    assert (tmp_path / "episode.gif").read_bytes()[:6] in (b"GIF87a", b"GIF89a")


def test_bad_arguments_are_explained(tmp_path, capsys):
    def refused(args):
        assert train_main(args) == 2
        return capsys.readouterr().err

    assert "give --algo and --env" in refused(["--no-progress"])
    assert "has no hyperparameter 'lr'" in refused(["--algo", "qmix", "--out", str(tmp_path), *SMALL, "--set", "lr=1"])
    assert "unknown task" in refused(["--algo", "qmix", "--env", "lbf/nope-v0", "--out", str(tmp_path)])
    assert "not a run folder" in refused(["--resume", str(tmp_path)])
    assert not list(tmp_path.iterdir())


def test_set_values_are_parsed():
    assert [parse_value(v) for v in ("false", "False", "true", "True", "None", "null", "64", "0.01", "batch")] == [
        False,
        False,
        True,
        True,
        None,
        None,
        64,
        0.01,
        "batch",
    ]


def test_yaml_config(tmp_path):
    config = tmp_path / "qmix.yaml"
    config.write_text("learning_rate: 0.001\nmixing_embed_dim: 16\nbatch_size: 4\n")
    assert (
        train_main(
            [
                "--algo",
                "qmix",
                "--timesteps",
                "300",
                "--eval-freq",
                "1000",
                "--config",
                str(config),
                "--out",
                str(tmp_path),
                "--env",
                "lbf/8x8-2p-3f-v0",
                "--no-progress",
                "--eval-episodes",
                "2",
            ]
        )
        == 0
    )
    info = json.loads(next(tmp_path.glob("qmix-*/run.json")).read_text())
    assert info["hyperparameters"]["learning_rate"] == 0.001 and info["hyperparameters"]["mixing_embed_dim"] == 16


def test_env_given_as_module_callable(tmp_path):
    args = [
        "--algo",
        "vdn",
        "--env",
        "troupe_envs.lbf_v0:parallel_env",
        "--timesteps",
        "300",
        "--eval-freq",
        "1000",
        "--eval-episodes",
        "2",
        "--out",
        str(tmp_path),
        "--no-progress",
    ]
    assert train_main(args) == 0
    info = json.loads(next(tmp_path.glob("vdn-*/run.json")).read_text())
    assert info["env"] == "troupe_envs.lbf_v0:parallel_env"
    assert train_main(["--algo", "vdn", "--env", "no_such_module:make", "--out", str(tmp_path)]) == 2


@pytest.mark.parametrize("algo", ["mappo", "maddpg"])
def test_actor_critics_train_resume_and_evaluate(algo, tmp_path, capsys):
    extra = ["--set", "n_envs=2"] if algo == "mappo" else ["--set", "batch_size=4"]
    args = ["--algo", algo, "--env", "lbf/8x8-2p-3f-v0", "--no-progress", "--eval-episodes", "3", *extra]
    assert train_main([*args, "--timesteps", "800", "--eval-freq", "400", "--out", str(tmp_path)]) == 0
    run = tmp_path / f"{algo}-lbf_8x8-2p-3f-v0-seed0"
    info = json.loads((run / "run.json").read_text())
    assert info["algorithm"] == algo
    info["timesteps"] = 1500
    (run / "run.json").write_text(json.dumps(info))
    assert train_main(["--resume", str(run), "--no-progress"]) == 0
    with np.load(run / "evaluations.npz") as data:
        assert data["timesteps"][-1] >= 1500
    capsys.readouterr()
    assert eval_main([str(run), "--episodes", "3", "--checkpoint", "final"]) == 0
    assert f"{algo} (" in capsys.readouterr().out
