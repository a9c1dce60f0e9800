"""Short seeded training runs of every algorithm, and a digest of every parameter and optimiser tensor.

``tests/data/same_numbers.json`` holds the digests the code gave before the
restructuring of issue 15 (recorded with ``python tests/same_numbers.py``); the
test asserts that the code still trains to bit-identical numbers.  The last
bits of torch's and the BLAS libraries' products depend on the CPU (its vector
width, its vendor's kernels), so the file keeps one set of digests per kind of
machine they were recorded on (:func:`machine`), and a run must give one of them.  The
on-policy cases with several envs were re-recorded once since, on purpose,
when collection became one path over auto-resetting copies (issue 19): a copy
whose episode ends no longer waits for the others but plays on, and its next
episode's first steps are trained on as a piece; the off-policy cases and the
collections of one env did not change.  Each case is
a short run on a small LBF (or MPE) task with a fixed seed, long enough for
several updates, in whole-episode and segment or recurrent variants.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import torch as th

FIXTURE = Path(__file__).with_name("data") / "same_numbers.json"

CASES = {  # name: (algorithm, env, steps, hyperparameters)
    "iql": ("iql", "lbf", 600, {"batch_size": 4}),
    "iql-rnn": ("iql", "lbf", 600, {"batch_size": 4, "use_rnn": True}),
    "vdn": ("vdn", "lbf", 600, {"batch_size": 4}),
    "qmix": ("qmix", "lbf", 600, {"batch_size": 4}),
    "qmix-rnn-own-nets": ("qmix", "lbf", 600, {"batch_size": 4, "use_rnn": True, "share_parameters": False}),
    "ia2c": ("ia2c", "lbf", 1200, {"n_envs": 4}),
    "ia2c-segments-rnn": ("ia2c", "lbf", 1200, {"n_envs": 4, "rollout_steps": 5, "use_rnn": True}),
    "central_v": ("central_v", "lbf", 1200, {"n_envs": 4}),
    "coma": ("coma", "lbf", 1200, {"n_envs": 4}),
    "ippo": ("ippo", "lbf", 1200, {"n_envs": 4}),
    "mappo": ("mappo", "lbf", 1200, {"n_envs": 4, "use_rnn": True}),
    "maddpg": ("maddpg", "lbf", 600, {"batch_size": 4}),
    "maddpg-spread": ("maddpg", "mpe", 600, {"batch_size": 4}),
}


def machine() -> str:
    """The kind of machine whose numbers a run gives: the CPU's model name and torch's vector instructions."""
    model = "unknown CPU"
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        names = [
            line.split(":", 1)[1].strip() for line in cpuinfo.read_text().splitlines() if line.startswith("model name")
        ]
        model = names[0] if names else model
    return f"{model}, {th.backends.cpu.get_cpu_capability()}"


def make_env(kind: str):
    import troupe_envs

    if kind == "lbf":
        return troupe_envs.make("lbf/8x8-2p-3f-v0", field_size=5, max_num_food=2, max_cycles=25)
    return troupe_envs.make("mpe/spread-v0", max_cycles=25)


def train(name: str) -> dict[str, str]:
    """The digest of every tensor of the model after the case's training run."""
    from troupe_baselines import ALGORITHMS

    algo, env, steps, hyper = CASES[name]
    cls = ALGORITHMS[algo]
    n_envs = hyper.get("n_envs", 1)
    model = cls([lambda: make_env(env)] * n_envs, seed=7, **hyper)
    model.learn(steps)
    digests = {}
    for module, state in model.get_parameters().items():
        for key, tensor in state.items():
            digests[f"{module}.{key}"] = hashlib.sha256(tensor.detach().contiguous().numpy().tobytes()).hexdigest()
    for opt_name, opt in model._optimizers().items():
        for i, (_, st) in enumerate(sorted(opt.state_dict()["state"].items())):
            for key, value in st.items():
                if th.is_tensor(value):
                    digest = hashlib.sha256(value.detach().contiguous().numpy().tobytes()).hexdigest()
                    digests[f"optimizer:{opt_name}.{i}.{key}"] = digest
    digests["num_timesteps"] = str(model.num_timesteps)
    digests["n_updates"] = str(model.n_updates)
    return digests


if __name__ == "__main__":  # python tests/same_numbers.py [CASE ...]: re-record those cases (default: all) here
    th.set_num_threads(1)
    FIXTURE.parent.mkdir(exist_ok=True)
    recorded = json.loads(FIXTURE.read_text()) if FIXTURE.exists() else {}
    here = recorded.setdefault(machine(), {})
    here.update({name: train(name) for name in sys.argv[1:] or CASES})
    FIXTURE.write_text(json.dumps(recorded, indent=1, sort_keys=True) + "\n")
    print(f"wrote {FIXTURE} ({machine()})", file=sys.stderr)
