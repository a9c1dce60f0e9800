"""IA2C, Central-V, IPPO, MAPPO, COMA and MADDPG: targets, estimators, I/O, determinism, resume, masks."""

import zipfile

import numpy as np
import pytest
import torch as th
from test_core import ToyEnv, small_lbf

import troupe_envs
from troupe_baselines import COMA, IA2C, IPPO, MADDPG, MAPPO, CentralV, ModelFileError
from troupe_baselines.coma import counterfactual_baseline
from troupe_baselines.common.callbacks import CheckpointCallback, EvalCallback
from troupe_baselines.common.distributions import gumbel_softmax
from troupe_baselines.common.returns import lambda_returns, nstep_returns

ACTOR_CRITICS = [IA2C, CentralV, IPPO, MAPPO, COMA]
ALL = [*ACTOR_CRITICS, MADDPG]


def small(cls, env_fn=small_lbf, seed=0, **kw):
    """A small configuration of ``cls`` on two envs (on-policy) or a small buffer (MADDPG)."""
    if cls is MADDPG:
        kw = {"batch_size": 4, "buffer_size": 50, **kw}
        return cls(env_fn(), seed=seed, **kw)
    return cls([env_fn, env_fn], seed=seed, n_envs=2, **kw)


# ------------------------------------------------------------- critic targets
def _episode():
    # two episodes of one agent: the first terminated after 3 steps, the second cut off after 4
    rewards = th.tensor([[1.0, 2.0, 3.0, 0.0], [1.0, 1.0, 1.0, 1.0]]).unsqueeze(-1)
    values = th.tensor([[10.0, 20.0, 30.0, 40.0, 50.0], [1.0, 2.0, 3.0, 4.0, 5.0]]).unsqueeze(-1)
    terminated = th.tensor([[False, False, True, False], [False, False, False, False]])
    lengths = th.tensor([3, 4])
    return rewards, values, terminated, lengths


def test_nstep_returns_by_hand():
    rewards, values, terminated, lengths = _episode()
    g = 0.5
    got = nstep_returns(rewards, values, terminated, lengths, g, 2)[..., 0]
    # terminated episode: no value after the end; cut-off episode: bootstrap from V(s_4) = 5
    expected = [
        [1 + g * 2 + g**2 * 30, 2 + g * 3, 3, 0],
        [1 + g * 1 + g**2 * 3, 1 + g * 1 + g**2 * 4, 1 + g * 1 + g**2 * 5, 1 + g * 5],
    ]
    np.testing.assert_allclose(got[0, :3], expected[0][:3])
    np.testing.assert_allclose(got[1], expected[1])


def test_lambda_returns_by_hand():
    rewards, values, terminated, lengths = _episode()
    g, lam = 0.5, 0.8
    got = lambda_returns(rewards, values, terminated, lengths, g, lam)[..., 0]
    g2 = 3.0  # terminated: G_2 = r_2
    g1 = 2 + g * ((1 - lam) * 30 + lam * g2)
    g0 = 1 + g * ((1 - lam) * 20 + lam * g1)
    np.testing.assert_allclose(got[0, :3], [g0, g1, g2], rtol=1e-6)
    h3 = 1 + g * 5  # cut off: G_3 = r_3 + gamma V(s_4)
    h2 = 1 + g * ((1 - lam) * 4 + lam * h3)
    h1 = 1 + g * ((1 - lam) * 3 + lam * h2)
    h0 = 1 + g * ((1 - lam) * 2 + lam * h1)
    np.testing.assert_allclose(got[1], [h0, h1, h2, h3], rtol=1e-6)
    # lambda = 0 is the 1-step target (compared where the episodes run)
    one_step = nstep_returns(rewards, values, terminated, lengths, g, 1)
    zero = lambda_returns(rewards, values, terminated, lengths, g, 0.0)
    filled = th.arange(4) < lengths.unsqueeze(1)
    np.testing.assert_allclose(zero[filled], one_step[filled])


# --------------------------------------------------------------- estimators
def test_coma_counterfactual_baseline_by_hand():
    pi = th.tensor([[0.2, 0.5, 0.3]])
    q = th.tensor([[1.0, -2.0, 4.0]])
    assert counterfactual_baseline(pi, q).item() == pytest.approx(0.2 * 1 - 0.5 * 2 + 0.3 * 4)
    # the advantage of the taken action 2: Q(s, u) minus the baseline
    assert (q[0, 2] - counterfactual_baseline(pi, q)[0]).item() == pytest.approx(4 - 0.4)


def test_coma_critic_sees_the_other_agents_actions_only():
    model = small(COMA)
    obs = th.zeros(1, 1, 2, model.spaces.obs_dim)
    states = th.zeros(1, 1, model.spaces.state_dim)
    actions = th.tensor([[[1, 4]]])
    x = model.coma_inputs(obs, states, actions)[0, 0]  # [agent, features]
    A, S, D = model.spaces.n_actions, model.spaces.state_dim, model.spaces.obs_dim
    joint = x[:, S + D : S + D + 2 * A]
    np.testing.assert_array_equal(joint[0], np.eye(A)[[0, 4]].reshape(-1) * np.repeat([0, 1], A))  # agent 0 sees u_1
    np.testing.assert_array_equal(joint[1], np.eye(A)[[1, 0]].reshape(-1) * np.repeat([1, 0], A))  # agent 1 sees u_0


def test_gumbel_softmax_by_hand():
    logits = th.tensor([1.0, 2.0, 0.0], requires_grad=True)
    noise = th.tensor([0.5, -0.2, 0.1])
    soft = gumbel_softmax(logits, temperature=0.5, hard=False, noise=noise)
    z = np.exp(np.array([1.5, 1.8, 0.1]) / 0.5)
    np.testing.assert_allclose(soft.detach().numpy(), z / z.sum(), rtol=1e-6)
    hard = gumbel_softmax(logits, temperature=0.5, hard=True, noise=noise)
    np.testing.assert_array_equal(hard.detach().numpy(), [0.0, 1.0, 0.0])
    # straight-through: the gradient of the hard sample is the soft sample's
    (hard * th.tensor([1.0, 2.0, 3.0])).sum().backward()
    grad_hard = logits.grad.clone()
    logits.grad = None
    (gumbel_softmax(logits, 0.5, hard=False, noise=noise) * th.tensor([1.0, 2.0, 3.0])).sum().backward()
    np.testing.assert_allclose(grad_hard.numpy(), logits.grad.numpy(), rtol=1e-6)


# ------------------------------------------------------------ common reward
def test_shared_reward_algorithms_say_so():
    with pytest.raises(TypeError, match="COMA has no hyperparameter 'common_reward'"):  # the team reward only
        COMA([small_lbf] * 2, n_envs=2, common_reward=False)
    # the others train each agent on its own reward, e.g. the adversary task's opposite rewards
    model = IA2C([lambda: troupe_envs.make("mpe/adversary-v0")] * 2, n_envs=2, common_reward=False, seed=0)
    model.learn(200)
    model = MADDPG(troupe_envs.make("mpe/adversary-v0"), common_reward=False, seed=0, batch_size=4)
    model.learn(300)
    assert model.n_updates > 0


def test_on_policy_needs_factories_for_several_envs():
    with pytest.raises(ValueError, match="pass a factory"):
        IA2C(small_lbf())
    assert IA2C(small_lbf, seed=0).env.n_envs == 10  # EPyMARL's 10 parallel envs by default


# ------------------------------------------------------ masks and third parties
@pytest.mark.parametrize("cls", ALL)
def test_masked_actions_are_never_taken(cls):
    model = small(cls, ToyEnv)
    model.learn(400)  # ToyEnv asserts that no masked action is taken
    for _ in range(20):
        actions, _ = model.predict(
            {"a": {"observation": np.zeros(3), "action_mask": np.array([0, 0, 1, 0])}, "b": np.zeros(2)},
            deterministic=False,
        )
        assert actions["a"] == 2 and actions["b"] in (0, 1)


# ----------------------------------------------------------- save and load
@pytest.mark.parametrize("cls", ALL)
def test_save_load_round_trip(cls, tmp_path):
    model = small(cls)
    model.learn(600)
    path = model.save(tmp_path / cls.name)
    with zipfile.ZipFile(path) as archive:
        assert sorted(archive.namelist()) == ["metadata.json", "optimizer.pt", "parameters.safetensors"]
    loaded = cls.load(path, env=small_lbf())
    for name, state in model.get_parameters().items():
        for k, v in state.items():
            assert th.equal(v, loaded.get_parameters()[name][k]), (name, k)
    assert loaded.config == model.config and loaded.n_updates == model.n_updates > 0
    for a, b in zip(model._optimizers().values(), loaded._optimizers().values()):
        assert a.state_dict()["state"].keys() == b.state_dict()["state"].keys()
    env = small_lbf()
    obs, infos = env.reset(seed=3)
    masks = {a: i["action_mask"] for a, i in infos.items()}
    assert model.predict(obs, action_masks=masks)[0] == cls.load(path).predict(obs, action_masks=masks)[0]
    with pytest.raises(ModelFileError, match=f"holds a '{cls.name}' model"):
        (IA2C if cls is not IA2C else COMA).load(path)


# ------------------------------------------------------------ determinism
@pytest.mark.parametrize("cls", ALL)
def test_same_seed_same_training(cls):
    def run(seed):
        model = small(cls, seed=seed)
        model.learn(600)
        return list(model.ep_returns), model.get_parameters()["policy"]

    a_returns, a_params = run(4)
    b_returns, b_params = run(4)
    _, c_params = run(5)
    for k in a_params:
        assert th.equal(a_params[k], b_params[k])
    assert a_returns == b_returns
    assert any(not th.equal(a_params[k], c_params[k]) for k in a_params)


# ---------------------------------------------------------------- resuming
@pytest.mark.parametrize("cls", ALL)
def test_resumed_training_continues_exactly(cls, tmp_path):
    straight = small(cls, seed=3)  # the uninterrupted run, with the same checkpoint (it ends open episodes)
    straight.learn(600, callback=CheckpointCallback(10**9, tmp_path / "straight"))
    straight.learn(1200 - straight.num_timesteps, reset_num_timesteps=False)
    first = small(cls, seed=3)
    first.learn(600, callback=CheckpointCallback(10**9, tmp_path))
    envs = small_lbf() if cls is MADDPG else [small_lbf, small_lbf]
    resumed = cls.load_checkpoint(tmp_path / "last.zip", env=envs)
    resumed.learn(1200 - resumed.num_timesteps, reset_num_timesteps=False)
    assert resumed.num_timesteps == straight.num_timesteps
    for name, state in straight.get_parameters().items():
        for k, v in state.items():
            assert th.equal(v, resumed.get_parameters()[name][k]), (name, k)


@pytest.mark.parametrize("cls", [IA2C, MADDPG])
@pytest.mark.parametrize("greedy", [False, True])
def test_evaluations_sample_the_policy_unless_greedy(cls, greedy):
    model = small(cls, evaluation_greedy=greedy)
    s, N = model.spaces, model.n_agents
    obs = np.random.default_rng(0).normal(size=(64, N, s.obs_dim)).astype(np.float32)
    avail = np.ones((64, N, s.n_actions), bool)
    logits, _ = model.policy.act(obs, None)
    actions, _ = model._policy_step(obs, avail, None, "evaluate")
    assert np.array_equal(actions, logits.argmax(-1)) == greedy
    explored, _ = model._policy_step(obs, avail, None, "explore")  # exploring always samples
    assert not np.array_equal(explored, logits.argmax(-1))


def test_maddpg_epsilon_greedy_exploration_as_the_papers_appendix_d():
    model = small(MADDPG, epsilon_start=1.0, epsilon_finish=0.05, epsilon_anneal_time=1000)
    s, N = model.spaces, model.n_agents
    assert model.exploration_epsilon == 1.0
    obs = np.zeros((4000, N, s.obs_dim), np.float32)
    avail = np.ones((4000, N, s.n_actions), bool)
    avail[..., 0] = False
    with th.no_grad():  # a policy that always picks action 1 ...
        model.policy.fc2[0].bias.copy_(th.tensor([0.0, 50.0] + [0.0] * (s.n_actions - 2)))
    actions, _ = model._policy_step(obs, avail, None, "explore")
    counts = np.bincount(actions.ravel(), minlength=s.n_actions) / actions.size
    # ... explores uniformly over the available actions at epsilon 1, never the masked one
    np.testing.assert_allclose(counts, [0.0] + [1 / (s.n_actions - 1)] * (s.n_actions - 1), atol=0.02)
    evaluated, _ = model._policy_step(obs, avail, None, "evaluate")
    assert (evaluated == 1).all()  # evaluations never take random actions
    model.num_timesteps = 500
    assert model.exploration_epsilon == pytest.approx(0.525)
    model.num_timesteps = 5000
    assert model.exploration_epsilon == pytest.approx(0.05)
    assert small(MADDPG).exploration_epsilon == 1.0  # the default anneals from 1, as appendix D
    assert small(MADDPG, epsilon_start=0.0, epsilon_finish=0.0).exploration_epsilon == 0.0  # EPyMARL's: none


# ----------------------------------------------------------------- repr
def test_repr_names_the_changed_hyperparameters():
    text = repr(small(MAPPO))
    assert text.startswith("MAPPO(agents=['agent_0', 'agent_1']") and "'n_envs': 2" in text


def test_maddpg_critics_on_joint_observations():
    model = MADDPG(small_lbf(), seed=0, batch_size=4, critic_inputs="observations")
    s = model.spaces
    assert model.critic.nets[0][0].in_features == 2 * s.obs_dim + 2 * s.n_actions + 2
    model.learn(300)
    assert model.n_updates > 0
    with pytest.raises(ValueError, match="'state' or 'observations'"):
        MADDPG(small_lbf(), critic_inputs="both")


@pytest.mark.parametrize("others", ["buffer", "policy"])
def test_maddpg_actor_loss_takes_the_other_agents_actions_from_the_buffer_or_their_policies(others):
    model = MADDPG(small_lbf(), seed=0, batch_size=4, actor_others=others)
    s, N = model.spaces, model.n_agents
    obs, states = th.randn(2, 3, N, s.obs_dim), th.randn(2, 3, s.state_dim)
    avail, mask = th.ones(2, 3, N, s.n_actions, dtype=th.bool), th.ones(2, 3, N)
    buffer_actions = [th.nn.functional.one_hot(th.full((2, 3, N), a), s.n_actions).float() for a in (0, 1)]
    losses = []
    for onehot in buffer_actions:
        model.torch_rng.manual_seed(1)  # the same Gumbel noise
        losses.append(float(model.actor_loss(obs, states, avail, onehot, mask)))
    assert (losses[0] != losses[1]) == (others == "buffer")
    model.torch_rng.manual_seed(1)
    model.actor_loss(obs, states, avail, buffer_actions[0], mask).backward()  # reaches the actor
    assert model.policy.fc1[0].weight.grad.abs().sum() > 0
    with pytest.raises(ValueError, match="'buffer' or 'policy'"):
        MADDPG(small_lbf(), actor_others="target")


def test_reward_standardisation_per_batch_as_the_papers_appendix_b():
    model = small(COMA, standardise_rewards="batch")
    reward = np.array([[[1.0, 0.0], [3.0, 0.0]], [[0.0, 0.0], [9.0, 9.0]]])  # [B=2, T=2, N=2]
    filled = np.array([[True, True], [True, False]])
    team = reward.sum(-1)[filled]  # COMA learns the team reward: 1, 3, 0
    expected = (np.array([1.0, 3.0, 0.0]) - team.mean()) / (team.std() + 1e-10)
    got = model._reward(reward, filled).numpy()
    np.testing.assert_allclose(got[filled][:, 0], expected, rtol=1e-6)
    with pytest.raises(ValueError, match="True, False or 'batch'"):
        small(IA2C, standardise_rewards="running")


# ------------------------------------------------------ rollout segments
def spread():
    return troupe_envs.make("mpe/spread-v0", max_cycles=12)  # every episode lasts 12 steps


@pytest.mark.parametrize("share_parameters", [True, False])
def test_segments_continue_the_episodes_and_carry_the_gru_state(share_parameters):
    model = small(IA2C, spread, use_rnn=True, rollout_steps=5, share_parameters=share_parameters)
    pieces = [model._collect("explore", segment=5) for _ in range(3)]  # 5 + 5 + 2 steps of one episode, then 3
    assert [p.lengths.tolist() for p in pieces] == [[5, 5], [5, 5], [2, 2, 3, 3]]
    assert [p.finished.tolist() for p in pieces] == [[False, False], [False, False], [True, True, False, False]]
    assert pieces[2].copies.tolist() == [0, 1, 0, 1]  # no copy waits: the next episode's first 3 steps
    first, second, third = pieces[0].batch.obs, pieces[1].batch.obs, pieces[2].batch.obs[:2, :3]
    np.testing.assert_array_equal(second[:, 0], first[:, -1])
    np.testing.assert_array_equal(third[:, 0], second[:, -1])
    whole_obs = np.concatenate([first[:, :-1], second[:, :-1], third], axis=1)
    with th.no_grad():
        whole = model.policy.forward_sequence(th.as_tensor(whole_obs))
        for k, piece in enumerate(pieces):
            rows = slice(0, 2)  # the first episode's rows
            obs = th.as_tensor(piece.batch.obs[rows, : piece.lengths[0] + 1])
            part = model.policy.forward_sequence(obs, th.as_tensor(piece.initial_hidden[rows]))
            th.testing.assert_close(part, whole[:, 5 * k : 5 * k + obs.shape[1]])
    assert not np.any(pieces[0].initial_hidden) and np.any(pieces[1].initial_hidden)
    assert not np.any(pieces[2].initial_hidden[2:])  # the new episodes start from a zero state
    returns = pieces[0].returns + pieces[1].returns + pieces[2].returns[:2]
    np.testing.assert_allclose(pieces[2].episode_returns, returns, rtol=1e-6)
    fourth = model._collect("explore", segment=5)  # the new episodes go on, with their GRU state
    assert fourth.lengths.tolist() == [5, 5] and np.any(fourth.initial_hidden)
    np.testing.assert_array_equal(fourth.batch.obs[:, 0], pieces[2].batch.obs[2:, 3])


def test_learning_in_segments_counts_finished_episodes_only():
    model = small(IA2C, spread, rollout_steps=5)
    model.learn(2 * 12 * 3 + 2 * 5)  # 82 steps: nine segments of 5 steps in each of 2 envs
    assert model.num_timesteps == 90 and model.n_updates == 9
    assert model.n_episodes == 6 and len(model.ep_returns) == 6  # 45 steps per env: three 12-step episodes


def test_segment_training_is_deterministic():
    def run(seed):
        model = small(IA2C, seed=seed, rollout_steps=5)
        model.learn(600)
        return list(model.ep_returns), model.get_parameters()["policy"]

    a_returns, a_params = run(2)
    b_returns, b_params = run(2)
    assert a_returns == b_returns
    assert all(th.equal(a_params[k], b_params[k]) for k in a_params)


def test_rollout_steps_must_be_positive():
    with pytest.raises(ValueError, match="rollout_steps must be None"):
        small(IA2C, rollout_steps=0)


def test_resumed_segment_training_starts_the_episodes_afresh(tmp_path):
    first = small(IA2C, spread, seed=3, rollout_steps=5)
    first.learn(20, callback=CheckpointCallback(10**9, tmp_path))  # stops 10 steps into the first episodes
    resumed = IA2C.load_checkpoint(tmp_path / "last.zip", env=[spread, spread])
    assert resumed.config.rollout_steps == 5 and resumed.num_timesteps == 20
    resumed.learn(2 * 10, reset_num_timesteps=False)  # 10 steps per env: the new 12-step episodes go on
    assert resumed.num_timesteps == 40 and resumed.n_episodes == 0
    resumed.learn(2 * 5, reset_num_timesteps=False)  # and end after 12
    assert resumed.num_timesteps == 50 and resumed.n_episodes == 2


def test_the_state_is_computed_only_where_training_reads_it(tmp_path):
    ia2c, central_v = small(IA2C, spread), small(CentralV, spread)
    assert not ia2c.env.with_state and central_v.env.with_state
    assert not np.any(ia2c._collect("explore").batch.state)
    assert np.any(central_v._collect("explore").batch.state)
    evaluation = EvalCallback(spread(), eval_freq=10**9, n_eval_episodes=1)
    central_v.learn(24, callback=evaluation)
    assert not evaluation.eval_env.with_state  # acting never reads it
    central_v.save(tmp_path / "cv.zip")
    assert CentralV.load(tmp_path / "cv.zip", env=[spread, spread]).env.with_state  # it may train on
