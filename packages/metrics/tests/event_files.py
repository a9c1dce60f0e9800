"""Minimal TensorBoard event files for the reader tests (the package itself only reads them)."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from troupe_metrics.readers.tensorboard import masked_crc


def write_events(path: Path, scalars: dict[str, tuple[np.ndarray, np.ndarray]]) -> None:
    """Write scalars ``{tag: (steps, values)}`` as a minimal event file."""

    def varint(n: int) -> bytes:
        out = bytearray()
        while True:
            b = n & 0x7F
            n >>= 7
            out.append(b | (0x80 if n else 0))
            if not n:
                return bytes(out)

    def field(number: int, wire: int, payload: bytes) -> bytes:
        key = varint((number << 3) | wire)
        return key + (varint(len(payload)) + payload if wire == 2 else payload)

    records = [field(3, 2, b"brain.Event:2")]  # file_version
    for tag, (steps, values) in scalars.items():
        for step, value in zip(steps, values):
            val = field(1, 2, tag.encode()) + field(2, 5, struct.pack("<f", float(value)))
            summary = field(1, 2, val)
            records.append(field(2, 0, varint(int(step))) + field(5, 2, summary))
    with open(path, "wb") as fh:
        for record in records:
            header = struct.pack("<Q", len(record))
            fh.write(header + struct.pack("<I", masked_crc(header)) + record + struct.pack("<I", masked_crc(record)))
