"""The task registry: ids, overrides, errors, PettingZoo's registry."""

import pettingzoo
import pytest

import troupe_envs
from troupe_envs import UnknownTaskError

PAPER_LBF = [
    "lbf/8x8-2p-3f-v0",
    "lbf/8x8-2p-2f-coop-v0",
    "lbf/8x8-3p-1f-coop-v0",
    "lbf/10x10-2p-8f-v0",
    "lbf/2s-8x8-2p-3f-v0",
]
LATER_LBF = [
    "lbf/2s-8x8-2p-2f-coop-v0",
    "lbf/10x10-3p-3f-v0",
    "lbf/2s-10x10-3p-3f-v0",
    "lbf/15x15-3p-5f-v0",
    "lbf/15x15-4p-3f-v0",
    "lbf/15x15-4p-5f-v0",
]


def test_every_lbf_task_is_registered():
    assert troupe_envs.tasks("lbf") == PAPER_LBF + LATER_LBF
    assert troupe_envs.tasks("lbf", paper_only=True) == PAPER_LBF


@pytest.mark.parametrize(
    "task_id, agents, obs_size, state_size",
    [
        ("lbf/8x8-2p-3f-v0", 2, 15, 15),
        ("lbf/8x8-2p-2f-coop-v0", 2, 12, 12),
        ("lbf/8x8-3p-1f-coop-v0", 3, 12, 12),
        ("lbf/10x10-2p-8f-v0", 2, 30, 30),
        ("lbf/2s-8x8-2p-3f-v0", 2, 15, 15),
        ("lbf/15x15-4p-5f-v0", 4, 27, 27),
    ],
)
def test_spaces_match_the_original(task_id, agents, obs_size, state_size):
    env = troupe_envs.make(task_id)
    assert len(env.possible_agents) == agents
    for agent in env.possible_agents:
        assert env.observation_space(agent).shape == (obs_size,)
        assert env.action_space(agent).n == 6
    assert env.state_space.shape == (state_size,)
    assert env.max_cycles == 50


def test_task_parameters():
    coop = troupe_envs.make("lbf/8x8-3p-1f-coop-v0")
    assert coop.config.force_coop and coop.config.max_num_food == 1 and coop.config.sight == 8
    assert troupe_envs.make("lbf/2s-10x10-3p-3f-v0").config.sight == 2
    assert troupe_envs.spec("lbf/8x8-2p-3f-v0").in_paper


def test_overrides_change_parameters():
    env = troupe_envs.make("lbf/8x8-2p-3f-v0", render_mode="rgb_array", sight=3, max_cycles=100, players=3)
    assert (env.config.sight, env.max_cycles, len(env.possible_agents)) == (3, 100, 3)
    assert env.render_mode == "rgb_array"
    assert "lbf/8x8-2p-3f-v0" in repr(env) and "sight=3" in repr(env)


def test_unknown_task_lists_what_exists():
    with pytest.raises(UnknownTaskError) as err:
        troupe_envs.make("lbf/8x8-2p-3f-v1")
    message = str(err.value)
    assert "Did you mean 'lbf/8x8-2p-3f-v0'" in message
    assert all(task in message for task in PAPER_LBF + LATER_LBF)
    assert isinstance(err.value, KeyError)


def test_unknown_parameter_lists_the_parameters():
    with pytest.raises(TypeError, match=r"unknown parameter 'sigth' \(did you mean 'sight'\?\).*force_coop"):
        troupe_envs.make("lbf/8x8-2p-3f-v0", sigth=2)


def test_register_checks_ids():
    with pytest.raises(ValueError, match="already registered"):
        troupe_envs.register("lbf/8x8-2p-3f-v0", troupe_envs.lbf_v0.parallel_env)
    with pytest.raises(ValueError, match="family/name-v0"):
        troupe_envs.register("no-version", troupe_envs.lbf_v0.parallel_env)


def test_pettingzoo_registry_builds_our_tasks():
    env = pettingzoo.make("parallel", "lbf/2s-8x8-2p-3f-v0")
    assert isinstance(env, pettingzoo.ParallelEnv) and env.config.sight == 2
    aec = pettingzoo.make("aec", "lbf/8x8-2p-3f-v0", max_cycles=10)
    assert isinstance(aec, pettingzoo.AECEnv)
    assert aec.unwrapped.max_cycles == 10


def test_pettingzoo_style_constructors():
    par = troupe_envs.lbf_v0.parallel_env(players=3, field_size=(6, 9))
    par.reset(seed=0)
    assert par.game.rows == 6 and par.game.cols == 9
    aec = troupe_envs.lbf_v0.env(players=3)
    aec.reset(seed=0)
    assert aec.agent_selection == "agent_0"
