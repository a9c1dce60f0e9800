"""Multi-Agent Particle Environments (Lowe et al.; Papoudakis et al., appendix A.1).

Each scenario is a family of its own (``FAMILIES["spread"]``, exported by
``troupe_envs.mpe_spread_v0``); ``parallel_env(scenario, ...)`` picks one by name.
"""

from __future__ import annotations

from functools import partial
from typing import Any

from pettingzoo import AECEnv

from troupe_envs._utils.family import Family
from troupe_envs.mpe.adversary import Adversary
from troupe_envs.mpe.env import MPEEnv, MPEVectorEnv
from troupe_envs.mpe.predator_prey import PredatorPrey
from troupe_envs.mpe.scenario import MPEConfig, Scenario
from troupe_envs.mpe.speaker_listener import SpeakerListener
from troupe_envs.mpe.spread import Spread

SCENARIOS: dict[str, type[Scenario]] = {
    "spread": Spread,
    "speaker_listener": SpeakerListener,
    "adversary": Adversary,
    "predator_prey": PredatorPrey,
}


def _play(
    scenario: type[Scenario], config: MPEConfig, render_mode: str | None = None, task_id: str | None = None
) -> MPEEnv:
    """An env playing ``scenario`` with the checked ``config`` (how a scenario's family builds its env)."""
    return MPEEnv(scenario(config), render_mode=render_mode, task_id=task_id)


def _play_vector(
    scenario: type[Scenario],
    config: MPEConfig,
    num_envs: int,
    render_mode: str | None = None,
    task_id: str | None = None,
    seed: int | None = None,
) -> MPEVectorEnv:
    """``num_envs`` copies of ``scenario`` with the checked ``config`` (a scenario family's vector env)."""
    return MPEVectorEnv(scenario(config), num_envs, render_mode=render_mode, task_id=task_id, seed=seed)


FAMILIES: dict[str, Family[MPEConfig, MPEEnv]] = {
    name: Family(scenario.config_class, partial(_play, scenario), vector=partial(_play_vector, scenario))
    for name, scenario in SCENARIOS.items()
}


def family(scenario: str) -> Family[MPEConfig, MPEEnv]:
    """The family of ``scenario`` (``ValueError`` naming the scenarios if there is none)."""
    if scenario not in FAMILIES:
        raise ValueError(f"unknown MPE scenario {scenario!r}; scenarios are {sorted(SCENARIOS)}")
    return FAMILIES[scenario]


def parallel_env(scenario: str, render_mode: str | None = None, task_id: str | None = None, **params: Any) -> MPEEnv:
    """An MPE ``ParallelEnv`` of ``scenario``; ``params`` are the fields of its config (:class:`MPEConfig` and more)."""
    return family(scenario).parallel_env(render_mode=render_mode, task_id=task_id, **params)


def raw_env(scenario: str, render_mode: str | None = None, **params: Any) -> AECEnv:
    """The AEC version of :func:`parallel_env` (PettingZoo's conversion)."""
    return family(scenario).raw_env(render_mode=render_mode, **params)


def scenario_config(scenario: str, params: dict[str, Any]) -> MPEConfig:
    """The checked parameters (the env's and the scenario's) of ``scenario``."""
    return family(scenario).config(params)


__all__ = [
    "FAMILIES",
    "SCENARIOS",
    "MPEConfig",
    "MPEEnv",
    "MPEVectorEnv",
    "Scenario",
    "family",
    "parallel_env",
    "raw_env",
    "scenario_config",
]
