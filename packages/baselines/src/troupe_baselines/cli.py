"""``troupe-train`` and ``troupe-eval``: train, resume, evaluate and watch multi-agent policies.

    troupe-train --algo qmix --env lbf/8x8-2p-3f-v0 --timesteps 2000000 --seed 0 \\
        --eval-freq 50000 --eval-episodes 100 --out runs/
    troupe-train --resume runs/qmix-lbf_8x8-2p-3f-v0-seed0
    troupe-eval runs/qmix-lbf_8x8-2p-3f-v0-seed0 --checkpoint best --episodes 100 --render episode.gif

A run folder holds ``run.json`` (what was trained, with which hyperparameters),
``progress.csv`` (SB3 logger), ``evaluations.npz`` (SB3 layout), ``best_model.zip``,
``final_model.zip`` and ``checkpoints/last.zip`` (resumable); ``troupe-metrics`` reads it.
A refused input is one line on stderr and exit status 2, before anything is
written (see :mod:`troupe_baselines.cli_input`).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

from troupe_baselines import ALGORITHMS
from troupe_baselines.cli_input import (
    REFUSED,
    OneLineParser,
    UsageError,
    at_least,
    check_unchanged,
    hyperparameters,
    log_formats,
    make_env_factory,
    model_to_evaluate,
    parse_value,
    read_run_info,
    refuse,
    require_pillow,
    seed_list,
)
from troupe_baselines.common.io import atomic_write
from troupe_baselines.common.logger import LOG_FORMATS
from troupe_baselines.common.save_util import ModelFileError, load_model
from troupe_baselines.run_folder import (
    DEFAULT_LOG_FORMATS,
    TrainingRun,
    best_and_final,
    new_group,
    new_run,
    resumed_group,
    resumed_run,
    train,
    train_group,
)
from troupe_baselines.seed_group import SeedGroup

__all__ = ["eval_main", "make_env_factory", "parse_value", "train_main"]

# the values of the settings a new run takes when not given; a resumed run takes them from run.json
TRAIN_DEFAULTS: dict[str, Any] = {
    "timesteps": 2_000_000,
    "seed": 0,
    "eval_freq": 50_000,
    "eval_episodes": 100,
    "checkpoint_freq": 100_000,
    "out": Path("runs"),
    "log_formats": "stdout,csv",
}


def train_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="troupe-train", description="Train a multi-agent algorithm on a PettingZoo env.")
    p.add_argument("--algo", choices=sorted(ALGORITHMS), help="algorithm")
    p.add_argument("--env", help="troupe_envs task id (e.g. lbf/8x8-2p-3f-v0) or module:callable")
    p.add_argument(
        "--timesteps",
        type=at_least(1),
        help="environment steps to train (default 2M); with --resume, the run's new budget",
    )
    p.add_argument("--seed", type=at_least(0), help="random seed (default 0)")
    p.add_argument(
        "--seeds",
        type=seed_list,
        help="several seeds trained together in one process (e.g. 0-9): one run folder per seed "
        "(IQL, VDN, QMIX, IA2C, Central-V, IPPO, MAPPO)",
    )
    p.add_argument(
        "--eval-freq", type=at_least(0), help="evaluate every N steps (default 50000; 0: at the start and end only)"
    )
    p.add_argument("--eval-episodes", type=at_least(1), help="episodes per evaluation (default 100)")
    p.add_argument(
        "--checkpoint-freq",
        type=at_least(0),
        help="resumable checkpoint every N steps (default 100000; 0: at the end only)",
    )
    p.add_argument("--out", type=Path, help="parent folder of the run folder (default runs/)")
    p.add_argument("--config", help="YAML file of hyperparameters (overrides the algorithm's defaults)")
    p.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="one hyperparameter, e.g. --set learning_rate=1e-3"
    )
    p.add_argument(
        "--resume", type=Path, metavar="RUN", help="continue the run in this folder from its last checkpoint"
    )
    p.add_argument("--threads", type=at_least(1), default=1, help="torch threads (default 1)")
    p.add_argument(
        "--log-formats",
        help=f"SB3 logger outputs: any of {', '.join(LOG_FORMATS)} (tensorboard needs the tensorboard package) "
        "(default stdout,csv; a resumed run keeps its own)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def train_main(argv: list[str] | None = None) -> int:
    args = train_parser().parse_args(argv)
    th.set_num_threads(args.threads)
    if args.seeds is not None or (args.resume and _in_a_group(args.resume)):
        return _train_group(args)
    try:  # every input is checked here, before the run folder is made or changed
        run = _resumed_run(args) if args.resume else _new_run(args)
    except REFUSED as err:
        return refuse("troupe-train", err)
    if run is None:
        return 0
    trained = train(run, progress_bar=not args.no_progress)
    best, best_step, final = best_and_final(trained)
    print(
        f"\n{type(run.model).name} on {run.info['env']} (seed {run.info['seed']}): {run.model.num_timesteps} steps, "
        f"{trained.steps_per_second:,.0f} steps/s\n"
        f"best evaluation return {best:.3f} at {best_step} steps, final {final:.3f}\nrun folder: {run.folder}"
    )
    return 0


def _in_a_group(folder: Path) -> bool:
    """Whether the run in ``folder`` trained in a seed group of several seeds (then it resumes with its group)."""
    try:
        place = read_run_info(folder).get("seed_group")
    except REFUSED:
        return False  # the ordinary path says what is wrong with the folder
    return place is not None and len(place["seeds"]) > 1


def _train_group(args: argparse.Namespace) -> int:
    """``--seeds``, or ``--resume`` of a group's run: the seeds' runs trained together, one run folder each."""
    try:
        if args.resume:
            resumed = _resumed_group(args)
            if resumed is None:
                return 0
            group, runs = resumed
        else:
            if args.seed is not None:
                raise UsageError("--seeds trains a run per seed: drop --seed")
            settings = _new_settings(args)
            folders = [_run_dir(args, seed) for seed in args.seeds]
            group, runs = new_group(args.algo, args.env, folders, seeds=args.seeds, **settings)
    except REFUSED as err:
        return refuse("troupe-train", err)
    trained = train_group(group, runs, progress_bar=not args.no_progress)
    steps = sum(t.steps for t in trained)
    seconds = max(t.seconds for t in trained)
    print(
        f"\n{group.algorithm.name} on {runs[0].info['env']}, seeds {group.seeds} together: {steps:,} steps in "
        f"{seconds:.0f} s, "
        f"{steps / max(seconds, 1e-9):,.0f} steps/s in all"
    )
    for run, t in zip(runs, trained):
        best, best_step, final = best_and_final(t)
        print(f"seed {run.info['seed']}: best {best:.3f} at {best_step} steps, final {final:.3f}, {run.folder}")
    return 0


def _new_run(args: argparse.Namespace) -> TrainingRun:
    """A new run of ``--algo`` on ``--env``, checked and built; its folder is only named."""
    settings = _new_settings(args)
    return new_run(args.algo, args.env, _run_dir(args, args.seed), seed=args.seed, **settings)


def _new_settings(args: argparse.Namespace) -> dict[str, Any]:
    """The checked settings of a new run (defaults filled in), as :func:`new_run` takes them."""
    for name, value in TRAIN_DEFAULTS.items():
        if getattr(args, name) is None:
            setattr(args, name, value)
    if not args.algo or not args.env:
        raise UsageError("give --algo and --env (or --resume RUN)")
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out} is a file; give the folder to make the run folder in")
    return {
        "timesteps": args.timesteps,
        "eval_freq": args.eval_freq,
        "eval_episodes": args.eval_episodes,
        "checkpoint_freq": args.checkpoint_freq,
        "hyperparameters": hyperparameters(args.config, args.set, ALGORITHMS[args.algo].config_class),
        "log_formats": log_formats(args.log_formats),
        "threads": args.threads,
    }


def _run_dir(args: argparse.Namespace, seed: int) -> Path:
    """``<out>/<algo>-<env>-seed<seed>``, or with the time appended when that folder is not empty."""
    safe_env = args.env.replace("/", "_").replace(":", "_")
    run_dir = args.out / f"{args.algo}-{safe_env}-seed{seed}"
    if run_dir.exists() and any(run_dir.iterdir()):
        run_dir = args.out / f"{run_dir.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    return run_dir


def _resumed_group(args: argparse.Namespace) -> tuple[SeedGroup, list[TrainingRun]] | None:
    """The seed group of ``--resume``'s run, from its runs' last common checkpoint (``None``: all finished)."""
    info = read_run_info(args.resume)
    if args.seeds is not None:
        raise UsageError("--resume continues the seed group that the run trained in; drop --seeds")
    check_unchanged(args, info)
    stored = ",".join(info.get("log_formats", DEFAULT_LOG_FORMATS))
    formats = log_formats(stored if args.log_formats is None else args.log_formats)
    notes: list[str] = []
    resumed = resumed_group(
        args.resume, timesteps=args.timesteps, log_formats=formats, threads=args.threads, notes=notes
    )
    if resumed is None:
        print(
            f"troupe-train: the seed group of {args.resume} already finished; give --timesteps M to train further",
            file=sys.stderr,
        )
    for note in notes:
        print(f"troupe-train: {note}", file=sys.stderr)
    return resumed


def _resumed_run(args: argparse.Namespace) -> TrainingRun | None:
    """The run in ``--resume``'s folder from its last checkpoint; ``None`` if it finished and no more is asked.

    ``--timesteps`` sets a new budget; ``--log-formats`` replaces the run's
    formats; the other settings of run.json may be repeated but not changed.
    """
    info = read_run_info(args.resume)
    check_unchanged(args, info)
    stored = ",".join(info.get("log_formats", DEFAULT_LOG_FORMATS))
    formats = log_formats(stored if args.log_formats is None else args.log_formats)  # tensorboard still there?
    notes: list[str] = []
    run = resumed_run(args.resume, timesteps=args.timesteps, log_formats=formats, threads=args.threads, notes=notes)
    if run is None:
        print(
            f"troupe-train: {args.resume} already finished at {info['num_timesteps']} steps; "
            "give --timesteps M to train further",
            file=sys.stderr,
        )
        return None
    for note in notes:
        print(f"troupe-train: {note}", file=sys.stderr)
    return run


def eval_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="troupe-eval", description="Evaluate (and watch) a trained policy.")
    p.add_argument("run", type=Path, help="a run folder of troupe-train (or a model .zip with --env)")
    p.add_argument("--checkpoint", default="best", help="best, final, last, or a path to a model file (default best)")
    p.add_argument("--episodes", type=at_least(1), default=100, help="evaluation episodes (default 100)")
    p.add_argument("--env", help="env for a bare model file (troupe_envs id or module:callable)")
    p.add_argument("--render", type=Path, metavar="FILE.gif", help="write one rendered episode as an animated GIF")
    p.add_argument("--seed", type=at_least(0), default=12345, help="seed of the evaluation episodes")
    return p


def eval_main(argv: list[str] | None = None) -> int:
    args = eval_parser().parse_args(argv)
    try:  # every input is checked here, before anything is evaluated or written
        path, env_spec = model_to_evaluate(args)
        algorithm = load_model(path)[0]["algorithm"]
        if algorithm not in ALGORITHMS:
            raise ModelFileError(path, f"holds a {algorithm!r} model; this version has {', '.join(ALGORITHMS)}")
        cls = ALGORITHMS[algorithm]
        factory = make_env_factory(env_spec)
        model = cls.load(path, env=factory())
        if args.render:
            require_pillow()
    except REFUSED as err:
        return refuse("troupe-eval", err)
    model.rng = np.random.default_rng(args.seed)
    env = factory()
    env.reset(seed=args.seed)
    result = model.evaluate(env, args.episodes)
    line = (
        f"{cls.name} ({path}): team return {result['mean_return']:.3f} +- {result['std_return']:.3f} "
        f"over {args.episodes} episodes"
    )
    if "win_rate" in result:
        line += f", win rate {result['win_rate']:.2f}"
    print(line)
    if args.render:
        frames = render_episode(model, make_env_factory(env_spec, render_mode="rgb_array")(), args.seed)
        write_gif(args.render, frames)
        print(f"wrote {len(frames)} frames to {args.render}")
    return 0


def render_episode(model, env, seed: int) -> list[np.ndarray]:
    """Frames of one episode, acting as the evaluations do."""
    obs, infos = env.reset(seed=seed)
    frames = [env.render()]
    hidden = None
    while env.agents:
        masks = {a: i["action_mask"] for a, i in infos.items() if isinstance(i, dict) and "action_mask" in i}
        actions, hidden = model.predict(obs, state=hidden, action_masks=masks, evaluation=True)
        obs, _, _, _, infos = env.step({a: actions[a] for a in env.agents})
        frames.append(env.render())
    return frames


def write_gif(path: Path, frames: list[np.ndarray], fps: int = 5) -> None:
    """``frames`` as an animated GIF (needs Pillow), written atomically."""
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    duration = int(1000 / fps)
    atomic_write(
        path,
        lambda fh: images[0].save(fh, format="GIF", save_all=True, append_images=images[1:], duration=duration, loop=0),
    )


if __name__ == "__main__":
    sys.exit(train_main())
