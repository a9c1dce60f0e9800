"""The repeated matrix games: payoffs, episodes, returns, PettingZoo's tests and the vector form."""

import numpy as np
import pytest
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, parallel_seed_test, render_test, state_test
from vector_equivalence import assert_plays_like_single_envs

import troupe_envs
from troupe_envs import matrix_v0

TASKS = ["matrix/climbing-v0", *(f"matrix/penalty-{k}-v0" for k in (0, 25, 50, 75, 100))]
CLIMBING = [[11, -30, 0], [-30, 7, 0], [0, 6, 5]]


def penalty(k):
    return [[k, 0, 10], [0, 2, 0], [10, 0, k]]


def test_the_paper_tasks_are_registered():
    assert troupe_envs.tasks("matrix") == TASKS
    assert all("paper-later" in troupe_envs.spec(t).tags for t in TASKS)


PAYOFFS = [(TASKS[0], CLIMBING)] + [(t, penalty(-k)) for t, k in zip(TASKS[1:], (0, 25, 50, 75, 100))]


@pytest.mark.parametrize("task_id, payoff", PAYOFFS)
def test_both_agents_receive_the_payoff_of_the_joint_action(task_id, payoff):
    env = troupe_envs.make(task_id)
    obs, infos = env.reset(seed=0)
    for a in range(3):
        for b in range(3):
            obs, rewards, _, _, infos = env.step({"agent_0": a, "agent_1": b})
            assert rewards == {"agent_0": payoff[a][b], "agent_1": payoff[a][b]}
            assert all(np.array_equal(o, [0, 0]) for o in obs.values())  # the observation never changes
            assert all(m.tolist() == [1, 1, 1] for m in (i["action_mask"] for i in infos.values()))
    np.testing.assert_array_equal(env.state(), np.zeros(4))


def test_an_episode_is_truncated_after_25_steps():
    env = troupe_envs.make("matrix/climbing-v0")
    env.reset(seed=0)
    for t in range(25):
        _, _, terminations, truncations, _ = env.step({"agent_0": 0, "agent_1": 0})
        assert not any(terminations.values()) and all(truncations.values()) == (t == 24)
    assert env.agents == []
    assert troupe_envs.make("matrix/climbing-v0", max_cycles=5).max_cycles == 5


@pytest.mark.parametrize(
    "task_id, optimal, random_mean",
    [
        ("matrix/climbing-v0", 275, -31 / 9 * 25),
        ("matrix/penalty-0-v0", 250, 22 / 9 * 25),
        ("matrix/penalty-25-v0", 250, -28 / 9 * 25),
        ("matrix/penalty-50-v0", 250, -78 / 9 * 25),
        ("matrix/penalty-75-v0", 250, -128 / 9 * 25),
        ("matrix/penalty-100-v0", 250, -178 / 9 * 25),
    ],
)
def test_optimal_and_random_returns(task_id, optimal, random_mean):
    """The README's table: each agent's episode return under the best joint action and under uniform play."""
    payoff = troupe_envs.make(task_id).config.payoff
    assert payoff.max() * 25 == optimal and payoff.mean() * 25 == pytest.approx(random_mean)
    vec = troupe_envs.make_vec(task_id, 4000, seed=0)
    vec.reset()
    best = np.unravel_index(payoff.argmax(), payoff.shape)
    rng = np.random.default_rng(0)
    greedy, uniform = np.zeros(4000), np.zeros(4000)
    for _ in range(25):
        greedy += vec.step(np.broadcast_to(best, (4000, 2)))[1][:, 0]
    for _ in range(25):
        uniform += vec.step(rng.integers(0, 3, (4000, 2)))[1][:, 0]
    assert (greedy == optimal).all()
    assert uniform.mean() == pytest.approx(random_mean, abs=4 * uniform.std() / np.sqrt(4000))


def test_bad_parameters_are_explained():
    with pytest.raises(ValueError, match="penalty applies to the penalty game"):
        matrix_v0.parallel_env(game="climbing", penalty=25)
    with pytest.raises(ValueError, match=r"matrix: game must be 'climbing' or 'penalty', got 'stag'"):
        matrix_v0.parallel_env(game="stag")
    with pytest.raises(ValueError, match=r"matrix: penalty must be a finite number >= 0 \(k = -penalty"):
        matrix_v0.parallel_env(game="penalty", penalty=-25)
    with pytest.raises(ValueError, match=r"action 3 for agent 'agent_1' is not in Discrete\(3\)"):
        env = troupe_envs.make("matrix/climbing-v0")
        env.reset(seed=0)
        env.step({"agent_0": 0, "agent_1": 3})


@pytest.mark.parametrize("task_id", [TASKS[0], TASKS[-1]])
def test_pettingzoo_tests(task_id):
    parallel_api_test(troupe_envs.make(task_id), num_cycles=60)
    parallel_seed_test(lambda: troupe_envs.make(task_id), num_cycles=60)
    api_test(troupe_envs.make_aec(task_id), num_cycles=60)
    render_test(lambda render_mode=None: troupe_envs.make_aec(task_id, render_mode=render_mode))
    state_test(troupe_envs.make_aec(task_id), troupe_envs.make(task_id))


def test_max_cycles():
    max_cycles_test(matrix_v0)


def test_rendering_marks_the_last_joint_action():
    env = troupe_envs.make("matrix/penalty-25-v0", render_mode="rgb_array")
    env.reset(seed=0)
    blank = env.render()
    env.step({"agent_0": 2, "agent_1": 0})
    frame = env.render()
    assert frame.shape == (181, 181, 3) and frame.dtype == np.uint8
    assert tuple(frame[2 * 60 + 5, 5]) == (52, 101, 164) and tuple(blank[2 * 60 + 5, 5]) != (52, 101, 164)
    text = troupe_envs.make("matrix/penalty-25-v0", render_mode="ansi")
    text.reset(seed=0)
    text.step({"agent_0": 2, "agent_1": 0})
    lines = text.render().splitlines()
    assert lines == ["step 1/25", "  -25      0     10 ", "    0      2      0 ", "  [10]     0    -25 "]


@pytest.mark.parametrize("task_id", [TASKS[0], TASKS[3]])
def test_the_vector_env_plays_like_single_envs(task_id):
    ended = assert_plays_like_single_envs(
        lambda n: troupe_envs.make_vec(task_id, n), lambda: troupe_envs.make(task_id), 3, 0, 60
    )
    assert ended == 3 * 2
