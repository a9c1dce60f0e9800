"""Writing files atomically: the one way troupe_envs writes a file (PNG frames, pretrained opponents)."""

from __future__ import annotations

import os
import secrets
from pathlib import Path


def atomic_write(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` so that a reader finds the old file or the new one, never a part of it.

    The bytes go to a temporary file in the same folder (created if missing),
    which is flushed and fsynced and then renamed over ``path``
    (``os.replace``); if anything fails the temporary file is removed and
    ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    try:
        with open(tmp, "xb") as fh:  # "x": never another writer's file; the umask's permissions, as a plain write
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
