"""Model files: a zip of JSON metadata, safetensors weights and a weights-only optimiser state.

Nothing in a model file is pickled, so loading one runs no code:
``metadata.json`` (algorithm, hyperparameters, spaces, versions, counters),
``parameters.safetensors`` (every network's tensors, keyed ``<module>.<name>``)
and ``optimizer.pt`` (an optimiser ``state_dict`` of tensors and numbers, read
with ``torch.load(weights_only=True)``).  Files are written atomically.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import torch as th
from safetensors.torch import load as load_tensors
from safetensors.torch import save as save_tensors

from troupe_baselines.common.io import atomic_write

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
