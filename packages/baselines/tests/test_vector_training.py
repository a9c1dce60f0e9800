"""Training on vector envs: one collection path for single envs and array vector envs (issue 19).

``troupe_envs.make_vec(task, n)`` copy ``i`` plays the episodes of the single
env seeded ``seed + i``, so a model trained on it must train to the very
numbers of the same model on ``n`` single envs; and the runner's rules
(every step in exactly one row, copies that never wait, whole episodes for
replay buffers, pieces for on-policy updates) hold on both.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch as th

import troupe_envs
from troupe_baselines import IA2C, IPPO, QMIX, VDN
from troupe_baselines.common.env_adapter import adapt
from troupe_baselines.common.runner import EpisodeRunner

TASK = "lbf/8x8-2p-3f-v0"
SMALL = {"field_size": 5, "max_num_food": 2, "max_cycles": 25}


def singles(n: int) -> list:
    return [lambda: troupe_envs.make(TASK, **SMALL)] * n


def vector(n: int):
    return troupe_envs.make_vec(TASK, n, **SMALL)


def same_parameters(a, b) -> None:
    for name, state in a.get_parameters().items():
        for key, value in state.items():
            assert th.equal(value, b.get_parameters()[name][key]), (name, key)


@pytest.mark.parametrize(
    ("cls", "hyper", "steps"),
    [
        (IA2C, {"rollout_steps": 5, "use_rnn": True}, 1500),
        (IPPO, {}, 1500),
        (QMIX, {"batch_size": 4}, 800),
    ],
    ids=["ia2c-segments-rnn", "ippo-episodes", "qmix"],
)
def test_a_vector_env_trains_to_the_numbers_of_its_single_envs(cls, hyper, steps):
    on_singles = cls(singles(4), seed=3, n_envs=4, **hyper).learn(steps)
    on_vector = cls(vector(4), seed=3, **hyper).learn(steps)  # n_envs comes from the vector env
    assert on_vector.config.n_envs == 4
    assert on_vector.num_timesteps == on_singles.num_timesteps and on_vector.n_updates == on_singles.n_updates
    assert list(on_vector.ep_returns) == list(on_singles.ep_returns)
    same_parameters(on_vector, on_singles)
    a = on_singles.evaluate(singles(4), n_episodes=10, seed=5)
    b = on_vector.evaluate(vector(4), n_episodes=10, seed=5)
    assert a == b


@pytest.mark.parametrize("task", ["mpe/speaker-listener-v0", "mpe/predator-prey-pt-v0"])
def test_agents_of_different_sizes_train_alike_on_the_vector_env(task):
    """Speaker-listener's agents differ in observations and actions: padded alike on both paths."""
    make = [lambda: troupe_envs.make(task, max_cycles=10)] * 3
    on_singles = IPPO(make, seed=1, n_envs=3).learn(300)
    on_vector = IPPO(troupe_envs.make_vec(task, 3, max_cycles=10), seed=1).learn(300)
    assert on_vector.spaces == on_singles.spaces
    same_parameters(on_vector, on_singles)


def random_policy(rng: np.random.Generator):
    def step(obs, avail, hidden, mode):
        return (rng.random(avail.shape) * avail).argmax(axis=2), hidden

    return step


@pytest.mark.parametrize("segment", [7, None], ids=["segments", "until-each-copy-finished"])
@pytest.mark.parametrize("make", [singles, vector], ids=["singles", "vector"])
def test_pieces_use_every_step_once_and_chain_per_copy(make, segment):
    adapter = adapt(make(3), None, 3, with_state=True, training=True)
    runner = EpisodeRunner(adapter, hidden_dim=4, use_rnn=True)
    policy = random_policy(np.random.default_rng(0))
    last_obs = {}
    for _ in range(8):
        episodes = runner.run(policy, "explore", seed=1, segment=segment, pieces=True)
        copies, lengths = episodes.copies, episodes.lengths
        if segment is not None:
            assert np.bincount(copies, weights=lengths, minlength=3).tolist() == [7, 7, 7]  # nobody waits
        else:
            for e in range(3):
                finished = episodes.finished is None or episodes.finished[copies == e].any()
                assert finished, f"copy {e} finished no episode"
        for row, e in enumerate(copies.tolist()):  # a copy's rows follow each other
            if e in last_obs:
                np.testing.assert_array_equal(episodes.batch.obs[row, 0], last_obs.pop(e))
            if episodes.finished is not None and not episodes.finished[row]:
                last_obs[e] = episodes.batch.obs[row, lengths[row]]
        assert (lengths >= 1).all() and episodes.batch.filled.sum() == lengths.sum()


def test_replay_collections_return_whole_episodes_and_keep_the_rest_open():
    adapter = adapt(vector(4), None, 4, with_state=True, training=True)
    runner = EpisodeRunner(adapter, hidden_dim=4, use_rnn=False)
    policy = random_policy(np.random.default_rng(1))
    total = 0
    for _ in range(6):
        episodes = runner.run(policy, "explore", seed=2)
        assert episodes.finished is None  # every row a whole episode, from its first step
        assert set(episodes.copies.tolist()) == {0, 1, 2, 3}
        ends = episodes.batch.terminated[np.arange(len(episodes.lengths)), episodes.lengths - 1]
        assert (ends | (episodes.lengths == 25)).all()  # each row ends its episode: a terminal state or the limit
        total += int(episodes.lengths.sum())
    assert total > 6 * 4 * 5


def test_off_policy_updates_follow_the_episodes_not_the_collections():
    model = VDN(vector(8), seed=0, batch_size=4, train_every=2).learn(2000)
    # the first collection (>= 8 episodes) fills the buffer past batch_size: then one update per 2 episodes
    assert model.n_updates == model.n_episodes // 2
    assert model.n_updates > 2 * model._n_collections  # several updates per collection of 8 copies


def test_a_vector_env_with_another_n_envs_is_refused_naming_both():
    with pytest.raises(ValueError, match=r"n_envs=10 but the vector env has 4 copies"):
        IA2C(vector(4), n_envs=10)


def test_evaluation_takes_each_copys_first_episodes_round_robin():
    model = QMIX(singles(1), seed=0, evaluation_epsilon=0.0)  # greedy: the returns depend on the episodes only
    result = model.evaluate(vector(4), n_episodes=10, seed=9)
    # copy e plays the episodes of the single env seeded 9 + e: copies 0 and 1 three, 2 and 3 two
    single = troupe_envs.make(TASK, **SMALL)
    per_copy = [model.evaluate(single, n_episodes=3 if e < 2 else 2, seed=9 + e)["returns"] for e in range(4)]
    assert result["returns"] == [per_copy[e][k] for k in range(3) for e in range(4) if k < len(per_copy[e])]
