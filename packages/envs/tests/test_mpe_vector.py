"""MPE's vector env plays exactly the single envs' episodes (N copies beside N single envs), presents agents of
different sizes padded, checks its actions, and runs the pretrained opponents for all copies at once."""

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from vector_equivalence import assert_plays_like_single_envs

import troupe_envs
from troupe_envs import mpe_adversary_v0, mpe_predator_prey_v0, mpe_speaker_listener_v0, mpe_spread_v0
from troupe_envs.mpe.pretrained import PretrainedPolicy, load, write_policy

MPE_TASKS = troupe_envs.tasks("mpe")


def plays_like_single_envs(task_id, num_envs=4, seed=7, steps=40, **params):
    return assert_plays_like_single_envs(
        lambda n: troupe_envs.make_vec(task_id, n, **params),
        lambda: troupe_envs.make(task_id, **params),
        num_envs=num_envs,
        seed=seed,
        steps=steps,
    )


@pytest.mark.parametrize("continuous", [False, True], ids=["discrete", "continuous"])
@pytest.mark.parametrize("task_id", MPE_TASKS)
def test_every_task_plays_like_single_envs(task_id, continuous):
    ended = plays_like_single_envs(task_id, max_cycles=6, continuous_actions=continuous)
    assert ended == 4 * 6  # every copy restarted six times (40 steps of 6-step episodes)


OPTIONS = [
    ("mpe/spread-v0", dict(rules="mpe2")),
    ("mpe/spread-v0", dict(rules="mpe2", shared_reward=True, continuous_actions=True)),
    ("mpe/spread-v0", dict(n_agents=1, shared_reward=False)),
    ("mpe/spread-v0", dict(n_agents=9)),  # sums of 9 values: added in one order for one copy and for many
    ("mpe/speaker-listener-v0", dict(rules="mpe2")),
    ("mpe/speaker-listener-v0", dict(shared_reward=False, continuous_actions=True, rules="mpe2")),
    ("mpe/adversary-v0", dict(rules="mpe2", n_good=3)),
    ("mpe/predator-prey-v0", dict(rules="mpe2", continuous_actions=True)),
    ("mpe/predator-prey-v0", dict(n_predators=2, n_prey=3, n_obstacles=0)),
    ("mpe/predator-prey-v0", dict(n_predators=5, n_obstacles=4, max_cycles=1)),
    ("mpe/adversary-pt-v0", dict(opponent="troupe", rules="mpe2")),
    ("mpe/predator-prey-pt-v0", dict(opponent="troupe", continuous_actions=True)),
    ("mpe/predator-prey-pt-v0", dict(rules="mpe2")),
]


@pytest.mark.parametrize("task_id, options", OPTIONS, ids=[f"{t}-{o}" for t, o in OPTIONS])
def test_options_play_like_single_envs(task_id, options):
    assert plays_like_single_envs(task_id, num_envs=3, seed=2, steps=30, **{"max_cycles": 7, **options}) >= 3


def chase(obs):
    """A scripted prey: runs away from the first predator along the larger axis (a plain callable)."""
    dx, dy = obs[8:10]  # [vel, pos, 2 obstacles, first predator - pos, ...]
    return (1 if dx > 0 else 2) if abs(dx) >= abs(dy) else (3 if dy > 0 else 4)


def test_plain_opponent_policies_act_copy_by_copy_like_the_single_envs():
    options = dict(opponent_policy={"agent_0": chase}, max_cycles=9)
    assert plays_like_single_envs("mpe/predator-prey-v0", steps=30, **options) >= 4


class Counted:
    """A batched policy that counts its calls (``batch`` acts for every copy at once)."""

    def __init__(self, policy):
        self.policy, self.calls = policy, []

    def __call__(self, observation):
        return self.policy(observation)

    def batch(self, observations):
        self.calls.append(observations.shape)
        return self.policy.batch(observations)


def test_the_pretrained_opponent_acts_for_every_copy_in_one_call():
    """The -pt task's vector env is the plain task with the shipped prey, run once per step for all copies."""
    prey = Counted(load("predator_prey", "paper"))
    counted = troupe_envs.make_vec("mpe/predator-prey-v0", 6, seed=3, opponent_policy={"agent_0": prey})
    shipped = troupe_envs.make_vec("mpe/predator-prey-pt-v0", 6, seed=3)
    (obs, _), (expected, _) = counted.reset(), shipped.reset()
    rng = np.random.default_rng(0)
    for _ in range(30):
        actions = rng.integers(0, 5, (6, 3))
        obs, rewards, *_ = counted.step(actions)
        expected, expected_rewards, *_ = shipped.step(actions)
        np.testing.assert_array_equal(obs, expected)
        np.testing.assert_array_equal(rewards, expected_rewards)
    assert prey.calls == [(6, 14)] * 30


def test_batched_greedy_actions_are_each_rows_own():
    """``batch`` picks for every row what a call on that row alone picks, near-ties included."""
    rng = np.random.default_rng(0)
    for scenario, size in (("predator_prey", 14), ("adversary", 8)):
        policy = load(scenario, "paper")
        observations = rng.normal(0, 1, (3000, size)).astype(np.float32)
        np.testing.assert_array_equal(policy.batch(observations), [policy(o) for o in observations])


def test_exact_ties_go_to_the_first_action(tmp_path):
    w0, b0 = np.array([[1.0, 0.0], [0.0, 1.0]]), np.zeros(2)
    w1 = np.array([[1.0, 1.0], [1.0, 1.0], [0.5, 0.5]])  # logits 0 and 1 always tie
    policy = PretrainedPolicy(write_policy(tmp_path / "tie.npz", [(w0, b0), (w1, np.zeros(3))], {}))
    observations = np.random.default_rng(1).random((50, 2))
    np.testing.assert_array_equal(policy.batch(observations), 0)
    np.testing.assert_array_equal(policy.continuous.batch(observations), np.tile([1.0, 0.0, 0.0], (50, 1)))


# --------------------------------------------------------------- what the arrays hold
def test_agents_of_different_sizes_are_padded_and_their_own_spaces_exposed():
    vec = troupe_envs.make_vec("mpe/speaker-listener-v0", 5, seed=0)
    single = troupe_envs.make("mpe/speaker-listener-v0")
    assert vec.agent_observation_spaces == {a: single.observation_space(a) for a in single.possible_agents}
    assert vec.agent_action_spaces == {a: single.action_space(a) for a in single.possible_agents}
    assert vec.observation_space.shape == (5, 2, 11) and vec.single_state_space == single.state_space
    assert vec.single_action_space.nvec.tolist() == [3, 5] and vec.action_space.shape == (5, 2)
    obs, infos = vec.reset()
    assert vec.observation_space.contains(obs) and vec.state().shape == (5, 14)
    np.testing.assert_array_equal(obs[:, 0, 3:], 0)  # the speaker sees the goal's colour, then zeros
    np.testing.assert_array_equal(infos["action_mask"][0], [[1, 1, 1, 0, 0], [1, 1, 1, 1, 1]])
    np.testing.assert_array_equal(vec.state(), np.concatenate([obs[:, 0, :3], obs[:, 1]], axis=1))
    prey = troupe_envs.make_vec("mpe/predator-prey-v0", 2, seed=0).reset()[0][:, 3]
    assert prey.shape == (2, 16) and (prey[:, 14:] == 0).all() and (prey[:, :14] != 0).any()


def test_continuous_actions_have_no_masks_and_the_speaker_reads_its_first_three():
    vec = troupe_envs.make_vec("mpe/speaker-listener-v0", 3, seed=0, continuous_actions=True)
    obs, infos = vec.reset()
    assert "action_mask" not in infos and vec.action_space.shape == (3, 2, 5)
    assert vec.agent_action_spaces["speaker_0"].shape == (3,)
    with pytest.raises(RuntimeError, match=r"continuous .* no masks"):
        vec.action_masks()
    actions = np.zeros((3, 2, 5))
    actions[:, 0, :3] = [0.2, 0.7, 0.1]
    actions[:, 0, 3:] = 1.0  # past the speaker's message: ignored
    obs, _, _, _, infos = vec.step(actions)
    np.testing.assert_allclose(obs[:, 1, -3:], np.tile([0.2, 0.7, 0.1], (3, 1)), rtol=1e-6)
    assert set(infos) == {"final_obs", "final_state", "_final"}


# ------------------------------------------------------------------ the rules happen
def test_contacts_catches_and_boundary_penalties_happen_in_the_vector_env():
    vec = troupe_envs.make_vec("mpe/predator-prey-v0", 256, seed=0)
    vec.reset()
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(50):
        _, rewards, *_ = vec.step(rng.integers(0, 5, (256, 4)))
        seen |= {"catch"} if (rewards[:, 0] > 0).any() else set()
        seen |= {"boundary"} if (rewards[:, 3] % 10 != 0).any() else set()
        world = vec._game.world
        speed = np.sqrt((world.vel[:4] ** 2).sum(axis=1))
        seen |= {"speed limit"} if np.isclose(speed, 1.3).any() else set()
    assert seen == {"catch", "boundary", "speed limit"}


# ---------------------------------------------------------------------- bad actions
@pytest.mark.parametrize(
    "row, message",
    [
        ([3, 0], r"action 3 for agent 'speaker_0' in env 2 is not in Discrete\(3\): give an int in 0..2"),
        ([0, 5], r"action 5 for agent 'listener_0' in env 2 is not in Discrete\(5\): give an int in 0..4"),
        ([-1, 0], r"action -1 for agent 'speaker_0' in env 2"),
    ],
)
def test_bad_discrete_actions_name_the_copy_and_the_agent(row, message):
    vec = troupe_envs.make_vec("mpe/speaker-listener-v0", 4, seed=0)
    vec.reset()
    actions = np.zeros((4, 2), np.int64)
    actions[2] = row
    with pytest.raises(ValueError, match=message):
        vec.step(actions)


@pytest.mark.parametrize(
    "where, value, message",
    [
        ((1, 2, 0), np.nan, r"action array\(\[nan, .*for agent 'agent_2' in env 1 is not in Box.*give 5 finite floats"),
        ((3, 0, 4), 1.5, r"for agent 'agent_0' in env 3 is not in Box\(0\.0, 1\.0, \(5,\), float32\)"),
        ((0, 1, 2), -0.25, r"for agent 'agent_1' in env 0 is not in Box"),
        ((2, 2, 1), np.inf, r"for agent 'agent_2' in env 2 is not in Box"),
    ],
)
def test_bad_continuous_actions_name_the_copy_and_the_agent(where, value, message):
    vec = troupe_envs.make_vec("mpe/spread-v0", 4, seed=0, continuous_actions=True)
    vec.reset()
    state = vec.state()
    actions = np.full((4, 3, 5), 0.5)
    actions[where] = value
    with pytest.raises(ValueError, match=message):
        vec.step(actions)
    np.testing.assert_array_equal(vec.state(), state)  # a rejected step changes nothing
    vec.step(np.full((4, 3, 5), 0.5))


def test_continuous_actions_of_the_wrong_shape_or_kind_are_refused():
    vec = troupe_envs.make_vec("mpe/speaker-listener-v0", 4, seed=0, continuous_actions=True)
    vec.reset()
    with pytest.raises(ValueError, match=r"shape \(num_envs, n_agents, 5\) = \(4, 2, 5\), .*got shape \(4, 2, 3\)"):
        vec.step(np.zeros((4, 2, 3)))
    with pytest.raises(ValueError, match=r"actions must be numbers, 5 finite floats in \[0, 1\] .*got <U1 values"):
        vec.step(np.full((4, 2, 5), "a"))
    vec.step(np.zeros((4, 2, 5), np.int64))  # ints in the box are fine


def test_bad_opponent_actions_name_the_copy():
    def sometimes_bad(obs):
        return 9 if obs[2] > 0.5 else 0  # x position

    vec = troupe_envs.make_vec("mpe/predator-prey-v0", 64, seed=0, opponent_policy={"agent_0": sometimes_bad})
    vec.reset()
    message = r"opponent_policy\['agent_0'\] returned a bad action in env \d+: action 9 for agent 'agent_0' is not"
    with pytest.raises(ValueError, match=message):
        vec.step(np.zeros((64, 3), np.int64))

    class Batched:
        def __call__(self, obs):
            return 0

        def batch(self, obs):
            return np.where(obs[:, 2] > 0.5, 7, 0)

    vec = troupe_envs.make_vec("mpe/predator-prey-v0", 64, seed=0, opponent_policy={"agent_0": Batched()})
    vec.reset()
    message = r"opponent_policy\['agent_0'\] returned bad actions: action 7 for agent 'agent_0' in env \d+ is not"
    with pytest.raises(ValueError, match=message):
        vec.step(np.zeros((64, 3), np.int64))


# ------------------------------------------------------------ render, repr, pickle
def test_render_draws_the_chosen_copy_as_its_single_env():
    vec = troupe_envs.make_vec("mpe/adversary-pt-v0", 3, seed=20, render_mode="rgb_array")
    vec.reset()
    actions = np.array([[1, 2], [3, 4], [0, 2]])
    vec.step(actions)
    for i in range(3):
        single = troupe_envs.make("mpe/adversary-pt-v0", render_mode="rgb_array")
        single.reset(seed=20 + i)
        single.step(dict(zip(single.possible_agents, actions[i].tolist())))
        np.testing.assert_array_equal(vec.render(i), single.render())
    with pytest.raises(ValueError, match=r"index must be an int in 0..2"):
        vec.render(3)


def test_repr_and_pickling():
    vec = troupe_envs.make_vec("mpe/predator-prey-pt-v0", 5, seed=1, opponent="troupe", continuous_actions=True)
    assert repr(vec) == "<MPEVectorEnv mpe/predator-prey-pt-v0 x 5: continuous_actions=True, opponent='troupe'>"
    assert repr(troupe_envs.make_vec("mpe/spread-v0", 2)) == "<MPEVectorEnv mpe/spread-v0 x 2: defaults>"
    vec.reset()
    rng = np.random.default_rng(0)
    vec.step(rng.random((5, 3, 5)))
    copy = pickle.loads(pickle.dumps(vec))
    for _ in range(30):  # through an auto-reset: the copies' generators travel too
        actions = rng.random((5, 3, 5))
        for got, expected in zip(copy.step(actions)[:4], vec.step(actions)[:4]):
            np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(copy.state(), vec.state())
    single = troupe_envs.make("mpe/spread-v0")
    single.reset(seed=0)
    restored = pickle.loads(pickle.dumps(single))
    restored.world.pos[0] = [0.5, 0.5]  # the restored env's world is still a view of its own game
    assert restored._obs[0][2:4].tolist() == [0.5, 0.5] and single._obs[0][2:4].tolist() != [0.5, 0.5]


# ----------------------------------------------------------------- property-based
SCENARIO_PARAMS = {
    mpe_spread_v0: st.fixed_dictionaries(
        {"n_agents": st.integers(1, 9), "shared_reward": st.sampled_from([None, True, False])}
    ),
    mpe_speaker_listener_v0: st.fixed_dictionaries({"shared_reward": st.sampled_from([None, True, False])}),
    mpe_adversary_v0: st.fixed_dictionaries({"n_good": st.integers(1, 4)}),
    mpe_predator_prey_v0: st.fixed_dictionaries(
        {"n_predators": st.integers(1, 4), "n_prey": st.integers(1, 3), "n_obstacles": st.integers(0, 3)}
    ),
}


@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(
    data=st.data(),
    module=st.sampled_from(list(SCENARIO_PARAMS)),
    max_cycles=st.integers(1, 8),
    continuous=st.booleans(),
    rules=st.sampled_from(["original", "mpe2"]),
    seed=st.integers(0, 2**31 - 1),
)
def test_random_configurations_play_like_single_envs(data, module, max_cycles, continuous, rules, seed):
    params = dict(max_cycles=max_cycles, continuous_actions=continuous, rules=rules)
    params.update(data.draw(SCENARIO_PARAMS[module]))
    assert_plays_like_single_envs(
        lambda n: module.vector_env(n, **params), lambda: module.parallel_env(**params), 3, seed, 20
    )
