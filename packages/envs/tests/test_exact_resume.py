"""Exact resume: every random draw of an env comes from its ``np_random``, so saving that generator's state
between episodes and restoring it (into a fresh env of the same task) replays the following episodes.

troupe-baselines' checkpoints rely on this: they save ``env.unwrapped.np_random.bit_generator.state``
and set it again in the envs of the resumed run, which are not reset yet.
"""

import copy
import random

import numpy as np
import pytest

import troupe_envs

ONE_PER_FAMILY = ["lbf/8x8-2p-3f-v0", "mpe/spread-v0", "rware/tiny-2ag-v0", "smaclite/3m-v0"]


def play(env, episodes, seed):
    """``episodes`` episodes, each from ``reset()`` without a seed, with random legal actions of a generator of
    their own; everything the env returned."""
    rng = np.random.default_rng(seed)
    trace = []
    for _ in range(episodes):
        obs, infos = env.reset()
        trace.append((obs, infos))
        while env.agents:
            actions = {a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"]))) for a in env.agents}
            obs, rewards, terminations, truncations, infos = env.step(actions)
            trace.append((obs, rewards, terminations, truncations, infos))
    return trace


def played(task_id):
    """An env of ``task_id`` after a seeded reset and two episodes, and its generator's state then."""
    env = troupe_envs.make(task_id, max_cycles=30)
    env.reset(seed=7)
    play(env, 2, seed=0)
    return env, copy.deepcopy(env.np_random.bit_generator.state)


@pytest.mark.parametrize("task_id", ONE_PER_FAMILY)
def test_a_saved_state_restored_in_a_fresh_env_replays_the_following_episodes(task_id):
    env, saved = played(task_id)
    expected = play(env, 3, seed=1)
    fresh = troupe_envs.make(task_id, max_cycles=30)
    fresh.np_random.bit_generator.state = saved  # before its first reset, as in a resumed run
    np.testing.assert_equal(play(fresh, 3, seed=1), expected)
    other = troupe_envs.make(task_id, max_cycles=30)
    other.reset(seed=8)  # another stream: other episodes (the test would not notice a draw from elsewhere otherwise)
    with pytest.raises(AssertionError):
        np.testing.assert_equal(play(other, 3, seed=1), expected)


@pytest.mark.parametrize("task_id", ONE_PER_FAMILY)
def test_an_assigned_generator_is_the_one_the_game_draws_from(task_id):
    env, saved = played(task_id)
    expected = play(env, 3, seed=1)
    restored = np.random.default_rng()
    restored.bit_generator.state = saved
    env.np_random = restored  # the used env, after more episodes: the game keeps no generator of its own
    assert env.np_random is restored and env.np_random_seed is None
    np.testing.assert_equal(play(env, 3, seed=1), expected)


@pytest.mark.parametrize("task_id", ONE_PER_FAMILY)
def test_playing_leaves_the_global_generators_alone(task_id):
    np.random.seed(0)
    random.seed(0)
    before = np.random.get_state(), random.getstate()
    env = troupe_envs.make(task_id, max_cycles=30)
    env.reset(seed=3)
    play(env, 2, seed=0)
    after = np.random.get_state(), random.getstate()
    np.testing.assert_equal(after, before)
