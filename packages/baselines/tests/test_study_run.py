"""troupe-study end to end through the real command: the smoke preset, a kill -9 of the driver, a failing run."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

STUDY = str(Path(sys.executable).with_name("troupe-study"))
HERE = Path(__file__).parent
# the final tables and results: equal, byte for byte, however the study was interrupted
RESULTS = [
    "report/max_returns.csv", "report/average_returns.csv", "report/normalised_returns.csv",
    "report/table3_vs_paper.csv", "report/selected_configs.csv", "report/aggregates.csv", "report/reliability.md",
    "report/runs.csv",
    "results/evaluations.csv", "results/marl_eval.json", "reevaluation.json",
]  # fmt: skip


def study(*args: str, **kwargs) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(HERE)}
    return subprocess.run([STUDY, *args], capture_output=True, text=True, timeout=900, env=env, **kwargs)


@pytest.mark.parametrize("options", [[], ["--seed-groups"]], ids=["runs", "seed-groups"])
def test_the_smoke_preset_end_to_end_and_after_a_kill(tmp_path, options):
    """One test (pytest-xdist would otherwise run the uninterrupted study once per worker)."""
    out = tmp_path / "smoke"
    start = time.monotonic()
    done = study("run", "--preset", "smoke", "--out", str(out), "--workers", "2", *options)
    assert done.returncode == 0, done.stderr
    the_smoke_study_is_complete(out, grouped=bool(options))
    a_killed_driver_resumes_to_the_same_tables(out, time.monotonic() - start, tmp_path / "killed", options)


def the_smoke_study_is_complete(out: Path, grouped: bool) -> None:
    runs = sorted(p.parent.relative_to(out).as_posix() for p in out.glob("runs/*/*/*/seed*/run.json"))
    assert len(runs) == 2 * 2 * 2 * 2  # tasks x algorithms x configs x seeds
    for run in runs:
        info = json.loads((out / run / "run.json").read_text())
        assert info["finished"] and info["keep_models"] and info["study"]["label"] in ("vdn", "ia2c")
        assert ("seed_group" in info) == grouped  # a configuration's two seeds trained as one group
        if grouped:
            assert info["seed_group"] == {"seeds": [0, 1], "folders": ["seed0", "seed1"]}
        models = sorted((out / run / "models").glob("model_*.zip"))
        assert len(models) >= 4  # every evaluation's model: step 0, three more and the last step
    # the grouped runs' tiny budgets leave every return on 2f-coop at 0 here: no reliability ranking (a note says so)
    for name in [
        *(r for r in RESULTS if not (grouped and r == "report/reliability.md")),
        "report/index.html",
        "report/failed_runs.md",
        "report/curves_lbf_8x8-2p-3f-v0.png",
        "report/normalised_curves_lbf.png",
    ]:
        assert (out / name).is_file(), name
    table = (out / "report/table3_vs_paper.md").read_text()
    assert "(paper 0.93 ± 0.03" in table and "(paper 0.98 ± 0.02" in table  # IA2C 8x8-2p-3f, VDN 2f-coop
    # the maximum returns are the re-evaluations of the selected step's models
    reevaluated = json.loads((out / "reevaluation.json").read_text())
    assert len(reevaluated) == 2 * 2 * 2 and all(len(r["returns"]) == 6 for r in reevaluated.values())
    page = (out / "report/index.html").read_text()
    assert 'id="vs_paper"' in page and 'id="selected"' in page and 'href="../runs/' in page
    status = study("status", str(out))
    assert status.returncode == 0 and "16 done, 0 running, 0 failed, 0 left" in status.stdout
    again = study("run", "--preset", "smoke", "--out", str(out), "--no-report", *(["--seed-groups"] if grouped else []))
    assert again.returncode == 0 and "done" not in again.stdout.replace("study folder", "")  # nothing left to train
    if grouped:  # the study folder says how it was run: without the option it is another study
        other = study("run", "--preset", "smoke", "--out", str(out), "--no-report")
        assert other.returncode == 2 and "its study.json differs in seed_groups" in other.stderr


def a_killed_driver_resumes_to_the_same_tables(reference: Path, duration: float, out: Path, options: list) -> None:
    delay = random.Random(os.getpid()).uniform(0.1, 0.7) * duration
    driver = subprocess.Popen(
        [STUDY, "run", "--preset", "smoke", "--out", str(out), "--workers", "2", *options],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    time.sleep(delay)
    driver.send_signal(signal.SIGKILL)
    driver.wait()
    time.sleep(1.0)  # its workers die with it (PR_SET_PDEATHSIG)
    resumed = study("run", "--preset", "smoke", "--out", str(out), "--workers", "2", *options)
    assert resumed.returncode == 0, resumed.stderr
    for name in RESULTS:
        if not (reference / name).exists():  # (see the_smoke_study_is_complete)
            assert not (out / name).exists(), name
            continue
        assert (out / name).read_bytes() == (reference / name).read_bytes(), f"{name} (killed after {delay:.1f} s)"


def test_a_second_driver_on_a_study_folder_is_refused(tmp_path):
    from troupe_baselines.study.driver import study_lock
    from troupe_baselines.study.yaml_lines import StudyError

    with study_lock(tmp_path):
        other = study("run", "--preset", "smoke", "--out", str(tmp_path))
        assert other.returncode == 2
        assert other.stderr.startswith(f"troupe-study: {tmp_path} is in use by another troupe-study driver (pid")
        with pytest.raises(StudyError, match="in use"), study_lock(tmp_path):
            pass
    changed = study("run", "--preset", "smoke", "--out", str(tmp_path), "--seeds", "0", "--dry-run")
    assert changed.returncode == 0


FAILING = """\
name: failing
tasks: [lbf/8x8-2p-3f-v0, study_envs:broken]
algorithms: [vdn]
seeds: 1
budget: {off_policy: 600, on_policy: 600}
evaluation: {evaluations: 2, episodes: 2}
checkpoints: 2
configs: {vdn: {small: {batch_size: 4, buffer_size: 100}}}
retries: 1
report: {bootstrap: 20}
"""


def test_a_failing_run_is_retried_then_reported_while_the_others_finish(tmp_path):
    path = tmp_path / "failing.yaml"
    path.write_text(FAILING)
    out = tmp_path / "study"
    done = study("run", str(path), "--out", str(out), "--workers", "2")
    assert done.returncode == 0, done.stderr
    assert "trying again (attempt 2)" in done.stdout and "FAILED after 2 attempt(s): RuntimeError" in done.stdout
    state = json.loads((out / "state.json").read_text())["runs"]
    broken = state["runs/study_envs_broken/vdn/small/seed0"]
    assert broken["status"] == "failed" and broken["attempts"] == 2 and len(broken["errors"]) == 2
    assert state["runs/lbf_8x8-2p-3f-v0/vdn/small/seed0"]["status"] == "done"
    failed = (out / "report/failed_runs.md").read_text()
    assert "runs/study_envs_broken/vdn/small/seed0" in failed and "the env broke (a test)" in failed
    assert "1 of the study&#x27;s 2 final runs are not finished" in (out / "report/index.html").read_text()
    status = study("status", str(out))
    assert "1 done, 0 running, 1 failed, 0 left" in status.stdout and "the env broke" in status.stdout


def test_a_run_whose_parameters_become_nan_fails_with_its_error(tmp_path):
    from troupe_baselines.study.plan import PlannedRun
    from troupe_baselines.study.worker import execute

    run = PlannedRun(
        stage="final", task="study_envs:nan_rewards", label="vdn", algorithm="vdn", config="small",
        hyperparameters={"batch_size": 4, "buffer_size": 50}, seed=0, timesteps=1500, eval_freq=1500,
        eval_episodes=1, checkpoint_freq=500, keep_models=False,
    )  # fmt: skip
    result = execute(run, tmp_path / "run")
    assert result["status"] == "failed"
    assert result["error"].startswith("FloatingPointError: ") and "became NaN or infinite by step" in result["error"]
