"""Convert the paper's pretrained MPE opponents (EPyMARL's MADDPG actors) to troupe_envs' numpy format.

EPyMARL (Apache-2.0; its NOTICE lists ``src/pretrained/*`` as its own work)
shipped the opponents of the paper's Adversary(PT) and Predator-Prey(PT)
tasks from its first public commit on: ``src/pretrained/prey_params.pt`` and
``src/pretrained/adv_params.pt`` (the same blobs later under
``src/envs/pretrained``).  Each holds ``agent_params``, one MADDPG agent per
entry, whose ``policy`` is an actor ``BatchNorm1d(in) -> Linear -> ReLU ->
Linear -> ReLU -> Linear(5)`` played greedily (argmax).  This script

1. reads the two files with ``torch.load(..., weights_only=True)`` (tensors
   and plain values only; nothing is unpickled beyond that),
2. folds the batch normalisation (eval mode: the stored running statistics)
   into the first linear layer and reorders the five outputs to our action
   order (EPyMARL's MPE fork: 1 = +x, 2 = -x, 3 = +y, 4 = -y; ours 1 = -x,
   2 = +x, 3 = -y, 4 = +y),
3. writes the prey (``agent_params[-1]``) and the adversary
   (``agent_params[0]``) into ``troupe_envs/mpe/pretrained/`` and the other
   agents of the same files (the paper's predators and good agents, used to
   measure the opponents) into ``packages/envs/tests/data/epymarl/``,
4. plays the opponents in our envs with the original networks (torch) and
   records their observations, logits and actions there too, as test data.

    # the source: the bare git dir that the session's `fetch` gives, or a folder with the two files
    .venv/bin/python tools/convert_epymarl_opponents.py /work/.mirror/uoe-agents+epymarl/repo
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import subprocess
from pathlib import Path

import numpy as np
import torch
from torch import nn

import troupe_envs
from troupe_envs._utils.files import atomic_write
from troupe_envs.mpe.pretrained import PAPER_ACTION_ORDER, write_policy

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_OUT = ROOT / "packages/envs/src/troupe_envs/mpe/pretrained"
TEST_OUT = ROOT / "packages/envs/tests/data/epymarl"
COMMIT = "4bcbb1c"  # EPyMARL's first public commit
FILES = {
    # our name: (file in EPyMARL, git blob id, the agent entries: (index, our agent, our file))
    "predator_prey": (
        "src/pretrained/prey_params.pt",
        "7e2f31f7d54fd03fff347458341ad28794a31775",
        (
            (-1, "agent_0", PACKAGE_OUT / "predator_prey_paper.npz"),
            *((i, f"adversary_{i}", TEST_OUT / f"predator_{i}.npz") for i in range(3)),
        ),
    ),
    "adversary": (
        "src/pretrained/adv_params.pt",
        "374d2bac70871a061118c77efbb68a24b2253b05",
        (
            (0, "adversary_0", PACKAGE_OUT / "adversary_paper.npz"),
            *((i + 1, f"agent_{i}", TEST_OUT / f"good_{i}.npz") for i in range(2)),
        ),
    ),
}
TASKS = {"predator_prey": "mpe/predator-prey-v0", "adversary": "mpe/adversary-v0"}
OPPONENT = {"predator_prey": "agent_0", "adversary": "adversary_0"}
RECORD_EPISODES = 80  # x 25 steps: the observations the test replays, per opponent


class Actor(nn.Module):
    """EPyMARL's MADDPG actor as its ``ddpg.py`` describes it (our code; the same layer names)."""

    def __init__(self, n_in: int, hidden: int, n_out: int) -> None:
        super().__init__()
        self.in_fn = nn.BatchNorm1d(n_in)
        self.fc1 = nn.Linear(n_in, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.fc3 = nn.Linear(hidden, n_out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = torch.relu(self.fc1(self.in_fn(x)))
        return self.fc3(torch.relu(self.fc2(h)))


def git_blob_id(data: bytes) -> str:
    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


def read_source(source: Path, path: str, blob: str) -> bytes:
    """The bytes of ``path`` at EPyMARL's first commit (a git dir) or of its file name in a folder."""
    if (source / "HEAD").exists() or (source / ".git").exists():
        git_dir = source / ".git" if (source / ".git").exists() else source
        data = subprocess.run(
            ["git", "--git-dir", str(git_dir), "show", f"{COMMIT}:{path}"], check=True, capture_output=True
        ).stdout
    else:
        data = (source / Path(path).name).read_bytes()
    if git_blob_id(data) != blob:
        raise SystemExit(f"{path}: git blob {git_blob_id(data)}, expected EPyMARL's {blob}; not converting")
    return data


def load_actor(state: dict[str, torch.Tensor]) -> Actor:
    hidden, n_in = state["fc1.weight"].shape
    actor = Actor(n_in, hidden, state["fc3.weight"].shape[0])
    actor.load_state_dict(state)
    return actor.eval()


def fold(actor: Actor) -> list[tuple[np.ndarray, np.ndarray]]:
    """``[(w, b)] * 3`` of the same map with the normalisation folded in and the outputs in our order."""
    bn = actor.in_fn
    scale = (bn.weight / torch.sqrt(bn.running_var + bn.eps)).double()
    shift = bn.bias.double() - bn.running_mean.double() * scale
    w1, b1 = actor.fc1.weight.double(), actor.fc1.bias.double()
    order = list(PAPER_ACTION_ORDER)
    layers = [
        (w1 * scale[None, :], b1 + w1 @ shift),
        (actor.fc2.weight.double(), actor.fc2.bias.double()),
        (actor.fc3.weight.double()[order], actor.fc3.bias.double()[order]),
    ]
    return [(w.detach().numpy(), b.detach().numpy()) for w, b in layers]


def torch_policy(actor: Actor):
    """``policy(obs) -> (action in our order, logits in our order)`` with the original network."""

    def policy(obs: np.ndarray) -> tuple[int, np.ndarray]:
        with torch.no_grad():
            logits = actor(torch.as_tensor(np.asarray(obs, np.float32))[None])[0].numpy()[list(PAPER_ACTION_ORDER)]
        return int(np.argmax(logits)), logits

    return policy


def record(name: str, opponent, others: dict[str, Actor], seed: int = 1000) -> dict[str, np.ndarray]:
    """The opponent's observations, original logits and actions over episodes against three kinds of team."""
    env = troupe_envs.make(TASKS[name])
    me = OPPONENT[name]
    team = {a: torch_policy(actor) for a, actor in others.items()}
    obs_log, logit_log, action_log = [], [], []
    for episode in range(RECORD_EPISODES):
        rng = np.random.default_rng(seed + episode)
        obs, _ = env.reset(seed=seed + episode)
        kind = episode % 2  # even: random teammates, odd: the paper's own other agents
        while env.agents:
            action, logits = opponent(obs[me])
            obs_log.append(obs[me])
            logit_log.append(logits)
            action_log.append(action)
            actions = {a: (team[a](obs[a])[0] if kind else int(rng.integers(5))) for a in env.agents if a != me}
            obs, *_ = env.step({**actions, me: action})
    return {
        "obs": np.array(obs_log, np.float32),
        "logits": np.array(logit_log, np.float32),
        "action": np.array(action_log, np.int8),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="EPyMARL's git dir, or a folder with its two .pt files")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    recordings: dict[str, np.ndarray] = {}
    for name, (path, blob, entries) in FILES.items():
        data = read_source(args.source, path, blob)
        agent_params = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)["agent_params"]
        actors = {}
        for index, agent, out in entries:
            actor = load_actor(agent_params[index]["policy"])
            actors[agent] = actor
            layers = fold(actor)
            sizes = [layers[0][0].shape[1]] + [w.shape[0] for w, _ in layers]
            info = {
                "task": TASKS[name],
                "agent": agent,
                "source": f"EPyMARL (github.com/uoe-agents/epymarl) commit {COMMIT}, {path}, agent_params[{index}]",
                "git_blob": blob,
                "licence": "Apache-2.0, (c) the EPyMARL authors; see NOTICE-EPYMARL in troupe_envs/mpe/pretrained",
                "algorithm": "MADDPG, every agent trained for 25000 episodes (the paper's appendix A.1)",
                "episodes": 25_000,
                "layers": sizes,
                "conversion": (
                    "BatchNorm1d (eval, running statistics, eps "
                    f"{actor.in_fn.eps:g}) folded into the first layer; outputs reordered by "
                    f"{PAPER_ACTION_ORDER} to our action order"
                ),
            }
            write_policy(out, layers, info)
            print(f"{agent} of {TASKS[name]}: {sizes} -> {out.relative_to(ROOT)}")
        me = OPPONENT[name]
        others = {a: actor for a, actor in actors.items() if a != me}
        for key, value in record(name, torch_policy(actors[me]), others).items():
            recordings[f"{name}/{key}"] = value
    recordings["info"] = np.array(
        json.dumps({"made_by": "tools/convert_epymarl_opponents.py", "episodes_per_opponent": RECORD_EPISODES})
    )
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **recordings)
    path = atomic_write(TEST_OUT / "recorded.npz", buffer.getvalue())
    counts = [len(recordings[f"{name}/obs"]) for name in FILES]
    print(f"recorded {' + '.join(map(str, counts))} observations -> {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
