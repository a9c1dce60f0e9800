"""The pretrained MPE opponents: numpy actors shipped with troupe_envs and the -pt tasks that use them."""

import numpy as np
import pytest

import troupe_envs
from troupe_envs.mpe.pretrained import PretrainedPolicy, load, write_policy


def test_forward_pass_by_hand(tmp_path):
    w0, b0 = np.array([[1.0, -1.0], [0.5, 2.0]]), np.array([0.0, -1.0])
    w1, b1 = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 1.0]]), np.array([0.1, 0.0, 0.0])
    path = write_policy(tmp_path / "p.npz", [(w0, b0), (w1, b1)], {"agent": "x", "task": "t"})
    policy = PretrainedPolicy(path)
    # hidden = relu([1 - 2, 0.5 + 4 - 1]) = [0, 3.5]; logits = [0.1, 3.5, 3.5] -> first maximum
    np.testing.assert_allclose(policy.logits([1.0, 2.0]), [0.1, 3.5, 3.5], rtol=1e-6)
    assert policy([1.0, 2.0]) == 1
    np.testing.assert_array_equal(policy.one_hot([1.0, 2.0]), [0, 1, 0])
    with pytest.raises(ValueError, match="takes observations of 2 values, got 3"):
        policy([1.0, 2.0, 3.0])
    with pytest.raises(FileNotFoundError, match="train_mpe_opponents"):
        PretrainedPolicy(tmp_path / "missing.npz")


@pytest.mark.parametrize("source", ["paper", "troupe"])
@pytest.mark.parametrize(
    "task, opponent, learners",
    [
        ("mpe/adversary-pt-v0", "adversary_0", ["agent_0", "agent_1"]),
        ("mpe/predator-prey-pt-v0", "agent_0", ["adversary_0", "adversary_1", "adversary_2"]),
    ],
)
def test_pretrained_tasks_hand_the_opponent_to_the_shipped_policy(task, opponent, learners, source):
    env = troupe_envs.make(task, opponent=source)
    assert env.possible_agents == learners and "paper" in troupe_envs.spec(task).tags
    policy = load("adversary" if "adversary" in task else "predator_prey", source)
    assert policy.info["agent"] == opponent and policy.info["task"] == task.replace("-pt", "")
    # the same episode as the plain task with the opponent's actions taken from the stored actor
    plain = troupe_envs.make(task.replace("-pt", ""))
    obs, _ = env.reset(seed=3)
    full, _ = plain.reset(seed=3)
    rng = np.random.default_rng(0)
    while env.agents:
        actions = {a: int(rng.integers(5)) for a in env.agents}
        obs, rewards, *_ = env.step(actions)
        full, full_rewards, *_ = plain.step({**actions, opponent: policy(full[opponent])})
        for a in env.agents:
            np.testing.assert_array_equal(obs[a], full[a])
            assert rewards[a] == full_rewards[a]


def test_our_opponents_play_better_than_random():
    for name in ("adversary", "predator_prey"):
        scores = load(name, "troupe").info["scores"]
        assert scores["pretrained"]["opponent"] > scores["random"]["opponent"] + 1.0, (name, scores)
        assert load(name, "troupe").info["episodes"] == 25_000


def test_load_names_the_opponents():
    with pytest.raises(ValueError, match=r"opponent must be one of \('paper', 'troupe'\), got 'mine'"):
        load("adversary", "mine")
    with pytest.raises(FileNotFoundError, match="convert_epymarl_opponents"):
        load("spread")
