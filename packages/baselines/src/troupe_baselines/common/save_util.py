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
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import torch as th
from safetensors.torch import load as load_tensors
from safetensors.torch import save as save_tensors

FORMAT_VERSION = 1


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
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {"format_version": FORMAT_VERSION, **metadata}
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("metadata.json", json.dumps(meta, indent=1, sort_keys=True))
            archive.writestr(
                "parameters.safetensors", save_tensors({k: v.detach().contiguous().cpu() for k, v in tensors.items()})
            )
            if optimizer_state is not None:
                buffer = io.BytesIO()
                th.save(optimizer_state, buffer)
                archive.writestr("optimizer.pt", buffer.getvalue())
            for name, data in (extra or {}).items():
                archive.writestr(name, data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load_model(
    path: str | os.PathLike[str], extra: tuple[str, ...] = ()
) -> tuple[dict[str, Any], dict[str, th.Tensor], dict[str, Any] | None, dict[str, bytes]]:
    path = Path(path)
    if not path.exists() and path.with_suffix(".zip").exists():
        path = path.with_suffix(".zip")
    if not path.exists():
        raise ModelFileError(path, "does not exist")
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            for required in ("metadata.json", "parameters.safetensors"):
                if required not in names:
                    raise ModelFileError(path, f"is not a troupe-baselines model: {required} is missing")
            metadata = json.loads(archive.read("metadata.json"))
            tensors = load_tensors(archive.read("parameters.safetensors"))
            optimizer = None
            if "optimizer.pt" in names:
                optimizer = th.load(io.BytesIO(archive.read("optimizer.pt")), weights_only=True)
            missing = [name for name in extra if name not in names]
            if missing:
                raise ModelFileError(path, f"is not a resumable checkpoint: {', '.join(missing)} missing")
            extras = {name: archive.read(name) for name in extra}
    except zipfile.BadZipFile:
        raise ModelFileError(path, "is not a zip file (damaged or not a model)") from None
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise ModelFileError(path, "has a damaged metadata.json") from None
    except (RuntimeError, ValueError, OSError) as err:
        if isinstance(err, ModelFileError):
            raise
        raise ModelFileError(path, f"has damaged tensors ({err})") from None
    if metadata.get("format_version") != FORMAT_VERSION:
        raise ModelFileError(
            path, f"has format version {metadata.get('format_version')!r}; this library reads {FORMAT_VERSION}"
        )
    return metadata, tensors, optimizer, extras
