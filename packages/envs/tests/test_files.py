"""Writing files: the atomic-write helper and the PNG writer that uses it."""

import os
import struct
import zlib

import numpy as np
import pytest

from troupe_envs._utils import files
from troupe_envs._utils.files import atomic_write
from troupe_envs._utils.png import encode_png, write_png
from troupe_envs.mpe.pretrained import PretrainedPolicy, write_policy


def test_atomic_write_creates_folders_and_replaces_the_file(tmp_path):
    path = tmp_path / "a" / "b" / "f.bin"
    assert atomic_write(path, b"first") == path
    assert path.read_bytes() == b"first"
    atomic_write(str(path), b"second")
    assert path.read_bytes() == b"second"
    assert sorted(p.name for p in path.parent.iterdir()) == ["f.bin"]  # no temporary file left
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask  # a plain file's permissions, not mkstemp's 0600


def test_a_failed_write_leaves_the_old_file_and_no_temporary_file(tmp_path, monkeypatch):
    path = tmp_path / "f.bin"
    path.write_bytes(b"old")

    def fail(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(files.os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        atomic_write(path, b"new")
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["f.bin"]
    with pytest.raises(TypeError):
        atomic_write(tmp_path / "g.bin", "not bytes")  # fails while writing: nothing left behind either
    assert [p.name for p in tmp_path.iterdir()] == ["f.bin"]


def test_png_writer_round_trip(tmp_path):
    frame = np.random.default_rng(0).integers(0, 255, size=(7, 5, 3), dtype=np.uint8)
    data = encode_png(frame)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    assert (width, height) == (5, 7)
    length = struct.unpack(">I", data[33:37])[0]
    raw = np.frombuffer(zlib.decompress(data[41 : 41 + length]), np.uint8).reshape(7, 16)
    np.testing.assert_array_equal(raw[:, 1:].reshape(7, 5, 3), frame)
    path = write_png(tmp_path / "sub" / "f.png", frame)
    assert path.read_bytes() == data
    with pytest.raises(ValueError, match="uint8"):
        encode_png(frame.astype(np.float32))


def test_policy_writer_writes_one_file_in_place(tmp_path):
    layers = [(np.ones((2, 3)), np.zeros(2))]
    path = write_policy(tmp_path / "p.npz", layers, {"agent": "a"})
    assert [p.name for p in tmp_path.iterdir()] == ["p.npz"]
    assert PretrainedPolicy(path).info == {"agent": "a"}
