"""Pretrained MPE opponents: small feed-forward actors stored as numpy arrays, run with numpy.

``<scenario>_<opponent>.npz`` drives the adversary of ``mpe/adversary-pt-v0``
(scenario ``adversary``) or the prey of ``mpe/predator-prey-pt-v0``
(``predator_prey``); ``opponent`` is ``paper``, the MADDPG actors that EPyMARL
shipped with the paper (converted by ``tools/convert_epymarl_opponents.py``;
Apache-2.0, see ``NOTICE-EPYMARL``), or ``troupe``, our own MADDPG actors
(``tools/train_mpe_opponents.py``).  Each file holds the layers ``w0, b0, w1,
b1, ...`` of a ReLU MLP from the agent's own observation to action logits in
our action order, and ``info`` (JSON: where it comes from, how it was made).
Nothing is pickled.
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np

from troupe_envs._utils.files import atomic_write

HERE = Path(__file__).parent
#: the shipped opponents of each scenario: the paper's (the -pt tasks' default) and ours
Opponent = Literal["paper", "troupe"]
OPPONENTS: tuple[str, ...] = get_args(Opponent)
#: our action k is action ``PAPER_ACTION_ORDER[k]`` of EPyMARL's MPE fork, which moves +x, -x, +y, -y on
#: actions 1-4 (the original MPE's one-hot input: ``u = (a[1] - a[2], a[3] - a[4])``); ours -x, +x, -y, +y
PAPER_ACTION_ORDER = (0, 2, 1, 4, 3)


class PretrainedPolicy:
    """``policy(observation) -> action``: the greedy action of a stored MLP actor."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(
                f"no pretrained policy at {path}; remake it with tools/convert_epymarl_opponents.py (the paper's) "
                "or tools/train_mpe_opponents.py (ours)"
            )
        with np.load(path, allow_pickle=False) as data:
            n = sum(1 for k in data.files if k.startswith("w"))
            self.layers = [(data[f"w{i}"].astype(np.float64), data[f"b{i}"].astype(np.float64)) for i in range(n)]
            self.info: dict[str, Any] = json.loads(str(data["info"]))
        self.path = path
        self.obs_dim = self.layers[0][0].shape[1]
        self.n_actions = self.layers[-1][0].shape[0]

    def logits(self, observation: np.ndarray) -> np.ndarray:
        x = np.asarray(observation, dtype=np.float64).reshape(-1)
        if x.size != self.obs_dim:
            raise ValueError(f"{self.path.name} takes observations of {self.obs_dim} values, got {x.size}")
        for i, (w, b) in enumerate(self.layers):
            x = w @ x + b
            if i < len(self.layers) - 1:
                x = np.maximum(x, 0.0)
        return x

    def __call__(self, observation: np.ndarray) -> int:
        return int(np.argmax(self.logits(observation)))

    def one_hot(self, observation: np.ndarray) -> np.ndarray:
        """The greedy action as a continuous MPE action (one-hot over no-op, left, right, down, up)."""
        out = np.zeros(self.n_actions, np.float32)
        out[self(observation)] = 1.0
        return out

    def __repr__(self) -> str:
        sizes = [self.obs_dim] + [w.shape[0] for w, _ in self.layers]
        return f"PretrainedPolicy({self.info.get('agent')!r} of {self.info.get('task')!r}, layers {sizes})"


def load(scenario: str, opponent: str = "paper") -> PretrainedPolicy:
    """The shipped opponent of ``scenario`` (``"adversary"`` or ``"predator_prey"``): ``"paper"`` or ``"troupe"``."""
    if opponent not in OPPONENTS:
        raise ValueError(f"opponent must be one of {OPPONENTS}, got {opponent!r}")
    return PretrainedPolicy(HERE / f"{scenario}_{opponent}.npz")


def write_policy(path: str | os.PathLike[str], layers: Sequence[tuple[np.ndarray, np.ndarray]], info: dict) -> Path:
    """Write ``[(weight [out, in], bias [out]), ...]`` and ``info`` as an ``.npz``, atomically."""
    arrays: dict[str, np.ndarray] = {"info": np.array(json.dumps(info))}
    for i, (w, b) in enumerate(layers):
        arrays[f"w{i}"], arrays[f"b{i}"] = np.asarray(w, np.float32), np.asarray(b, np.float32)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return atomic_write(path, buffer.getvalue())
