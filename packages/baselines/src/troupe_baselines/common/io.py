"""Atomic file writes: the one way troupe_baselines writes a file that a killed run must not leave half-written.

The data goes to a temporary file beside the target, is flushed to disk, and
replaces the target in one ``os.replace``; a kill at any moment leaves either
the old file or the new one, never a mix.  A leftover temporary file of a
killed write is named ``.<name>.<random>.tmp``.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any


def atomic_write(path: str | os.PathLike[str], write: Callable[[IO[bytes]], None]) -> Path:
    """Create or replace ``path`` with what ``write`` writes into the binary file object it gets."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Create or replace ``path`` with ``data``."""
    return atomic_write(path, lambda fh: fh.write(data))


def atomic_write_json(path: str | os.PathLike[str], data: Any) -> Path:
    """Create or replace ``path`` with ``data`` as indented JSON."""
    return atomic_write_bytes(path, json.dumps(data, indent=1).encode())


def remove_stale_temporaries(folder: str | os.PathLike[str]) -> None:
    """Delete the temporary files that killed writes left in ``folder`` (their targets are intact)."""
    folder = Path(folder)
    if folder.is_dir():
        for tmp in folder.glob(".*.tmp"):
            tmp.unlink(missing_ok=True)
