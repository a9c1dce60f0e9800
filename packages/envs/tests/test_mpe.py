"""The Multi-Agent Particle Environments: physics, formulas, actions, opponents, API."""

import warnings

import numpy as np
import pytest
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, parallel_seed_test, render_test, state_test

import troupe_envs
from troupe_envs import mpe_adversary_v0, mpe_predator_prey_v0, mpe_speaker_listener_v0, mpe_spread_v0
from troupe_envs.mpe.predator_prey import boundary_penalty
from troupe_envs.mpe.speaker_listener import LANDMARK_COLORS

MPE_TASKS = troupe_envs.tasks("mpe")
MODULES = [mpe_speaker_listener_v0, mpe_spread_v0, mpe_adversary_v0, mpe_predator_prey_v0]


def all_observations(env):
    """Every scenario agent's current observation, fixed-policy agents included, in scenario order."""
    return list(env._obs)


# ------------------------------------------------------------ PettingZoo
@pytest.mark.parametrize("task_id", MPE_TASKS)
@pytest.mark.parametrize("continuous", [False, True])
def test_parallel_api(task_id, continuous):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(troupe_envs.make(task_id, continuous_actions=continuous), num_cycles=100)


@pytest.mark.parametrize("task_id", MPE_TASKS)
def test_seed_aec_render_and_state(task_id):
    parallel_seed_test(lambda: troupe_envs.make(task_id), num_cycles=100)
    api_test(troupe_envs.make_aec(task_id), num_cycles=100)
    render_test(lambda render_mode=None: troupe_envs.make_aec(task_id, render_mode=render_mode))
    state_test(troupe_envs.make_aec(task_id), troupe_envs.make(task_id))


@pytest.mark.parametrize("module", MODULES)
def test_max_cycles(module):
    max_cycles_test(module)


@pytest.mark.parametrize(
    "task_id, sizes, n_actions",
    [
        ("mpe/speaker-listener-v0", {"speaker_0": 3, "listener_0": 11}, {"speaker_0": 3, "listener_0": 5}),
        ("mpe/spread-v0", dict.fromkeys(["agent_0", "agent_1", "agent_2"], 18), None),
        ("mpe/adversary-v0", {"adversary_0": 8, "agent_0": 10, "agent_1": 10}, None),
        ("mpe/predator-prey-v0", {"adversary_0": 16, "adversary_1": 16, "adversary_2": 16, "agent_0": 14}, None),
    ],
)
def test_spaces_match_the_anchors(task_id, sizes, n_actions):
    env = troupe_envs.make(task_id)
    assert env.possible_agents == list(sizes)
    for agent, size in sizes.items():
        assert env.observation_space(agent).shape == (size,)
        assert env.action_space(agent).n == (n_actions or {}).get(agent, 5)
    assert env.state_space.shape == (sum(sizes.values()),)
    assert env.max_cycles == 25


# ---------------------------------------------------------------- physics
def reference_step(pos, vel, u, size, movable, collide, max_speed):
    """The original core.py World.step, written entity by entity."""
    n = len(pos)
    force = [np.zeros(2) if i >= len(u) else np.array(u[i], float) for i in range(n)]
    for a in range(n):
        for b in range(a + 1, n):
            if not (collide[a] and collide[b]):
                continue
            delta = pos[a] - pos[b]
            dist = np.sqrt(np.sum(np.square(delta)))
            k = 1e-3
            penetration = np.logaddexp(0, -(dist - (size[a] + size[b])) / k) * k
            f = 100.0 * delta / dist * penetration
            if movable[a]:
                force[a] = force[a] + f
            if movable[b]:
                force[b] = force[b] - f
    pos, vel = pos.copy(), vel.copy()
    for i in range(n):
        if not movable[i]:
            continue
        vel[i] = vel[i] * (1 - 0.25) + force[i] / 1.0 * 0.1
        if max_speed[i] is not None:
            speed = np.sqrt(np.sum(np.square(vel[i])))
            if speed > max_speed[i]:
                vel[i] = vel[i] / speed * max_speed[i]
        pos[i] = pos[i] + vel[i] * 0.1
    return pos, vel


@pytest.mark.parametrize("task_id", MPE_TASKS)
def test_physics_follows_the_original_update_order(task_id):
    env = troupe_envs.make(task_id)
    env.reset(seed=1)
    scenario, world = env.scenario, env.world
    specs = list(scenario.agents) + list(scenario.landmarks)
    movable = [getattr(s, "movable", False) for s in specs]
    max_speed = [getattr(s, "max_speed", None) for s in specs]
    rng = np.random.default_rng(0)
    for t in range(60):
        # crowd the entities now and then so that contacts happen
        pos = rng.uniform(-0.3, 0.3, world.pos.shape) if t % 10 == 0 else world.pos.copy()
        env.set_world_state(pos, world.vel.copy())
        u = rng.uniform(-5, 5, (scenario.n_agents, 2)) * np.array(movable[: scenario.n_agents])[:, None]
        expected_pos, expected_vel = reference_step(
            world.pos.copy(), world.vel.copy(), u, world.size, movable, [s.collide for s in specs], max_speed
        )
        world.step(u)
        np.testing.assert_allclose(world.pos, expected_pos, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(world.vel, expected_vel, rtol=1e-12, atol=1e-12)


def test_discrete_actions_push_along_the_axes_with_the_agents_gain():
    env = troupe_envs.make("mpe/predator-prey-v0")
    env.reset(seed=0)
    env.set_world_state(np.array([[-0.8, -0.8], [0.8, -0.8], [-0.8, 0.8], [0.8, 0.8], [0.0, 0.3], [0.0, -0.3]]))
    env.step({"adversary_0": 2, "adversary_1": 1, "adversary_2": 4, "agent_0": 3})
    # v = F * dt with F = accel * direction (predators 3.0, prey 4.0)
    np.testing.assert_allclose(env.world.vel[:4], [[0.3, 0], [-0.3, 0], [0, 0.3], [0, -0.4]], atol=1e-12)
    np.testing.assert_allclose(env.world.vel[4:], 0.0)  # obstacles never move


def test_continuous_actions_use_differences_of_opposite_components():
    env = troupe_envs.make("mpe/spread-v0", continuous_actions=True)
    env.reset(seed=0)
    env.set_world_state(np.array([[-0.8, 0.0], [0.0, 0.0], [0.8, 0.0], [0, 1], [1, 0], [0, -1]], float))
    still = np.zeros(5, np.float32)
    env.step({"agent_0": np.array([0, 0, 1, 0, 0.5], np.float32), "agent_1": still, "agent_2": still})
    np.testing.assert_allclose(env.world.vel[0], [0.5, 0.25])  # 5.0 * (1, 0.5) * dt
    with pytest.raises(ValueError, match=r"agent 'agent_1'.*floats in \[0, 1\]"):
        env.step({"agent_0": still, "agent_1": np.array([2, 0, 0, 0, 0]), "agent_2": still})


def test_speaker_utterance_reaches_the_listener():
    env = troupe_envs.make("mpe/speaker-listener-v0")
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(obs["speaker_0"], LANDMARK_COLORS[env.scenario.goal], rtol=1e-6)
    np.testing.assert_array_equal(obs["listener_0"][-3:], 0)
    obs, rewards, *_ = env.step({"speaker_0": 2, "listener_0": 0})
    np.testing.assert_array_equal(obs["listener_0"][-3:], [0, 0, 1])
    goal = env.world.pos[2 + env.scenario.goal]
    d2 = float(np.sum((env.world.pos[1] - goal) ** 2))
    assert rewards == pytest.approx({"speaker_0": -2 * d2, "listener_0": -2 * d2})  # shared: sum over both


def test_spread_counts_collisions_with_itself_like_the_original():
    env = troupe_envs.make("mpe/spread-v0", shared_reward=False)
    env.reset(seed=0)
    landmarks = [[0.5, 0.5], [-0.5, 0.5], [0.0, -0.5]]
    env.set_world_state(np.array([[0.0, 0.0], [0.1, 0.0], [0.9, 0.9], *landmarks]))
    d = env.world.dist
    cover = sum(min(d[a, lm] for a in range(3)) for lm in range(3, 6))
    np.testing.assert_allclose(env.scenario.rewards(env.world), [-cover - 2, -cover - 2, -cover - 1])


def test_predator_prey_contacts_and_boundary():
    env = troupe_envs.make("mpe/predator-prey-v0")
    env.reset(seed=0)
    pos = np.array([[0.0, 0.0], [0.1, 0.0], [0.9, -0.9], [0.05, 0.05], [-0.6, 0.6], [0.6, 0.6]])
    env.set_world_state(pos)
    # the prey touches predators 0 and 1: +10 per contact for every predator, -10 each for the prey
    np.testing.assert_allclose(env.scenario.rewards(env.world), [20, 20, 20, -20])
    pos[3] = [0.95, -1.2]
    env.set_world_state(pos)
    assert env.scenario.rewards(env.world)[3] == pytest.approx(-(0.5 + min(np.exp(0.4), 10)))
    assert [boundary_penalty(x) for x in (0.5, 0.95, 1.0, 3.0)] == pytest.approx([0, 0.5, 1.0, 10.0])


# ------------------------------------------------------ opponent policies
def test_opponent_policy_acts_inside_the_env():
    seen = []

    def prey(obs):
        seen.append(obs.copy())
        return 1

    env = troupe_envs.make("mpe/predator-prey-v0", opponent_policy={"agent_0": prey})
    assert env.possible_agents == ["adversary_0", "adversary_1", "adversary_2"]
    assert env.state_space.shape == (48,)
    obs, infos = env.reset(seed=0)
    assert set(obs) == set(infos) == set(env.possible_agents)
    before = env.world.pos[3].copy()
    for _ in range(3):
        env.step({a: 0 for a in env.agents})
    assert len(seen) == 3 and seen[0].shape == (14,)
    assert env.world.pos[3, 0] < before[0]  # action 1 pushes along -x


def test_opponent_observation_is_the_one_before_the_step():
    calls = []
    env = troupe_envs.make("mpe/adversary-v0", opponent_policy={"adversary_0": lambda o: calls.append(o) or 0})
    env.reset(seed=3)
    first = all_observations(env)[0].copy()
    env.step({"agent_0": 2, "agent_1": 2})
    np.testing.assert_array_equal(calls[0], first)
    assert env.possible_agents == ["agent_0", "agent_1"]


def test_opponent_policy_errors():
    with pytest.raises(ValueError, match=r"unknown agents \['prey'\]"):
        troupe_envs.make("mpe/predator-prey-v0", opponent_policy={"prey": lambda o: 0})
    with pytest.raises(ValueError, match="leave at least one"):
        troupe_envs.make("mpe/spread-v0", opponent_policy=dict.fromkeys(["agent_0", "agent_1", "agent_2"], lambda o: 0))
    env = troupe_envs.make("mpe/predator-prey-v0", opponent_policy={"agent_0": lambda o: 9})
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"opponent_policy\['agent_0'\] returned a bad action"):
        env.step({a: 0 for a in env.agents})


# ------------------------------------------------------- rollouts, seeds
@pytest.mark.parametrize("task_id", MPE_TASKS)
def test_long_random_rollouts_stay_in_spaces_and_repeat_under_a_seed(task_id):
    def run(seed):
        env = troupe_envs.make(task_id)
        rng = np.random.default_rng(seed)
        obs, _ = env.reset(seed=seed)
        trace = []
        for _ in range(200):
            if not env.agents:
                obs, _ = env.reset()
            for agent, o in obs.items():
                assert env.observation_space(agent).contains(o)
            assert env.state_space.contains(env.state())
            actions = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
            obs, rewards, terms, _, _ = env.step(actions)
            assert not any(terms.values())
            trace.append(np.concatenate([*obs.values(), list(rewards.values())]))
        return np.array(trace)

    np.testing.assert_array_equal(run(5), run(5))
    assert not np.array_equal(run(5), run(6))


def test_truncation_after_25_steps():
    env = troupe_envs.make("mpe/spread-v0")
    env.reset(seed=0)
    for t in range(25):
        _, _, terms, truncs, _ = env.step({a: 0 for a in env.agents})
        assert all(truncs.values()) == (t == 24) and not any(terms.values())
    assert env.agents == []


def test_bad_actions_and_parameters():
    env = troupe_envs.make("mpe/speaker-listener-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action 3 for agent 'speaker_0' is not in Discrete\(3\)"):
        env.step({"speaker_0": 3, "listener_0": 0})
    with pytest.raises(ValueError, match="no action for agent 'listener_0'"):
        env.step({"speaker_0": 0})
    with pytest.raises(TypeError, match=r"unknown parameter 'N'.*n_agents"):
        troupe_envs.make("mpe/spread-v0", N=4)
    assert troupe_envs.make("mpe/spread-v0", n_agents=4).observation_space("agent_3").shape == (24,)


def test_rgb_array_is_headless():
    env = troupe_envs.make("mpe/predator-prey-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (700, 700, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) >= 4  # background, arena, predators, prey, obstacles
