"""Property-based: random action dicts and random parameters never crash deep inside or pass silently.

Every outcome is either a success whose observations lie in their spaces
(with valid action masks), or a ``ValueError``/``TypeError`` with a message;
any other exception fails the test.  A rejected step changes nothing, and a
step with a legal action for exactly the live agents always succeeds.
Examples are derandomised (the same on every run) and few, to stay fast.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from gymnasium import spaces
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import troupe_envs

SETTINGS = settings(
    max_examples=100,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
ACTION_TASKS = [
    ("lbf/8x8-2p-3f-v0", {}),
    ("rware/tiny-2ag-v0", {}),
    ("rware/tiny-2ag-v0", {"msg_bits": 1}),
    ("mpe/spread-v0", {}),
    ("mpe/spread-v0", {"continuous_actions": True}),
    ("mpe/speaker-listener-v0", {"continuous_actions": True}),
    ("mpe/predator-prey-v0", {}),
    ("mpe/adversary-pt-v0", {}),
    ("smaclite/3m-v0", {}),
]

# anything a confused caller might pass as an action (or a parameter)
ARRAYS = hnp.arrays(
    st.sampled_from([np.int64, np.int8, np.uint8, np.float32, np.float64, np.bool_]),
    hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=6),
)
JUNK = st.one_of(
    st.integers(-3, 40),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.none(),
    st.text(max_size=4),
    st.sampled_from(["True", "False", "0", "1", "abc"]),
    st.lists(st.one_of(st.integers(-2, 6), st.floats(-1, 2), st.none()), max_size=6),
    ARRAYS,
    st.dictionaries(st.text(max_size=2), st.integers(0, 3), max_size=2),
)


# ------------------------------------------------------------------- checks
def assert_valid_outcome(env, obs: dict[str, Any], infos: dict[str, Any]) -> None:
    """Every agent's observation lies in its space and its action mask fits its action space."""
    assert set(obs) == set(env.possible_agents) == set(infos)
    for agent in env.possible_agents:
        assert env.observation_space(agent).contains(obs[agent]), agent
        space = env.action_space(agent)
        if isinstance(space, spaces.Box):
            assert "action_mask" not in infos[agent]
            continue
        if isinstance(space, spaces.MultiDiscrete):
            masks, sizes = infos[agent]["action_mask"], space.nvec.tolist()
        else:
            masks, sizes = (infos[agent]["action_mask"],), [int(space.n)]
        assert len(masks) == len(sizes)
        for mask, n in zip(masks, sizes):
            assert mask.dtype == np.int8 and mask.shape == (n,)
            assert set(np.unique(mask).tolist()) <= {0, 1} and mask.any()


def assert_explained(err: Exception) -> None:
    assert isinstance(err, ValueError | TypeError) and str(err).strip(), repr(err)


def legal_action(data: st.DataObject, space: spaces.Space, mask: Any) -> Any:
    """A legal action in one of the forms callers use (ints, numpy ints and arrays, lists)."""
    if isinstance(space, spaces.Box):
        values = st.floats(0.0, 1.0, width=32)
        array = hnp.arrays(st.sampled_from([np.float32, np.float64]), space.shape, elements=values)
        return data.draw(st.one_of(array, st.lists(values, min_size=space.shape[0], max_size=space.shape[0])))
    if isinstance(space, spaces.MultiDiscrete):
        parts = [data.draw(st.sampled_from(np.flatnonzero(m).tolist())) for m in mask]
        return data.draw(st.sampled_from([parts, np.array(parts), tuple(parts)]))
    index = data.draw(st.sampled_from(np.flatnonzero(mask).tolist()))
    return data.draw(st.sampled_from([index, np.int64(index), np.array(index), np.array([index])]))


def random_legal_actions(env, infos: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
    actions = {}
    for agent in env.agents:
        space = env.action_space(agent)
        if isinstance(space, spaces.Box):
            actions[agent] = rng.random(space.shape).astype(np.float32)
        elif isinstance(space, spaces.MultiDiscrete):
            actions[agent] = np.array([rng.choice(np.flatnonzero(m)) for m in infos[agent]["action_mask"]])
        else:
            actions[agent] = int(rng.choice(np.flatnonzero(infos[agent]["action_mask"])))
    return actions


# ------------------------------------------------------------ action dicts
@pytest.mark.parametrize("task_id, params", ACTION_TASKS, ids=[f"{t}{p or ''}" for t, p in ACTION_TASKS])
@SETTINGS
@given(data=st.data())
def test_random_action_dicts_are_played_or_explained(task_id, params, data):
    env = troupe_envs.make(task_id, **params)
    obs, infos = env.reset(seed=data.draw(st.integers(0, 1000)))
    for _ in range(3):
        actions, missing, junk = {}, [], False
        for agent in env.agents:
            kind = data.draw(st.sampled_from(["legal", "legal", "junk", "missing"]))
            if kind == "missing":
                missing.append(agent)
            elif kind == "junk":
                actions[agent], junk = data.draw(JUNK), True
            else:
                actions[agent] = legal_action(data, env.action_space(agent), infos[agent].get("action_mask"))
        extra = data.draw(st.lists(st.sampled_from(["agent_9", "prey", "adversary_0", "agent_0", 0, None]), max_size=1))
        extra = [k for k in extra if k not in env.agents]
        for key in extra:
            actions[key] = 0
        before = env.state().copy()
        try:
            obs, _, _, _, infos = env.step(actions)
        except (ValueError, TypeError) as err:
            event(f"step refused with a {type(err).__name__}")
            assert_explained(err)
            assert missing or extra or junk, f"legal actions {actions} were rejected: {err}"
            if missing or extra:
                assert isinstance(err, ValueError) and "every live agent in env.agents" in str(err)
                assert all(repr(name) in str(err) for name in missing + extra)
            np.testing.assert_array_equal(env.state(), before)  # a rejected step changes nothing
            continue
        event("step played")
        assert not missing and not extra, f"{actions} was accepted without every live agent exactly once"
        assert_valid_outcome(env, obs, infos)
        if not env.agents:
            obs, infos = env.reset()


# -------------------------------------------------------------- parameters
def maybe(values: st.SearchStrategy) -> st.SearchStrategy:
    """A sensible value four times in five, anything else otherwise.

    (``st.one_of(values, JUNK)`` would not do: Hypothesis soon runs out of new
    sensible values such as booleans and then draws almost only junk.)
    """
    return st.sampled_from([values] * 4 + [JUNK]).flatmap(lambda strategy: strategy)


def positive(high: int = 8) -> st.SearchStrategy:
    return maybe(st.integers(-1, high))


def numbers(low: float, high: float) -> st.SearchStrategy:
    return maybe(st.one_of(st.integers(int(low), int(high)), st.floats(low, high)))


LEVELS = st.one_of(st.integers(0, 4), st.lists(st.integers(0, 4), min_size=1, max_size=4))
PARAMETERS = {
    "lbf/8x8-2p-3f-v0": {
        "players": positive(4),
        "field_size": maybe(st.one_of(st.integers(2, 10), st.tuples(st.integers(2, 10), st.integers(2, 10)))),
        "max_num_food": positive(5),
        "sight": maybe(st.one_of(st.none(), st.integers(0, 6))),
        "max_cycles": positive(20),
        "force_coop": maybe(st.booleans()),
        "min_player_level": maybe(LEVELS),
        "max_player_level": maybe(LEVELS),
        "min_food_level": maybe(LEVELS),
        "max_food_level": maybe(st.one_of(st.none(), LEVELS)),
        "normalize_reward": maybe(st.booleans()),
        "grid_observation": maybe(st.booleans()),
        "observe_agent_levels": maybe(st.booleans()),
        "penalty": numbers(-1, 2),
    },
    "rware/tiny-2ag-v0": {
        "n_agents": positive(5),
        "shelf_columns": positive(5),
        "shelf_rows": positive(3),
        "column_height": positive(6),
        "layout": maybe(st.sampled_from([None, "x.g\n...", "xx..\nx..g\n....", "x.g\nxx", "...", ""])),
        "request_queue_size": maybe(st.one_of(st.none(), st.integers(-1, 6))),
        "sensor_range": positive(3),
        "msg_bits": positive(2),
        "max_cycles": positive(20),
        "max_inactivity_steps": maybe(st.one_of(st.none(), st.integers(-1, 5))),
        "reward_type": maybe(st.sampled_from(["individual", "global", "two_stage", "team"])),
        "observation_type": maybe(st.sampled_from(["flattened", "dict", "image", "image_dict", "pixels"])),
        "image_observation_layers": maybe(
            st.lists(st.sampled_from(["shelves", "requests", "agents", "agent_direction", "goals", "walls"]))
        ),
        "image_observation_directional": maybe(st.booleans()),
        "normalised_coordinates": maybe(st.booleans()),
    },
    "mpe/spread-v0": {
        "max_cycles": positive(10),
        "continuous_actions": maybe(st.booleans()),
        "n_agents": positive(5),
        "shared_reward": maybe(st.sampled_from([None, True, False])),
        "opponent_policy": maybe(st.sampled_from([None, {}, {"agent_0": lambda o: 0}, {"agent_0": lambda o: "x"}])),
        "rules": maybe(st.sampled_from(["original", "mpe2"])),
    },
    "mpe/predator-prey-v0": {
        "max_cycles": positive(10),
        "continuous_actions": maybe(st.booleans()),
        "n_predators": positive(4),
        "n_prey": positive(3),
        "n_obstacles": maybe(st.integers(-1, 4)),
        "opponent_policy": maybe(st.sampled_from([None, {"agent_0": lambda o: 4}, {"prey": lambda o: 0}])),
    },
    "mpe/adversary-pt-v0": {
        "max_cycles": positive(10),
        "continuous_actions": maybe(st.booleans()),
        "n_good": positive(3),
        "opponent": maybe(st.sampled_from(["paper", "troupe"])),
        "rules": maybe(st.sampled_from(["original", "mpe2"])),
    },
    "smaclite/3m-v0": {
        "map_name": maybe(st.sampled_from(["3m", "2s3z", "MMM2", "4m", "missing.json", ""])),
        "max_cycles": maybe(st.one_of(st.none(), st.integers(-1, 10))),
        "reward_only_positive": maybe(st.booleans()),
        "reward_death_value": numbers(-1, 20),
        "reward_win": numbers(-1, 300),
        "reward_defeat": numbers(-10, 10),
        "reward_negative_scale": numbers(-1, 2),
        "reward_scale": maybe(st.booleans()),
        "reward_scale_rate": numbers(-1, 30),
        "state_last_action": maybe(st.booleans()),
        "unavailable_actions": maybe(st.sampled_from(["raise", "stop", "ignore"])),
    },
}
RENDER_MODES = st.sampled_from([None, None, None, None, "rgb_array", "window", 1])


@pytest.mark.parametrize("task_id", list(PARAMETERS))
@SETTINGS
@given(data=st.data())
def test_random_parameters_build_a_working_env_or_are_explained(task_id, data):
    choices = PARAMETERS[task_id]
    names = data.draw(st.lists(st.sampled_from(sorted(choices)), unique=True, max_size=3))
    params = {name: data.draw(choices[name], label=name) for name in names}
    render_mode = data.draw(RENDER_MODES)
    try:
        env = troupe_envs.make(task_id, render_mode=render_mode, **params)
    except (ValueError, TypeError) as err:
        assert_explained(err)
        event(f"refused with a {type(err).__name__}")
        return
    event("built and played")
    obs, infos = env.reset(seed=0)
    assert_valid_outcome(env, obs, infos)
    rng = np.random.default_rng(0)
    for _ in range(5):
        try:
            obs, _, _, _, infos = env.step(random_legal_actions(env, infos, rng))
        except (ValueError, TypeError) as err:  # only a fixed opponent's bad action may be refused
            assert "opponent_policy" in str(err), err
            return
        assert_valid_outcome(env, obs, infos)
        if not env.agents:
            obs, infos = env.reset()
    if render_mode == "rgb_array":
        assert env.render().ndim == 3
