"""The original MPE's rules (the paper's; the default) and mpe2's (``rules="mpe2"``), against recordings of mpe2.

``tests/data/mpe_golden.npz`` (``tools/make_mpe_golden.py``) holds mpe2 1.1.1
episodes: per scenario 8 seeds x 25 states, the actions drawn from
``numpy.random.default_rng(seed)`` agent by agent.  With ``rules="mpe2"`` we
replay them exactly; with the original rules the observations are the same and
the rewards differ only where the README lists a difference.
"""

import json
from pathlib import Path

import numpy as np
import pytest

import troupe_envs

GOLDEN = np.load(Path(__file__).parent / "data" / "mpe_golden.npz")
TASK_OF = {
    "speaker_listener": "mpe/speaker-listener-v0",
    "spread": "mpe/spread-v0",
    "adversary": "mpe/adversary-v0",
    "predator_prey": "mpe/predator-prey-v0",
}
SEEDS = 8
STEPS = 25


def golden(scenario: str, key: str, k: int) -> np.ndarray:
    return GOLDEN[f"{scenario}/{key}"][k]


def mpe2_rewards(scenario: str, k: int) -> np.ndarray:
    """mpe2's per-agent rewards at recorded state ``k`` (spread: ``local_ratio=0.5`` of its two terms)."""
    terms = golden(scenario, "reward_terms", k)
    return 0.5 * terms[:, 0] + 0.5 * terms[:, 1] if scenario == "spread" else terms[:, 0]


def observations(env) -> np.ndarray:
    return np.concatenate(list(env._obs))


def test_the_recordings_are_whole_episodes():
    assert json.loads(str(GOLDEN["meta"])) == dict.fromkeys(TASK_OF, SEEDS * STEPS)


@pytest.mark.parametrize("scenario", list(TASK_OF))
def test_mpe2_rules_replay_mpe2_episodes_step_for_step(scenario):
    """Same seed, same actions: mpe2's positions, velocities, observations and rewards at every step."""
    for seed in range(SEEDS):
        env = troupe_envs.make(TASK_OF[scenario], rules="mpe2")
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for t in range(STEPS):
            k = seed * STEPS + t
            if t:
                _, rewards, *_ = env.step({a: int(rng.integers(env.action_space(a).n)) for a in env.agents})
                np.testing.assert_allclose(list(rewards.values()), mpe2_rewards(scenario, k), rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(env.world.pos, golden(scenario, "pos", k), rtol=0, atol=1e-12)
            np.testing.assert_allclose(env.world.vel, golden(scenario, "vel", k), rtol=0, atol=1e-12)
            np.testing.assert_allclose(observations(env), golden(scenario, "obs", k), rtol=0, atol=1e-6)


@pytest.mark.parametrize("scenario", list(TASK_OF))
def test_original_rules_at_mpe2s_recorded_states(scenario):
    """The observation layouts are mpe2's; the rewards differ only in the listed ways."""
    env = troupe_envs.make(TASK_OF[scenario])
    assert env.config.rules == "original"
    env.reset(seed=0)
    for k in range(SEEDS * STEPS):
        goal = int(golden(scenario, "goal", k))
        env.set_world_state(
            golden(scenario, "pos", k),
            golden(scenario, "vel", k),
            golden(scenario, "comm", k),
            goal=None if goal < 0 else goal,
        )
        np.testing.assert_array_equal(observations(env), golden(scenario, "obs", k))
        terms = golden(scenario, "reward_terms", k)
        expected = terms[:, 0].copy()
        if scenario == "spread":  # the whole cover term and collisions counted with the agent itself
            expected = terms[:, 0] + terms[:, 1] - 1.0
        if scenario == "adversary":  # minus the squared distance to the goal (mpe2: the distance)
            expected[0] = -(terms[0, 0] ** 2)
        np.testing.assert_allclose(env.scenario.rewards(env.world), expected, rtol=1e-12, atol=1e-12)


def test_the_update_orders():
    """Original: the new velocity moves the agent; mpe2: the old one does, then the velocity changes."""
    new_velocity = 0.75 * 0.5 + 5.0 * 0.1  # damped old velocity 0.5 plus force 5 (+x) times dt
    for rules, x in (("original", new_velocity * 0.1), ("mpe2", 0.5 * 0.1)):
        env = troupe_envs.make("mpe/spread-v0", n_agents=1, rules=rules)
        env.reset(seed=0)
        env.set_world_state(np.array([[0.0, 0.0], [0.5, 0.5]]), vel=np.array([[0.5, 0.0], [0.0, 0.0]]))
        env.step({"agent_0": 2})
        np.testing.assert_allclose(env.world.vel[0], [new_velocity, 0.0], rtol=1e-12)
        np.testing.assert_allclose(env.world.pos[0], [x, 0.0], rtol=1e-12)


def test_adversary_is_rewarded_with_minus_its_squared_distance_to_the_goal():
    # the adversary 2 from the goal (landmark 0, entity 3); the good agents' reward is the same in both
    pos = np.array([[1.2, 1.6], [1.0, 1.0], [-1.0, 0.0], [0.0, 0.0], [0.9, -0.9]])
    good = -1.0 + 2.0  # the nearer good agent (agent_1) is 1 from the goal
    for rules, adversary in (("original", -4.0), ("mpe2", -2.0)):
        env = troupe_envs.make("mpe/adversary-v0", rules=rules)
        env.reset(seed=0)
        env.set_world_state(pos, goal=0)
        np.testing.assert_allclose(env.scenario.rewards(env.world), [adversary, good, good], rtol=1e-12)


@pytest.mark.parametrize("task_id", ["mpe/spread-v0", "mpe/speaker-listener-v0"])
def test_sharing_follows_the_rules_unless_given(task_id):
    rng = np.random.default_rng(0)
    for rules, shared in (("original", None), ("mpe2", None), ("mpe2", True), ("original", False)):
        env = troupe_envs.make(task_id, rules=rules, shared_reward=shared)
        env.reset(seed=1)
        _, rewards, *_ = env.step({a: int(rng.integers(env.action_space(a).n)) for a in env.agents})
        own = env.scenario.rewards(env.world)
        expect_shared = (rules == "original") if shared is None else shared
        expected = np.full(len(own), own.sum()) if expect_shared else own
        np.testing.assert_allclose(list(rewards.values()), expected)


def test_spread_mpe2_reward_is_half_cover_half_collisions_with_others():
    env = troupe_envs.make("mpe/spread-v0", rules="mpe2")
    env.reset(seed=0)
    landmarks = [[0.5, 0.5], [-0.5, 0.5], [0.0, -0.5]]
    env.set_world_state(np.array([[0.0, 0.0], [0.1, 0.0], [0.9, 0.9], *landmarks]))
    d = env.world.dist
    cover = sum(min(d[a, lm] for a in range(3)) for lm in range(3, 6))
    np.testing.assert_allclose(env.scenario.rewards(env.world), [-cover / 2 - 0.5, -cover / 2 - 0.5, -cover / 2])


@pytest.mark.parametrize("task_id", troupe_envs.tasks("mpe"))
def test_every_mpe_task_plays_the_original_rules_by_default_and_takes_mpe2s(task_id):
    assert troupe_envs.make(task_id).config.rules == "original"
    env = troupe_envs.make(task_id, rules="mpe2")
    assert env.world.position_first and not troupe_envs.make(task_id).world.position_first
    with pytest.raises(ValueError, match=r"rules must be 'original' or 'mpe2', got 'pettingzoo'"):
        troupe_envs.make(task_id, rules="pettingzoo")


def test_shared_reward_takes_a_bool_or_none():
    with pytest.raises(TypeError, match=r"shared_reward must be a bool \(True or False\) or None, got 'yes'"):
        troupe_envs.make("mpe/spread-v0", shared_reward="yes")
