"""The target-value cache: cached target values always equal a fresh forward pass of the target networks."""

import numpy as np
import pytest
import torch as th

import troupe_envs
from troupe_baselines import IQL, MADDPG, QMIX
from troupe_baselines.common.target_cache import TargetCache


def small_lbf():
    return troupe_envs.make("lbf/8x8-2p-3f-v0", field_size=5, max_num_food=2, max_cycles=25)


def direct_and_cached(model, batch):
    """The target values of ``batch`` computed afresh and through the model's cache."""
    obs, states, avail = (th.as_tensor(a) for a in (batch.obs, batch.state, batch.avail))
    steps = obs.shape[1] - 1
    if isinstance(model, MADDPG):

        def compute(rows):
            return model._next_q(obs[rows], states[rows], avail[rows])
    else:

        def compute(rows):
            return model.target_policy.forward_sequence(obs[rows])[:, 1:]

    with th.no_grad():
        return compute(slice(None)), model._target_values(batch, steps, compute)


@pytest.mark.parametrize("cls", [IQL, QMIX, MADDPG])
def test_cached_target_values_match_the_target_networks(cls):
    # a small buffer (episodes are overwritten often) and a target copy every 3 updates
    model = cls(small_lbf(), seed=0, batch_size=6, buffer_size=10, target_update_interval=3, use_rnn=True)
    model.learn(400)
    assert model.target_cache is not None and model.target_cache.hits > 0
    rng = np.random.default_rng(1)
    for _ in range(12):
        model.learn(25, reset_num_timesteps=False)  # one more episode and update
        batch = model.buffer.sample(6, rng)
        direct, cached = direct_and_cached(model, batch)
        filled = th.as_tensor(batch.filled)
        assert th.allclose(direct[filled], cached[filled], atol=1e-5)


def test_cache_is_off_for_soft_updates_or_no_memory():
    assert IQL(small_lbf(), target_update_interval=0.01).target_cache is None
    assert IQL(small_lbf(), target_cache_mib=0).target_cache is None
    model = IQL(small_lbf(), seed=0, batch_size=4, buffer_size=8)
    model.learn(300)
    assert (model.target_cache.tags >= 0).any()
    model.set_parameters(model.get_parameters())
    assert (model.target_cache.tags == -1).all()  # new target parameters: nothing cached is trusted


def test_direct_mapped_slots_and_memory_bound():
    per_episode = 4 * 5 * 2 * 3
    cache = TargetCache(capacity=100, steps=5, shape=(2, 3), max_bytes=7 * per_episode)
    assert cache.n_slots == 7 and cache.values.nbytes == 7 * per_episode
    calls = []

    def compute(rows):
        calls.append(rows.tolist())
        return th.full((rows.size, 5, 2, 3), float(len(calls)))

    index, ids = np.array([0, 7]), np.array([10, 11])  # both map to slot 0
    first = cache.fetch(index, ids, 0, 5, compute)
    assert calls == [[0, 1]] and first[0, 0, 0, 0] == 1
    cache.fetch(index[1:], ids[1:], 0, 5, compute)  # slot 0 holds buffer slot 7's episode: a hit
    assert len(calls) == 1 and cache.hits == 1
    cache.fetch(index[:1], ids[:1], 0, 5, compute)  # buffer slot 0 was evicted: recomputed
    cache.fetch(index[:1], ids[:1], 1, 5, compute)  # a new target version: recomputed
    cache.fetch(index[:1], np.array([12]), 1, 5, compute)  # a new episode in that slot: recomputed
    assert len(calls) == 4
    assert TargetCache(capacity=10, steps=5, shape=(2, 3), max_bytes=per_episode - 1).enabled is False
