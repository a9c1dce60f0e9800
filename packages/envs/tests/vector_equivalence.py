"""Playing a vector env beside single envs of the same task and checking that they agree step for step.

``assert_plays_like_single_envs(make_vec, make_single, num_envs, seed, steps)``
resets the vector env with ``seed`` and single env ``i`` with ``seed + i``,
steps them with the same seeded random legal actions, and compares every
observation, mask, state, reward, termination, truncation and info; when a
single env's episode ends, the vector env's ``final_*`` infos must hold what
the single env ended with and its next values the single env's unseeded
reset.  Agents with smaller spaces than others (MPE) must match the vector
env's padded arrays, with zeros after their own values; continuous actions
(no masks) are uniform in ``[0, 1)``, each agent given its own first entries; ``MultiDiscrete`` ones
(RWARE's message bits) uniform in every part.
Used by every vectorised family's tests.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def _stack(values: list):
    """Values of one structure on a new first axis: arrays stacked, dicts key by key, and a tuple of dicts (a
    ``Tuple`` space) as one dict with one more axis, as a vector env holds it."""
    first = values[0]
    if isinstance(first, dict):
        return {key: _stack([value[key] for value in values]) for key in first}
    if isinstance(first, tuple):
        return _stack([_stack(list(value)) for value in values])
    arrays = [np.asarray(value) for value in values]
    if len({a.shape for a in arrays}) > 1:  # agents of different sizes (MPE): zeros after each one's own values
        width = max(a.shape[-1] for a in arrays)
        arrays = [np.pad(a, [(0, 0)] * (a.ndim - 1) + [(0, width - a.shape[-1])]) for a in arrays]
    return np.stack(arrays)


def _assert_equal(got, expected, message: str) -> None:
    """Arrays, or dicts of them, equal entry by entry."""
    if isinstance(expected, dict):
        assert isinstance(got, dict) and got.keys() == expected.keys(), f"{message}: keys {list(got)}"
        for key in expected:
            _assert_equal(got[key], expected[key], f"{message} [{key}]")
    else:
        np.testing.assert_array_equal(got, expected, err_msg=message)


def _row(batch, i: int):
    return {key: _row(value, i) for key, value in batch.items()} if isinstance(batch, dict) else batch[i]


def _joined(mask):
    return np.concatenate(mask) if isinstance(mask, tuple) else mask


def _check_start(vec_obs, vec_infos, vec_state, singles, i, obs, infos, where):
    agents = singles[i].possible_agents
    _assert_equal(_row(vec_obs, i), _stack([obs[a] for a in agents]), f"{where}: observations of copy {i}")
    assert ("action_mask" in vec_infos) == ("action_mask" in infos[agents[0]]), f"{where}: masks of copy {i}"
    if "action_mask" in vec_infos:
        # a MultiDiscrete agent's masks (a tuple, one per part) lie side by side in the vector env's
        masks = _stack([_joined(infos[a]["action_mask"]) for a in agents])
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
        nvec = getattr(vec.action_space, "nvec", None)
        if nvec is not None and nvec.ndim == 3:  # MultiDiscrete agents (RWARE's message bits): every part uniform
            actions = rng.integers(0, nvec)
            chosen = [dict(zip(agents, row)) for row in actions]
        elif "action_mask" in infos:
            masks = infos["action_mask"]
            actions = (rng.random(masks.shape) * masks).argmax(axis=2)  # uniform among the legal actions
            chosen = [dict(zip(agents, row.tolist())) for row in actions]
        else:  # continuous actions
            actions = rng.random(vec.action_space.shape)
            sizes = [singles[0].action_space(a).shape[0] for a in agents]
            chosen = [{a: row[j, :size] for j, (a, size) in enumerate(zip(agents, sizes))} for row in actions]
        obs, rewards, terminations, truncations, infos = vec.step(actions)
        state = vec.state()
        for i, env in enumerate(singles):
            where = f"step {t + 1}"
            s_obs, s_rew, s_term, s_trunc, s_infos = env.step(chosen[i])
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
