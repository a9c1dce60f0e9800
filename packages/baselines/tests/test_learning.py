"""Short learning runs: each algorithm clearly beats a random policy on a small LBF task (fixed seeds)."""

import numpy as np
import pytest

import troupe_envs
from troupe_baselines import COMA, IA2C, IPPO, IQL, MADDPG, MAPPO, QMIX, VDN, CentralV


def small_lbf():
    return troupe_envs.make("lbf/8x8-2p-3f-v0", field_size=5, max_num_food=2, max_cycles=25)


def random_return(make_env=small_lbf, episodes=300):
    """The mean team return of uniformly random available actions."""
    env, rng, returns = make_env(), np.random.default_rng(0), []
    for ep in range(episodes):
        _, infos = env.reset(seed=1000 + ep)
        total = 0.0
        while env.agents:
            actions = {a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"]))) for a in env.agents}
            _, rewards, _, _, infos = env.step(actions)
            total += sum(rewards.values())
        returns.append(total)
    return float(np.mean(returns))


@pytest.mark.slow
@pytest.mark.parametrize("cls, steps, seed", [(VDN, 20_000, 0), (QMIX, 40_000, 0), (IQL, 10_000, 0)])
def test_learns_clearly_better_than_random(cls, steps, seed):
    baseline = random_return()  # about 0.35: random agents collect a third of the food
    model = cls(small_lbf(), seed=seed, epsilon_anneal_time=steps // 2)
    model.learn(steps)
    trained = model.evaluate(small_lbf(), n_episodes=100, seed=12345)["mean_return"]  # seeded: repeatable
    assert trained > baseline + 0.15, (trained, baseline)


@pytest.mark.slow
@pytest.mark.parametrize(
    "cls, steps",
    [(IA2C, 30_000), (CentralV, 30_000), (IPPO, 20_000), (MAPPO, 20_000), (COMA, 40_000), (MADDPG, 15_000)],
)
def test_actor_critics_learn_clearly_better_than_random(cls, steps):
    baseline = random_return()
    env = small_lbf() if cls is MADDPG else small_lbf  # the on-policy ones step 10 envs made by the factory
    model = cls(env, seed=0)
    model.learn(steps)
    trained = model.evaluate(small_lbf(), n_episodes=100, seed=12345)["mean_return"]
    assert trained > baseline + 0.15, (trained, baseline)


@pytest.mark.slow
@pytest.mark.parametrize("use_rnn", [False, True])
def test_ia2c_learns_from_rollout_segments(use_rnn):
    baseline = random_return()
    model = IA2C(small_lbf, seed=0, rollout_steps=5, use_rnn=use_rnn, hidden_dim=64)  # 10 envs, 5 steps each
    model.learn(30_000)
    trained = model.evaluate(small_lbf(), n_episodes=100, seed=12345)["mean_return"]
    assert trained > baseline + 0.15, (trained, baseline)


@pytest.mark.slow
def test_maddpg_learns_spread_with_its_defaults():
    # random agents: about -700 per episode (team return); the default config passes -560 by 50k steps
    def spread():
        return troupe_envs.make("mpe/spread-v0")

    baseline = random_return(spread, episodes=100)
    model = MADDPG(spread(), seed=0)
    model.learn(50_000)
    trained = model.evaluate(spread(), n_episodes=100, seed=12345)["mean_return"]
    assert trained > baseline + 100, (trained, baseline)
