"""Environment steps per second during training: ours and EPyMARL's, timed side by side in one run.

Every algorithm that both have (IQL, VDN, QMIX, IA2C, Central-V = EPyMARL's MAA2C, COMA, MADDPG,
IPPO, MAPPO) trains from scratch on LBF 8x8-2p-3f (time limit 50) and RWARE tiny-4ag (time
limit 500), learning included, on each side with EPyMARL's shipped networks and schedule.

    make bench-training                # creates .venv-epymarl (EPyMARL at cbc38c0) and runs this
    python benchmarks/training_speed.py --epymarl .venv-epymarl/epymarl \\
        [--steps N] [--rounds 2] [--tasks lbf rware] [--algos qmix ia2c ...] [--json runs.json] [--log runs.log]
    python benchmarks/training_speed.py --table-from runs.json [more.json ...]   # the table again, rounds merged

Every run is a fresh process of this interpreter (``make bench-training`` uses ``.venv-epymarl``,
where troupe's packages are installed editable beside EPyMARL's requirements: one Python, torch
and numpy for both) with one torch and one BLAS thread:

* EPyMARL: its own ``src/main.py`` with its shipped ``algs/<alg>.yaml`` and ``envs/gymma.yaml``,
  through ``benchmarks/epymarl_launcher.py`` (which times it); only the cadence is set on the
  command line: test and log intervals beyond ``t_max``, ``use_cuda=False``.
* Ours: ``ALGORITHMS[name](env, **EPYMARL_CONFIG[name]).learn(steps)``, timed around ``learn``.

Rounds alternate: in every round each (task, algorithm) runs both sides back to back, who goes
first swapping from one pair to the next. The table gives each side's median round, the ratio
of the medians and the range of the per-round ratios. Steps/s is each side's env steps of
training over its training time (EPyMARL runs until ``t_env > t_max``: a batch of episodes past
the budget). What stays unequal is listed in packages/baselines/README.md ("Speed").

Without EPyMARL (no ``src/main.py`` under ``--epymarl``, or no ``sacred`` in this interpreter)
the benchmark says so and times ours alone.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

from training_speed_table import Results, summary, table

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
DEFAULT_EPYMARL = ROOT / ".venv-epymarl" / "epymarl"
THREAD_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
BIG = 10**9  # EPyMARL's test and log intervals: never reached


class Task(NamedTuple):
    ours: str  # our task id (its max_cycles is EPyMARL's time_limit below)
    key: str  # EPyMARL's env_args.key (gymma)
    time_limit: int
    steps: int  # default budget: on RWARE the off-policy algorithms' 32-episode batch needs 16k steps


TASKS = {
    "lbf": Task("lbf/8x8-2p-3f-v0", "lbforaging:Foraging-8x8-2p-3f-v3", 50, 10_000),
    "rware": Task("rware/tiny-4ag-v0", "rware:rware-tiny-4ag-v2", 500, 20_000),
}
# our name -> EPyMARL's config (src/config/algs/<name>.yaml)
EPYMARL_ALGS = {
    "iql": "iql",
    "vdn": "vdn",
    "qmix": "qmix",
    "ia2c": "ia2c",
    "central_v": "maa2c",
    "coma": "coma",
    "maddpg": "maddpg",
    "ippo": "ippo",
    "mappo": "mappo",
}
# our hyperparameters where our defaults differ from EPyMARL's shipped configs (cbc38c0), so that
# both sides train the same networks on the same schedule: our QMIX defaults to GRU agents; our
# COMA to TD(lambda 0.8) targets and a 128-unit critic (EPyMARL: 10-step targets, critic of
# hidden_dim 64); our MADDPG to EPyMARL's first release (MLP actors, batch 16, soft targets, lr
# 7e-4, epsilon-greedy, batch reward standardisation) and to the other agents' actions from the
# buffer in the actor loss (EPyMARL's learner: their current policies')
EPYMARL_CONFIG = {
    "qmix": {"use_rnn": False},
    "coma": {"td_lambda": None, "q_nstep": 10, "critic_hidden_dim": 64},
    "maddpg": {
        "use_rnn": True,
        "batch_size": 32,
        "target_update_interval": 200,
        "learning_rate": 5e-4,
        "standardise_rewards": True,
        "epsilon_start": 0.0,
        "epsilon_finish": 0.0,
        "actor_others": "policy",
    },
}
# set on both sides for one task: EPyMARL preallocates its replay buffer in float32, and MADDPG's
# 50000 episodes of tiny-4ag would take some 60 GB (20k steps store 40 episodes either way)
TASK_OVERRIDES = {("rware", "maddpg"): {"buffer_size": 5000}}
NETWORKS = {
    "iql": "IQL (GRU 128)",
    "vdn": "VDN (MLP 64)",
    "qmix": "QMIX (MLP 64)",
    "ia2c": "IA2C (GRU 128, 10 envs)",
    "central_v": "Central-V / MAA2C (GRU 128, 10 envs)",
    "coma": "COMA (GRU 64, 10 envs)",
    "maddpg": "MADDPG (GRU 128, batch 32)",
    "ippo": "IPPO (GRU 128, 10 envs)",
    "mappo": "MAPPO (GRU 128, 10 envs)",
}


def label(task_name: str, alg: str) -> str:
    """The table's name of an algorithm's networks, with the task's overrides."""
    extra = "".join(f", {k} {v}" for k, v in TASK_OVERRIDES.get((task_name, alg), {}).items())
    return NETWORKS[alg][:-1] + extra + ")"


def epymarl_command(epymarl: Path, alg: str, task_name: str, steps: int, seed: int, out: str) -> list[str]:
    task = TASKS[task_name]
    overrides = [f"{k}={v}" for k, v in TASK_OVERRIDES.get((task_name, alg), {}).items()]
    launcher = [sys.executable, str(HERE / "epymarl_launcher.py"), "--epymarl", str(epymarl), "--out", out, "--"]
    config = [f"--config={EPYMARL_ALGS[alg]}", "--env-config=gymma", "with"]
    cadence = [f"{k}={BIG}" for k in ("test_interval", "log_interval", "runner_log_interval", "learner_log_interval")]
    return [
        *launcher,
        *config,
        f"env_args.key={task.key}",
        f"env_args.time_limit={task.time_limit}",
        f"t_max={steps}",
        f"seed={seed}",
        "use_cuda=False",
        "test_nepisode=1",  # EPyMARL raises it to one batch of its runner
        *cadence,
        "save_model=False",
        "use_tensorboard=False",
        *overrides,
    ]


def ours_command(alg: str, task_name: str, steps: int, seed: int, out: str) -> list[str]:
    worker = ["--worker", alg, "--worker-task", task_name, "--worker-out", out]
    return [sys.executable, str(Path(__file__).resolve()), *worker, "--steps", str(steps), "--seed", str(seed)]


def run_ours(alg: str, task_name: str, steps: int, seed: int, out: str) -> None:
    """The worker: one training run of ours in this (fresh) process, its record written to ``out``."""
    import torch

    import troupe_envs
    from troupe_baselines import ALGORITHMS

    torch.set_num_threads(1)
    task_id = TASKS[task_name].ours
    config = {**EPYMARL_CONFIG.get(alg, {}), **TASK_OVERRIDES.get((task_name, alg), {})}
    model = ALGORITHMS[alg](lambda: troupe_envs.make(task_id), seed=seed, n_threads=1, **config)
    start = time.perf_counter()
    model.learn(steps)
    seconds = time.perf_counter() - start
    record = {"t_env": int(model.num_timesteps), "seconds": seconds, "updates": int(model.n_updates)}
    record["steps_per_second"] = record["t_env"] / seconds
    buf = getattr(model, "buffer", None)
    if buf is not None:
        record["buffer_bytes_per_episode"] = float(buf.bytes_per_episode())
        record["buffer_vs_float32"] = float(buf.bytes_per_episode() / buf.float32_bytes_per_episode())
        tc = getattr(model, "target_cache", None)
        if tc is not None:
            record["cache_bytes_per_episode"] = float(tc.values.nbytes / buf.capacity)
            record["cache_hit_rate"] = float(tc.hit_rate)
    Path(out).write_text(json.dumps(record))


def epymarl_missing(epymarl: Path) -> str | None:
    """Why EPyMARL cannot run here, or None."""
    if not (epymarl / "src" / "main.py").is_file():
        return f"no {epymarl / 'src' / 'main.py'}"
    if importlib.util.find_spec("sacred") is None:
        return f"no sacred in {sys.executable}"
    return None


def one_run(side: str, command: list[str], out: str, log: Path | None) -> dict:
    """One run in a fresh process: its record, or ``{"error": ...}`` with the end of its stderr."""
    record = {"side": side, "load_before": os.getloadavg()[0], "started": time.time()}
    env = {**os.environ, **THREAD_ENV, "PYTHONWARNINGS": "ignore"}
    proc = subprocess.run(command, env=env, capture_output=True, text=True, cwd=ROOT)
    if log is not None:
        with open(log, "a") as fh:
            fh.write(f"\n===== {side}: {' '.join(command)}\n{proc.stdout}\n{proc.stderr}")
    if proc.returncode != 0 or not os.path.getsize(out):
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        return {**record, "error": f"exit {proc.returncode}: " + " / ".join(tail)}
    return {**record, **json.loads(Path(out).read_text())}


def run_side(side: str, alg: str, task_name: str, steps: int, seed: int, args: argparse.Namespace) -> dict:
    fd, out = tempfile.mkstemp(suffix=".json", prefix=f"speed_{side}_")
    os.close(fd)
    try:
        if side == "ours":
            command = ours_command(alg, task_name, steps, seed, out)
        else:
            command = epymarl_command(args.epymarl, alg, task_name, steps, seed, out)
        return one_run(side, command, out, args.log)
    finally:
        os.unlink(out)


def _progress(rounds: int, rec: dict) -> None:
    if "error" in rec:
        text = f"failed: {rec['error']}"
    else:
        text = f"{rec['steps_per_second']:,.0f} steps/s ({rec['t_env']:,} steps in {rec['seconds']:.1f} s"
        text += f", {rec['updates']} updates, load {rec['load_before']:.1f})"
    where = f"round {rec['round'] + 1}/{rounds} {rec['task']} {rec['algorithm']} {rec['side']}"
    print(f"  {where}: {text}", file=sys.stderr, flush=True)


def labels_of(results: Results) -> dict[tuple[str, str], str]:
    return {key: label(*key) for key in results}


def rounds(args: argparse.Namespace, sides: list[str]) -> Results:
    """Every (task, algorithm) on every side, ``args.rounds`` times, alternating who goes first."""
    pairs = [(t, a) for t in args.tasks for a in args.algos]
    results: Results = {p: [] for p in pairs}
    for r in range(args.rounds):
        for i, (task_name, alg) in enumerate(pairs):
            steps = args.steps or TASKS[task_name].steps
            for side in sides if (r + i) % 2 == 0 else sides[::-1]:
                rec = run_side(side, alg, task_name, steps, r, args)
                rec.update(task=task_name, algorithm=alg, round=r)
                results[task_name, alg].append(rec)
                _progress(args.rounds, rec)
                if args.json:
                    args.json.write_text(json.dumps([x for v in results.values() for x in v], indent=1))
    return results


def table_from(paths: list[Path]) -> Results:
    """The table of runs recorded with ``--json`` (several files: their rounds merged)."""
    records = [r for p in paths for r in json.loads(p.read_text())]
    keys = [(t, a) for t in TASKS for a in EPYMARL_ALGS]
    results = {k: [r for r in records if (r["task"], r["algorithm"]) == k] for k in keys}
    results = {k: v for k, v in results.items() if v}
    print(summary(results, f"{len(paths)} recorded file(s)"))
    print(table(results, labels_of(results), with_epymarl=any(r["side"] == "epymarl" for r in records)), flush=True)
    return results


def main(argv: list[str] | None = None) -> Results:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, help="env steps of training per run (default: lbf 10k, rware 20k)")
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds; each side's median is reported")
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), choices=list(TASKS))
    parser.add_argument("--algos", nargs="+", default=list(EPYMARL_ALGS), choices=list(EPYMARL_ALGS))
    parser.add_argument("--epymarl", type=Path, default=Path(os.environ.get("EPYMARL_DIR", DEFAULT_EPYMARL)))
    parser.add_argument("--json", type=Path, help="also write every run's record to this JSON file (after each run)")
    parser.add_argument("--log", type=Path, help="append every run's stdout and stderr to this file")
    parser.add_argument("--table-from", nargs="+", type=Path, metavar="JSON", help="the table of runs saved by --json")
    parser.add_argument("--worker", choices=list(EPYMARL_ALGS), help=argparse.SUPPRESS)  # internal: one run of ours
    parser.add_argument("--worker-task", choices=list(TASKS), help=argparse.SUPPRESS)
    parser.add_argument("--worker-out", help=argparse.SUPPRESS)
    parser.add_argument("--seed", type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        run_ours(args.worker, args.worker_task, args.steps or TASKS[args.worker_task].steps, args.seed, args.worker_out)
        return {}
    if args.table_from:
        return table_from(args.table_from)

    missing = epymarl_missing(args.epymarl)
    if missing:
        print(f"EPyMARL not installed ({missing}; `make bench-training` installs it): timing ours alone", flush=True)
    t0 = time.time()
    results = rounds(args, ["ours"] if missing else ["ours", "epymarl"])
    print(summary(results, f"{(time.time() - t0) / 60:.0f} min in all"))
    print(table(results, labels_of(results), with_epymarl=not missing), flush=True)
    return results


if __name__ == "__main__":
    main()
