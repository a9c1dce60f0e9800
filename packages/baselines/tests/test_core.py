"""The shared core: env adapter, buffer, networks, selection, save/load, determinism."""

import zipfile

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from pettingzoo import ParallelEnv

import troupe_envs
from troupe_baselines import IQL, QMIX, VDN, ModelFileError, MultiAgentEnvAdapter
from troupe_baselines.common.buffers import EpisodeReplayBuffer
from troupe_baselines.qmix import QMixer


def small_lbf():
    return troupe_envs.make("lbf/8x8-2p-3f-v0", field_size=5, max_num_food=2, max_cycles=25)


class ToyEnv(ParallelEnv):
    """A third-party env: two agents with different spaces, a dict observation with a mask, one leaves early."""

    metadata = {"name": "toy_v0"}  # noqa: RUF012 - PettingZoo's convention

    def __init__(self, max_cycles=6):
        self.possible_agents = ["a", "b"]
        self.max_cycles = max_cycles
        self._obs = {
            "a": spaces.Dict({"observation": spaces.Box(0, 1, (3,)), "action_mask": spaces.MultiBinary(4)}),
            "b": spaces.Box(0, 1, (2,)),
        }
        self._act = {"a": spaces.Discrete(4), "b": spaces.Discrete(2)}

    def observation_space(self, agent):
        return self._obs[agent]

    def action_space(self, agent):
        return self._act[agent]

    def _observe(self):
        out = {}
        if "a" in self.agents:
            out["a"] = {
                "observation": np.full(3, self.t / 10, np.float32),
                "action_mask": np.array([0, 1, 1, 0], np.int8),
            }
        if "b" in self.agents:
            out["b"] = np.full(2, 0.5, np.float32)
        return out

    def reset(self, seed=None, options=None):
        self.agents = self.possible_agents[:]
        self.t = 0
        return self._observe(), {a: {} for a in self.agents}

    def step(self, actions):
        assert set(actions) == set(self.agents), actions
        if "a" in actions:
            assert actions["a"] in (1, 2), "a masked action was taken"
        self.t += 1
        rewards = {a: float(actions[a] == 1) for a in self.agents}
        leave_b = self.t == 2
        done = self.t >= self.max_cycles
        terms = {a: (a == "b" and leave_b) for a in self.agents}
        truncs = {a: done for a in self.agents}
        obs = self._observe()
        infos = {a: {} for a in self.agents}
        self.agents = [a for a in self.agents if not (terms[a] or truncs[a])]
        return obs, rewards, terms, truncs, infos


# ---------------------------------------------------------------- adapter
def test_adapter_pads_observations_and_actions_and_masks():
    adapter = MultiAgentEnvAdapter(ToyEnv())
    assert (adapter.obs_dim, adapter.n_actions, adapter.state_dim, adapter.episode_limit) == (3, 4, 6, 6)
    obs, state, avail = adapter.reset()
    np.testing.assert_array_equal(avail[0], [[0, 1, 1, 0], [1, 1, 0, 0]])  # b's padded actions are masked
    np.testing.assert_array_equal(obs[0, 1], [0.5, 0.5, 0.0])
    np.testing.assert_array_equal(state[0], obs[0].reshape(-1))
    for t in range(6):
        step = adapter.step(np.array([[1, 1]]))
        if t >= 2:  # b has left: zeros, and only the no-op
            np.testing.assert_array_equal(step.obs[0, 1], 0)
            np.testing.assert_array_equal(step.avail[0, 1], [1, 0, 0, 0])
    assert step.truncated[0] and not step.terminated[0]
    obs, _state, avail = adapter.reset(copies=np.array([0]))  # the next episode: b is back
    np.testing.assert_array_equal(obs[0, 1], [0.5, 0.5, 0.0])
    np.testing.assert_array_equal(avail[0], [[0, 1, 1, 0], [1, 1, 0, 0]])


def test_adapter_uses_state_and_keeps_each_agents_reward():
    adapter = MultiAgentEnvAdapter(troupe_envs.make("mpe/adversary-v0"))
    assert adapter.obs_dim == 10 and adapter.state_dim == 28 and adapter.episode_limit == 25
    _obs, state, _ = adapter.reset([0])
    env = adapter.envs[0]
    np.testing.assert_array_equal(state[0], env.state())
    twin = troupe_envs.make("mpe/adversary-v0")
    twin.reset(seed=0)
    _, rewards, *_ = twin.step(dict.fromkeys(twin.agents, 0))
    reward = adapter.step(np.zeros((1, 3), int)).reward
    assert reward.shape == (1, 3)
    np.testing.assert_allclose(reward[0], [rewards[a] for a in adapter.agents], rtol=1e-6)
    assert reward[0, 0] != reward[0, 1]  # general-sum: the adversary is rewarded differently


def test_adapter_rejects_continuous_actions_and_unknown_limits():
    with pytest.raises(ValueError, match="need Discrete actions"):
        MultiAgentEnvAdapter(troupe_envs.make("mpe/spread-v0", continuous_actions=True))
    env = ToyEnv()
    del env.max_cycles
    with pytest.raises(ValueError, match="episode_limit"):
        MultiAgentEnvAdapter(env)


# ----------------------------------------------------------------- buffer
def test_buffer_stores_small_integers_compactly_and_switches_when_needed():
    buf = EpisodeReplayBuffer(4, 3, 2, 2, 4, 3)
    obs = np.array([[[1, -1], [2, 3]]] * 4, np.float32)
    args = (np.zeros((4, 4)), np.ones((4, 2, 3), bool), np.zeros((3, 2), int), np.ones((3, 2)), np.zeros(3, bool))
    buf.add(obs, *args)
    assert buf.obs.dtype == np.int8
    buf.add(obs + 0.5, *args)  # not integers any more: stored as float32, the old episode intact
    assert buf.obs.dtype == np.float32
    np.testing.assert_array_equal(buf.obs[0, :4], obs)
    np.testing.assert_array_equal(buf.obs[1, :4], obs + 0.5)
    sample = buf.sample(2, np.random.default_rng(0))
    assert sample.obs.shape == (2, 4, 2, 2) and sample.filled.all()


def test_buffer_holds_the_rows_it_needs_doubling_up_to_its_capacity():
    # MADDPG's 50,000 episodes of a SMAC-lite 3s5z-sized episode: 29 GiB as float32 if held at once
    big = EpisodeReplayBuffer(50_000, 150, 8, 128, 200, 14)
    assert big.rows == 64 and big.nbytes < 2**30
    buf = EpisodeReplayBuffer(100, 3, 2, 2, 4, 3)
    args = (np.zeros((4, 4)), np.ones((4, 2, 3), bool), np.zeros((3, 2), int), np.ones((3, 2)), np.zeros(3, bool))
    for k in range(130):
        buf.add(np.full((4, 2, 2), k + 0.5, np.float32), *args)
        assert buf.rows == (64 if k < 64 else 100) and buf.size == min(k + 1, 100)
    # the ring wrapped: slots 0-29 hold episodes 100-129, the rest 30-99; ids and contents moved with the growth
    assert buf.episode_ids.tolist() == list(range(100, 130)) + list(range(30, 100))
    np.testing.assert_array_equal(buf.obs[:, 0, 0, 0], np.array(buf.episode_ids, np.float32) + 0.5)


def test_buffer_memory_for_lbf():
    model = VDN(small_lbf(), seed=0, buffer_size=50)
    model.learn(600)
    assert model.buffer.obs.dtype == np.int8
    assert model.buffer.bytes_per_episode() <= 0.25 * model.buffer.float32_bytes_per_episode()


# ---------------------------------------------------------------- networks
def test_qmix_mixer_is_monotonic_in_every_agent_q():
    th.manual_seed(0)
    mixer = QMixer(3, 5)
    qs = th.randn(64, 3, requires_grad=True)
    q_tot = mixer(qs, th.randn(64, 5)).sum()
    (grad,) = th.autograd.grad(q_tot, qs)
    assert (grad >= 0).all()


def test_selection_never_picks_masked_actions():
    model = VDN(small_lbf(), seed=0)
    rng = np.random.default_rng(1)
    for _ in range(200):
        avail = rng.random((3, 2, 6)) < 0.4
        avail[..., 0] = rng.random((3, 2)) < 0.5
        avail[~avail.any(-1), 3] = True
        q = rng.normal(size=(3, 2, 6))
        for eps in (0.0, 0.5, 1.0):
            chosen = model._select(q, avail, eps)
            assert np.take_along_axis(avail, chosen[..., None], -1).all()


def test_training_on_a_third_party_env_respects_its_masks():
    model = QMIX(ToyEnv(), seed=0, batch_size=4, buffer_size=20)
    model.learn(300)  # ToyEnv asserts that no masked action is taken
    actions, _ = model.predict(
        {"a": {"observation": np.zeros(3), "action_mask": np.array([0, 0, 1, 0])}, "b": np.zeros(2)}
    )
    assert actions["a"] == 2 and actions["b"] in (0, 1)


# ----------------------------------------------------------- save and load
@pytest.mark.parametrize("cls", [IQL, VDN, QMIX])
def test_save_load_round_trip(cls, tmp_path):
    env = small_lbf()
    model = cls(env, seed=0, batch_size=8, buffer_size=50)
    model.learn(800)
    path = model.save(tmp_path / "model")
    assert path.suffix == ".zip"
    with zipfile.ZipFile(path) as archive:
        assert sorted(archive.namelist()) == ["metadata.json", "optimizer.pt", "parameters.safetensors"]
    loaded = cls.load(path, env=small_lbf())
    for name, state in model.get_parameters().items():
        for k, v in state.items():
            assert th.equal(v, loaded.get_parameters()[name][k])
    assert loaded.num_timesteps == model.num_timesteps and loaded.config == model.config
    obs, infos = env.reset(seed=3)
    masks = {a: i["action_mask"] for a, i in infos.items()}
    assert model.predict(obs, action_masks=masks)[0] == loaded.predict(obs, action_masks=masks)[0]
    no_env = cls.load(path)  # predicting needs no env
    assert no_env.predict(obs, action_masks=masks)[0] == model.predict(obs, action_masks=masks)[0]


def test_damaged_and_mismatched_files_are_explained(tmp_path):
    model = VDN(small_lbf(), seed=0)
    path = model.save(tmp_path / "vdn.zip")
    with pytest.raises(ModelFileError, match="holds a 'vdn' model, not 'qmix'"):
        QMIX.load(path)
    with pytest.raises(ModelFileError, match="trained on agents/obs/actions/state"):
        VDN.load(path, env=troupe_envs.make("lbf/8x8-3p-1f-coop-v0"))
    broken = tmp_path / "broken.zip"
    broken.write_bytes(path.read_bytes()[:200])
    with pytest.raises(ModelFileError, match="not a zip file"):
        VDN.load(broken)
    with pytest.raises(ModelFileError, match="does not exist"):
        VDN.load(tmp_path / "missing.zip")
    with pytest.raises(TypeError, match=r"VDN has no hyperparameter 'learning_rat' \(did you mean 'learning_rate'\?\)"):
        VDN(small_lbf(), learning_rat=1e-3)


@pytest.mark.parametrize(
    ("name", "value"),
    [("use_rnn", "False"), ("use_rnn", 0), ("batch_size", 8.5), ("batch_size", True), ("learning_rate", "1e-3")],
)
def test_hyperparameters_of_the_wrong_type_are_refused(name, value):
    with pytest.raises(TypeError, match=rf"Config\.{name} must be"):
        VDN(small_lbf(), **{name: value})


def test_hyperparameters_of_the_right_type_pass():
    model = VDN(small_lbf(), use_rnn=False, batch_size=np.int64(8), learning_rate=1, target_update_interval=0.01)
    assert model.config.batch_size == 8 and model.config.learning_rate == 1


def test_train_every_spaces_the_updates():
    def updates(train_every):
        model = VDN(small_lbf(), seed=0, batch_size=4, buffer_size=50, train_every=train_every)
        model.learn(40 * 25)  # 40 episodes of at most 25 steps
        return model.n_episodes, model.n_updates

    episodes, every_one = updates(1)
    assert every_one == episodes - 3  # one per episode once 4 are stored
    episodes, every_five = updates(5)
    assert every_five == len([k for k in range(4, episodes + 1) if k % 5 == 0])
    with pytest.raises(ValueError, match="train_every must be an integer >= 1"):
        VDN(small_lbf(), train_every=0)


# ------------------------------------------------------------ determinism
def test_same_seed_same_training():
    def run(seed):
        model = QMIX(small_lbf(), seed=seed, batch_size=8, buffer_size=100)
        model.learn(1500)
        return list(model.ep_returns), model.get_parameters()["mixer"]

    a_returns, a_params = run(4)
    b_returns, b_params = run(4)
    c_returns, _ = run(5)
    assert a_returns == b_returns and a_returns != c_returns
    for k in a_params:
        assert th.equal(a_params[k], b_params[k])


# ---------------------------------------------------------------- resuming
def test_resumed_training_continues_exactly(tmp_path):
    from troupe_baselines.common.callbacks import CheckpointCallback

    def fresh():
        return QMIX(small_lbf(), seed=3, batch_size=8, buffer_size=100)

    straight = fresh()
    straight.learn(3000)
    first = fresh()
    first.learn(1500, callback=CheckpointCallback(10**9, tmp_path))  # saves last.zip when training ends
    resumed = QMIX.load_checkpoint(tmp_path / "last.zip", env=small_lbf())
    assert resumed.num_timesteps == first.num_timesteps
    resumed.learn(3000 - resumed.num_timesteps, reset_num_timesteps=False)
    assert resumed.num_timesteps == straight.num_timesteps
    for name, state in straight.get_parameters().items():
        for k, v in state.items():
            assert th.equal(v, resumed.get_parameters()[name][k]), (name, k)
    assert list(resumed.ep_returns)[-5:] == list(straight.ep_returns)[-5:]
    with pytest.raises(ModelFileError, match="not a resumable checkpoint"):
        QMIX.load_checkpoint(first.save(tmp_path / "plain.zip"), env=small_lbf())


def test_eval_callback_writes_sb3_evaluations(tmp_path):
    from troupe_baselines.common.callbacks import EvalCallback

    model = VDN(small_lbf(), seed=0, batch_size=8)
    callback = EvalCallback(
        small_lbf(), eval_freq=500, n_eval_episodes=3, log_path=tmp_path, best_model_save_path=tmp_path
    )
    model.learn(1600, callback=callback)
    with np.load(tmp_path / "evaluations.npz") as data:
        assert data["results"].shape == (4, 3)  # at 0 and after 500, 1000, 1500 steps
        assert data["timesteps"][0] == 0
    assert (tmp_path / "best_model.zip").exists()


@pytest.mark.parametrize("share, agent_id", [(True, True), (True, False), (False, False)])
@pytest.mark.parametrize("use_rnn", [True, False])
def test_whole_episode_unroll_equals_stepping(share, agent_id, use_rnn):
    from troupe_baselines.common.networks import AgentNetwork

    th.manual_seed(0)
    net = AgentNetwork(5, 4, 3, 16, use_rnn=use_rnn, share_parameters=share, add_agent_id=agent_id)
    obs = th.randn(2, 7, 3, 5)
    hidden, steps = None, []
    for t in range(7):
        q, hidden = net(obs[:, t], hidden)
        steps.append(q)
    th.testing.assert_close(net.forward_sequence(obs), th.stack(steps, dim=1))
    # acting runs the same maths in numpy: the same values, step after step
    hidden, acted = None, []
    for t in range(7):
        q, hidden = net.act(obs[:, t].numpy(), hidden)
        acted.append(q)
    np.testing.assert_allclose(np.stack(acted, axis=1), th.stack(steps, dim=1).detach().numpy(), rtol=1e-5, atol=1e-6)
    # parameters changed in place (an optimiser step) or loaded: acting sees the new values
    with th.no_grad():
        for p in net.parameters():
            p.mul_(0.5)
    np.testing.assert_allclose(net.act(obs[:, 0].numpy())[0], net(obs[:, 0])[0].detach().numpy(), rtol=1e-5, atol=1e-6)
    net.load_state_dict(AgentNetwork(5, 4, 3, 16, use_rnn, share, agent_id).state_dict())
    np.testing.assert_allclose(net.act(obs[:, 0].numpy())[0], net(obs[:, 0])[0].detach().numpy(), rtol=1e-5, atol=1e-6)


def test_importing_troupe_baselines_does_not_import_troupe_envs():
    import subprocess
    import sys

    code = "import sys, troupe_baselines, troupe_baselines.cli; print('troupe_envs' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_evaluations_repeat_under_a_seed(tmp_path):
    from troupe_baselines.common.callbacks import EvalCallback

    def run():
        model = VDN(small_lbf(), seed=2, batch_size=8)
        callback = EvalCallback(small_lbf(), eval_freq=500, n_eval_episodes=4)
        model.learn(1200, callback=callback)
        return callback.results

    assert run() == run()


def test_several_envs_collect_together():
    model = VDN(small_lbf, n_envs=3, seed=0, batch_size=8)  # a factory: one env per collector
    model.learn(1000)
    assert model.env.n_envs == 3 and model.n_episodes % 3 == 0
    assert model.buffer.size == model.n_episodes


def test_training_on_smaclite_reports_win_rates_and_smacs_return():
    make = lambda: troupe_envs.make("smaclite/3m-v0")  # noqa: E731
    model = QMIX(make(), seed=0, batch_size=4, reward_scalarisation="mean")
    assert (model.env.obs_dim, model.env.state_dim, model.env.n_actions) == (30, 48, 9)
    model.learn(300)
    result = model.evaluate(make(), n_episodes=3, seed=0)
    assert 0.0 <= result["win_rate"] <= 1.0
    # every agent gets SMAC's team reward: the mean over agents is SMAC's return (at most 20)
    assert all(0.0 <= r <= 20.0 + 1e-6 for r in result["returns"])
    summed = QMIX(make(), seed=0, batch_size=4).evaluate(make(), n_episodes=3, seed=0)["returns"]
    fresh = QMIX(make(), seed=0, batch_size=4, reward_scalarisation="mean").evaluate(make(), n_episodes=3, seed=0)
    np.testing.assert_allclose(summed, 3 * np.array(fresh["returns"]), rtol=1e-5)
    with pytest.raises(ValueError, match="'sum' or 'mean'"):
        QMIX(make(), reward_scalarisation="max")


def test_iql_learns_individual_rewards_and_the_mixers_refuse_them():
    model = IQL(troupe_envs.make("mpe/adversary-v0"), common_reward=False, seed=0, batch_size=4)
    model.learn(300)
    assert model.n_updates > 0
    for cls in (VDN, QMIX):  # the mixers learn the team reward: they have no such hyperparameter
        with pytest.raises(TypeError, match=f"{cls.__name__} has no hyperparameter 'common_reward'"):
            cls(troupe_envs.make("mpe/adversary-v0"), common_reward=False)


def test_sb3_logger_outputs_and_stopping_on_a_reward_threshold(tmp_path):
    import json as jsonlib

    from stable_baselines3.common.callbacks import StopTrainingOnRewardThreshold
    from stable_baselines3.common.logger import configure

    from troupe_baselines.common.callbacks import EvalCallback

    model = VDN(small_lbf(), seed=0, batch_size=8)
    model.set_logger(configure(str(tmp_path), ["csv", "json"]))
    stop = StopTrainingOnRewardThreshold(reward_threshold=-1.0)  # any evaluation beats it
    evaluation = EvalCallback(small_lbf(), eval_freq=500, n_eval_episodes=2, callback_on_new_best=stop)
    model.learn(50_000, callback=evaluation, log_interval=1)
    assert model.num_timesteps < 2_000  # stopped at the first evaluation after the start
    header = (tmp_path / "progress.csv").read_text().splitlines()[0].split(",")
    assert {"time/fps", "time/total_timesteps", "rollout/ep_rew_mean", "eval/mean_reward"} <= set(header)
    rows = [jsonlib.loads(line) for line in (tmp_path / "progress.json").read_text().splitlines()]
    assert rows and all(r["time/fps"] > 0 for r in rows if "time/fps" in r)


@pytest.mark.parametrize("n_threads", [1, 2])
def test_learn_and_evaluate_run_torch_and_blas_on_n_threads_and_restore_them(n_threads):
    from stable_baselines3.common.callbacks import BaseCallback
    from threadpoolctl import threadpool_info, threadpool_limits

    def threads():
        blas = {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}
        return blas, th.get_num_threads()

    class Probe(BaseCallback):
        seen: set = set()  # noqa: RUF012

        def _on_step(self):
            blas, torch_threads = threads()
            Probe.seen |= {(b, torch_threads) for b in blas}
            return True

    before = th.get_num_threads()
    th.set_num_threads(3)
    try:
        with threadpool_limits(limits=3, user_api="blas"):
            model = VDN(small_lbf(), seed=0, batch_size=4, n_threads=n_threads)
            model.learn(100, callback=Probe())
            assert Probe.seen == {(n_threads, n_threads)}  # one by default: a busy second core stalls every step
            assert threads() == ({3}, 3)  # restored afterwards
            model.evaluate(small_lbf(), 1)
            assert threads() == ({3}, 3)
    finally:
        th.set_num_threads(before)
    with pytest.raises(ValueError, match="n_threads"):
        VDN(small_lbf(), n_threads=0)


def test_progress_bar_stays_within_its_total_and_tables_print_above_it(monkeypatch):
    import io

    terminal = io.StringIO()  # stdout and stderr on one terminal, as a user sees them
    monkeypatch.setattr("sys.stdout", terminal)
    monkeypatch.setattr("sys.stderr", terminal)
    model = VDN(small_lbf(), seed=0, batch_size=4, verbose=1)
    model.learn(130, progress_bar=True, log_interval=1)  # episodes of up to 50 steps overshoot 130
    assert model.num_timesteps > 130

    def shown(line: str) -> str:  # what a terminal shows of a line that carriage returns overwrite
        visible = ""
        for part in line.split("\r"):
            visible = part + visible[len(part) :]
        return visible.rstrip()

    lines = [shown(line) for line in terminal.getvalue().split("\n")]
    bar_lines = [line for line in lines if line.startswith("vdn:")]
    assert bar_lines and "130/130" in bar_lines[-1] and f"{model.num_timesteps}step" not in terminal.getvalue()
    table_lines = [line for line in lines if "-----" in line or "|    " in line]
    assert table_lines and all(line[0] in "|-" for line in table_lines), lines  # no bar mixed into a table line


def test_python_api_refuses_nonsense_counts_and_a_mismatched_evaluation_env(tmp_path):
    from troupe_baselines.common.callbacks import CheckpointCallback, EvalCallback

    model = VDN(small_lbf(), seed=0, batch_size=4)
    with pytest.raises(ValueError, match="total_timesteps must be an integer >= 0, got -100"):
        model.learn(-100)
    with pytest.raises(TypeError, match="total_timesteps"):
        model.learn(2.5)
    with pytest.raises(ValueError, match="n_episodes must be an integer >= 1, got 0"):
        model.evaluate(small_lbf(), n_episodes=0)
    with pytest.raises(ValueError, match="the evaluation env: was trained on"):
        model.evaluate(troupe_envs.make("lbf/8x8-2p-3f-v0"), n_episodes=1)  # other observation sizes
    with pytest.raises(ValueError, match="n_eval_episodes must be an integer >= 1, got 0"):
        EvalCallback(small_lbf(), n_eval_episodes=0)
    with pytest.raises(ValueError, match="eval_freq"):
        EvalCallback(small_lbf(), eval_freq=-5)
    with pytest.raises(ValueError, match="save_freq"):
        CheckpointCallback(-1, tmp_path)


def test_a_model_file_with_refused_hyperparameters_is_a_model_file_error(tmp_path):
    path = VDN(small_lbf(), seed=0, batch_size=4).save(tmp_path / "vdn.zip")
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    import json as jsonlib

    metadata = jsonlib.loads(members["metadata.json"])
    metadata["hyperparameters"]["gamma"] = 2.0  # as an edited or foreign file might hold
    members["metadata.json"] = jsonlib.dumps(metadata).encode()
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    with pytest.raises(ModelFileError, match=r"refuses.*gamma"):
        VDN.load(path)


def test_predict_acts_as_evaluations_do_with_evaluation_true():
    env = small_lbf()
    obs, infos = env.reset(seed=3)
    masks = {a: i["action_mask"] for a, i in infos.items()}
    model = QMIX(small_lbf(), seed=0, batch_size=4, evaluation_epsilon=1.0)  # evaluations act at random
    greedy = {tuple(model.predict(obs, action_masks=masks)[0].values()) for _ in range(30)}
    assert len(greedy) == 1  # deterministic=True: SB3's meaning, the greedy action
    evaluated = {tuple(model.predict(obs, action_masks=masks, evaluation=True)[0].values()) for _ in range(30)}
    assert len(evaluated) > 1  # evaluation_epsilon 1: as model.evaluate acts
    model = QMIX(small_lbf(), seed=0, batch_size=4, evaluation_epsilon=0.0)
    assert {tuple(model.predict(obs, action_masks=masks, evaluation=True)[0].values()) for _ in range(30)} == greedy


def test_two_models_in_one_process_do_not_disturb_each_other():
    from troupe_baselines import COMA, MADDPG

    def make(cls, seed, **hyper):
        return cls([small_lbf] * hyper.get("n_envs", 1), seed=seed, **hyper)

    for cls, hyper in ((MADDPG, {"batch_size": 4}), (COMA, {"n_envs": 2})):  # both draw torch random numbers
        alone = make(cls, 5, **hyper).learn(300).get_parameters()
        th.manual_seed(123)
        before = th.get_rng_state()
        b = make(cls, 5, **hyper)
        make(MADDPG, 9, batch_size=4).learn(300)  # another model trains between B's construction and training
        after = b.learn(300).get_parameters()
        assert th.equal(th.get_rng_state(), before)  # torch's global generator is not the models'
        for name, state in alone.items():
            for key, tensor in state.items():
                assert th.equal(tensor, after[name][key]), (cls.__name__, name, key)
