"""troupe_envs reproduces the original lbforaging 2.0.0 game step for step.

``data/lbf_golden.npz`` holds trajectories recorded from the original package
by ``tools/make_lbf_golden.py``: for each case and seed, the observations
after ``reset(seed)`` and after each of a fixed sequence of actions, the
rewards and the end-of-episode flags.  Replaying the same seed and actions
here must give identical observations and rewards.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from troupe_envs import lbf_v0

DATA = np.load(Path(__file__).parent / "data" / "lbf_golden.npz")
META = json.loads(str(DATA["cases"]))
CASES = [(key, seed) for key in META["cases"] for seed in META["seeds"]]


@pytest.mark.parametrize("key, seed", CASES)
def test_replays_the_original_game(key, seed):
    params = dict(META["cases"][key])
    params["field_size"] = tuple(params["field_size"])
    env = lbf_v0.parallel_env(**params)
    agents = env.possible_agents
    obs, _ = env.reset(seed=seed)
    expected_obs = DATA[f"{key}/{seed}/obs"]
    np.testing.assert_array_equal(np.stack([obs[a] for a in agents]), expected_obs[0], err_msg="after reset")
    for t, joint in enumerate(DATA[f"{key}/{seed}/actions"]):
        obs, rewards, terms, truncs, _ = env.step(dict(zip(agents, joint.tolist())))
        np.testing.assert_array_equal(np.stack([obs[a] for a in agents]), expected_obs[t + 1], err_msg=f"step {t + 1}")
        np.testing.assert_allclose([rewards[a] for a in agents], DATA[f"{key}/{seed}/rewards"][t], rtol=1e-12)
        # the original reports a time-out as "done"; we split it into termination and truncation
        assert (terms[agents[0]] or truncs[agents[0]]) == DATA[f"{key}/{seed}/dones"][t]
