"""TensorBoard event files, read without TensorFlow.

An event file is a TFRecord stream (``length``, CRC of the length, an
``Event`` protobuf, CRC of the data; CRCs are masked CRC-32C).  Scalars come
from ``Summary.Value.simple_value`` (TF1, torch, SB3) or a scalar
``tensor`` (TF2).  The curve of each tag uses the event ``step``.
"""

from __future__ import annotations

import struct
from pathlib import Path

from troupe_metrics.readers.errors import LogFormatError


def _crc32c_table() -> list[int]:
    table = []
    for n in range(256):
        c = n
        for _ in range(8):
            c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1
        table.append(c)
    return table


_TABLE = _crc32c_table()


def crc32c(data: bytes) -> int:
    crc = 0xFFFFFFFF
    table = _TABLE
    for byte in data:
        crc = table[(crc ^ byte) & 0xFF] ^ (crc >> 8)
    return crc ^ 0xFFFFFFFF


def masked_crc(data: bytes) -> int:
    crc = crc32c(data)
    return (((crc >> 15) | (crc << 17)) + 0xA282EAD8) & 0xFFFFFFFF


def _varint(buf: bytes, pos: int) -> tuple[int, int]:
    result = shift = 0
    while True:
        if pos >= len(buf):
            raise ValueError("truncated varint")
        b = buf[pos]
        pos += 1
        result |= (b & 0x7F) << shift
        if not b & 0x80:
            return result, pos
        shift += 7


def _fields(buf: bytes):
    """Yield ``(field number, wire type, value)`` of a protobuf message."""
    pos = 0
    while pos < len(buf):
        key, pos = _varint(buf, pos)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, pos = _varint(buf, pos)
        elif wire == 1:
            value, pos = buf[pos : pos + 8], pos + 8
        elif wire == 2:
            length, pos = _varint(buf, pos)
            value, pos = buf[pos : pos + length], pos + length
        elif wire == 5:
            value, pos = buf[pos : pos + 4], pos + 4
        else:
            raise ValueError(f"unsupported protobuf wire type {wire}")
        if pos > len(buf):
            raise ValueError("truncated protobuf field")
        yield number, wire, value


def _tensor_scalar(buf: bytes) -> float | None:
    """A scalar ``TensorProto`` (float_val 5, double_val 6, int_val 7, int64_val 10, or tensor_content 4)."""
    dtype, content = 0, None
    for number, wire, value in _fields(buf):
        if number == 1 and wire == 0:
            dtype = value
        elif number == 4 and wire == 2:
            content = value
        elif number == 5:
            return struct.unpack("<f", value)[0] if wire == 5 else struct.unpack_from("<f", value)[0]
        elif number == 6:
            return struct.unpack("<d", value)[0] if wire == 1 else struct.unpack_from("<d", value)[0]
        elif number in (7, 10) and wire == 0:
            return float(value)
    if content is not None:
        kinds = {1: "<f", 2: "<d", 3: "<i", 9: "<q"}  # DT_FLOAT, DT_DOUBLE, DT_INT32, DT_INT64
        if dtype in kinds and len(content) == struct.calcsize(kinds[dtype]):
            return float(struct.unpack(kinds[dtype], content)[0])
    return None


def read_events(path: Path) -> dict[str, tuple[list[float], list[float]]]:
    """``{tag: (steps, values)}`` of every scalar summary in the file, in file order."""
    data = Path(path).read_bytes()
    out: dict[str, tuple[list[float], list[float]]] = {}
    pos = records = 0
    while pos < len(data):
        if pos + 12 > len(data):
            raise LogFormatError(path, f"is truncated: a record header is cut off at byte {pos}")
        header = data[pos : pos + 8]
        (length,) = struct.unpack("<Q", header)
        (length_crc,) = struct.unpack("<I", data[pos + 8 : pos + 12])
        if masked_crc(header) != length_crc:
            what = "is not a TensorBoard event file" if records == 0 else "is corrupt"
            raise LogFormatError(path, f"{what}: bad record checksum at byte {pos}")
        start, end = pos + 12, pos + 12 + length
        if end + 4 > len(data):
            raise LogFormatError(path, f"is truncated: record {records} is cut off")
        event = data[start:end]
        (data_crc,) = struct.unpack("<I", data[end : end + 4])
        if masked_crc(event) != data_crc:
            raise LogFormatError(path, f"is corrupt: bad data checksum in record {records}")
        try:
            _read_event(event, out)
        except ValueError as err:
            raise LogFormatError(path, f"record {records} is not an Event protobuf ({err})") from None
        pos = end + 4
        records += 1
    if records == 0:
        raise LogFormatError(path, "is empty")
    return out


def _read_event(event: bytes, out: dict[str, tuple[list[float], list[float]]]) -> None:
    step, summary = 0, None
    for number, wire, value in _fields(event):
        if number == 2 and wire == 0:
            step = value
        elif number == 5 and wire == 2:
            summary = value
    if summary is None:
        return
    for number, wire, value in _fields(summary):
        if number != 1 or wire != 2:
            continue
        tag, scalar = None, None
        for vn, vw, vv in _fields(value):
            if vn == 1 and vw == 2:
                tag = vv.decode("utf-8", "replace")
            elif vn == 2 and vw == 5:
                scalar = struct.unpack("<f", vv)[0]
            elif vn == 8 and vw == 2:
                scalar = _tensor_scalar(vv)
        if tag is not None and scalar is not None:
            steps, values = out.setdefault(tag, ([], []))
            steps.append(float(step))
            values.append(float(scalar))
