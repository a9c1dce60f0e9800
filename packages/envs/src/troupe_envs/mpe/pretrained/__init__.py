"""Pretrained MPE opponents: small feed-forward actors stored as numpy arrays, run with numpy.

``<scenario>_<opponent>.npz`` drives the adversary of ``mpe/adversary-pt-v0``
(scenario ``adversary``) or the prey of ``mpe/predator-prey-pt-v0``
(``predator_prey``); ``opponent`` is ``paper``, the MADDPG actors that EPyMARL
shipped with the paper (converted by ``tools/convert_epymarl_opponents.py``;
Apache-2.0, see ``NOTICE-EPYMARL``), or ``troupe``, our own MADDPG actors
(``tools/train_mpe_opponents.py``).  Each file holds the layers ``w0, b0, w1,
b1, ...`` of a ReLU MLP from the agent's own observation to action logits in
our action order, and ``info`` (JSON: where it comes from, how it was made).
Nothing is pickled.  The actors run in float32, as they were trained.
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
            self.layers = [(data[f"w{i}"].astype(np.float32), data[f"b{i}"].astype(np.float32)) for i in range(n)]
            self.info: dict[str, Any] = json.loads(str(data["info"]))
        self.path = path
        self.obs_dim = self.layers[0][0].shape[1]
        self.n_actions = self.layers[-1][0].shape[0]

    def logits(self, observation: np.ndarray) -> np.ndarray:
        """The action logits of one observation."""
        return self._forward(self._row(observation))[0]

    def _row(self, observation: np.ndarray) -> np.ndarray:
        """One observation as a row ``[1, obs_dim]`` (``ValueError`` for another size)."""
        x = np.asarray(observation, dtype=np.float32).reshape(1, -1)
        if x.shape[1] != self.obs_dim:
            raise ValueError(f"{self.path.name} takes observations of {self.obs_dim} values, got {x.shape[1]}")
        return x

    def _forward(self, x: np.ndarray) -> np.ndarray:
        """The logits of observations ``[k, obs_dim]``."""
        x = np.ascontiguousarray(x, dtype=np.float32)
        last = len(self.layers) - 1
        for i, (w, b) in enumerate(self.layers):
            x = x @ w.T
            x += b
            if i < last:
                np.maximum(x, 0.0, out=x)
        return x

    def batch(self, observations: np.ndarray) -> np.ndarray:
        """The greedy actions of observations ``[k, obs_dim]``, int64 ``[k]``, each the one ``policy(row)`` picks.

        A matrix product over many rows rounds in other last bits than one
        over a single row (BLAS picks its kernels by shape); a row whose two
        best logits lie within 1e-3 of each other, where that could matter,
        is therefore computed again on its own.
        """
        x = np.asarray(observations, dtype=np.float32)
        if x.ndim != 2 or x.shape[1] != self.obs_dim:
            raise ValueError(f"{self.path.name} takes observations [k, {self.obs_dim}], got shape {x.shape}")
        logits = self._forward(x)
        actions = logits.argmax(axis=1)
        if len(x) > 1:
            rows = np.arange(len(x))
            best = logits[rows, actions]
            logits[rows, actions] = -np.inf
            close = best - logits.max(axis=1) <= 1e-3 * (1.0 + np.abs(best))
            for k in np.flatnonzero(close).tolist():
                actions[k] = self._forward(x[k : k + 1])[0].argmax()
        return actions

    def __call__(self, observation: np.ndarray) -> int:
        """The greedy action (the first of equal logits)."""
        return int(self.batch(self._row(observation))[0])

    def one_hot(self, observation: np.ndarray) -> np.ndarray:
        """The greedy action as a continuous MPE action (one-hot over no-op, left, right, down, up)."""
        out = np.zeros(self.n_actions, np.float32)
        out[self(observation)] = 1.0
        return out

    @property
    def continuous(self) -> OneHotPolicy:
        """This policy acting in continuous-action envs: its greedy action as a one-hot vector."""
        return OneHotPolicy(self)

    def __repr__(self) -> str:
        sizes = [self.obs_dim] + [w.shape[0] for w, _ in self.layers]
        return f"PretrainedPolicy({self.info.get('agent')!r} of {self.info.get('task')!r}, layers {sizes})"


class OneHotPolicy:
    """A :class:`PretrainedPolicy` in continuous-action envs: ``fn(observation)`` and ``fn.batch(observations)``
    give its greedy action as a one-hot float32 vector (the original's continuous input for that move)."""

    def __init__(self, policy: PretrainedPolicy) -> None:
        self.policy = policy
        self._eye = np.eye(policy.n_actions, dtype=np.float32)

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        return self.policy.one_hot(observation)

    def batch(self, observations: np.ndarray) -> np.ndarray:
        """One-hot greedy actions ``[k, n_actions]`` of observations ``[k, obs_dim]``."""
        return self._eye[self.policy.batch(observations)]

    def __repr__(self) -> str:
        return f"OneHotPolicy({self.policy!r})"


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
