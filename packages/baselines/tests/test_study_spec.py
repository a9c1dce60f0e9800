"""Study files: refused with one line naming the key and line before anything runs; presets; the plan."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from troupe_baselines.study import Study, StudyError
from troupe_baselines.study.cli import main
from troupe_baselines.study.presets import config_names, named_config, preset_names
from troupe_baselines.study.report import paper_values

GOOD = """\
name: t
tasks: [lbf/8x8-2p-3f-v0, mpe/spread-v0]
algorithms: [vdn, {name: ia2c-ns, algorithm: ia2c, set: {share_parameters: false}}]
seeds: [0, 3]
budget: {off_policy: 1000, on_policy: 4000, family: {mpe: {on_policy: 8000}}}
evaluation: {evaluations: 4, episodes: 2}
configs:
  vdn:
    base: {batch_size: 8}
    grid: {set: {batch_size: 8}, grid: {learning_rate: [1e-4, 3.0e-4], hidden_dim: [32, 64]}}
  ia2c-ns:
    paper: {use: paper-2021/ia2c-lbf-ns, family: {mpe: {use: paper-2021/ia2c-mpe-ns}}}
"""


def refused(tmp_path: Path, text: str, capsys) -> str:
    path = tmp_path / "study.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    assert not out.exists()  # refused before anything was written
    err = capsys.readouterr().err
    assert err.startswith("troupe-study: ") and err.count("\n") == 1, err
    return err


@pytest.mark.parametrize(
    "change, expected",
    [
        (("seeds: [0, 3]", "seeds: [0, 3]\nsedes: 2"), "line 5: a study file has no key 'sedes'"),
        (("mpe/spread-v0", "mpe/sprad-v0"), "line 2: task 'mpe/sprad-v0'"),
        (("algorithms: [vdn,", "algorithms: [vdnn,"), "line 3: unknown algorithm 'vdnn'"),
        (("base: {batch_size: 8}", "base: {batch_sise: 8}"), "did you mean 'batch_size'?"),
        (
            ("base: {batch_size: 8}", "base: {batch_size: -8}"),
            "line 9: configs.vdn.base on lbf: VDNConfig.batch_size must be an integer >= 1",
        ),
        (
            ("use: paper-2021/ia2c-lbf-ns", "use: paper-2021/ia2c-lbf-nz"),
            "unknown named config 'paper-2021/ia2c-lbf-nz'",
        ),
        (("episodes: 2", "episodes: 0"), "line 6: evaluation.episodes must be an integer >= 1"),
        (("  vdn:\n", "  qmix:\n"), "line 8: configs names 'qmix', which is not among the study's algorithms"),
        (("budget: {off_policy: 1000, ", "budget: {"), "budget has no off_policy"),
        (("grid: {learning_rate", "grid: {learning_rate: [], x"), "line 10: configs.vdn.grid: grid.learning_rate must"),
        (("seeds: [0, 3]", "seeds: [0, 3"), "not valid YAML"),
        (("seeds: [0, 3]", "seeds: [0, 3]\nseed_groups: yes please"), "line 5: seed_groups must be true or false"),
    ],
)
def test_a_bad_study_file_is_refused_naming_the_key_and_line(tmp_path, capsys, change, expected):
    assert change[0] in GOOD
    assert expected in refused(tmp_path, GOOD.replace(*change, 1), capsys)


def test_the_plan_expands_tasks_algorithms_configs_grids_and_seeds():
    study = Study.from_file(_write(GOOD))
    plan = study.plan()
    # vdn: (1 + 2x2 grid) configs x 2 tasks x 2 seeds; ia2c-ns: 1 config x 2 tasks x 2 seeds
    assert len(plan) == 5 * 2 * 2 + 1 * 2 * 2
    grid = {r.config: r.hyperparameters for r in plan if r.label == "vdn" and r.task == "mpe/spread-v0"}
    assert grid["grid-000"] == {"batch_size": 8, "hidden_dim": 32, "learning_rate": 1e-4}
    assert grid["grid-003"] == {"batch_size": 8, "hidden_dim": 64, "learning_rate": 3e-4}
    ia2c = {r.task: r for r in plan if r.label == "ia2c-ns"}
    assert ia2c["mpe/spread-v0"].hyperparameters == {
        **named_config("paper-2021/ia2c-mpe-ns"),
        "share_parameters": False,
    }
    assert ia2c["lbf/8x8-2p-3f-v0"].hyperparameters["use_rnn"] is True  # Table 15, LBF: GRU
    assert (ia2c["mpe/spread-v0"].timesteps, ia2c["lbf/8x8-2p-3f-v0"].timesteps) == (8000, 4000)
    assert ia2c["mpe/spread-v0"].eval_freq == 2000 and {r.seed for r in plan} == {0, 3}
    assert len({r.run_id for r in plan}) == len(plan)
    narrowed = Study.from_file(_write(GOOD), tasks=["mpe/spread-v0"], algorithms=["vdn"], seeds=[3]).plan()
    assert len(narrowed) == 5 and {(r.task, r.label, r.seed) for r in narrowed} == {("mpe/spread-v0", "vdn", 3)}
    with pytest.raises(StudyError, match="the study has no algorithm 'qmix'"):
        Study.from_file(_write(GOOD), algorithms=["qmix"])


def test_seed_groups_make_a_unit_of_a_configurations_seeds_where_the_algorithm_stacks():
    from troupe_baselines.study.plan import units

    text = GOOD.replace("algorithms: [vdn,", "algorithms: [vdn, coma,", 1)
    assert text != GOOD
    plan = Study.from_file(_write(text)).plan()
    grouped = units(plan, seed_groups=True)
    assert sorted(r.run_id for u in grouped for r in u) == sorted(r.run_id for r in plan)
    for unit in grouped:
        assert len({(r.stage, r.task, r.label, r.config) for r in unit}) == 1
        assert [r.seed for r in unit] == ([0] if unit[0].label == "coma" else [0, 3]) or unit[0].seed == 3
    assert {len(u) for u in grouped if u[0].label == "coma"} == {1}  # COMA does not stack: a run a unit
    assert {len(u) for u in grouped if u[0].label != "coma"} == {2}
    assert {len(u) for u in units(plan, seed_groups=False)} == {1}
    assert Study.from_file(_write(GOOD), seed_groups=True).spec.seed_groups
    assert not Study.from_file(_write(GOOD)).spec.seed_groups


def test_seed_groups_split_where_their_replay_buffers_would_not_fit(monkeypatch):
    """Ten QMIX seeds on SMAC-lite 3s5z hold about 3.5 GiB of replay each at capacity: groups of two under 8 GiB."""
    from troupe_baselines.study import plan as planning

    text = (
        "name: m\ntasks: [smaclite/3s5z-v0, lbf/8x8-2p-3f-v0]\nalgorithms: [qmix, ia2c]\nseeds: 10\n"
        "budget: {off_policy: 1000, on_policy: 1000}\n"
    )
    runs = Study.from_file(_write(text)).plan()
    per_seed = planning.replay_bytes(next(r for r in runs if r.task.startswith("smaclite") and r.label == "qmix"))
    assert 3 * 2**30 < per_seed < 4 * 2**30  # 5000 episodes of 151 steps, 8 agents x 128 values, float32
    grouped = planning.units(runs, seed_groups=True)
    sizes = {(u[0].task, u[0].label): [len(x) for x in grouped if (x[0].task, x[0].label) == (u[0].task, u[0].label)]
             for u in grouped}  # fmt: skip
    assert sizes[("smaclite/3s5z-v0", "qmix")] == [2] * 5
    assert sizes[("lbf/8x8-2p-3f-v0", "qmix")] == [10]  # 50 MiB a seed
    assert sizes[("smaclite/3s5z-v0", "ia2c")] == [10]  # no replay buffer
    chunks = [[r.seed for r in u] for u in grouped if u[0].task.startswith("smaclite") and u[0].label == "qmix"]
    assert chunks == [[0, 1], [2, 3], [4, 5], [6, 7], [8, 9]]  # seeds in order: the same units when resumed
    monkeypatch.setattr(planning, "GROUP_MEMORY", 2**40)
    assert max(len(u) for u in planning.units(runs, seed_groups=True)) == 10


def test_a_dry_run_times_groups_the_size_of_the_studys_units(monkeypatch, capsys):
    from troupe_baselines.study import dry_run
    from troupe_baselines.study import plan as planning

    timed = {}
    monkeypatch.setattr(dry_run, "measure", lambda algo, task, steps, hyper, seeds: timed.setdefault(algo, seeds))
    text = "name: g\ntasks: [lbf/8x8-2p-3f-v0]\nalgorithms: [vdn, ia2c]\nseeds: 3\nseed_groups: true\n"
    study = str(_write(text + "budget: {off_policy: 1000, on_policy: 1000}\n"))
    per_seed = planning.replay_bytes(next(r for r in Study.from_file(study).plan() if r.label == "vdn"))
    monkeypatch.setattr(planning, "GROUP_MEMORY", 2 * per_seed)  # VDN's three seeds: a group of two, then one
    assert main(["run", study, "--dry-run", "--measure", "9"]) == 0
    assert timed["vdn"] == 2 and timed["ia2c"] == 3


def test_a_dry_run_names_the_unit_with_the_most_replay_memory_and_warns_past_the_machine(capsys, monkeypatch):
    import os

    pages = {"SC_PAGE_SIZE": 4096, "SC_PHYS_PAGES": 24 * 2**30 // 4096}  # a 24 GiB machine
    monkeypatch.setattr(os, "sysconf", lambda name: pages[name])
    assert main(["run", "--preset", "smoke", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "replay memory: up to 2 MiB in one unit (vdn on lbf/" in out and "smaller" not in out  # buffer_size 200
    assert (
        main(["run", "--preset", "paper-2020", "--dry-run", "--tasks", "smaclite/1c3s5z-v0", "--algos", "maddpg"]) == 0
    )
    out = capsys.readouterr().out  # 50,000 episodes of 181 steps x 9 agents x 162 values
    assert "replay memory: up to 58.8 GiB in one unit (maddpg on smaclite/1c3s5z-v0;" in out
    assert "give that algorithm a smaller buffer_size" in out


def test_the_python_api_takes_the_file_keys():
    study = Study(tasks=["lbf/8x8-2p-3f-v0"], algorithms=["iql"], seeds=1, budget={"off_policy": 10, "on_policy": 10})
    (run,) = study.plan()
    assert (run.algorithm, run.config, run.timesteps, run.eval_episodes) == ("iql", "default", 10, 100)
    with pytest.raises(StudyError, match=r"Study\(\.\.\.\): a study file has no key 'seed'"):
        Study(tasks=["lbf/8x8-2p-3f-v0"], algorithms=["iql"], seed=1)


def test_presets_load_and_the_paper_presets_have_the_papers_size(capsys):
    assert {"smoke", "paper-2020", "paper-2021", "paper-2021-search"} <= set(preset_names())
    p2020 = Study.preset("paper-2020")
    assert len(p2020.spec.tasks) == 17 and len(p2020.spec.algorithms) == 7 and len(p2020.spec.seeds) == 10
    assert len(p2020.plan()) == 17 * 7 * 10 and p2020.spec.reevaluation_episodes == 1000
    plan = p2020.plan()
    assert {r.timesteps for r in plan} == {2_000_000, 20_000_000}
    paper_text_rware = {  # the paper's IA2C and Central-V on RWARE, as its text describes them
        "rollout_steps": 5,
        "common_reward": False,
        "standardise_rewards": False,
        "use_rnn": False,
        "hidden_dim": 64,
    }
    for algorithm in ("ia2c", "central_v"):
        family = {r.task.split("/")[0]: r.hyperparameters for r in plan if r.algorithm == algorithm}
        assert family["rware"] == paper_text_rware
        assert family["lbf"] == {} and family["smaclite"] == {"reward_scalarisation": "mean"}
    central_v_mpe = {
        r.hyperparameters["standardise_rewards"]
        for r in plan
        if r.algorithm == "central_v" and r.task.startswith("mpe")
    }
    assert central_v_mpe == {"batch"}
    rware = {
        a: [r.hyperparameters for r in plan if r.algorithm == a and r.task.startswith("rware")]
        for a in ("iql", "maddpg", "coma", "vdn", "qmix")
    }
    # the paper trained COMA, VDN and QMIX on the team reward there (the defaults), the others on their own
    assert all(len(runs) == 3 * 10 for runs in rware.values())
    assert all(h == {"common_reward": False} for a in ("iql", "maddpg") for h in rware[a])
    assert all(h == {} for a in ("coma", "vdn", "qmix") for h in rware[a])
    p2021 = Study.preset("paper-2021")
    assert len(p2021.spec.algorithms) == 18 and len(p2021.spec.seeds) == 5  # nine, with and without sharing
    assert {r.timesteps for r in p2021.plan() if r.task.startswith("rware")} == {4_000_000, 40_000_000}
    assert {r.eval_freq for r in p2021.plan() if r.task.startswith("lbf")} == {50_000, 500_000}
    assert main(["run", "--preset", "paper-2020", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "in all: 1,190 runs" in out and "CPU-hours" in out


def test_a_dry_run_with_seed_groups_times_the_groups_here(capsys):
    args = ["run", "--preset", "smoke", "--dry-run", "--measure", "200", "--seed-groups", "--tasks", "lbf/8x8-2p-3f-v0"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "measured vdn on lbf/8x8-2p-3f-v0:" in out and "measured ia2c on lbf/8x8-2p-3f-v0:" in out
    assert "timed here, seed groups of up to 2 seeds where the algorithm stacks" in out
    assert main(["run", "--preset", "smoke", "--dry-run", "--seed-groups"]) == 0
    assert "with seed groups, --measure STEPS times the groups" in capsys.readouterr().out


def test_the_2021_named_configs_are_tables_12_to_29():
    lines = (Path(__file__).with_name("data") / "paper2021_selected.csv").read_text().splitlines()
    rows = list(csv.DictReader(line for line in lines if not line.startswith("#")))
    names = {"MAA2C": "central_v", "SMAC": "smaclite"}
    assert len(rows) == 90 and len(config_names()) == 90
    for row in rows:
        algo, family = names.get(row["alg"], row["alg"].lower()), names.get(row["env"], row["env"].lower())
        config = named_config(f"paper-2021/{algo}-{family}{'-ns' if row['sharing'] == 'NS' else ''}")
        assert config["hidden_dim"] == int(row["hidden_dim"]) and config["learning_rate"] == float(row["lr"])
        assert config["use_rnn"] == (row["network"] == "GRU")
        assert config["standardise_rewards"] == (row["reward_std"] == "True")
        assert config["target_update_interval"] == float(row["target_update"].split(":")[-1])
        assert config.get("share_parameters", True) == (row["sharing"] == "PS")
        columns = {"eval_epsilon": "evaluation_epsilon", "epsilon_anneal": "epsilon_anneal_time", "n_step": "q_nstep"}
        for column in ("eval_epsilon", "epsilon_anneal", "entropy_coef", "n_step", "actor_reg"):
            key = columns.get(column, column)
            assert config.get(key) == (None if row[column] == "-" else float(row[column])), (row, key)


def test_table_3_of_the_2020_paper_is_shipped():
    values = paper_values()
    assert len(values) == 17 * 7
    assert values[("lbf/8x8-2p-3f-v0", "qmix")] == ("return", 0.99, 0.01)
    assert values[("mpe/spread-v0", "maddpg")] == ("return", -383.56, 8.15)
    assert values[("smaclite/3s5z-v0", "qmix")] == ("win_rate", 0.95, 0.03)


def _write(text: str) -> Path:
    import tempfile

    path = Path(tempfile.mkdtemp()) / "study.yaml"
    path.write_text(text)
    return path
