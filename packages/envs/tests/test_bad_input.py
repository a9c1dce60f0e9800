"""Bad actions and bad parameters in every family: a ValueError/TypeError that names the problem."""

from __future__ import annotations

import dataclasses
import re
import typing
from collections.abc import Sequence

import numpy as np
import pytest

import troupe_envs
from troupe_envs._utils.params import Params, param
from troupe_envs.lbf import LBFConfig
from troupe_envs.mpe import SCENARIOS
from troupe_envs.rware import RWAREConfig
from troupe_envs.smaclite import SMACliteConfig

ONE_PER_FAMILY = ["lbf/8x8-2p-3f-v0", "rware/tiny-2ag-v0", "mpe/spread-v0", "mpe/speaker-listener-v0", "smaclite/3m-v0"]
# a task of each config class, to build with a parameter overridden
TASK_OF_CONFIG = {
    LBFConfig: "lbf/8x8-2p-3f-v0",
    RWAREConfig: "rware/tiny-2ag-v0",
    SMACliteConfig: "smaclite/3m-v0",
    SCENARIOS["spread"].config_class: "mpe/spread-v0",
    SCENARIOS["speaker_listener"].config_class: "mpe/speaker-listener-v0",
    SCENARIOS["adversary"].config_class: "mpe/adversary-v0",
    SCENARIOS["predator_prey"].config_class: "mpe/predator-prey-v0",
}
BOOL_PARAMETERS = [
    (task, name)
    for cls, task in TASK_OF_CONFIG.items()
    for name, hint in typing.get_type_hints(cls).items()
    if hint is bool
]


def started(task_id: str, **params):
    env = troupe_envs.make(task_id, **params)
    env.reset(seed=0)
    return env


# ------------------------------------------------------------------ actions
@pytest.mark.parametrize("task_id", [*ONE_PER_FAMILY, "mpe/spread-v0+continuous", "rware/tiny-2ag-v0+msg"])
def test_missing_agents_are_named(task_id):
    task_id, _, variant = task_id.partition("+")
    extra = {"continuous": {"continuous_actions": True}, "msg": {"msg_bits": 1}}.get(variant, {})
    env = started(task_id, **extra)
    everyone = ", ".join(map(repr, env.agents))
    with pytest.raises(ValueError, match=f"no action for agents {everyone}: every live agent in env.agents"):
        env.step({})
    last = env.agents[-1]
    some = {a: env.action_space(a).sample() for a in env.agents[:-1]}
    with pytest.raises(ValueError, match=rf"no action for agent '{last}': every live agent in env.agents needs"):
        env.step(some)


@pytest.mark.parametrize("task_id", ONE_PER_FAMILY)
def test_wrong_and_unknown_actions_are_named(task_id):
    env = started(task_id)
    first, *others = env.agents
    legal = dict.fromkeys(others, 1)  # legal in every family (smaclite: stop)
    for bad in ("1", 1.0, None, True, [0, 1], np.zeros((2, 2), int), env.action_space(first).n, -1):
        with pytest.raises(ValueError, match=rf"for agent '{first}' is not in Discrete\(\d+\): give an int"):
            env.step({first: bad, **legal})
    with pytest.raises(ValueError, match=r"unknown or finished agents \['ghost'\].*every live agent"):
        env.step({**dict.fromkeys(env.agents, 1), "ghost": 0})
    with pytest.raises(ValueError, match="actions must be a dict"):
        env.step([1] * len(env.agents))


@pytest.mark.parametrize(
    "bad", [np.array([np.nan, 0, 0, 0, 0]), np.array([0, np.inf, 0, 0, 0]), np.zeros(4), np.zeros((1, 5)), "0.5"]
)
def test_bad_continuous_actions_are_named(bad):
    env = started("mpe/spread-v0", continuous_actions=True)
    still = np.zeros(5, np.float32)
    with pytest.raises(ValueError, match=r"for agent 'agent_1' is not in Box.*give 5 finite floats in \[0, 1\]"):
        env.step({"agent_0": still, "agent_1": bad, "agent_2": still})


def test_a_rejected_step_changes_nothing():
    env = started("smaclite/3m-v0")
    state = env.state().copy()
    with pytest.raises(ValueError):
        env.step({"agent_0": 1, "agent_1": 1})
    np.testing.assert_array_equal(env.state(), state)
    env.step({"agent_0": 1, "agent_1": 1, "agent_2": 1})  # and the env plays on


def test_stepping_after_the_end_asks_for_a_reset():
    env = started("mpe/spread-v0", max_cycles=1)
    env.step({a: 0 for a in env.agents})
    with pytest.raises(RuntimeError, match=r"the episode is over; call reset\(\) first"):
        env.step({})


# --------------------------------------------------------------- parameters
def test_every_boolean_parameter_is_covered():
    names = {name for _, name in BOOL_PARAMETERS}
    assert {"force_coop", "reward_only_positive", "normalize_reward", "grid_observation"} <= names
    assert {"continuous_actions", "state_last_action", "normalised_coordinates"} <= names


@pytest.mark.parametrize("task_id, name", BOOL_PARAMETERS)
@pytest.mark.parametrize("value", ["False", "True", 0, 1, None])
def test_boolean_parameters_take_only_booleans(task_id, name, value):
    family = troupe_envs.spec(task_id).family
    message = rf"{family}.*: {name} must be a bool \(True or False\), got {re.escape(repr(value))} \(an? \w+\)"
    with pytest.raises(TypeError, match=message):
        troupe_envs.make(task_id, **{name: value})


@pytest.mark.parametrize(
    "task_id, params, error, message",
    [
        ("smaclite/3m-v0", dict(reward_win="abc"), TypeError, r"reward_win must be a finite number >= 0, got 'abc'"),
        ("smaclite/3m-v0", dict(reward_scale_rate=0), ValueError, r"reward_scale_rate must be a finite number > 0"),
        ("smaclite/3m-v0", dict(reward_death_value=float("nan")), ValueError, r"reward_death_value .* got nan"),
        ("smaclite/3m-v0", dict(max_cycles=0), ValueError, r"max_cycles must be an int >= 1 or None"),
        ("smaclite/3m-v0", dict(unavailable_actions="ignore"), ValueError, r"'raise' or 'stop', got 'ignore'"),
        ("smaclite/3m-v0", dict(map_name=3), TypeError, r"map_name must be a str, got 3 \(an int\)"),
        ("lbf/8x8-2p-3f-v0", dict(sight=0), ValueError, r"lbf: sight must be an int >= 1 or None .*got 0"),
        ("lbf/8x8-2p-3f-v0", dict(players=2.0), TypeError, r"players must be an int >= 1, got 2.0 \(a float\)"),
        ("lbf/8x8-2p-3f-v0", dict(max_num_food=0), ValueError, r"max_num_food must be an int >= 1, got 0"),
        ("lbf/8x8-2p-3f-v0", dict(max_cycles=-5), ValueError, r"max_cycles must be an int >= 1, got -5"),
        ("lbf/8x8-2p-3f-v0", dict(penalty=-0.5), ValueError, r"penalty must be a finite number >= 0, got -0.5"),
        ("lbf/8x8-2p-3f-v0", dict(field_size=(8, 2)), ValueError, r"field_size must be .*3x3.*got \(8, 2\)"),
        ("lbf/8x8-2p-3f-v0", dict(min_player_level=[1, 0]), ValueError, r"min_player_level must be .*got \[1, 0\]"),
        ("lbf/8x8-2p-3f-v0", dict(min_food_level=5), ValueError, r"min_food_level 5 can exceed"),
        ("rware/tiny-2ag-v0", dict(sensor_range=0), ValueError, r"sensor_range must be an int >= 1, got 0"),
        ("rware/tiny-2ag-v0", dict(msg_bits=-1), ValueError, r"msg_bits must be an int >= 0, got -1"),
        ("rware/tiny-2ag-v0", dict(reward_type=1), TypeError, r"reward_type must be 'individual', 'global' or"),
        ("rware/tiny-2ag-v0", dict(image_observation_layers=("walls",)), ValueError, r"any of 'shelves'.*'walls'"),
        ("rware/tiny-2ag-v0", dict(image_observation_layers=()), ValueError, r"at least one layer"),
        ("rware/tiny-2ag-v0", dict(layout=["x.g"]), TypeError, r"layout must be a str or None"),
        ("rware/tiny-2ag-v0", dict(n_agents=200), ValueError, r"n_agents=200 robots do not fit"),
        ("mpe/spread-v0", dict(n_agents=0), ValueError, r"mpe spread: n_agents must be an int >= 1, got 0"),
        ("mpe/spread-v0", dict(max_cycles="25"), TypeError, r"max_cycles must be an int >= 1, got '25' \(a str\)"),
        ("mpe/predator-prey-v0", dict(n_obstacles=-1), ValueError, r"n_obstacles must be an int >= 0, got -1"),
        ("mpe/adversary-v0", dict(opponent_policy={"adversary_0": 3}), TypeError, r"dict from strs to callables"),
        ("mpe/adversary-pt-v0", dict(opponent_policy="abc"), TypeError, r"opponent_policy must be a dict"),
        ("mpe/adversary-pt-v0", dict(n_good=3), ValueError, r"pretrained adversary_0 .* takes 8 observation values"),
    ],
)
def test_bad_parameters_name_the_parameter_and_what_is_allowed(task_id, params, error, message):
    with pytest.raises(error, match=message):
        troupe_envs.make(task_id, **params)


def test_numpy_scalars_ints_for_floats_and_lists_for_tuples_are_accepted():
    env = troupe_envs.make("lbf/8x8-2p-3f-v0", players=np.int64(3), penalty=1, field_size=[6, np.int32(9)])
    assert env.config.players == 3 and type(env.config.players) is int
    assert env.config.penalty == 1.0 and type(env.config.penalty) is float
    assert env.config.field_size == (6, 9) and env.game.cols == 9
    env = troupe_envs.make("lbf/8x8-2p-3f-v0", grid_observation=np.bool_(True), min_player_level=[1, 2])
    assert env.config.grid_observation is True and env.config.min_player_level == (1, 2)
    env = troupe_envs.make("rware/tiny-2ag-v0", image_observation_layers=["shelves"], observation_type="image")
    assert env.config.image_observation_layers == ("shelves",)
    assert troupe_envs.make("smaclite/3m-v0", reward_win=np.float32(100)).config.reward_win == 100.0


def test_the_mechanism_reports_what_each_annotation_allows():
    @dataclasses.dataclass(frozen=True)
    class Example(Params):
        label = "example"
        pair: tuple[int, str] = (1, "a")
        ratio: float = param(0.5, ge=0, le=1)
        counts: Sequence[int] = param((1,), gt=0)

    assert Example(pair=[2, "b"]).pair == (2, "b")
    with pytest.raises(TypeError, match=r"example: pair must be a tuple \(an int, a str\), got \('a', 1\)"):
        Example(pair=("a", 1))
    with pytest.raises(ValueError, match=r"ratio must be a finite number in \[0, 1\], got 1.5"):
        Example(ratio=1.5)
    with pytest.raises(ValueError, match=r"counts must be a tuple or list of ints > 0, got \[1, 0\]"):
        Example(counts=[1, 0])
