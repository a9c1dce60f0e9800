"""The vector env core (``troupe_envs.make_vec``): arrays, auto-reset, seeding, checks, rendering, pickling."""

import pickle
from types import MappingProxyType

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import troupe_envs
from troupe_envs import registry

TASK = "lbf/2s-8x8-2p-3f-v0"


def legal(infos, rng):
    masks = infos["action_mask"]
    return (rng.random(masks.shape) * masks).argmax(axis=2)


def test_arrays_have_the_agent_axis_and_lie_in_their_spaces():
    vec = troupe_envs.make_vec(TASK, 6, seed=0)
    single = troupe_envs.make(TASK)
    assert (vec.num_envs, vec.n_agents, vec.possible_agents) == (6, 2, single.possible_agents)
    assert vec.agent_observation_space == single.observation_space("agent_0")
    assert vec.single_observation_space.shape == (2, 15) and vec.observation_space.shape == (6, 2, 15)
    assert vec.single_action_space.nvec.tolist() == [6, 6] and vec.action_space.shape == (6, 2)
    assert vec.single_state_space == single.state_space and vec.state_space.shape == (6, 15)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs, infos = vec.reset()
    assert obs.dtype == np.float32 and vec.observation_space.contains(obs)
    assert infos["action_mask"].shape == (6, 2, 6) and infos["action_mask"].dtype == np.int8
    rng = np.random.default_rng(0)
    for _ in range(60):
        obs, rewards, terminations, truncations, infos = vec.step(legal(infos, rng))
        assert vec.observation_space.contains(obs) and vec.state_space.contains(vec.state())
        assert rewards.shape == terminations.shape == truncations.shape == (6, 2)
        assert rewards.dtype == np.float64 and terminations.dtype == truncations.dtype == bool
        assert infos["_final"].shape == (6,) and infos["final_obs"].shape == obs.shape
        np.testing.assert_array_equal(vec.action_masks(), infos["action_mask"])


def test_same_step_auto_reset_hands_back_the_final_observation():
    vec = troupe_envs.make_vec("lbf/8x8-2p-3f-v0", 3, seed=5, max_cycles=4)  # full sight: absolute positions
    obs, infos = vec.reset()
    zeros = np.zeros((3, 2), np.int64)
    for t in range(1, 5):
        before = vec.state()
        obs, _, terminations, truncations, infos = vec.step(zeros)
        if t < 4:  # nobody ended: the final values are the current ones
            assert not infos["_final"].any() and infos["final_obs"] is obs
            np.testing.assert_array_equal(infos["final_state"], vec.state())
    assert truncations.all() and not terminations.any() and infos["_final"].all()
    # NONE for everyone: the last state is the state before, and the new episodes started already
    np.testing.assert_array_equal(infos["final_state"], before)
    assert not np.array_equal(vec.state(), before)
    np.testing.assert_array_equal(vec.state()[:, -6:], obs[:, 0, -6:])  # agent_0's view: the new episodes
    _, _, terminations, truncations, infos = vec.step(zeros)
    assert not truncations.any() and not infos["_final"].any()  # the new episodes play on


def test_copy_i_plays_the_single_envs_episodes_with_seed_plus_i():
    vec = troupe_envs.make_vec(TASK, 3, seed=40)
    obs, _ = vec.reset()
    for i in range(3):
        single_obs, _ = troupe_envs.make(TASK).reset(seed=40 + i)
        np.testing.assert_array_equal(obs[i], np.stack(list(single_obs.values())))
    again, _ = troupe_envs.make_vec(TASK, 3).reset(seed=40)  # seeding at reset is the same
    np.testing.assert_array_equal(again, obs)
    mixed, _ = vec.reset(seed=[41, None, 40])  # a seed per copy; None continues that copy's stream
    np.testing.assert_array_equal(mixed[0], obs[1])
    np.testing.assert_array_equal(mixed[2], obs[0])
    assert not np.array_equal(mixed[1], obs[1])
    unseeded = [troupe_envs.make_vec(TASK, 2).reset()[0] for _ in range(2)]
    assert not np.array_equal(*unseeded)  # fresh entropy without a seed


@pytest.mark.parametrize(
    "actions, message",
    [
        (np.zeros((4, 2)), r"actions must be ints, one per agent of each copy \(shape \(4, 2\)\); got float64 values"),
        (np.zeros((4, 2), bool), "got bool values"),
        ("north", "got <U5 values"),
        (np.zeros((4, 3), np.int64), r"must have shape \(num_envs, n_agents\) = \(4, 2\).*got shape \(4, 3\)"),
        (np.zeros(4, np.int64), r"got shape \(4,\)"),
        ([[0, 0], [0, 0], [0, 6], [0, 0]], r"action 6 for agent 'agent_1' in env 2 is not in Discrete\(6\)"),
        (np.array([[0, 0], [0, 0], [0, 0], [-1, 0]]), r"action -1 for agent 'agent_0' in env 3 .* an int in 0..5"),
        ([[0, 0], [0]], "no array"),
    ],
)
def test_bad_actions_raise_value_errors_naming_the_copy_and_agent(actions, message):
    vec = troupe_envs.make_vec(TASK, 4, seed=0)
    vec.reset()
    state = vec.state()
    with pytest.raises(ValueError, match=message):
        vec.step(actions)
    np.testing.assert_array_equal(vec.state(), state)  # a rejected step changes nothing
    vec.step([[0, 0]] * 4)  # nested lists of ints are fine


def test_stepping_or_reading_before_reset_raises():
    vec = troupe_envs.make_vec(TASK, 2)
    for call in (lambda: vec.step(np.zeros((2, 2), np.int64)), vec.state, vec.action_masks):
        with pytest.raises(RuntimeError, match="reset"):
            call()


@pytest.mark.parametrize("mode", ["rgb_array", "ansi"])
def test_render_draws_the_chosen_copy_as_the_single_env(mode):
    vec = troupe_envs.make_vec(TASK, 3, seed=8, render_mode=mode)
    vec.reset()
    single = troupe_envs.make(TASK, render_mode=mode)
    single.reset(seed=10)
    np.testing.assert_array_equal(vec.render(2), single.render())
    assert not np.array_equal(vec.render(0), single.render())
    for bad in (3, -1, 1.0, True):
        with pytest.raises(ValueError, match=r"index must be an int in 0..2"):
            vec.render(bad)


def test_render_without_a_mode_warns_and_human_shows_a_window():
    vec = troupe_envs.make_vec(TASK, 2, seed=0)
    vec.reset()
    with pytest.warns(UserWarning, match="render_mode"):
        assert vec.render() is None
    pytest.importorskip("pygame", reason="the render extra is installed by the test extra")
    human = troupe_envs.make_vec(TASK, 2, seed=0, render_mode="human")
    human.reset()
    assert human.render(1) is None
    human.close()
    with pytest.raises(ValueError, match="render_mode 'window'"):
        troupe_envs.make_vec(TASK, 2, render_mode="window")


def test_repr_names_the_task_the_copies_and_the_changed_parameters():
    vec = troupe_envs.make_vec(TASK, 16, max_cycles=9)
    assert repr(vec) == "<LBFVectorEnv lbf/2s-8x8-2p-3f-v0 x 16: sight=2, max_cycles=9>"


def test_a_pickled_vector_env_continues_identically():
    vec = troupe_envs.make_vec(TASK, 4, seed=2, max_cycles=6, render_mode="rgb_array")
    _, infos = vec.reset()
    rng = np.random.default_rng(0)
    for _ in range(8):
        _, _, _, _, infos = vec.step(legal(infos, rng))
    clone = pickle.loads(pickle.dumps(vec))
    for _ in range(20):  # auto-resets included: the copies' generators travel too
        actions = legal(infos, rng)
        a, b = vec.step(actions), clone.step(actions)
        infos = a[4]
        for x, y in zip(a[:4], b[:4]):
            np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(vec.render(1), clone.render(1))


def test_make_vec_checks_its_arguments_and_refuses_tasks_without_a_vector_env(monkeypatch):
    families = ("lbf", "matrix", "mpe", "rware", "smaclite")
    assert all(troupe_envs.spec(t).vectorised for f in families for t in troupe_envs.tasks(f))

    def plain(render_mode=None, task_id=None, **params):  # a user's own task: a plain PettingZoo factory
        return troupe_envs.make(TASK, render_mode=render_mode, **params)

    spec = registry.TaskSpec("mine/plain-v0", plain, MappingProxyType({}), (), "")
    monkeypatch.setitem(registry._REGISTRY, spec.id, spec)  # only for this test: other tests list every task
    assert troupe_envs.make("mine/plain-v0").possible_agents == troupe_envs.make(TASK).possible_agents
    with pytest.raises(NotImplementedError) as err:
        troupe_envs.make_vec("mine/plain-v0", 4)
    message = str(err.value)
    assert "'mine/plain-v0' has no vector env: the mine family is not vectorised yet" in message
    assert "Vectorised families: lbf, matrix, mpe, rware, smaclite" in message
    assert "make('mine/plain-v0') builds the single env" in message
    for bad, error in [(0, ValueError), (-3, ValueError), (2.0, TypeError), (True, TypeError), ("4", TypeError)]:
        with pytest.raises(error, match="num_envs must be an int >= 1"):
            troupe_envs.make_vec(TASK, bad)
    with pytest.raises(TypeError, match="seed must be an int or None"):
        troupe_envs.make_vec(TASK, 2, seed=1.5)
    with pytest.raises(ValueError, match=r"seed must be an int \(copy i gets seed \+ i\), a sequence of 2"):
        troupe_envs.make_vec(TASK, 2).reset(seed=[1, 2, 3])
    with pytest.raises(troupe_envs.UnknownTaskError, match="Did you mean"):
        troupe_envs.make_vec("lbf/8x8-2p-3f-v9", 2)
    with pytest.raises(TypeError, match="unknown parameter 'sigth'"):
        troupe_envs.make_vec(TASK, 2, sigth=3)
    with pytest.raises(ValueError, match="lbf: sight must be an int >= 1"):
        troupe_envs.make_vec(TASK, 2, sight=0)
    assert troupe_envs.make_vec(TASK, 2, max_episode_steps=7).max_cycles == 7  # the originals' names too


def test_the_copies_generators_can_be_saved_and_restored():
    vec = troupe_envs.make_vec(TASK, 3, seed=1, max_cycles=5)
    _, infos = vec.reset()
    rng = np.random.default_rng(0)
    for _ in range(7):
        _, _, _, _, infos = vec.step(legal(infos, rng))
    saved = [g.bit_generator.state for g in vec.np_randoms]
    expected = vec.reset()[0]
    fresh = troupe_envs.make_vec(TASK, 3, max_cycles=5)
    fresh.np_randoms = [np.random.default_rng() for _ in range(3)]
    for g, state in zip(fresh.np_randoms, saved):
        g.bit_generator.state = state
    np.testing.assert_array_equal(fresh.reset()[0], expected)
