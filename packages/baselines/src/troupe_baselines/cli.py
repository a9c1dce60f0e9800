"""``troupe-train`` and ``troupe-eval``: train, resume, evaluate and watch multi-agent policies.

    troupe-train --algo qmix --env lbf/8x8-2p-3f-v0 --timesteps 2000000 --seed 0 \\
        --eval-freq 50000 --eval-episodes 100 --out runs/
    troupe-train --resume runs/qmix-lbf_8x8-2p-3f-v0-seed0
    troupe-eval runs/qmix-lbf_8x8-2p-3f-v0-seed0 --checkpoint best --episodes 100 --render episode.gif

A run folder holds ``run.json`` (what was trained, with which hyperparameters),
``progress.csv`` (SB3 logger), ``evaluations.npz`` (SB3 layout), ``best_model.zip``,
``final_model.zip`` and ``checkpoints/last.zip`` (resumable); ``troupe-metrics`` reads it.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.logger import configure

import troupe_baselines
from troupe_baselines import ALGORITHMS
from troupe_baselines.common.callbacks import CheckpointCallback, EvalCallback


def make_env_factory(spec: str, env_kwargs: dict[str, Any] | None = None, render_mode: str | None = None):
    """``spec`` is a troupe_envs task id or ``module:callable`` returning a PettingZoo ParallelEnv."""
    kwargs = dict(env_kwargs or {})
    if ":" in spec and "/" not in spec.split(":", 1)[0]:
        module, _, attr = spec.partition(":")
        try:
            fn = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as err:
            raise SystemExit(
                f"troupe-train: cannot load env {spec!r} ({err}); give a troupe_envs id or module:callable"
            ) from None
        return lambda: fn(**kwargs, **({"render_mode": render_mode} if render_mode else {}))
    try:
        import troupe_envs
    except ImportError:
        raise SystemExit("troupe-train: --env names a troupe_envs task but troupe-envs is not installed") from None
    troupe_envs.spec(spec)  # raises with the list of tasks when unknown
    return lambda: troupe_envs.make(spec, render_mode=render_mode, **kwargs)


def parse_value(text: str) -> Any:
    """A ``--set`` value: JSON (numbers, true/false, null, lists), Python's True/False/None, else the string."""
    python = {"True": True, "False": False, "None": None}
    if text in python:
        return python[text]
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def _hyperparameters(args: argparse.Namespace, config_class: type) -> dict[str, Any]:
    values: dict[str, Any] = {}
    if args.config:
        import yaml

        with open(args.config) as fh:
            loaded = yaml.safe_load(fh) or {}
        if not isinstance(loaded, dict):
            raise SystemExit(f"troupe-train: {args.config} must hold a mapping of hyperparameters")
        values.update(loaded)
    for item in args.set or []:
        key, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"troupe-train: --set takes key=value, got {item!r}")
        values[key.strip()] = parse_value(value.strip())
    known = {f.name for f in dataclasses.fields(config_class)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise SystemExit(f"troupe-train: unknown hyperparameter(s) {unknown}; they are {sorted(known)}")
    return values


def train_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="troupe-train", description="Train a multi-agent algorithm on a PettingZoo env.")
    p.add_argument("--algo", choices=sorted(ALGORITHMS), help="algorithm")
    p.add_argument("--env", help="troupe_envs task id (e.g. lbf/8x8-2p-3f-v0) or module:callable")
    p.add_argument("--timesteps", type=int, default=2_000_000, help="environment steps to train (default 2M)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--eval-freq", type=int, default=50_000, help="evaluate every N steps (default 50000)")
    p.add_argument("--eval-episodes", type=int, default=100, help="episodes per evaluation (default 100)")
    p.add_argument("--checkpoint-freq", type=int, default=100_000, help="resumable checkpoint every N steps")
    p.add_argument("--out", type=Path, default=Path("runs"), help="parent folder of the run folder (default runs/)")
    p.add_argument("--config", help="YAML file of hyperparameters (overrides the algorithm's defaults)")
    p.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="one hyperparameter, e.g. --set learning_rate=1e-3"
    )
    p.add_argument(
        "--resume", type=Path, metavar="RUN", help="continue the run in this folder from its last checkpoint"
    )
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument(
        "--log-formats",
        default="stdout,csv",
        help="SB3 logger outputs: any of stdout, csv, json, log, tensorboard (needs tensorboard) (default stdout,csv)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def train_main(argv: list[str] | None = None) -> int:
    args = train_parser().parse_args(argv)
    th.set_num_threads(args.threads)
    if args.resume:
        run_dir = args.resume
        try:
            info = json.loads((run_dir / "run.json").read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise SystemExit(f"troupe-train: {run_dir} is not a run folder ({err})") from None
        cls = ALGORITHMS[info["algorithm"]]
        factory = make_env_factory(info["env"])
        checkpoint = run_dir / "checkpoints" / "last.zip"
        if not checkpoint.exists():
            raise SystemExit(f"troupe-train: {checkpoint} is missing; nothing to resume")
        model = cls.load_checkpoint(checkpoint, env=[factory for _ in range(info["hyperparameters"]["n_envs"])])
        total = info["timesteps"]
        args.eval_freq, args.eval_episodes = info["eval_freq"], info["eval_episodes"]
        args.checkpoint_freq = info["checkpoint_freq"]
    else:
        if not args.algo or not args.env:
            raise SystemExit("troupe-train: give --algo and --env (or --resume RUN)")
        cls = ALGORITHMS[args.algo]
        hyper = _hyperparameters(args, cls.config_class)
        factory = make_env_factory(args.env)
        n_envs = hyper.get("n_envs", cls.defaults.get("n_envs", cls.config_class.n_envs))
        model = cls([factory for _ in range(n_envs)], seed=args.seed, **hyper)
        safe_env = args.env.replace("/", "_").replace(":", "_")
        run_dir = args.out / f"{args.algo}-{safe_env}-seed{args.seed}"
        if run_dir.exists() and any(run_dir.iterdir()):
            run_dir = args.out / f"{run_dir.name}-{time.strftime('%Y%m%d-%H%M%S')}"
        run_dir.mkdir(parents=True, exist_ok=True)
        total = args.timesteps
        info = {
            "troupe_baselines_version": troupe_baselines.__version__,
            "algorithm": cls.name,
            "env": args.env,
            "task": args.env,
            "seed": args.seed,
            "timesteps": total,
            "eval_freq": args.eval_freq,
            "eval_episodes": args.eval_episodes,
            "checkpoint_freq": args.checkpoint_freq,
            "hyperparameters": dataclasses.asdict(model.config),
        }
        _write_json(run_dir / "run.json", info)
    model.set_logger(configure(str(run_dir), [f.strip() for f in args.log_formats.split(",") if f.strip()]))
    evaluation = EvalCallback(
        factory(), args.eval_freq, args.eval_episodes, log_path=run_dir, best_model_save_path=run_dir
    )
    checkpoints = CheckpointCallback(args.checkpoint_freq, run_dir / "checkpoints")
    start, start_steps = time.perf_counter(), model.num_timesteps
    model.learn(
        max(total - model.num_timesteps, 0),
        callback=[evaluation, checkpoints],
        progress_bar=not args.no_progress,
        reset_num_timesteps=False,
    )
    model.save(run_dir / "final_model.zip")
    if not evaluation.timesteps or evaluation.timesteps[-1] != model.num_timesteps:
        evaluation.evaluate()
    elapsed = time.perf_counter() - start
    results = [float(np.mean(r)) for r in evaluation.results]
    print(
        f"\n{cls.name} on {info['env']} (seed {info['seed']}): {model.num_timesteps} steps, "
        f"{(model.num_timesteps - start_steps) / max(elapsed, 1e-9):,.0f} steps/s\n"
        f"best evaluation return {max(results):.3f} at {evaluation.timesteps[int(np.argmax(results))]} steps, "
        f"final {results[-1]:.3f}\nrun folder: {run_dir}"
    )
    return 0


def eval_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="troupe-eval", description="Evaluate (and watch) a trained policy.")
    p.add_argument("run", type=Path, help="a run folder of troupe-train (or a model .zip with --env)")
    p.add_argument("--checkpoint", default="best", help="best, final, last, or a path to a model file (default best)")
    p.add_argument("--episodes", type=int, default=100, help="evaluation episodes (default 100)")
    p.add_argument("--env", help="env for a bare model file (troupe_envs id or module:callable)")
    p.add_argument("--render", type=Path, metavar="FILE.gif", help="write one rendered episode as an animated GIF")
    p.add_argument("--seed", type=int, default=12345, help="seed of the evaluation episodes")
    return p


def eval_main(argv: list[str] | None = None) -> int:
    args = eval_parser().parse_args(argv)
    from troupe_baselines.common.save_util import load_model

    if args.run.is_dir():
        info = json.loads((args.run / "run.json").read_text())
        env_spec = args.env or info["env"]
        choices = {
            "best": args.run / "best_model.zip",
            "final": args.run / "final_model.zip",
            "last": args.run / "checkpoints" / "last.zip",
        }
        path = choices.get(args.checkpoint, Path(args.checkpoint))
    else:
        path, env_spec = args.run, args.env
        if env_spec is None:
            raise SystemExit("troupe-eval: give --env for a bare model file")
    metadata = load_model(path)[0]
    cls = ALGORITHMS[metadata["algorithm"]]
    factory = make_env_factory(env_spec)
    model = cls.load(path, env=factory())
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
        actions, hidden = model.predict(
            obs, state=hidden, action_masks=masks, deterministic=model.evaluation_deterministic
        )
        obs, _, _, _, infos = env.step({a: actions[a] for a in env.agents})
        frames.append(env.render())
    return frames


def write_gif(path: Path, frames: list[np.ndarray], fps: int = 5) -> None:
    try:
        from PIL import Image
    except ImportError:
        raise SystemExit('troupe-eval: --render needs Pillow: pip install "troupe-baselines[render]"') from None
    images = [Image.fromarray(f) for f in frames]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
    os.replace(tmp, path)


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=1))
    os.replace(tmp, path)


if __name__ == "__main__":
    sys.exit(train_main())
