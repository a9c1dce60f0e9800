"""The multi-robot warehouse: API, the original's trajectories, every rule at hand-made states."""

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, parallel_seed_test, render_test, state_test

import troupe_envs
from troupe_envs import rware_v0
from troupe_envs.rware.game import DOWN, LEFT_DIR, RIGHT_DIR, UP
from troupe_envs.rware.layout import Layout

NOOP, FORWARD, LEFT, RIGHT, TOGGLE = range(5)
RWARE_TASKS = troupe_envs.tasks("rware")
PAPER_TASKS = [t for t in RWARE_TASKS if "variant" not in troupe_envs.spec(t).tags]
ONE_PER_SIZE = ["rware/medium-6ag-hard-v0", "rware/large-3ag-easy-v0", "rware/tiny-1ag-v0"]
GOLDEN = np.load(Path(__file__).parent / "data" / "rware_golden.npz")
META = json.loads(str(GOLDEN["cases"]))


# ------------------------------------------------------------ PettingZoo
@pytest.mark.parametrize("task_id", RWARE_TASKS)
def test_parallel_api_seed_and_render_on_every_task(task_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(troupe_envs.make(task_id), num_cycles=60)
    parallel_seed_test(lambda: troupe_envs.make(task_id), num_cycles=60)
    render_test(lambda render_mode=None: troupe_envs.make_aec(task_id, render_mode=render_mode))


@pytest.mark.parametrize("task_id", PAPER_TASKS + ONE_PER_SIZE)
def test_aec_api_and_state(task_id):
    api_test(troupe_envs.make_aec(task_id), num_cycles=60)
    state_test(troupe_envs.make_aec(task_id), troupe_envs.make(task_id))


@pytest.mark.parametrize(
    "params",
    [
        dict(observation_type="dict"),
        dict(observation_type="image"),
        dict(observation_type="image_dict", normalised_coordinates=True),
        dict(msg_bits=2),
        dict(sensor_range=2, reward_type="two_stage"),
    ],
)
def test_parallel_api_for_other_observations_and_actions(params):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(troupe_envs.make("rware/tiny-4ag-v0", **params), num_cycles=100)


def test_max_cycles():
    max_cycles_test(rware_v0)


def test_registered_tasks_follow_the_original():
    # 4 sizes x 19 agent counts x 3 difficulties, less those the original cannot run:
    # "hard" with one robot (no requests) and tiny "easy" with 16+ robots (every shelf requested)
    assert len(RWARE_TASKS) == 220
    assert troupe_envs.tasks("rware", paper_only=True) == [
        "rware/tiny-2ag-v0",
        "rware/tiny-4ag-v0",
        "rware/small-2ag-v0",
    ]
    assert "rware/small-4ag-v0" in troupe_envs.tasks("rware", tag="paper-later")
    env = troupe_envs.make("rware/small-4ag-hard-v0")
    assert (env.layout.rows, env.layout.cols, env.game.n_shelves) == (20, 10, 80)
    assert env.config.queue_size == 2 and env.max_cycles == 500
    assert env.observation_space("agent_0").shape == (71,)
    assert troupe_envs.make("rware/tiny-3ag-easy-v0").config.queue_size == 6
    assert troupe_envs.make("rware/large-2ag-v0").layout.rows == 29


# -------------------------------------------------- the original's games
@pytest.mark.parametrize("key", list(META["cases"]))
def test_replays_the_original(key):
    """Same seed, same actions -> the observations and rewards rware 2.0.0 recorded (ties included)."""
    params = META["cases"][key]
    bits = params.get("msg_bits", 0)
    for seed in META["seeds"]:
        env = rware_v0.parallel_env(max_cycles=META["steps"], **params)
        agents = env.possible_agents
        expected = GOLDEN[f"{key}/{seed}/obs"]
        obs, _ = env.reset(seed=seed)
        np.testing.assert_array_equal(np.stack([flat(obs[a]) for a in agents]), expected[0], err_msg=f"seed {seed}")
        moves, messages = GOLDEN[f"{key}/{seed}/moves"], GOLDEN[f"{key}/{seed}/messages"]
        for t in range(len(moves)):
            if bits:
                actions = {a: np.array([moves[t, i], *messages[t, i]]) for i, a in enumerate(agents)}
            else:
                actions = {a: int(moves[t, i]) for i, a in enumerate(agents)}
            obs, rewards, *_ = env.step(actions)
            got = np.stack([flat(obs[a]) for a in agents])
            np.testing.assert_array_equal(got, expected[t + 1], err_msg=f"seed {seed} step {t + 1}")
            assert [rewards[a] for a in agents] == list(GOLDEN[f"{key}/{seed}/rewards"][t])


def flat(obs):
    if isinstance(obs, dict):
        return np.concatenate([obs["image"].ravel(), obs["features"]])
    return np.asarray(obs).ravel()


# --------------------------------------------------------------- movement
LAYOUT = """
.....
.xxx.
.xxx.
.....
..g..
"""


def warehouse(agents, carrying=None, **params):
    """A 5x5 warehouse with agents placed as (x, y, heading); shelves 0..5 stand in rows 1-2."""
    params.setdefault("request_queue_size", 1)
    env = rware_v0.parallel_env(n_agents=len(agents), layout=LAYOUT, **params)
    env.reset(seed=0)
    env.game.set_state(agents, carrying=carrying, requests=[5])
    return env


def step(env, *actions):
    return env.step(dict(zip(env.possible_agents, actions)))


def xy(env, i):
    """Robot ``i``'s cell as ``(x, y)``."""
    y, x = divmod(env.game.cell[i], env.game.cols)
    return x, y


def places(env):
    return [xy(env, i) for i in range(env.game.n)]


def test_forward_turns_and_clamping():
    env = warehouse([(0, 0, UP), (4, 3, RIGHT_DIR)])
    step(env, FORWARD, FORWARD)  # both face the wall: they stay
    assert places(env) == [(0, 0), (4, 3)]
    step(env, RIGHT, LEFT)
    assert env.game.dir == [RIGHT_DIR, UP]
    step(env, FORWARD, FORWARD)
    assert places(env) == [(1, 0), (4, 2)]


def test_chain_follows_its_leader():
    env = warehouse([(0, 3, RIGHT_DIR), (1, 3, RIGHT_DIR), (2, 3, RIGHT_DIR)])
    step(env, FORWARD, FORWARD, FORWARD)
    assert places(env) == [(1, 3), (2, 3), (3, 3)]


def test_blocked_chain_stays():
    env = warehouse([(0, 3, RIGHT_DIR), (1, 3, RIGHT_DIR), (2, 3, UP)])
    step(env, FORWARD, FORWARD, NOOP)  # the front robot does not move: nobody behind it does
    assert places(env) == [(0, 3), (1, 3), (2, 3)]


def test_head_on_swap_fails():
    env = warehouse([(1, 3, RIGHT_DIR), (2, 3, LEFT_DIR)])
    step(env, FORWARD, FORWARD)
    assert places(env) == [(1, 3), (2, 3)]


def test_rotation_of_four_moves_together():
    env = warehouse([(0, 3, RIGHT_DIR), (1, 3, DOWN), (1, 4, LEFT_DIR), (0, 4, UP)])
    step(env, FORWARD, FORWARD, FORWARD, FORWARD)
    assert places(env) == [(1, 3), (1, 4), (0, 4), (0, 3)]


def test_two_robots_into_one_cell_the_longer_queue_wins():
    # agents 0 and 1 both head for (2, 3); agent 2 queues behind agent 1
    env = warehouse([(1, 3, RIGHT_DIR), (3, 3, LEFT_DIR), (4, 3, LEFT_DIR)])
    step(env, FORWARD, FORWARD, FORWARD)
    assert places(env) == [(1, 3), (2, 3), (3, 3)]


def test_equal_queues_let_exactly_one_robot_in():
    env = warehouse([(1, 3, RIGHT_DIR), (3, 3, LEFT_DIR)])
    step(env, FORWARD, FORWARD)
    assert env.game.last_tie
    assert sorted(places(env)) in ([(1, 3), (2, 3)], [(2, 3), (3, 3)])


def test_unloaded_robots_drive_under_shelves_loaded_ones_cannot():
    env = warehouse([(1, 0, DOWN), (3, 0, DOWN)], carrying=[None, None])
    step(env, FORWARD, TOGGLE)  # robot 1 is on a corridor: nothing to pick up
    assert places(env) == [(1, 1), (3, 0)] and env.game.carrying == [-1, -1]
    step(env, TOGGLE, NOOP)  # robot 0 picks up the shelf it stands under
    shelf = env.game.carrying[0]
    assert shelf == 0
    step(env, FORWARD, NOOP)  # carrying, it cannot drive into the shelf below
    assert places(env)[0] == (1, 1)
    step(env, RIGHT, NOOP)
    step(env, RIGHT, NOOP)
    step(env, FORWARD, NOOP)  # back up onto the corridor, with the shelf
    assert places(env)[0] == (1, 0) and env.game.shelf_cell[shelf] == 0 * 5 + 1


def test_loaded_robot_may_follow_a_loaded_robot():
    env = warehouse([(0, 3, RIGHT_DIR), (1, 3, RIGHT_DIR)], carrying=[0, 1])
    step(env, FORWARD, FORWARD)
    assert places(env) == [(1, 3), (2, 3)]


def test_drop_only_off_the_highway():
    env = warehouse([(1, 0, DOWN)], carrying=[0])  # shelf 0 rides on the robot; its cell (1, 1) is free
    step(env, TOGGLE)  # on a corridor: the shelf stays on the robot
    assert env.game.carrying == [0]
    step(env, FORWARD)
    step(env, TOGGLE)  # (1, 1) is a shelf cell: the shelf is put down there
    assert env.game.carrying == [-1] and env.game.shelf_cell[0] == 1 * 5 + 1


# ---------------------------------------------------------------- deliveries
DELIVERY = """
x.x
...
.g.
"""


def delivery_env(reward_type="individual", n=2):
    env = rware_v0.parallel_env(n_agents=n, layout=DELIVERY, request_queue_size=1, reward_type=reward_type)
    env.reset(seed=0)
    agents = [(1, 1, DOWN), (0, 2, UP), (2, 2, UP)][:n]
    env.game.set_state(agents, carrying=[0] + [None] * (n - 1), requests=[0])
    return env


def test_individual_delivery_pays_the_carrier_and_replaces_the_request():
    env = delivery_env()
    _, rewards, *_ = step(env, FORWARD, NOOP)
    assert rewards == {"agent_0": 1.0, "agent_1": 0.0}
    assert env.game.requests == [1] and env.game.requested == [False, True]
    _, rewards, *_ = step(env, NOOP, NOOP)  # shelf 0 is no longer requested: no second payment
    assert rewards == {"agent_0": 0.0, "agent_1": 0.0}


def test_global_delivery_pays_everyone():
    env = delivery_env("global")
    _, rewards, *_ = step(env, FORWARD, NOOP)
    assert rewards == {"agent_0": 1.0, "agent_1": 1.0}


def test_two_stage_pays_half_on_delivery_and_half_on_return():
    env = delivery_env("two_stage", n=1)
    _, rewards, *_ = step(env, FORWARD)
    assert rewards == {"agent_0": 0.5}
    for action in (RIGHT, RIGHT, FORWARD, FORWARD, LEFT, FORWARD):  # turn around, go to the free shelf cell (0, 0)
        step(env, action)
    assert xy(env, 0) == (0, 0)
    _, rewards, *_ = step(env, TOGGLE)
    assert rewards == {"agent_0": 0.5} and env.game.carrying == [-1]


def test_new_requests_are_never_already_requested():
    env = troupe_envs.make("rware/tiny-4ag-v0")
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(2000):
        if not env.agents:
            env.reset()
        env.step({a: int(rng.choice(5, p=[0.05, 0.5, 0.15, 0.15, 0.15])) for a in env.agents})
        requests = env.game.requests
        assert len(set(requests)) == len(requests) == 4
        assert sorted(np.flatnonzero(env.game.requested)) == sorted(requests)


# -------------------------------------------------------------- observations
def test_flattened_observation_at_a_known_state():
    env = warehouse([(1, 0, DOWN), (2, 0, LEFT_DIR)])
    obs = env._observe(env.game)[0]
    assert obs.shape == (71,)
    np.testing.assert_array_equal(obs[:8], [1, 0, 0, 0, 1, 0, 0, 1])  # x, y, carrying, heading DOWN, on highway
    cells = obs[8:].reshape(9, 7)
    # window rows y = -1 (off the floor), 0, 1; columns x = 0, 1, 2
    empty = [0, 1, 0, 0, 0, 0, 0]
    for k in range(3):
        np.testing.assert_array_equal(cells[k], empty)
    np.testing.assert_array_equal(cells[4], [1, 0, 1, 0, 0, 0, 0])  # itself, heading DOWN
    np.testing.assert_array_equal(cells[5], [1, 0, 0, 1, 0, 0, 0])  # agent_1, heading LEFT
    np.testing.assert_array_equal(cells[6], empty)  # (0, 1) is a corridor
    np.testing.assert_array_equal(cells[7], [0, 1, 0, 0, 0, 1, 0])  # shelf 0, not requested
    np.testing.assert_array_equal(cells[8], [0, 1, 0, 0, 0, 1, 0])  # shelf 1


def test_requested_carried_shelves_and_messages_are_seen():
    env = warehouse([(1, 1, UP), (2, 1, UP)], carrying=[None, 1], msg_bits=1)
    env.game.set_state([(1, 1, UP), (2, 1, UP)], carrying=[None, 1], requests=[1])
    env.step({"agent_0": np.array([NOOP, 1]), "agent_1": np.array([NOOP, 0])})
    obs = env._observe(env.game)[0]
    cells = obs[8:].reshape(9, 8)
    np.testing.assert_array_equal(cells[4], [1, 1, 0, 0, 0, 1, 1, 0])  # itself, message 1, under shelf 0
    np.testing.assert_array_equal(cells[5], [1, 1, 0, 0, 0, 0, 1, 1])  # agent_1 carrying requested shelf 1


def test_dict_observation_matches_the_flattened_one():
    flat_env = warehouse([(1, 1, UP), (3, 2, RIGHT_DIR)])
    dict_env = warehouse([(1, 1, UP), (3, 2, RIGHT_DIR)], observation_type="dict")
    for vec, d in zip(flat_env._observe(flat_env.game), dict_env._observe(dict_env.game)):
        assert list(d["self"]["location"]) == list(vec[:2])
        assert d["self"]["direction"] == int(np.argmax(vec[3:7]))
        for k, sensor in enumerate(d["sensors"]):
            cell = vec[8 + 7 * k : 15 + 7 * k]
            assert sensor["has_agent"][0] == cell[0] and sensor["has_shelf"][0] == cell[5]
            assert sensor["shelf_requested"][0] == cell[6]
    assert dict_env.observation_space("agent_0").contains(dict_env._observe(dict_env.game)[0])


def test_image_layers_are_not_transposed_and_rotate_with_the_heading():
    layers = ("agents", "agent_direction", "agent_load", "goals")
    env = warehouse(
        [(1, 3, RIGHT_DIR), (2, 3, UP)],
        carrying=[None, 2],
        observation_type="image",
        image_observation_layers=layers,
        image_observation_directional=False,
    )
    image = env._observe(env.game)[1]  # agent_1 at (2, 3), north up
    agents, direction, load, goals = image
    np.testing.assert_array_equal(agents, [[0, 0, 0], [1, 1, 0], [0, 0, 0]])
    np.testing.assert_array_equal(direction, [[0, 0, 0], [4, 1, 0], [0, 0, 0]])  # RIGHT = 3 + 1, UP = 0 + 1
    np.testing.assert_array_equal(load, [[0, 0, 0], [0, 1, 0], [0, 0, 0]])
    np.testing.assert_array_equal(goals, [[0, 0, 0], [0, 0, 0], [0, 1, 0]])
    turned = warehouse(
        [(1, 3, RIGHT_DIR), (2, 3, UP)], carrying=[None, 2], observation_type="image", image_observation_layers=layers
    )
    ahead = turned._observe(turned.game)[0][3]  # agent_0 faces right: the goal (2, 4) is ahead-right
    np.testing.assert_array_equal(ahead, np.rot90(env._observe(env.game)[0][3], k=1))


@pytest.mark.parametrize("observation_type", ["flattened", "dict", "image", "image_dict"])
def test_long_random_rollouts_stay_in_spaces_and_repeat_under_a_seed(observation_type):
    def run(seed):
        env = troupe_envs.make("rware/tiny-4ag-v0", observation_type=observation_type, max_cycles=150)
        rng = np.random.default_rng(seed)
        obs, _ = env.reset(seed=seed)
        trace = []
        for _ in range(400):
            if not env.agents:
                obs, _ = env.reset()
            for agent in env.agents:
                assert env.observation_space(agent).contains(obs[agent])
            assert env.state_space.contains(env.state())
            obs, rewards, terms, _, _ = env.step({a: int(rng.integers(5)) for a in env.agents})
            assert not any(terms.values())
            trace.append((tuple(env.game.cell), tuple(env.game.dir), tuple(env.game.requests), tuple(rewards.values())))
        return trace

    assert run(3) == run(3)
    assert run(3) != run(4)


# -------------------------------------------------------------- episode end
def test_time_limit_and_inactivity_truncate():
    env = troupe_envs.make("rware/tiny-2ag-v0", max_cycles=5)
    env.reset(seed=0)
    for t in range(5):
        _, _, terms, truncs, _ = env.step({a: NOOP for a in env.agents})
        assert all(truncs.values()) == (t == 4) and not any(terms.values())
    env = troupe_envs.make("rware/tiny-2ag-v0", max_inactivity_steps=3)
    env.reset(seed=0)
    for _ in range(3):
        _, _, _, truncs, _ = env.step({a: NOOP for a in env.agents})
    assert all(truncs.values()) and env.agents == []


# ------------------------------------------------------------------- errors
def test_bad_input_is_explained():
    env = troupe_envs.make("rware/tiny-2ag-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action 5 for agent 'agent_1' is not in Discrete\(5\)"):
        env.step({"agent_0": 0, "agent_1": 5})
    msg = troupe_envs.make("rware/tiny-2ag-v0", msg_bits=1)
    msg.reset(seed=0)
    with pytest.raises(ValueError, match=r"MultiDiscrete\(\[5, 2\]\)"):
        msg.step({"agent_0": np.array([1, 2]), "agent_1": np.array([0, 0])})
    with pytest.raises(ValueError, match="rectangular"):
        Layout.parse("x.g\nxx")
    with pytest.raises(ValueError, match="at least one goal"):
        Layout.parse("x..\n...")
    with pytest.raises(ValueError, match="reward_type must be 'individual', 'global' or 'two_stage', got 'team'"):
        troupe_envs.make("rware/tiny-2ag-v0", reward_type="team")
    with pytest.raises(ValueError, match="odd"):
        troupe_envs.make("rware/tiny-2ag-v0", shelf_columns=4)
    with pytest.raises(ValueError, match="must be below the 32 shelves"):
        troupe_envs.make("rware/tiny-2ag-v0", request_queue_size=32)
    assert troupe_envs.make("rware/tiny-2ag-v0", max_steps=10).max_cycles == 10  # the original's name
    with pytest.raises(TypeError, match=r"max_steps.*only one"):
        rware_v0.parallel_env(max_steps=10, max_cycles=11)


def test_rgb_array_is_headless():
    env = troupe_envs.make("rware/tiny-2ag-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (11 * 30 + 1, 10 * 30 + 1, 3) and frame.dtype == np.uint8
