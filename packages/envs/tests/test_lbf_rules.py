"""The rules of Level-Based Foraging at hand-made states."""

import numpy as np
import pytest

from troupe_envs import lbf_v0

NONE, NORTH, SOUTH, WEST, EAST, LOAD = range(6)


def make(players, food, size=6, **params):
    """An env reset and then set to ``players`` [(row, col, level)] and ``food`` {(row, col): level}."""
    params.setdefault("max_num_food", max(len(food), 1))
    env = lbf_v0.parallel_env(players=len(players), field_size=size, **params)
    env.reset(seed=0)
    env.game.set_state(players, food)
    return env


def step(env, *actions):
    return env.step(dict(zip(env.possible_agents, actions)))


def positions(env):
    g = env.game
    return [(r, c) for r, c in zip(g.pos_r, g.pos_c)]


# ---------------------------------------------------------------- loading
def test_group_whose_levels_add_up_collects_food_and_shares_reward_by_level():
    env = make([(2, 1, 1), (2, 3, 2)], {(2, 2): 3, (4, 4): 1})
    _, rewards, terms, truncs, _ = step(env, LOAD, LOAD)
    assert env.game.field[2 * 6 + 2] == 0
    # reward_i = level_i * food / (group level * food spawned) = level_i * 3 / (3 * 4)
    assert rewards == pytest.approx({"agent_0": 1 * 3 / 12, "agent_1": 2 * 3 / 12})
    assert not any(terms.values()) and not any(truncs.values())


def test_group_too_weak_leaves_food_and_pays_penalty():
    env = make([(2, 1, 1), (2, 3, 1)], {(2, 2): 3}, penalty=0.25)
    _, rewards, *_ = step(env, LOAD, LOAD)
    assert env.game.field[2 * 6 + 2] == 3
    assert rewards == {"agent_0": -0.25, "agent_1": -0.25}


def test_only_loading_neighbours_join_the_group():
    env = make([(2, 1, 1), (2, 3, 1)], {(2, 2): 2})
    _, rewards, *_ = step(env, LOAD, NONE)  # agent_1 is adjacent but does not load
    assert env.game.field[2 * 6 + 2] == 2
    assert rewards == {"agent_0": 0.0, "agent_1": 0.0}
    _, rewards, terms, *_ = step(env, LOAD, LOAD)
    assert rewards == pytest.approx({"agent_0": 0.5, "agent_1": 0.5})
    assert all(terms.values())  # the last food is gone: a true terminal state


def test_diagonal_agents_cannot_load():
    env = make([(1, 1, 2)], {(2, 2): 1})
    _, _, _, _, infos = env.step({"agent_0": LOAD})
    assert infos["agent_0"]["action_mask"][LOAD] == 0
    assert env.game.field[2 * 6 + 2] == 1


def test_separate_groups_load_separate_food_in_one_step():
    env = make([(1, 1, 1), (4, 4, 1)], {(1, 2): 1, (4, 3): 1})
    _, rewards, terms, *_ = step(env, LOAD, LOAD)
    assert rewards == pytest.approx({"agent_0": 0.5, "agent_1": 0.5})
    assert all(terms.values())


def test_unnormalised_reward_is_level_times_food_level():
    env = make([(2, 1, 1), (2, 3, 2)], {(2, 2): 3}, normalize_reward=False)
    _, rewards, *_ = step(env, LOAD, LOAD)
    assert rewards == {"agent_0": 3.0, "agent_1": 6.0}


def test_episode_team_return_is_one_when_all_food_is_collected():
    env = lbf_v0.parallel_env(players=2, field_size=5, max_num_food=2, max_cycles=20_000)
    rng = np.random.default_rng(0)
    for seed in range(5):
        env.reset(seed=seed)
        team_return = 0.0
        while env.agents:
            _, rewards, terms, truncs, _ = env.step({a: int(rng.integers(6)) for a in env.agents})
            team_return += sum(rewards.values())
        assert all(terms.values()) and not any(truncs.values())
        assert team_return == pytest.approx(1.0)


# --------------------------------------------------------------- movement
FAR_FOOD = {(4, 4): 1}  # keeps the episode going: no food left means a terminal state


def test_moves_follow_the_compass():
    env = make([(2, 2, 1)], FAR_FOOD)
    for action, expected in [(NORTH, (1, 2)), (SOUTH, (2, 2)), (WEST, (2, 1)), (EAST, (2, 2)), (NONE, (2, 2))]:
        env.step({"agent_0": action})
        assert positions(env) == [expected]


def test_two_agents_moving_into_one_cell_both_stay():
    env = make([(2, 1, 1), (2, 3, 1)], FAR_FOOD)
    step(env, EAST, WEST)
    assert positions(env) == [(2, 1), (2, 3)]


def test_moving_into_a_staying_agent_fails():
    env = make([(2, 1, 1), (2, 2, 1)], FAR_FOOD)
    step(env, EAST, NONE)
    assert positions(env) == [(2, 1), (2, 2)]


def test_swaps_and_follow_the_leader_succeed():
    env = make([(2, 1, 1), (2, 2, 1)], FAR_FOOD)
    step(env, EAST, WEST)  # swap: each target is claimed once
    assert positions(env) == [(2, 2), (2, 1)]
    step(env, WEST, WEST)  # agent_1 moves on, agent_0 follows into its cell
    assert positions(env) == [(2, 1), (2, 0)]


def test_blocked_chain_can_stack_agents_as_in_the_original():
    # agent_1 is stopped by a contest with agent_2 while agent_0 moves into its cell
    env = make([(2, 0, 1), (2, 1, 1), (1, 2, 1)], FAR_FOOD)
    step(env, EAST, EAST, SOUTH)
    assert positions(env) == [(2, 1), (2, 1), (1, 2)]


def test_forbidden_moves_are_no_ops():
    env = make([(0, 0, 1), (2, 3, 1)], {(2, 2): 1})
    _, _, _, _, infos = step(env, NONE, NONE)
    assert list(infos["agent_0"]["action_mask"]) == [1, 0, 1, 0, 1, 0]
    assert list(infos["agent_1"]["action_mask"]) == [1, 1, 1, 0, 1, 1]
    step(env, NORTH, WEST)  # off the grid / onto food
    assert positions(env) == [(0, 0), (2, 3)]
    step(env, LOAD, NONE)  # loading with no food around
    assert positions(env) == [(0, 0), (2, 3)]


def test_masks_are_int8_and_match_the_rules_every_step():
    env = lbf_v0.parallel_env(players=3, field_size=6, max_num_food=3)
    rng = np.random.default_rng(1)
    _, infos = env.reset(seed=3)
    while env.agents:
        g = env.game
        for i, agent in enumerate(env.possible_agents):
            mask = infos[agent]["action_mask"]
            assert mask.dtype == np.int8 and mask.shape == (6,)
            r, c = g.pos_r[i], g.pos_c[i]
            neighbours = [(r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)]
            inside = [0 <= rr < 6 and 0 <= cc < 6 for rr, cc in neighbours]
            food = [ok and g.field[rr * 6 + cc] > 0 for ok, (rr, cc) in zip(inside, neighbours)]
            expected = [1] + [int(ok and not f) for ok, f in zip(inside, food)] + [int(any(food))]
            assert mask.tolist() == expected
        _, _, _, _, infos = env.step({a: int(rng.integers(6)) for a in env.agents})


# ------------------------------------------------------------ time limits
def test_time_limit_is_a_truncation_and_ends_the_episode():
    env = lbf_v0.parallel_env(max_cycles=7)
    env.reset(seed=0)
    env.game.set_state([(0, 0, 1), (7, 7, 1)], {(4, 4): 2})
    for t in range(7):
        _, _, terms, truncs, _ = step(env, NONE, NONE)
        assert not any(terms.values())
        assert all(truncs.values()) == (t == 6)
    assert env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        step(env, NONE, NONE)


def test_max_episode_steps_is_an_alias_of_max_cycles():
    assert lbf_v0.parallel_env(max_episode_steps=9).max_cycles == 9
    with pytest.raises(TypeError, match="only one"):
        lbf_v0.parallel_env(max_episode_steps=9, max_cycles=10)


# ---------------------------------------------------------------- spawning
@pytest.mark.parametrize("coop", [False, True])
def test_food_levels_and_placement_follow_the_original(coop):
    env = lbf_v0.parallel_env(players=3, field_size=8, max_num_food=3, force_coop=coop)
    seen_levels = set()
    for seed in range(200):
        env.reset(seed=seed)
        g = env.game
        lowest = sum(sorted(g.levels)[:3])
        assert all(1 <= lv <= 2 for lv in g.levels)
        cells = [divmod(cell, 8) for cell in g.food_cells]
        assert len(cells) == 3
        for r, c in cells:
            assert 1 <= r <= 6 and 1 <= c <= 6  # never on the border
            level = g.field[r * 8 + c]
            assert (level == lowest) if coop else (1 <= level <= lowest)
            seen_levels.add(level)
        for (r1, c1), (r2, c2) in ((a, b) for a in cells for b in cells if a < b):
            # no other food in the 3x3 block nor two cells away on the same row/column
            assert max(abs(r1 - r2), abs(c1 - c2)) > 1
            assert not (r1 == r2 and abs(c1 - c2) == 2) and not (c1 == c2 and abs(r1 - r2) == 2)
        assert not set(cells) & set(zip(g.pos_r, g.pos_c))
        assert len(set(zip(g.pos_r, g.pos_c))) == 3
    if not coop:
        assert seen_levels == {1, 2, 3, 4, 5, 6}


def test_explicit_food_level_bounds_per_item():
    env = lbf_v0.parallel_env(max_num_food=2, min_food_level=[3, 1], max_food_level=[3, 1])
    env.reset(seed=0)
    assert sorted(env.game.field[c] for c in env.game.food_cells) == [1, 3]


# --------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "actions, message",
    [
        ({"agent_0": 6, "agent_1": 0}, r"action 6 for agent 'agent_0' is not in Discrete\(6\)"),
        ({"agent_0": -1, "agent_1": 0}, "agent 'agent_0'"),
        ({"agent_0": 1.0, "agent_1": 0}, "give an int in 0..5"),
        ({"agent_0": "north", "agent_1": 0}, "agent 'agent_0'"),
        ({"agent_0": True, "agent_1": 0}, "agent 'agent_0'"),
        ({"agent_0": 1}, "no action for agent 'agent_1'"),
        ({"agent_0": 1, "agent_1": 0, "agent_7": 0}, r"unknown or finished agents \['agent_7'\]"),
        ([1, 0], "must be a dict"),
    ],
)
def test_bad_actions_raise_value_errors_that_name_the_agent(actions, message):
    env = lbf_v0.parallel_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(actions)


def test_numpy_integer_actions_are_accepted():
    env = lbf_v0.parallel_env()
    env.reset(seed=0)
    env.step({"agent_0": np.int64(1), "agent_1": np.array(2)})


def test_step_before_reset_and_unknown_agent_spaces():
    env = lbf_v0.parallel_env()
    with pytest.raises(RuntimeError, match="before reset"):
        env.step({"agent_0": 0, "agent_1": 0})
    with pytest.raises(ValueError, match="unknown agent 'agent_9'"):
        env.observation_space("agent_9")


@pytest.mark.parametrize(
    "params, message",
    [
        (dict(players=0), "players must be"),
        (dict(field_size=2), "at least 3x3"),
        (dict(players=10, field_size=3), "do not fit"),
        (dict(sight=0), "sight must be"),
        (dict(min_player_level=3, max_player_level=2), "min_player_level 3 > max_player_level 2"),
        (dict(max_num_food=2, max_food_level=[1, 2, 3]), "has 3 entries but there are 2 items"),
        (dict(penalty=-1), "penalty"),
        (dict(render_mode="window"), "render_mode 'window'"),
    ],
)
def test_bad_parameters_are_explained(params, message):
    with pytest.raises(ValueError, match=message):
        lbf_v0.parallel_env(**params)


def test_parameters_of_the_wrong_type_raise_type_errors():
    with pytest.raises(TypeError, match=r"field_size must be an int >= 3 or a tuple of 2 ints >= 3.*got \(8,\)"):
        lbf_v0.parallel_env(field_size=(8,))


def test_set_state_rejects_impossible_layouts():
    env = lbf_v0.parallel_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="stands on food"):
        env.game.set_state([(1, 1, 1), (2, 2, 1)], {(1, 1): 1})
    with pytest.raises(ValueError, match="off the 8x8 field"):
        env.game.set_state([(1, 1, 1), (9, 2, 1)], {})


def test_no_food_at_all_is_terminal_at_the_first_step():
    env = make([(2, 2, 1)], {})
    _, _, terms, truncs, _ = env.step({"agent_0": NONE})
    assert all(terms.values()) and not any(truncs.values())
