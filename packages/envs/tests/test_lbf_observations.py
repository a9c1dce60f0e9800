"""LBF observations, state, seeding and rendering."""

import pickle
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import troupe_envs
from troupe_envs import lbf_v0

NONE, NORTH, SOUTH, WEST, EAST, LOAD = range(6)


def at_state(players, food, **params):
    params.setdefault("max_num_food", max(len(food), 1))
    env = lbf_v0.parallel_env(players=len(players), **params)
    env.reset(seed=0)
    env.game.set_state(players, food)
    return env


def observe(env):
    return {a: o.tolist() for a, o in zip(env.possible_agents, env._observe(env.game))}


# ------------------------------------------------------------ vector layout
def test_partial_sight_window_contents():
    env = at_state([(0, 0, 1), (2, 2, 2)], {(1, 1): 1, (3, 3): 2}, field_size=6, sight=1)
    obs = observe(env)
    # agent_0's window is clipped to rows/cols 0..1: it sees food (1,1) but not (3,3); like the
    # original it sees agents up to 2*sight cells from the window corner, so agent_1 at (2,2) too
    assert obs["agent_0"] == [1, 1, 1, -1, -1, 0, 0, 0, 1, 2, 2, 2]
    # agent_1's window starts at (1,1): coordinates are relative to it; agent_0 is out of sight
    assert obs["agent_1"] == [0, 0, 1, 2, 2, 2, 1, 1, 2, -1, -1, 0]


def test_full_view_lists_food_row_major_and_self_first():
    env = at_state([(5, 5, 1), (0, 7, 2), (3, 0, 1)], {(6, 2): 2, (1, 1): 3}, field_size=8, max_num_food=3)
    obs = observe(env)
    food = [1, 1, 3, 6, 2, 2, -1, -1, 0]
    assert obs["agent_0"] == [*food, 5, 5, 1, 0, 7, 2, 3, 0, 1]
    assert obs["agent_1"] == [*food, 0, 7, 2, 5, 5, 1, 3, 0, 1]
    assert obs["agent_2"] == [*food, 3, 0, 1, 5, 5, 1, 0, 7, 2]


def test_hidden_levels_drop_the_level_column_of_agents():
    env = at_state([(5, 5, 1), (0, 7, 2)], {(1, 1): 3}, field_size=8, observe_agent_levels=False)
    assert observe(env)["agent_1"] == [1, 1, 3, 0, 7, 5, 5]
    assert env.observation_space("agent_0").shape == (7,)


def test_grid_observation_layers():
    env = at_state([(0, 0, 2), (1, 2, 1)], {(2, 1): 3}, field_size=5, sight=1, grid_observation=True)
    grids = env._observe(env.game)
    assert grids.shape == (2, 3, 3, 3)
    agents, food, access = grids[0]
    # agent_0 at the corner: the row above and the column left are outside the field
    np.testing.assert_array_equal(agents, [[0, 0, 0], [0, 2, 0], [0, 0, 0]])
    np.testing.assert_array_equal(food, np.zeros((3, 3)))
    np.testing.assert_array_equal(access, [[0, 0, 0], [0, 0, 1], [0, 1, 1]])
    agents, food, access = grids[1]  # centred on (1, 2)
    np.testing.assert_array_equal(agents, [[0, 0, 0], [0, 1, 0], [0, 0, 0]])
    np.testing.assert_array_equal(food, [[0, 0, 0], [0, 0, 0], [3, 0, 0]])
    np.testing.assert_array_equal(access, [[1, 1, 1], [1, 0, 1], [0, 1, 1]])
    assert env.observation_space("agent_0").contains(grids[0])


def test_state_keeps_a_slot_per_food_and_empties_it_when_collected():
    env = at_state([(1, 0, 2), (4, 4, 1)], {(1, 1): 1, (3, 3): 1}, field_size=6)
    np.testing.assert_array_equal(env.state(), [1, 1, 1, 3, 3, 1, 1, 0, 2, 4, 4, 1])
    env.step({"agent_0": LOAD, "agent_1": NONE})
    np.testing.assert_array_equal(env.state(), [-1, -1, 0, 3, 3, 1, 1, 0, 2, 4, 4, 1])
    assert env.state_space.contains(env.state())


# ------------------------------------------------- spaces over random play
@settings(max_examples=40, deadline=None, derandomize=True)  # the same examples in every run
@given(
    size=st.integers(3, 12),
    players=st.integers(1, 5),
    food=st.integers(1, 6),
    sight=st.one_of(st.none(), st.integers(1, 4)),
    coop=st.booleans(),
    grid=st.booleans(),
    levels=st.booleans(),
    max_level=st.integers(1, 4),
    seed=st.integers(0, 2**31 - 1),
)
def test_observations_and_state_stay_in_their_spaces(size, players, food, sight, coop, grid, levels, max_level, seed):
    env = lbf_v0.parallel_env(
        field_size=size,
        players=min(players, size * size),
        max_num_food=food,
        sight=sight,
        force_coop=coop,
        grid_observation=grid,
        observe_agent_levels=levels,
        max_player_level=max_level,
        max_cycles=60,
    )
    rng = np.random.default_rng(seed)
    obs, infos = env.reset(seed=seed)
    for _ in range(3):  # a few episodes, resets included
        while True:
            for agent in env.possible_agents:
                space = env.observation_space(agent)
                assert obs[agent].dtype == np.float32 and space.contains(obs[agent]), (agent, obs[agent], space)
                mask = infos[agent]["action_mask"]
                assert mask.dtype == np.int8 and mask[NONE] == 1
            assert env.state_space.contains(env.state())
            if not env.agents:
                break
            actions = {a: int(rng.integers(6)) for a in env.agents}
            obs, rewards, terms, truncs, infos = env.step(actions)
            assert all(np.isfinite(r) for r in rewards.values())
            assert set(terms) == set(truncs) == set(env.possible_agents)
        obs, infos = env.reset()


# ---------------------------------------------------------------- seeding
def rollout(env, seed, steps=120, action_seed=0):
    rng = np.random.default_rng(action_seed)
    obs, infos = env.reset(seed=seed)
    trace = [np.concatenate(list(obs.values()))]
    for _ in range(steps):
        if not env.agents:
            obs, infos = env.reset()
        actions = {a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"]))) for a in env.agents}
        obs, rewards, _, _, infos = env.step(actions)
        trace.append(np.concatenate([*obs.values(), list(rewards.values())]))
    return trace


@pytest.mark.parametrize("task_id", ["lbf/8x8-2p-3f-v0", "lbf/2s-10x10-3p-3f-v0"])
def test_same_seed_same_episodes(task_id):
    a = rollout(troupe_envs.make(task_id), seed=7)
    b = rollout(troupe_envs.make(task_id), seed=7)
    c = rollout(troupe_envs.make(task_id), seed=8)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_reset_with_a_seed_does_not_depend_on_the_past():
    env = troupe_envs.make("lbf/8x8-2p-3f-v0")
    rollout(env, seed=1, steps=300)
    again = rollout(env, seed=7)
    fresh = rollout(troupe_envs.make("lbf/8x8-2p-3f-v0"), seed=7)
    assert all(np.array_equal(x, y) for x, y in zip(again, fresh))


def test_pickled_env_continues_identically():
    env = troupe_envs.make("lbf/2s-8x8-2p-3f-v0")
    rollout(env, seed=3, steps=10)
    clone = pickle.loads(pickle.dumps(env))
    actions = {a: 1 for a in env.agents}
    for x, y in zip(env.step(actions)[0].values(), clone.step(actions)[0].values()):
        np.testing.assert_array_equal(x, y)
    assert env.reset()[0].keys() == clone.reset()[0].keys()
    np.testing.assert_array_equal(env.state(), clone.state())


# -------------------------------------------------------------- rendering
def test_rgb_array_frame_is_headless_and_shows_the_entities():
    env = troupe_envs.make("lbf/2s-8x8-2p-3f-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.game.set_state([(0, 0, 1), (7, 7, 2)], {(3, 3): 2})
    frame = env.render()
    assert frame.shape == (8 * 40 + 1, 8 * 40 + 1, 3) and frame.dtype == np.uint8
    centre = lambda r, c: tuple(frame[r * 40 + 6, c * 40 + 20])  # noqa: E731 - above the level digit
    assert centre(3, 3) == (196, 64, 52)  # food
    assert centre(0, 0) != centre(7, 7)  # agents in their own colours
    assert centre(5, 0) == (244, 241, 232)  # an unseen empty cell keeps the background


def test_ansi_render_lists_food_and_agents():
    env = troupe_envs.make("lbf/8x8-2p-3f-v0", render_mode="ansi")
    env.reset(seed=0)
    env.game.set_state([(0, 0, 1), (7, 7, 2)], {(3, 3): 2})
    text = env.render()
    lines = text.splitlines()
    assert lines[0] == "step 0/50"
    assert lines[1].split()[0] == "A0" and lines[4].split()[3] == "F2" and lines[8].split()[7] == "A1"


def test_human_render_returns_none_and_render_without_mode_warns():
    pytest.importorskip("pygame", reason="the render extra is installed by the test extra")
    env = troupe_envs.make("lbf/8x8-2p-3f-v0", render_mode="human")
    env.reset(seed=0)
    assert env.render() is None
    env.close()
    plain = troupe_envs.make("lbf/8x8-2p-3f-v0")
    plain.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert plain.render() is None


def test_importing_troupe_envs_loads_neither_torch_nor_pygame():
    code = "import sys, troupe_envs; troupe_envs.make('lbf/8x8-2p-3f-v0').reset(seed=0); " + (
        "print(sorted(m for m in ('torch', 'pygame') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
