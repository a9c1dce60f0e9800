"""SB3VecEnv: every agent of every copy one SB3 env slot, checked against the troupe vector env it wraps.

SB3 has no checker for a ``VecEnv`` (``check_env`` takes a ``gym.Env``), so
the tests step the SB3 env and a twin vector env with the same seed and
actions and compare slot by slot: observations, masks, rewards, dones, the
terminal observation and the time-out flag that PPO bootstraps from, and
Monitor's episode infos; then PPO learns on a matrix game and MaskablePPO
never plays a masked action.
"""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnvWrapper

import troupe_envs
from troupe_baselines.sb3_vec_env import SB3VecEnv

CASES = {  # task, overrides: time-outs (LBF), wins and losses before the limit (SMAC-lite), padded agents (MPE)
    "lbf/8x8-2p-3f-v0": {"max_cycles": 8},
    "smaclite/3m-v0": {"max_cycles": 20},
    "mpe/speaker-listener-v0": {"max_cycles": 6},
}


def legal_random(masks: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One random legal action per row of ``masks [..., n_actions]``."""
    return (rng.random(masks.shape) * masks).argmax(-1)


@pytest.mark.parametrize("task", list(CASES))
def test_slots_are_the_vector_envs_agents(task: str) -> None:
    n, seed = 3, 11
    twin = troupe_envs.make_vec(task, n, seed=seed, **CASES[task])
    env = SB3VecEnv(troupe_envs.make_vec(task, n, **CASES[task]))
    agents = twin.n_agents
    ids = np.tile(np.eye(agents, dtype=np.float32), (n, 1)) if env.agent_id else np.zeros((n * agents, 0), np.float32)
    assert env.agent_id == (task == "mpe/speaker-listener-v0")  # on where the agents' spaces differ
    assert env.num_envs == n * agents and env.action_space.n == twin.agent_action_space.n

    def as_slots(batch: np.ndarray) -> np.ndarray:
        return np.concatenate([batch.reshape(n * agents, -1), ids], axis=1)

    assert env.seed(seed)[: agents + 1] == [seed] * agents + [seed + 1]
    obs, infos = twin.reset()
    assert np.array_equal(env.reset(), as_slots(obs))
    returns, lengths, ends = np.zeros((n, agents)), np.zeros(n, int), {"term": 0, "trunc": 0, "won": 0}
    rng = np.random.default_rng(0)
    for _ in range(60):
        masks = infos["action_mask"].astype(bool)
        assert np.array_equal(env.action_masks(), masks.reshape(n * agents, -1))
        actions = legal_random(masks, rng)
        obs, rewards, terms, truncs, infos = twin.step(actions)
        slot_obs, slot_rewards, dones, slot_infos = env.step(actions.reshape(-1))
        returns += rewards
        lengths += 1
        assert np.array_equal(slot_obs, as_slots(obs))  # already the next episode's first where one ended
        assert np.allclose(slot_rewards, rewards.reshape(-1))
        assert np.array_equal(dones, (terms | truncs).reshape(-1))
        final = as_slots(infos["final_obs"])
        for i, info in enumerate(slot_infos):
            e, j = divmod(i, agents)
            if not dones[i]:
                assert info == {}
                continue
            assert np.array_equal(info["terminal_observation"], final[i])
            assert info["TimeLimit.truncated"] == bool(truncs[e, j] and not terms[e, j])
            assert info["episode"]["l"] == lengths[e]
            assert info["episode"]["r"] == pytest.approx(returns[e, j], abs=1e-5)
            if "final_battle_won" in infos:
                assert info["is_success"] == bool(infos["final_battle_won"][e])
                ends["won"] += int(info["is_success"])
            ends["trunc" if info["TimeLimit.truncated"] else "term"] += 1
        ended = np.asarray(infos["_final"])
        returns[ended], lengths[ended] = 0, 0
    assert ends["trunc"] > 0  # every case times out within 60 steps
    if task == "smaclite/3m-v0":
        assert ends["term"] > 0  # and SMAC-lite battles also end before the limit


def test_a_list_of_pettingzoo_factories_steps_as_make_vec() -> None:
    task, small = "lbf/8x8-2p-3f-v0", {"field_size": 5, "max_num_food": 2, "max_cycles": 6}
    vec = SB3VecEnv(troupe_envs.make_vec(task, 2, **small))
    singles = SB3VecEnv([lambda: troupe_envs.make(task, **small)] * 2)  # copy i seeded seed + i, as make_vec's
    vec.seed(4)
    singles.seed(4)
    assert np.array_equal(vec.reset(), singles.reset())
    rng = np.random.default_rng(1)
    for _ in range(20):
        masks = vec.action_masks()
        assert np.array_equal(masks, singles.action_masks())
        actions = legal_random(masks, rng)
        a, b = vec.step(actions), singles.step(actions)
        for x, y in zip(a[:3], b[:3]):
            assert np.array_equal(x, y)
        for x, y in zip(a[3], b[3]):
            assert x.keys() == y.keys()
            if x:
                assert np.array_equal(x["terminal_observation"], y["terminal_observation"])
                assert x["episode"]["r"] == y["episode"]["r"] and x["episode"]["l"] == y["episode"]["l"]


def test_team_reward_is_the_copys_sum() -> None:
    task = "lbf/8x8-2p-3f-v0"
    twin = troupe_envs.make_vec(task, 4, seed=0)
    env = SB3VecEnv(troupe_envs.make_vec(task, 4, seed=0), reward="team")
    _, infos = twin.reset(seed=0)
    env.seed(0)
    env.reset()
    rng, total = np.random.default_rng(2), 0.0
    for _ in range(80):
        actions = legal_random(infos["action_mask"], rng)
        _, rewards, *_, infos = twin.step(actions)
        _, slot_rewards, _, _ = env.step(actions.reshape(-1))
        assert np.allclose(slot_rewards, np.repeat(rewards.sum(axis=1), 2))
        total += rewards.sum()
    assert total > 0  # some food was loaded, so the sum was tested on non-zero rewards


def test_masked_actions_raise_or_play_the_first_legal_one() -> None:
    task = "mpe/speaker-listener-v0"  # the speaker (slot 0) has 3 actions, padded to the listener's 5
    strict = SB3VecEnv(troupe_envs.make_vec(task, 1, seed=0))
    strict.reset()
    assert strict.action_masks()[0].tolist() == [True, True, True, False, False]
    with pytest.raises(ValueError, match=r"MaskablePPO.*masked_actions='first_legal'"):
        strict.step(np.array([4, 0]))
    lenient = SB3VecEnv(troupe_envs.make_vec(task, 1, seed=0), masked_actions="first_legal")
    played = SB3VecEnv(troupe_envs.make_vec(task, 1, seed=0))
    lenient.reset()
    played.reset()
    for _ in range(3):
        assert np.array_equal(lenient.step(np.array([4, 3]))[0], played.step(np.array([0, 3]))[0])


def test_bad_input_is_refused_with_the_fix() -> None:
    with pytest.raises(ValueError, match="reward must be 'own'"):
        SB3VecEnv(troupe_envs.make_vec("lbf/8x8-2p-3f-v0", 1), reward="sum")
    with pytest.raises(ValueError, match="masked_actions must be"):
        SB3VecEnv(troupe_envs.make_vec("lbf/8x8-2p-3f-v0", 1), masked_actions="stop")
    with pytest.raises(ValueError, match="need a Box"):
        SB3VecEnv(troupe_envs.make_vec("rware/tiny-2ag-v0", 1, observation_type="dict"))
    with pytest.raises(ValueError, match="need Discrete"):
        SB3VecEnv(troupe_envs.make_vec("mpe/spread-v0", 1, continuous_actions=True))
    env = SB3VecEnv(troupe_envs.make_vec("lbf/8x8-2p-3f-v0", 2))
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros(4, int))
    env.reset()
    with pytest.raises(ValueError, match="give 4 int actions"):
        env.step(np.zeros(3, int))
    with pytest.raises(ValueError, match="no reset options"):
        env.set_options({"x": 1})


def test_the_rest_of_the_vec_env_api() -> None:
    vec = troupe_envs.make_vec("lbf/8x8-2p-3f-v0", 2, seed=0, render_mode="rgb_array")
    env = SB3VecEnv(vec)
    env.reset()
    assert env.render_mode == "rgb_array" and env.get_attr("render_mode") == ["rgb_array"] * 4
    assert env.has_attr("action_masks") and not env.has_attr("no_such_thing")
    assert np.stack(env.env_method("action_masks", indices=[1, 3])).shape == (2, 6)
    assert env.env_method("state")[0].shape == vec.state().shape  # the vector env's method, once for all slots
    assert env.env_is_wrapped(Monitor) == [True] * 4 and env.env_is_wrapped(VecEnvWrapper) == [False] * 4
    env.set_attr("marker", 7)
    assert vec.marker == 7
    assert np.array_equal(env.render(), vec.render(0))
    assert len(env.get_images()) == 4
    assert repr(env).startswith("SB3VecEnv(2 copies x 2 agents = 4 slots")


class CountMaskedActions(VecEnvWrapper):
    """Counts the actions a learner plays that the env's masks forbid."""

    def __init__(self, venv: SB3VecEnv) -> None:
        super().__init__(venv)
        self.played = self.masked = 0

    def reset(self) -> np.ndarray:
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        masks = self.venv.action_masks()
        self.masked += int((~masks[np.arange(len(actions)), actions]).sum())
        self.played += len(actions)
        self.venv.step_async(actions)

    def step_wait(self):
        return self.venv.step_wait()


def test_maskable_ppo_never_plays_a_masked_action() -> None:
    sb3_contrib = pytest.importorskip("sb3_contrib")
    env = CountMaskedActions(SB3VecEnv(troupe_envs.make_vec("smaclite/3m-v0", 4)))
    model = sb3_contrib.MaskablePPO("MlpPolicy", env, n_steps=32, batch_size=128, n_epochs=2, seed=0)
    model.learn(1536)
    assert env.played >= 1536 and env.masked == 0
    assert len(model.ep_info_buffer) > 0 and len(model.ep_success_buffer) > 0  # Monitor's infos, battle_won


def test_ppo_learns_the_climbing_game() -> None:
    env = SB3VecEnv(troupe_envs.make_vec("matrix/climbing-v0", 8))
    evaluation = SB3VecEnv(troupe_envs.make_vec("matrix/climbing-v0", 4))
    model = PPO("MlpPolicy", env, n_steps=25, batch_size=100, n_epochs=4, learning_rate=3e-3, seed=0)

    def mean_return() -> float:  # sampling the policy: the untrained one plays about uniformly at random
        evaluation.seed(1)
        return evaluate_policy(model, evaluation, n_eval_episodes=16, deterministic=False, warn=False)[0]

    before = mean_return()
    model.learn(4000)
    after = mean_return()
    # uniformly random play returns -86 a 25-step episode on average; an agreed diagonal action pays 5 to 11 a step
    assert before < -40 and after > 40, (before, after)
