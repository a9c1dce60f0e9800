"""Multi-Agent Particle Environments (Lowe et al.; Papoudakis et al., appendix A.1)."""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from troupe_envs._utils.params import build_config
from troupe_envs.mpe.adversary import Adversary
from troupe_envs.mpe.env import MPEEnv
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


def scenario_config(scenario: str, params: dict[str, Any]) -> MPEConfig:
    """The checked parameters (the env's and the scenario's) of ``scenario``."""
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown MPE scenario {scenario!r}; scenarios are {sorted(SCENARIOS)}")
    return build_config(SCENARIOS[scenario].config_class, params)


def parallel_env(scenario: str, render_mode: str | None = None, task_id: str | None = None, **params: Any) -> MPEEnv:
    """An MPE ``ParallelEnv`` of ``scenario``; ``params`` are the fields of its config (:class:`MPEConfig` and more)."""
    config = scenario_config(scenario, params)
    return MPEEnv(SCENARIOS[scenario](config), render_mode=render_mode, task_id=task_id)


def raw_env(scenario: str, render_mode: str | None = None, **params: Any):
    """The AEC version of :func:`parallel_env` (PettingZoo's conversion)."""
    return parallel_to_aec(parallel_env(scenario, render_mode=render_mode, **params))


__all__ = ["SCENARIOS", "MPEConfig", "MPEEnv", "Scenario", "parallel_env", "raw_env", "scenario_config"]
