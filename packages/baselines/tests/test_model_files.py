"""Damaged model files: whatever the damage, loading succeeds (an unused byte) or raises ModelFileError."""

import io
import zipfile

import pytest
import torch as th
from test_core import small_lbf

from troupe_baselines import QMIX, ModelFileError


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A small saved QMIX model (a few KB: every byte of it can be flipped)."""
    model = QMIX(small_lbf(), seed=0, hidden_dim=4, mixing_embed_dim=2, hypernet_embed=4, batch_size=2, buffer_size=2)
    return model.save(tmp_path_factory.mktemp("model") / "qmix.zip").read_bytes()


def loads_or_explains(path, blob: bytes) -> str:
    """``"ok"`` if ``blob`` loads, else the ModelFileError's message (any other error fails the test)."""
    path.write_bytes(blob)
    try:
        QMIX.load(path)
    except ModelFileError as err:
        assert str(path) in str(err) and "weights_only" not in str(err), err
        return str(err)
    return "ok"


def test_every_flipped_byte_and_every_truncation_is_a_model_file_error(saved, tmp_path):
    path = tmp_path / "damaged.zip"
    outcomes = []
    for position in range(len(saved)):
        for mask in (0x01, 0xFF):
            blob = bytearray(saved)
            blob[position] ^= mask
            outcomes.append(loads_or_explains(path, bytes(blob)))
    for length in range(0, len(saved), 7):
        assert loads_or_explains(path, saved[:length]) != "ok", length
    damaged = [o for o in outcomes if o != "ok"]
    assert len(damaged) > 0.9 * len(outcomes)  # only a few bytes (dates, attributes) are not read
    assert any("member parameters.safetensors is damaged" in o for o in damaged)
    assert any("is not a zip file" in o for o in damaged)


def rewritten(saved: bytes, name: str, data: bytes) -> bytes:
    """``saved`` with member ``name`` replaced by ``data`` (a valid zip: the damage is in the member itself)."""
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(saved)) as old, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as new:
        for info in old.infolist():
            new.writestr(info.filename, data if info.filename == name else old.read(info.filename))
    return out.getvalue()


def member(saved: bytes, name: str) -> bytes:
    with zipfile.ZipFile(io.BytesIO(saved)) as archive:
        return archive.read(name)


class NotATensor:
    """Pickled into an optimiser state, it makes torch's weights-only loader refuse the file."""


def pickled_object() -> bytes:
    out = io.BytesIO()
    th.save({"state": {}, "param_groups": [], "extra": NotATensor()}, out)
    return out.getvalue()


@pytest.mark.parametrize(
    ("name", "damage"),
    [
        ("metadata.json", lambda data: data[: len(data) // 2]),
        ("metadata.json", lambda data: b"\xff\xfe" + data),
        ("metadata.json", lambda data: b'{"format_version": 1}'),
        ("parameters.safetensors", lambda data: data[:100]),
        ("parameters.safetensors", lambda data: b"\x00" * 8 + data[8:]),
        ("optimizer.pt", lambda data: data[: len(data) // 2]),
        ("optimizer.pt", lambda data: bytes(b ^ 0x55 for b in data)),
        ("optimizer.pt", lambda data: pickled_object()),
    ],
)
def test_a_damaged_member_is_named(saved, tmp_path, name, damage):
    message = loads_or_explains(tmp_path / "damaged.zip", rewritten(saved, name, damage(member(saved, name))))
    assert f"member {name} is damaged" in message, message
    assert "weights_only" not in message and "trust" not in message
