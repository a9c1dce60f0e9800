"""Model files and checkpoints: a zip of JSON metadata, safetensors weights and a weights-only optimiser state.

Nothing in a model file is pickled, so loading one runs no code:
``metadata.json`` (algorithm, hyperparameters, spaces, versions, counters),
``parameters.safetensors`` (every network's tensors, keyed ``<module>.<name>``)
and ``optimizer.pt`` (an optimiser ``state_dict`` of tensors and numbers, read
with ``torch.load(weights_only=True)``).  Files are written atomically.
"""

from __future__ import annotations

import dataclasses
import io
import json
import os
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np
import torch as th
from safetensors.torch import load as load_tensors
from safetensors.torch import save as save_tensors
from stable_baselines3.common.callbacks import BaseCallback, CallbackList

from troupe_baselines.common.io import atomic_write
from troupe_baselines.common.records import Spaces
from troupe_baselines.version import __version__

FORMAT_VERSION = 1
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


class ModelFileError(ValueError):
    """A model file is missing, damaged, or was saved for another algorithm or env."""

    def __init__(self, path: str | os.PathLike[str], problem: str) -> None:
        super().__init__(f"{path}: {problem}")


def save_model(
    path: str | os.PathLike[str],
    metadata: dict[str, Any],
    tensors: dict[str, th.Tensor],
    optimizer_state: dict[str, Any] | None = None,
    extra: dict[str, bytes] | None = None,
) -> Path:
    path = Path(path)
    if path.suffix != ".zip":
        path = path.with_suffix(path.suffix + ".zip") if path.suffix else path.with_suffix(".zip")
    meta = {"format_version": FORMAT_VERSION, **metadata}
    members = {
        "metadata.json": json.dumps(meta, indent=1, sort_keys=True).encode(),
        "parameters.safetensors": save_tensors({k: v.detach().contiguous().cpu() for k, v in tensors.items()}),
    }
    if optimizer_state is not None:
        buffer = io.BytesIO()
        th.save(optimizer_state, buffer)
        members["optimizer.pt"] = buffer.getvalue()
    members.update(extra or {})

    def write(fh: IO[bytes]) -> None:
        with zipfile.ZipFile(fh, "w", compression=zipfile.ZIP_DEFLATED) as archive:
            for name, data in members.items():
                # a fixed date: the same model gives the same bytes (a resumed run's files equal the original's)
                archive.writestr(zipfile.ZipInfo(name, date_time=_ZIP_DATE), data, zipfile.ZIP_DEFLATED)

    atomic_write(path, write)
    return path


def load_model(
    path: str | os.PathLike[str], extra: tuple[str, ...] = ()
) -> tuple[dict[str, Any], dict[str, th.Tensor], dict[str, Any] | None, dict[str, bytes]]:
    """``(metadata, tensors, optimizer state or None, {name: bytes} of the ``extra`` members)`` of a model file.

    Any damage (a flipped byte, a cut-off file, a member that does not parse)
    raises :class:`ModelFileError` naming the file and, where one is at fault, the member.
    """
    path = Path(path)
    if not path.exists() and path.with_suffix(".zip").exists():
        path = path.with_suffix(".zip")
    if not path.exists():
        raise ModelFileError(path, "does not exist")
    try:
        archive = zipfile.ZipFile(path)
    except Exception:  # on damaged bytes zipfile raises BadZipFile, OSError, ValueError, struct.error, ...
        raise ModelFileError(path, "is not a zip file (damaged or not a model)") from None
    with archive:
        names = set(archive.namelist())
        for required in ("metadata.json", "parameters.safetensors"):
            if required not in names:
                raise ModelFileError(path, f"is not a troupe-baselines model: {required} is missing")
        missing = [name for name in extra if name not in names]
        if missing:
            raise ModelFileError(path, f"is not a resumable checkpoint: {', '.join(missing)} missing")
        wanted = ["metadata.json", "parameters.safetensors", *(["optimizer.pt"] if "optimizer.pt" in names else [])]
        data = {name: _member(path, name, archive.read, name) for name in [*wanted, *extra]}
    metadata = _member(path, "metadata.json", json.loads, data["metadata.json"])
    if not isinstance(metadata, dict) or metadata.get("format_version") != FORMAT_VERSION:
        version = metadata.get("format_version") if isinstance(metadata, dict) else None
        raise ModelFileError(path, f"has format version {version!r}; this library reads {FORMAT_VERSION}")
    lacking = [key for key in ("algorithm", "hyperparameters", "spaces") if key not in metadata]
    if lacking:
        raise ModelFileError(path, f"member metadata.json is damaged: it has no {', '.join(lacking)}")
    tensors = _member(path, "parameters.safetensors", load_tensors, data["parameters.safetensors"])
    optimizer = None
    if "optimizer.pt" in data:
        optimizer = _member(path, "optimizer.pt", _weights_only, data["optimizer.pt"])
    return metadata, tensors, optimizer, {name: data[name] for name in extra}


def _weights_only(data: bytes) -> Any:
    return th.load(io.BytesIO(data), weights_only=True)


def _member(path: Path, name: str, step: Callable[[Any], Any], argument: Any) -> Any:
    """``step(argument)`` (reading or parsing member ``name``), any failure as a :class:`ModelFileError`.

    The readers (zipfile, zlib, json, safetensors, torch) raise many kinds of
    error on damaged bytes, so every one is caught here, and only here.
    """
    try:
        return step(argument)
    except Exception as err:
        raise ModelFileError(path, f"member {name} is damaged ({_reason(err)})") from None


def _reason(err: Exception) -> str:
    """The error's kind and first line; torch's text is left out where it suggests ``weights_only=False``.

    That advice (load the file with pickle) is wrong for a damaged file and
    unsafe for an untrusted one: nothing in a model file needs pickle.
    """
    text = str(err).strip()
    if "weights_only" in text:
        return f"{type(err).__name__}: not a weights-only state of tensors and numbers"
    return f"{type(err).__name__}: {text.splitlines()[0]}" if text else type(err).__name__


# ---------------------------------------------------------------- an algorithm's networks
def module_states(modules: Mapping[str, th.nn.Module]) -> dict[str, dict[str, th.Tensor]]:
    """``{module: state_dict}`` (copies) of every module with parameters or buffers."""
    return {
        name: {k: v.detach().clone() for k, v in m.state_dict().items()}
        for name, m in modules.items()
        if m.state_dict()
    }


def load_module_states(
    modules: Mapping[str, th.nn.Module], parameters: Mapping[str, Mapping[str, th.Tensor]], exact_match: bool = True
) -> None:
    """Put ``parameters`` (as :func:`module_states` gives them) into ``modules``; ``ValueError`` if they don't fit."""
    current = module_states(modules)
    if exact_match and set(parameters) != set(current):
        raise ValueError(f"parameters for {sorted(parameters)}, the model has {sorted(current)}")
    for name, state in parameters.items():
        if name not in modules:
            raise ValueError(f"the model has no module {name!r}; it has {sorted(modules)}")
        try:
            modules[name].load_state_dict(state, strict=exact_match)
        except RuntimeError as err:
            raise ValueError(f"the {name} parameters do not fit this model: {err}") from None


# ---------------------------------------------------------------- an algorithm's model file
def save_algorithm(model: Any, path: str | os.PathLike[str], extra: dict[str, bytes] | None = None) -> Path:
    """``model``'s file: networks, optimisers, hyperparameters, spaces, versions and counters (plus ``extra``)."""
    tensors = {f"{name}.{k}": v for name, state in model.get_parameters().items() for k, v in state.items()}
    rms = model.reward_rms
    metadata = {
        "algorithm": model.name,
        "troupe_baselines_version": __version__,
        "torch_version": th.__version__,
        "hyperparameters": dataclasses.asdict(model.config),
        "spaces": dataclasses.asdict(model.spaces),
        "num_timesteps": model.num_timesteps,
        "n_updates": model.n_updates,
        "n_episodes": model.n_episodes,
        "seed": model.seed,
        "reward_rms": [float(rms.mean), float(rms.var), float(rms.count)],
    }
    optimizers = {name: opt.state_dict() for name, opt in model._optimizers().items()}
    return save_model(path, metadata, tensors, optimizers, extra)


def load_algorithm(
    cls: type, path: str | os.PathLike[str], env: Any, device: str, n_threads: int, overrides: dict[str, Any]
) -> Any:
    """A ``cls`` model from its file; ``env`` (optional) must match the saved spaces; ``overrides`` hyperparameters."""
    metadata, tensors, optimizer_state, _ = load_model(path)
    if metadata.get("algorithm") != cls.name:
        raise ModelFileError(
            path, f"holds a {metadata.get('algorithm')!r} model, not {cls.name!r}; load it with that class"
        )
    saved = metadata["spaces"]
    spaces = Spaces(
        **{**saved, "agents": tuple(saved["agents"]), "agent_actions": tuple(saved.get("agent_actions", ()))}
    )
    hyper = {**metadata["hyperparameters"], **overrides}
    try:
        model = cls(None, seed=metadata.get("seed"), device=device, n_threads=n_threads, _spaces=spaces, **hyper)
    except (TypeError, ValueError) as err:
        if overrides:
            raise
        raise ModelFileError(path, f"holds hyperparameters this version refuses ({err})") from None
    if env is not None:
        model.set_env(env, training=False)
    grouped: dict[str, dict[str, th.Tensor]] = {}
    for key, value in tensors.items():
        name, _, rest = key.partition(".")
        grouped.setdefault(name, {})[rest] = value
    try:
        model.set_parameters(grouped)
    except ValueError as err:
        raise ModelFileError(path, str(err)) from None
    if optimizer_state is not None:
        optimizers = model._optimizers()
        if set(optimizer_state) != set(optimizers):
            raise ModelFileError(path, f"has optimisers {sorted(optimizer_state)}, the model {sorted(optimizers)}")
        for name, opt in optimizers.items():
            opt.load_state_dict(optimizer_state[name])
    model.num_timesteps = metadata.get("num_timesteps", 0)
    model.n_updates = metadata.get("n_updates", 0)
    model.n_episodes = metadata.get("n_episodes", 0)
    mean, var, count = metadata.get("reward_rms", [0.0, 1.0, 1e-4])
    model.reward_rms.mean, model.reward_rms.var, model.reward_rms.count = np.float64(mean), np.float64(var), count
    return model


# ---------------------------------------------------------------- resumable checkpoints
def save_checkpoint(model: Any, path: str | os.PathLike[str]) -> Path:
    """A resumable snapshot: the model file plus the family's state (a replay buffer) and every RNG state.

    It also holds what the logger recorded but has not dumped, the last
    episodes' returns, and the state of the running ``learn()``'s callbacks
    that have one (an ``EvalCallback``'s evaluations and env), so that
    resuming with :func:`load_checkpoint` continues exactly as the
    uninterrupted run, files included (on CPU, for envs that expose their
    ``np_random`` generator, as troupe_envs do).  Copies may be in mid-episode
    here (segments, pieces, the open episodes of several copies), and an
    env's state in mid-episode cannot be saved, so a checkpoint ends the
    episodes in progress: the next collection starts new ones, in the
    uninterrupted run as in the resumed one.  (With one env and whole
    episodes nothing is in progress, and a checkpoint changes nothing.)
    """
    if model.runner is not None:
        model.runner.end_episodes()
    state = {
        "rng": model.rng.bit_generator.state,
        "env_rngs": model.env.rng_states() if model.env is not None else None,
        "torch_rng": model.torch_rng.get_state().tolist(),
        "n_collections": model._n_collections,
        "ep_returns": list(model.ep_returns),
        "pending_log": {k: _plain(v) for k, v in model.logger.name_to_value.items() if _plain(v) is not None},
        "callbacks": [[type(cb).__name__, cb.checkpoint_state()] for cb in _resumable(model._callback)],
        # a run of a seed group: its place in the group (troupe_baselines.seed_group)
        "seed_group": model.runner.group_state() if hasattr(model.runner, "group_state") else None,
    }
    extra = {**model._resume_extras(), "resume.json": json.dumps(state).encode()}
    return save_algorithm(model, path, extra)


def load_checkpoint(cls: type, path: str | os.PathLike[str], env: Any, device: str, n_threads: int) -> Any:
    """A ``cls`` model from :func:`save_checkpoint`, ready to ``learn(..., reset_num_timesteps=False)``.

    Callbacks of that ``learn()`` of the kinds the checkpoint saved (an
    ``EvalCallback``, ...) take their saved state back, in order
    (:func:`restored_callback_state`).
    """
    model = load_algorithm(cls, path, env, device, n_threads, {})
    _, _, _, extras = load_model(path, extra=("resume.json", *cls._resume_files))
    try:
        state = json.loads(extras["resume.json"])
        model._restore_extras(extras)
        model.rng.bit_generator.state = state["rng"]
        if state["env_rngs"] is not None and model.env is not None:
            model.env.set_rng_states(state["env_rngs"])
        model.torch_rng.set_state(th.tensor(state["torch_rng"], dtype=th.uint8))
        model._n_collections = state["n_collections"]
        model.ep_returns.extend(state["ep_returns"])
        model._resumed_state = {"pending_log": state["pending_log"], "callbacks": state["callbacks"]}
        if model.env is None:  # a seed group puts them back into its envs
            model._resumed_state["env_rngs"] = state["env_rngs"]
        model._resumed_state["seed_group"] = state.get("seed_group")
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise ModelFileError(path, f"has a damaged or older resume state ({type(err).__name__}: {err})") from None
    return model


def restored_callback_state(model: Any, callback: BaseCallback) -> dict[str, Any] | None:
    """The saved state of the first not yet restored callback of ``callback``'s kind, if the checkpoint has one."""
    saved = model._resumed_state.get("callbacks", [])
    for i, (kind, state) in enumerate(saved):
        if kind == type(callback).__name__:
            del saved[i]
            return state
    return None


def _plain(value: Any) -> int | float | bool | None:
    """A logged number as a JSON value (``None`` for what is not a number)."""
    if isinstance(value, (bool, int, float)):
        return value
    if isinstance(value, np.generic) and np.ndim(value) == 0:
        return value.item()
    return None


def _resumable(callback: BaseCallback | None) -> list[BaseCallback]:
    """The callbacks under ``callback`` (nested lists too) that have a checkpoint state."""
    if callback is None:
        return []
    if isinstance(callback, CallbackList):
        return [cb for child in callback.callbacks for cb in _resumable(child)]
    return [callback] if hasattr(callback, "checkpoint_state") else []
