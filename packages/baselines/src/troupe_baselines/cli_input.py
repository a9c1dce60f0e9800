"""What ``troupe-train`` and ``troupe-eval`` accept: arguments, hyperparameters, envs, log formats, run folders.

Every input the commands refuse raises :class:`UsageError` here, or the
library's own ``TypeError``/``ValueError`` (a hyperparameter out of range, a
damaged model file, an env the adapter cannot use).  The commands catch
:data:`REFUSED` around everything they do before training or evaluating and
print one line, ``<command>: <message>``, with exit status 2 (:func:`refuse`);
nothing is written before that.  An error while training is a bug and keeps
its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

from troupe_baselines import ALGORITHMS
from troupe_baselines.common.config import check_hyperparameters
from troupe_baselines.common.logger import check_log_formats


class UsageError(Exception):
    """An input a command refuses; the message names the problem and the fix."""


REFUSED = (UsageError, TypeError, ValueError)  # ValueError: ModelFileError and the config's range errors too

# the settings that run.json keeps (flag: key), which a resumed run may repeat but not change
RUN_SETTINGS = {
    "algo": "algorithm",
    "env": "env",
    "seed": "seed",
    "eval_freq": "eval_freq",
    "eval_episodes": "eval_episodes",
    "checkpoint_freq": "checkpoint_freq",
}
# what run.json must hold for resuming and evaluating
RUN_KEYS = ("algorithm", "env", "seed", "timesteps", "eval_freq", "eval_episodes", "checkpoint_freq", "hyperparameters")


def refuse(prog: str, err: BaseException) -> int:
    """Print ``err`` as one line ``<prog>: <message>`` on stderr; the exit status of a refused input (2)."""
    print(f"{prog}: {' '.join(str(err).split())}", file=sys.stderr)
    return 2


class OneLineParser(argparse.ArgumentParser):
    """argparse, with its errors on one line like the commands' other refusals (no usage text)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def at_least(minimum: int) -> Callable[[str], int]:
    """An argparse ``type``: an integer ``>= minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f"must be an integer >= {minimum}, got {text!r}")
        return value

    return parse


def make_env_factory(spec: str, env_kwargs: dict[str, Any] | None = None, render_mode: str | None = None):
    """``spec`` is a troupe_envs task id or ``module:callable`` returning a PettingZoo env."""
    kwargs = dict(env_kwargs or {})
    if ":" in spec and "/" not in spec.split(":", 1)[0]:
        module, _, attr = spec.partition(":")
        try:
            fn = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as err:
            raise UsageError(f"cannot load env {spec!r} ({err}); give a troupe_envs id or module:callable") from None
        return lambda: fn(**kwargs, **({"render_mode": render_mode} if render_mode else {}))
    try:
        import troupe_envs
    except ImportError:
        raise UsageError(f"env {spec!r} would be a troupe_envs task, but troupe-envs is not installed") from None
    try:
        troupe_envs.spec(spec)
    except KeyError as err:  # the registry's UnknownTaskError, with the list of tasks
        raise UsageError(f"{err} (or give module:callable)") from None
    return lambda: troupe_envs.make(spec, render_mode=render_mode, **kwargs)


def training_envs(spec: str, n_envs: int) -> Any:
    """What a run trains on: ``n_envs`` copies of ``spec``, as one vector env (``troupe_envs.make_vec``) where the
    task's family has one and there are several copies (the same episodes, the same numbers, faster), else a
    list of factories of single envs."""
    factory = make_env_factory(spec)
    if n_envs > 1 and "/" in spec and ":" not in spec:
        import troupe_envs

        if troupe_envs.spec(spec).vectorised:
            return troupe_envs.make_vec(spec, n_envs)
    return [factory for _ in range(n_envs)]


def seed_list(text: str) -> list[int]:
    """``--seeds``: ``0-9``, ``0,3,7`` or a mix (``0-4,10``): distinct seeds >= 0, in the order given."""
    seeds: list[int] = []
    try:
        for part in text.split(","):
            lo, _, hi = part.strip().partition("-")
            first, last = int(lo), int(hi) if hi else int(lo)
            if first < 0 or last < first:
                raise ValueError
            seeds.extend(range(first, last + 1))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a list of seeds: give a range 0-9, a list 0,3,7 or both (0-4,10)"
        ) from None
    if len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"{text!r} names a seed twice")
    return seeds


def parse_value(text: str) -> Any:
    """A ``--set`` value: JSON (numbers, true/false, null, lists), Python's True/False/None, else the string."""
    python = {"True": True, "False": False, "None": None}
    if text in python:
        return python[text]
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def hyperparameters(config: str | None, settings: list[str] | None, config_class: type) -> dict[str, Any]:
    """The hyperparameters of a ``--config`` YAML file (or a named config of ``troupe-study presets``, e.g.
    ``paper-2021/qmix-lbf``) and ``--set key=value`` items (these win), by name."""
    values: dict[str, Any] = {}
    if config and not Path(config).exists() and "/" in config and not config.endswith((".yaml", ".yml")):
        from troupe_baselines.study.presets import named_config_path  # a named config: paper-2021/qmix-lbf

        try:
            config = str(named_config_path(config))
        except ValueError as err:
            raise UsageError(f"--config {config}: no such file, and {err}") from None
    if config:
        import yaml

        try:
            with open(config) as fh:
                loaded = yaml.safe_load(fh) or {}
        except OSError as err:
            raise UsageError(f"--config {config}: cannot read it ({err.strerror}); give a YAML file") from None
        except yaml.YAMLError as err:
            raise UsageError(f"--config {config} is not valid YAML ({err})") from None
        if not isinstance(loaded, dict):
            raise UsageError(f"--config {config} must hold a mapping of hyperparameters (name: value)")
        values.update(loaded)
    for item in settings or []:
        key, sep, value = item.partition("=")
        if not sep:
            raise UsageError(f"--set takes key=value, got {item!r}")
        values[key.strip()] = parse_value(value.strip())
    check_hyperparameters(config_class.__name__, config_class, values)  # a TypeError: one line on stderr
    return values


def log_formats(text: str) -> list[str]:
    """The names of a ``--log-formats`` list, checked (known names; tensorboard installed where asked for)."""
    names = [f.strip() for f in text.split(",") if f.strip()]
    if not names:
        raise UsageError(f"--log-formats {text!r} names no format; give some of stdout, csv, json, log, tensorboard")
    check_log_formats(names)
    return names


def read_run_info(folder: Path) -> dict[str, Any]:
    """``run.json`` of a run folder of troupe-train, with what resuming and evaluating read."""
    if not folder.is_dir():
        raise UsageError(f"{folder} is not a run folder (no such folder); give a folder made by troupe-train")
    path = folder / "run.json"
    try:
        info = json.loads(path.read_text())
    except FileNotFoundError:
        raise UsageError(
            f"{folder} is not a run folder (no run.json in it); give a folder made by troupe-train"
        ) from None
    except (OSError, ValueError) as err:
        raise UsageError(f"{path} cannot be read ({err}); it is damaged, or not written by troupe-train") from None
    lacking = [key for key in RUN_KEYS if key not in info] if isinstance(info, dict) else list(RUN_KEYS)
    if lacking:
        raise UsageError(f"{path} has no {', '.join(lacking)}; it was not written by troupe-train")
    if info["algorithm"] not in ALGORITHMS:
        raise UsageError(f"{path} names algorithm {info['algorithm']!r}; this version has {', '.join(ALGORITHMS)}")
    return info


def check_unchanged(args: argparse.Namespace, info: dict[str, Any]) -> None:
    """Refuse flags given with ``--resume`` that would change what run.json says the run is."""
    for flag, key in RUN_SETTINGS.items():
        given = getattr(args, flag)
        if given is not None and given != info[key]:
            option = f"--{flag.replace('_', '-')}"
            raise UsageError(
                f"{option} {given} differs from the run's {info[key]} (its run.json); a resumed run keeps it: "
                f"drop {option}, or start a new run without --resume"
            )
    if args.out is not None:
        raise UsageError("--out is for new runs (a resumed run stays in its folder); drop --out")
    stored = info["hyperparameters"]
    given = hyperparameters(args.config, args.set, ALGORITHMS[info["algorithm"]].config_class)
    changed = [f"{k}={v!r} (the run has {stored.get(k)!r})" for k, v in given.items() if stored.get(k) != v]
    if changed:
        raise UsageError(
            f"--config/--set would change {', '.join(changed)}; a resumed run keeps its hyperparameters: "
            "drop them, or start a new run without --resume"
        )


def model_to_evaluate(args: argparse.Namespace) -> tuple[Path, str]:
    """The model file that ``troupe-eval``'s arguments name, and the env to evaluate it on."""
    if args.run.is_dir():
        info = read_run_info(args.run)
        choices = {
            "best": args.run / "best_model.zip",
            "final": args.run / "final_model.zip",
            "last": args.run / "checkpoints" / "last.zip",
        }
        path = choices.get(args.checkpoint, Path(args.checkpoint))
        if not path.exists():
            raise UsageError(f"{path} does not exist; --checkpoint takes best, final, last or a model file")
        return path, args.env or info["env"]
    if not args.run.exists():
        raise UsageError(f"{args.run} does not exist; give a run folder of troupe-train (or a model .zip with --env)")
    if args.env is None:
        raise UsageError(
            f"{args.run} is a model file: give --env, the env to evaluate it on (task id or module:callable)"
        )
    return args.run, args.env


def require_pillow() -> None:
    """Refuse ``--render`` without Pillow."""
    try:
        import PIL.Image  # noqa: F401
    except ImportError:
        raise UsageError('--render needs Pillow: pip install "troupe-baselines[render]"') from None
