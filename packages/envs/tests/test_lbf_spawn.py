"""The LBF spawner's numpy rounds across copies give each copy the loop's spawn and leave its generator alike."""

import numpy as np
import pytest

from troupe_envs import lbf_v0, make_vec
from troupe_envs.lbf.config import LBFConfig
from troupe_envs.lbf.spawn import _BATCH_FROM, Spawner

CONFIGS = [
    {},
    {"field_size": 10, "max_num_food": 8},
    {"players": 3, "field_size": 8, "max_num_food": 1, "force_coop": True},
    {"players": 4, "field_size": 15, "max_num_food": 5, "max_player_level": 3},
    {"field_size": (6, 11), "max_num_food": 2, "min_food_level": [3, 1], "max_food_level": [3, 2]},
    {"players": 9, "field_size": 3, "max_num_food": 1},  # a full field: players retry; the food's cell draws no word
    {"players": 2, "field_size": 5, "max_num_food": 4},  # room for fewer food: the attempts run out
    {"players": 3, "min_player_level": [1, 2, 3], "max_player_level": [1, 4, 3]},  # some levels draw no word
]


@pytest.mark.parametrize("overrides", CONFIGS, ids=lambda c: ",".join(f"{k}={v}" for k, v in c.items()) or "default")
def test_rounds_across_copies_spawn_what_the_loop_spawns(overrides):
    spawner = Spawner(LBFConfig(**overrides))
    slots, pad = spawner.count, spawner.rows * spawner.cols
    seeds = [7 * k for k in range(_BATCH_FROM + 5)]
    looped_rngs = [np.random.default_rng(s) for s in seeds]
    batched_rngs = [np.random.default_rng(s) for s in seeds]
    for _ in range(3):  # successive resets of the same generators
        batched = spawner.many(batched_rngs)
        for k, rng in enumerate(looped_rngs):
            one = spawner(rng)
            assert batched.cells[k].tolist() == one.cells
            assert batched.levels[k].tolist() == one.levels
            food = len(one.food_cells)
            assert batched.food_cells[k].tolist() == one.food_cells + [pad] * (slots - food)
            assert batched.food_levels[k].tolist() == one.food_levels + [0] * (slots - food)
            assert rng.bit_generator.state == batched_rngs[k].bit_generator.state
    assert spawner.many(looped_rngs[:1]).cells.shape == (1, spawner.n)  # the loop's arrays


def test_the_attempts_running_out_leave_food_slots_empty():
    spawner = Spawner(LBFConfig(players=2, field_size=5, max_num_food=4))
    spawns = spawner.many([np.random.default_rng(s) for s in range(_BATCH_FROM)])
    assert (spawns.food_levels == 0).any() and (spawns.food_levels > 0).any(axis=1).all()


def test_a_vector_env_resetting_many_copies_replays_the_single_envs():
    vec = make_vec("lbf/10x10-2p-8f-v0", 3 * _BATCH_FROM, seed=11)
    obs, _ = vec.reset(seed=11)
    for k in (0, 5, 3 * _BATCH_FROM - 1):
        single = lbf_v0.parallel_env(field_size=10, max_num_food=8)
        one, _ = single.reset(seed=11 + k)
        np.testing.assert_array_equal(obs[k], np.stack([one[a] for a in single.agents]))
