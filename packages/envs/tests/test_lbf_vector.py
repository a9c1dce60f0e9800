"""LBF's vector env plays exactly the single envs' episodes: N copies beside N single envs."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from vector_equivalence import assert_plays_like_single_envs

import troupe_envs
from troupe_envs import lbf_v0

OPTIONS = [
    dict(max_cycles=12),
    dict(max_cycles=12, grid_observation=True),
    dict(max_cycles=12, observe_agent_levels=False),
    dict(max_cycles=12, penalty=0.5, normalize_reward=False),
    dict(max_cycles=12, sight=1, observe_agent_levels=False),
    dict(max_cycles=12, sight=3, grid_observation=True),
    dict(max_cycles=30, field_size=(5, 9), players=5, max_num_food=4, sight=2),
    dict(max_cycles=40, field_size=4, players=1, max_num_food=1),  # episodes that terminate
    dict(max_cycles=20, min_player_level=[1, 3], max_player_level=[2, 3], min_food_level=2, max_food_level=4),
]


@pytest.mark.parametrize("task_id", troupe_envs.tasks("lbf"))
def test_every_task_plays_like_single_envs(task_id):
    ended = assert_plays_like_single_envs(
        lambda n: troupe_envs.make_vec(task_id, n, max_cycles=15),
        lambda: troupe_envs.make(task_id, max_cycles=15),
        num_envs=4,
        seed=11,
        steps=70,
    )
    assert ended >= 4 * 4  # every copy restarted several times


@pytest.mark.parametrize("options", OPTIONS, ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()))
def test_options_play_like_single_envs(options):
    ended = assert_plays_like_single_envs(
        lambda n: troupe_envs.make_vec("lbf/2s-8x8-2p-3f-v0", n, **options),
        lambda: troupe_envs.make("lbf/2s-8x8-2p-3f-v0", **options),
        num_envs=5,
        seed=3,
        steps=80,
    )
    assert ended >= 5


def test_terminations_and_penalties_happen_in_the_vector_env():
    """The cases above reach the rules that matter: food collected, episodes terminated, penalties paid."""
    vec = troupe_envs.make_vec("lbf/8x8-2p-2f-coop-v0", 64, seed=0, field_size=5, penalty=0.25, max_cycles=200)
    _, infos = vec.reset()
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(300):
        masks = infos["action_mask"]
        _, rewards, terminations, _, infos = vec.step((rng.random(masks.shape) * masks).argmax(axis=2))
        seen |= {"collected"} if (rewards > 0).any() else set()
        seen |= {"penalty"} if (rewards < 0).any() else set()
        seen |= {"terminated"} if terminations.any() else set()
    assert seen == {"collected", "penalty", "terminated"}


@settings(max_examples=25, deadline=None, derandomize=True, database=None)
@given(
    size=st.integers(3, 9),
    players=st.integers(1, 4),
    food=st.integers(1, 4),
    sight=st.one_of(st.none(), st.integers(1, 3)),
    coop=st.booleans(),
    grid=st.booleans(),
    levels=st.booleans(),
    max_level=st.integers(1, 3),
    penalty=st.sampled_from([0.0, 0.5]),
    seed=st.integers(0, 2**31 - 1),
)
def test_random_configurations_play_like_single_envs(
    size, players, food, sight, coop, grid, levels, max_level, penalty, seed
):
    params = dict(
        field_size=size,
        players=min(players, size * size),
        max_num_food=food,
        sight=sight,
        force_coop=coop,
        grid_observation=grid,
        observe_agent_levels=levels,
        max_player_level=max_level,
        penalty=penalty,
        max_cycles=9,
    )
    assert_plays_like_single_envs(
        lambda n: lbf_v0.vector_env(n, **params), lambda: lbf_v0.parallel_env(**params), 3, seed, 25
    )
