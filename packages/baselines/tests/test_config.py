"""Hyperparameter types and ranges, for every algorithm: refused values name the field, the value and the range."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from troupe_baselines import ALGORITHMS
from troupe_baselines.common.config import TABLE_END, TABLE_START, defaults_table, rules

# field: values it refuses, as (value, error); fields an algorithm lacks are skipped
REFUSED = {
    "learning_rate": [
        (0, ValueError),
        (-1e-3, ValueError),
        (math.nan, ValueError),
        (math.inf, ValueError),
        ("fast", TypeError),
    ],
    "gamma": [(0, ValueError), (2, ValueError), (1.0001, ValueError)],
    "hidden_dim": [(0, ValueError), (2.5, TypeError), (True, TypeError)],
    "grad_norm_clip": [(0, ValueError), (-1, ValueError)],
    "n_envs": [(0, ValueError), (1.0, TypeError)],
    "use_rnn": [("False", TypeError), (0, TypeError), (None, TypeError)],
    "standardise_rewards": [("running", ValueError), (2, TypeError)],
    "reward_scalarisation": [("max", ValueError), (None, TypeError)],
    "buffer_size": [(0, ValueError)],
    "batch_size": [(-4, ValueError), (8.5, TypeError)],
    "target_update_interval": [(0, ValueError), (-0.5, ValueError)],
    "target_cache_mib": [(-1, ValueError)],
    "train_every": [(0, ValueError)],
    "epsilon_start": [(1.5, ValueError), (-0.1, ValueError)],
    "epsilon_finish": [(-0.01, ValueError)],
    "evaluation_epsilon": [(2, ValueError)],
    "epsilon_anneal_time": [(-1, ValueError), (0.5, TypeError)],
    "mixing_embed_dim": [(0, ValueError)],
    "hypernet_layers": [(3, ValueError), ("2", TypeError)],
    "hypernet_embed": [(0, ValueError)],
    "entropy_coef": [(-0.01, ValueError)],
    "q_nstep": [(0, ValueError)],
    "td_lambda": [(1.5, ValueError), (-0.1, ValueError)],
    "epochs": [(0, ValueError)],
    "eps_clip": [(0, ValueError), (1.5, ValueError), (None, TypeError)],
    "rollout_steps": [(0, ValueError), (2.5, TypeError)],
    "critic_inputs": [("both", ValueError)],
    "actor_others": [("target", ValueError)],
    "actor_reg": [(-1, ValueError)],
    "gumbel_temperature": [(0, ValueError)],
    "evaluation_greedy": [("yes", TypeError)],
}
# values at the edges, and the ones that mean "off", that must still pass
ACCEPTED = {
    "learning_rate": [1, np.float32(1e-3)],
    "gamma": [1, 1e-6],
    "hidden_dim": [np.int64(8)],
    "target_cache_mib": [0],
    "epsilon_start": [0, 1],
    "epsilon_finish": [0.0],
    "evaluation_epsilon": [0],
    "epsilon_anneal_time": [0],
    "entropy_coef": [0],
    "actor_reg": [0],
    "td_lambda": [0, 1, None],
    "eps_clip": [1],
    "rollout_steps": [1, None],
    "target_update_interval": [1, 0.5, 3],
    "hypernet_layers": [1],
    "standardise_rewards": [False, "batch"],
}


def fields_of(cls, table):
    names = set(rules(cls.config_class))
    return [(name, value) for name, cases in table.items() if name in names for value in cases]


@pytest.mark.parametrize("cls", ALGORITHMS.values(), ids=ALGORITHMS.keys())
def test_every_field_has_a_type_and_a_range(cls):
    for name, rule in rules(cls.config_class).items():
        if int in rule.kinds or float in rule.kinds:
            assert str(rule.bounds), f"{cls.config_class.__name__}.{name} has no range"
        assert str not in rule.kinds, f"{cls.config_class.__name__}.{name} takes any string; give its Literal choices"
    assert fields_of(cls, REFUSED), "no refused value covers this algorithm"


@pytest.mark.parametrize("cls", ALGORITHMS.values(), ids=ALGORITHMS.keys())
def test_refused_hyperparameters_name_the_field_the_value_and_the_range(cls):
    for name, (value, error) in fields_of(cls, REFUSED):
        with pytest.raises(error) as caught:
            cls(None, **{name: value})  # refused by the config, before the missing env matters
        message = str(caught.value)
        assert f"{cls.config_class.__name__}.{name} must be " in message and message.endswith(f"got {value!r}"), message
    description = rules(cls.config_class)["gamma"].describe()
    assert description == "a number in (0, 1]"


@pytest.mark.parametrize("cls", ALGORITHMS.values(), ids=ALGORITHMS.keys())
def test_edge_values_and_off_switches_pass(cls):
    for name, value in fields_of(cls, ACCEPTED):
        config = cls.config_class(**{name: value})
        assert getattr(config, name) == value or (value is None and getattr(config, name) is None)
    cls.config_class()  # the defaults themselves


@pytest.mark.parametrize("name", ["qmix", "maddpg"])
def test_a_batch_larger_than_the_buffer_is_refused(name):
    cls = ALGORITHMS[name]
    with pytest.raises(ValueError, match=r"batch_size \(64\) must be at most buffer_size \(50\)"):
        cls(None, batch_size=64, buffer_size=50)
    cls.config_class(batch_size=50, buffer_size=50)


# hyperparameters an algorithm does not read are refused, naming the valid ones (issue 15)
NOT_READ = {
    "coma": ["eps_clip", "epochs", "common_reward", "buffer_size"],
    "iql": ["mixing_embed_dim", "hypernet_layers", "entropy_coef"],
    "vdn": ["hypernet_layers", "mixing_embed_dim", "common_reward"],
    "qmix": ["common_reward", "rollout_steps"],
    "ia2c": ["eps_clip", "epochs", "critic_hidden_dim", "buffer_size"],
    "central_v": ["eps_clip", "epsilon_start"],
    "ippo": ["critic_hidden_dim", "double_q"],
    "mappo": ["critic_inputs", "batch_size"],
    "maddpg": ["entropy_coef", "rollout_steps", "double_q"],
}


@pytest.mark.parametrize("name", sorted(NOT_READ))
def test_hyperparameters_an_algorithm_does_not_read_are_refused(name):
    cls = ALGORITHMS[name]
    for key in NOT_READ[name]:
        with pytest.raises(TypeError, match=f"{cls.__name__} has no hyperparameter {key!r}") as caught:
            cls(None, **{key: 1})
        assert "learning_rate" in str(caught.value)  # the valid ones are listed


def test_each_config_holds_exactly_what_its_algorithm_reads():
    fields = {name: {f.name for f in dataclasses.fields(cls.config_class)} for name, cls in ALGORITHMS.items()}
    assert {"mixing_embed_dim", "hypernet_layers", "hypernet_embed"} <= fields["qmix"]
    assert not {"mixing_embed_dim", "hypernet_layers", "hypernet_embed"} & (fields["vdn"] | fields["iql"])
    assert {"epochs", "eps_clip"} <= fields["ippo"] & fields["mappo"]
    assert not {"epochs", "eps_clip"} & (fields["ia2c"] | fields["central_v"] | fields["coma"])
    assert "critic_hidden_dim" in fields["coma"]  # the critic's width, hard-coded before
    team_only = {"vdn", "qmix", "coma"}
    assert all(("common_reward" in fields[name]) != (name in team_only) for name in fields)


def test_annotations_are_the_type_check():
    with pytest.raises(TypeError, match=r"rollout_steps must be None or an integer >= 1, got 2.5"):
        ALGORITHMS["ia2c"](None, rollout_steps=2.5)


def test_the_readme_table_is_the_configs_defaults():
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    start, end = readme.index(TABLE_START), readme.index(TABLE_END)
    assert readme[start + len(TABLE_START) : end].strip() == defaults_table(ALGORITHMS).strip(), (
        "regenerate it: python tools/hyperparameter_table.py"
    )
