"""A dependency-free PNG writer for RGB frames."""

from __future__ import annotations

import os
import struct
import zlib
from pathlib import Path

import numpy as np

from troupe_envs._utils.files import atomic_write


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def encode_png(frame: np.ndarray) -> bytes:
    """Encode an ``(H, W, 3)`` uint8 array as PNG bytes."""
    if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
        raise ValueError(f"expected an (H, W, 3) uint8 frame, got shape {frame.shape} dtype {frame.dtype}")
    height, width = frame.shape[:2]
    raw = np.concatenate([np.zeros((height, 1), np.uint8), frame.reshape(height, width * 3)], axis=1)
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + _chunk(b"IHDR", header)
        + _chunk(b"IDAT", zlib.compress(raw.tobytes(), 6))
        + _chunk(b"IEND", b"")
    )


def write_png(path: str | os.PathLike[str], frame: np.ndarray) -> Path:
    """Write ``frame`` to ``path`` as a PNG, atomically (:func:`~troupe_envs._utils.files.atomic_write`)."""
    return atomic_write(path, encode_png(frame))
