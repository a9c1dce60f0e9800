"""Playing a vector env beside single envs of the same task and checking that they agree step for step.

``assert_plays_like_single_envs(make_vec, make_single, num_envs, seed, steps)``
resets the vector env with ``seed`` and single env ``i`` with ``seed + i``,
steps them with the same seeded random legal actions, and compares every
observation, mask, state, reward, termination, truncation and info; when a
single env's episode ends, the vector env's ``final_*`` infos must hold what
the single env ended with and its next values the single env's unseeded
reset.  Used by every vectorised family's tests.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def _stack(values: dict, agents: list[str]) -> np.ndarray:
    return np.stack([np.asarray(values[a]) for a in agents])


def _check_start(vec_obs, vec_infos, vec_state, singles, i, obs, infos, where):
    agents = singles[i].possible_agents
    np.testing.assert_array_equal(vec_obs[i], _stack(obs, agents), err_msg=f"{where}: observations of copy {i}")
    masks = np.stack([infos[a]["action_mask"] for a in agents])
    np.testing.assert_array_equal(vec_infos["action_mask"][i], masks, err_msg=f"{where}: masks of copy {i}")
    np.testing.assert_array_equal(vec_state[i], singles[i].state(), err_msg=f"{where}: state of copy {i}")
    for key, value in vec_infos.items():
        if key != "action_mask" and not key.startswith(("final_", "_final")):
            np.testing.assert_array_equal(value[i], infos[agents[0]][key], err_msg=f"{where}: {key} of copy {i}")


def assert_plays_like_single_envs(
    make_vec: Callable[[int], object],
    make_single: Callable[[], object],
    num_envs: int,
    seed: int,
    steps: int,
) -> int:
    """Step both for ``steps`` steps; returns the number of episodes that ended (so tests can insist on resets)."""
    vec = make_vec(num_envs)
    singles = [make_single() for _ in range(num_envs)]
    agents = singles[0].possible_agents
    obs, infos = vec.reset(seed=seed)
    for i, env in enumerate(singles):
        _check_start(obs, infos, vec.state(), singles, i, *env.reset(seed=seed + i), "reset")
    rng = np.random.default_rng(seed)
    ended = 0
    for t in range(steps):
        masks = infos["action_mask"]
        actions = (rng.random(masks.shape) * masks).argmax(axis=2)  # uniform among the legal actions
        obs, rewards, terminations, truncations, infos = vec.step(actions)
        state = vec.state()
        for i, env in enumerate(singles):
            where = f"step {t + 1}"
            s_obs, s_rew, s_term, s_trunc, s_infos = env.step(dict(zip(agents, actions[i].tolist())))
            np.testing.assert_array_equal(rewards[i], [s_rew[a] for a in agents], err_msg=f"{where}: rewards of {i}")
            np.testing.assert_array_equal(terminations[i], [s_term[a] for a in agents], err_msg=f"{where}: term")
            np.testing.assert_array_equal(truncations[i], [s_trunc[a] for a in agents], err_msg=f"{where}: trunc")
            # what copy i ended this step with (its current values, when it did not end)
            final = {key[len("final_") :]: value for key, value in infos.items() if key.startswith("final_")}
            final_obs, final_state = final.pop("obs"), final.pop("state")
            _check_start(final_obs, final, final_state, singles, i, s_obs, s_infos, f"{where} (final)")
            assert bool(infos["_final"][i]) == (not env.agents), f"{where}: _final of copy {i}"
            if not env.agents:
                ended += 1
                _check_start(obs, infos, state, singles, i, *env.reset(), f"{where} (after the auto-reset)")
            else:
                _check_start(obs, infos, state, singles, i, s_obs, s_infos, where)
    return ended
