"""The task registry and the families' constructors: ids, overrides, errors, PettingZoo's registry."""

import dataclasses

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


def unknown(task_id):
    with pytest.raises(UnknownTaskError) as err:
        troupe_envs.make(task_id)
    assert isinstance(err.value, KeyError)
    return str(err.value)


def test_an_unknown_id_lists_the_close_matches_and_its_familys_tasks():
    message = unknown("lbf/8x8-2p-3f-v9")
    assert message.startswith("unknown task 'lbf/8x8-2p-3f-v9'. Did you mean 'lbf/8x8-2p-3f-v0'")
    assert message.endswith(f"The lbf tasks: {', '.join(PAPER_LBF + LATER_LBF)}.")
    assert "rware/" not in message and "mpe/" not in message and "smaclite/" not in message
    message = unknown("mpe/sprad-v0")
    assert "Did you mean 'mpe/spread-v0'" in message and all(t in message for t in troupe_envs.tasks("mpe"))


def test_an_unknown_rware_id_names_the_base_tasks_and_the_variant_pattern():
    message = unknown("rware/tiny-2ag-v1")
    assert "Did you mean 'rware/tiny-2ag-v0'" in message
    named = "rware/tiny-2ag-v0, rware/tiny-4ag-v0, rware/small-2ag-v0, rware/small-4ag-v0"
    assert f"The rware tasks: {named}, and 216 variants named " in message
    assert "rware/{tiny,small,medium,large}-{1..19}ag{,-easy,-hard}-v0" in message
    assert "rware/large-19ag-hard-v0" not in message and "troupe_envs.tasks('rware') lists all 220" in message
    assert len(message) < 600  # not the 220 ids
    assert len(troupe_envs.tasks("rware")) == 220 and len(troupe_envs.tasks("rware", tag="variant")) == 216


def test_an_unknown_family_lists_the_families():
    message = unknown("lfb/8x8-2p-3f-v0")
    assert "Did you mean 'lbf/8x8-2p-3f-v0'" in message
    assert "There is no family 'lfb': the families are lbf, matrix, mpe, rware, smaclite" in message
    assert "lbf/10x10" not in message
    message = unknown("spread")
    assert "Did you mean 'mpe/spread-v0'?" in message
    assert "Ids look like 'family/name-v0'; the families are lbf, matrix, mpe, rware, smaclite" in message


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


FAMILY_MODULES = {
    troupe_envs.lbf_v0: troupe_envs.lbf.LBFConfig,
    troupe_envs.matrix_v0: troupe_envs.matrix.MatrixConfig,
    troupe_envs.rware_v0: troupe_envs.rware.RWAREConfig,
    troupe_envs.smaclite_v0: troupe_envs.smaclite.SMACliteConfig,
    troupe_envs.mpe_spread_v0: troupe_envs.mpe.SCENARIOS["spread"].config_class,
    troupe_envs.mpe_speaker_listener_v0: troupe_envs.mpe.SCENARIOS["speaker_listener"].config_class,
    troupe_envs.mpe_adversary_v0: troupe_envs.mpe.SCENARIOS["adversary"].config_class,
    troupe_envs.mpe_predator_prey_v0: troupe_envs.mpe.SCENARIOS["predator_prey"].config_class,
}


@pytest.mark.parametrize("module", FAMILY_MODULES, ids=lambda m: m.__name__.split(".")[-1])
def test_every_family_module_has_the_pettingzoo_constructors(module):
    config_class = FAMILY_MODULES[module]
    assert module.parameter_names() == tuple(f.name for f in dataclasses.fields(config_class))
    par = module.parallel_env(max_cycles=7)
    assert isinstance(par, pettingzoo.ParallelEnv) and par.max_cycles == 7 and par.config == config_class(max_cycles=7)
    for aec in (module.raw_env(max_steps=7), module.env(max_episode_steps=7)):  # the originals' names too
        assert isinstance(aec, pettingzoo.AECEnv) and aec.unwrapped.max_cycles == 7
        aec.reset(seed=0)
        assert aec.agent_selection == par.possible_agents[0]
    with pytest.raises(TypeError, match="only one of them"):
        module.parallel_env(max_steps=7, max_cycles=8)


def test_an_override_under_another_name_replaces_the_tasks_value():
    assert troupe_envs.make("lbf/8x8-2p-3f-v0", max_episode_steps=9).max_cycles == 9  # the task says 50
    assert troupe_envs.make("mpe/adversary-pt-v0", max_steps=9).max_cycles == 9
    assert troupe_envs.make("smaclite/3m-v0", map="8m").config.map_name == "8m"  # the task says 3m
    with pytest.raises(TypeError, match="'max_steps' is another name for 'max_cycles'; give only one of them"):
        troupe_envs.make("rware/tiny-2ag-v0", max_steps=9, max_cycles=10)
