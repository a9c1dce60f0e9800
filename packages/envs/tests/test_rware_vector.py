"""RWARE's vector env plays exactly the single envs' episodes: N copies beside N single envs."""

import pickle

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from vector_equivalence import assert_plays_like_single_envs

import troupe_envs
from troupe_envs import rware_v0
from troupe_envs.rware import Layout

# two goals between shelves: random robots pick up, deliver (at either goal, both in one step too) and put back
BUSY = """
xgx
x.x
xgx
"""
OPTIONS = [
    dict(observation_type="dict"),
    dict(observation_type="dict", normalised_coordinates=True, sensor_range=2),
    dict(observation_type="image"),
    dict(observation_type="image", image_observation_directional=False, sensor_range=2),
    dict(
        observation_type="image_dict",
        normalised_coordinates=True,
        image_observation_layers=("shelves", "requests", "agents", "agent_direction", "agent_load", "goals"),
    ),
    dict(reward_type="global", sensor_range=3),
    dict(reward_type="two_stage", normalised_coordinates=True),
    dict(n_agents=12, request_queue_size=6),  # crowded: chains, cycles and ties
    dict(shelf_rows=3, shelf_columns=5, n_agents=5),  # large
    dict(max_inactivity_steps=4),
    dict(msg_bits=2),  # MultiDiscrete([5, 2, 2]) actions; the neighbours' messages in the observations
    dict(msg_bits=1, observation_type="dict", sensor_range=2),
    dict(msg_bits=3, observation_type="image_dict"),
]
BUSY_OPTIONS = [
    dict(reward_type=reward_type, observation_type=kind)
    for reward_type, kind in [("individual", "flattened"), ("global", "dict"), ("two_stage", "image_dict")]
]


def plays_like_single_envs(task_id, num_envs, seed, steps, **params):
    return assert_plays_like_single_envs(
        lambda n: troupe_envs.make_vec(task_id, n, **params),
        lambda: troupe_envs.make(task_id, **params),
        num_envs=num_envs,
        seed=seed,
        steps=steps,
    )


@pytest.mark.parametrize("task_id", troupe_envs.tasks("rware"))
def test_every_task_plays_like_single_envs(task_id):
    assert plays_like_single_envs(task_id, 2, seed=5, steps=13, max_cycles=6) == 2 * 2


@pytest.mark.parametrize("options", OPTIONS, ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()))
def test_options_play_like_single_envs(options):
    ended = plays_like_single_envs("rware/tiny-4ag-v0", 4, seed=3, steps=60, **{"max_cycles": 25, **options})
    assert ended >= 4 * 2


@pytest.mark.parametrize("options", BUSY_OPTIONS, ids=lambda o: ",".join(o.values()))
def test_deliveries_play_like_single_envs(options):
    params = dict(layout=BUSY, n_agents=2, request_queue_size=2, max_cycles=40, **options)
    assert plays_like_single_envs("rware/tiny-2ag-v0", 6, seed=1, steps=120, **params) >= 6 * 3


def test_the_rare_rules_happen_in_the_vector_env():
    """The cases above reach what is easy to get wrong: deliveries at both goals in one step, two-stage returns,
    and ties between equally long chains of moves (the single env's tie-break, copy by copy)."""
    vec = troupe_envs.make_vec("rware/tiny-2ag-v0", 64, seed=1, layout=BUSY, request_queue_size=2, max_cycles=40)
    _, infos = vec.reset()
    rng = np.random.default_rng(1)
    seen = set()
    for _ in range(120):
        masks = infos["action_mask"]
        _, rewards, _, _, infos = vec.step((rng.random(masks.shape) * masks).argmax(axis=2))
        seen |= {"two deliveries in a step"} if (rewards.sum(axis=1) >= 2).any() else set()
    crowded = troupe_envs.make_vec("rware/tiny-12ag-v0", 32, seed=3)
    _, infos = crowded.reset()
    for _ in range(60):
        masks = infos["action_mask"]
        _, _, _, _, infos = crowded.step((rng.random(masks.shape) * masks).argmax(axis=2))
        seen |= {"tie"} if crowded._game.last_tie.any() else set()
    assert seen == {"two deliveries in a step", "tie"}


@settings(max_examples=20, deadline=None, derandomize=True, database=None)
@given(
    n_agents=st.integers(1, 6),
    shelf_columns=st.sampled_from([1, 3, 5]),
    shelf_rows=st.integers(1, 2),
    column_height=st.integers(1, 4),
    queue=st.integers(1, 4),
    sensor_range=st.integers(1, 3),
    observation_type=st.sampled_from(["flattened", "dict", "image", "image_dict"]),
    reward_type=st.sampled_from(["individual", "global", "two_stage"]),
    normalised=st.booleans(),
    directional=st.booleans(),
    inactivity=st.one_of(st.none(), st.integers(2, 8)),
    seed=st.integers(0, 2**31 - 1),
)
def test_random_configurations_play_like_single_envs(
    n_agents,
    shelf_columns,
    shelf_rows,
    column_height,
    queue,
    sensor_range,
    observation_type,
    reward_type,
    normalised,
    directional,
    inactivity,
    seed,
):
    shelves = len(Layout.generate(shelf_columns, shelf_rows, column_height).shelf_cells)
    assume(shelves >= 2)  # a request, and a shelf to replace it with
    params = dict(
        n_agents=n_agents,
        shelf_columns=shelf_columns,
        shelf_rows=shelf_rows,
        column_height=column_height,
        request_queue_size=min(queue, shelves - 1),
        sensor_range=sensor_range,
        observation_type=observation_type,
        reward_type=reward_type,
        normalised_coordinates=normalised,
        image_observation_directional=directional,
        max_inactivity_steps=inactivity,
        max_cycles=9,
    )
    assert_plays_like_single_envs(
        lambda n: rware_v0.vector_env(n, **params), lambda: rware_v0.parallel_env(**params), 3, seed, 25
    )


@pytest.mark.parametrize("observation_type", ["flattened", "dict", "image", "image_dict"])
def test_arrays_have_the_agent_axis_and_lie_in_their_spaces(observation_type):
    vec = troupe_envs.make_vec("rware/tiny-4ag-v0", 5, seed=0, observation_type=observation_type, max_cycles=8)
    single = troupe_envs.make("rware/tiny-4ag-v0", observation_type=observation_type)
    assert vec.agent_observation_space == single.observation_space("agent_0")
    assert vec.single_state_space == single.state_space and vec.state_space.shape == (5, 7 * 4 + 3 * 32)
    obs, infos = vec.reset()
    rng = np.random.default_rng(0)
    for _ in range(8):  # the last step ends every episode
        assert vec.observation_space.contains(obs) and vec.state_space.contains(vec.state())
        obs, rewards, _, truncations, infos = vec.step(rng.integers(0, 5, (5, 4)))
        assert rewards.shape == truncations.shape == infos["action_mask"].shape[:2] == (5, 4)
    assert infos["_final"].all() and vec.observation_space.contains(infos["final_obs"])
    if observation_type == "dict":  # the window's sensors: one dict of arrays with a cell axis
        assert obs["sensors"]["has_agent"].shape == (5, 4, 9, 1) and obs["sensors"]["direction"].shape == (5, 4, 9)
        assert obs["self"]["location"].dtype == np.int32 and obs["self"]["direction"].shape == (5, 4)
    elif observation_type == "image_dict":
        assert obs["image"].shape == (5, 4, 5, 3, 3) and obs["features"].shape == (5, 4, 6)
    else:
        assert obs.shape == (5, 4, *single.observation_space("agent_0").shape)


def test_render_repr_pickle_and_bad_actions():
    vec = troupe_envs.make_vec("rware/tiny-2ag-v0", 3, seed=8, render_mode="rgb_array", max_cycles=5)
    vec.reset()
    single = troupe_envs.make("rware/tiny-2ag-v0", render_mode="rgb_array")
    single.reset(seed=10)
    np.testing.assert_array_equal(vec.render(2), single.render())
    assert repr(vec) == "<RWAREVectorEnv rware/tiny-2ag-v0 x 3: request_queue_size=2, max_cycles=5>"
    custom = troupe_envs.make_vec("rware/tiny-2ag-v0", 2, layout=BUSY, request_queue_size=1)
    assert repr(custom) == "<RWAREVectorEnv rware/tiny-2ag-v0 x 2: layout='3x3', request_queue_size=1>"
    rng = np.random.default_rng(0)
    for _ in range(4):
        vec.step(rng.integers(0, 5, (3, 2)))
    clone = pickle.loads(pickle.dumps(vec))
    for _ in range(12):  # auto-resets and new requests included: the copies' generators travel too
        actions = rng.integers(0, 5, (3, 2))
        for a, b in zip(vec.step(actions)[:4], clone.step(actions)[:4]):
            np.testing.assert_array_equal(a, b)
    state = vec.state()
    with pytest.raises(ValueError, match=r"action 5 for agent 'agent_1' in env 2 is not in Discrete\(5\)"):
        vec.step([[0, 0], [0, 0], [0, 5]])
    np.testing.assert_array_equal(vec.state(), state)
    talking = troupe_envs.make_vec("rware/tiny-2ag-v0", 2, msg_bits=2, seed=0)
    talking.reset()
    assert talking.action_space.shape == (2, 2, 3) and talking.single_action_space.nvec.tolist() == [[5, 2, 2]] * 2
    with pytest.raises(ValueError, match=r"shape \(num_envs, n_agents, 3\) = \(2, 2, 3\), 3 ints per agent"):
        talking.step(np.zeros((2, 2), int))
    with pytest.raises(ValueError, match=r"action \[1, 2, 0\] for agent 'agent_1' in env 0 is not in MultiDiscrete"):
        talking.step([[[0, 0, 0], [1, 2, 0]], [[0, 0, 0], [0, 0, 0]]])
