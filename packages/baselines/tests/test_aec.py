"""AEC envs (PettingZoo's agent-by-agent API) work wherever a parallel env does, through ``aec_to_parallel``."""

import pytest
from gymnasium import spaces
from pettingzoo import AECEnv

import troupe_envs
from troupe_baselines import IPPO, QMIX, MultiAgentEnvAdapter


def small_aec():
    return troupe_envs.make_aec("lbf/8x8-2p-3f-v0", field_size=5, max_num_food=2, max_cycles=25)


def test_qmix_learns_and_evaluates_on_an_aec_env():
    model = QMIX(small_aec(), seed=0, batch_size=2, buffer_size=4)
    model.learn(100)
    assert model.n_updates > 0
    assert len(model.evaluate(small_aec(), n_episodes=2)["returns"]) == 2


def test_ippo_learns_on_aec_env_factories():
    model = IPPO([small_aec, small_aec], seed=0, n_envs=2)
    model.learn(100)
    assert model.n_updates > 0


class TurnBased(AECEnv):
    """An AEC env that does not declare itself parallelizable."""

    metadata = {"name": "turn_based_v0"}  # noqa: RUF012 - PettingZoo's convention
    possible_agents = ["a", "b"]  # noqa: RUF012

    def observation_space(self, agent):
        return spaces.Box(0, 1, (2,))

    def action_space(self, agent):
        return spaces.Discrete(2)


def test_an_aec_env_pettingzoo_cannot_convert_is_refused_with_the_reason():
    with pytest.raises(ValueError, match="is_parallelizable"):
        MultiAgentEnvAdapter(TurnBased())
