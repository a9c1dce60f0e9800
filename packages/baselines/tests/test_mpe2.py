"""Training directly on mpe2's PettingZoo envs (a third-party package), no troupe_envs involved."""

import numpy as np
import pytest

mpe2 = pytest.importorskip("mpe2", reason='the test extra installs it: pip install --no-deps "mpe2==1.1.1"')

from mpe2 import simple_speaker_listener_v4, simple_spread_v3  # noqa: E402

from troupe_baselines import QMIX, VDN  # noqa: E402


def test_vdn_on_mpe2_spread(tmp_path):
    model = VDN(simple_spread_v3.parallel_env(max_cycles=25), seed=0, batch_size=8)
    assert (model.env.obs_dim, model.env.n_actions, model.env.state_dim) == (18, 5, 54)  # mpe2's state()
    model.learn(1500)
    result = model.evaluate(simple_spread_v3.parallel_env(max_cycles=25), n_episodes=3)
    assert np.isfinite(result["mean_return"]) and len(result["returns"]) == 3
    loaded = VDN.load(model.save(tmp_path / "vdn.zip"), env=simple_spread_v3.parallel_env(max_cycles=25))
    assert loaded.num_timesteps == model.num_timesteps


def test_qmix_on_mpe2_speaker_listener_pads_spaces():
    model = QMIX(simple_speaker_listener_v4.parallel_env(max_cycles=25), seed=0, batch_size=8)
    # the speaker sees 3 values and says one of 3 symbols; the listener sees 11 and has 5 moves
    assert (model.env.obs_dim, model.env.n_actions) == (11, 5)
    model.learn(800)
    env = simple_speaker_listener_v4.parallel_env(max_cycles=25)
    for seed in range(20):  # the speaker's padded actions 3 and 4 are never chosen
        obs, _ = env.reset(seed=seed)
        actions, _ = model.predict(obs, deterministic=False)
        assert actions["speaker_0"] in range(3) and actions["listener_0"] in range(5)


def test_actor_critics_on_mpe2_adversary_with_their_own_rewards(tmp_path):
    from mpe2 import simple_adversary_v3

    from troupe_baselines import IA2C, MADDPG

    def make():
        return simple_adversary_v3.parallel_env(max_cycles=25)

    model = IA2C([make, make], n_envs=2, common_reward=False, seed=0)
    assert (model.env.obs_dim, model.env.n_actions) == (10, 5)  # the adversary's 8 values padded to 10
    model.learn(500)
    loaded = IA2C.load(model.save(tmp_path / "ia2c.zip"), env=make())
    assert loaded.n_updates == model.n_updates > 0
    maddpg = MADDPG(make(), common_reward=False, seed=0, batch_size=4)
    maddpg.learn(300)
    result = maddpg.evaluate(make(), n_episodes=2)
    assert np.isfinite(result["mean_return"]) and maddpg.n_updates > 0
