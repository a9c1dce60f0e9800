"""Multi-Agent Particle Environments (Lowe et al.; Papoudakis et al., appendix A.1)."""

from __future__ import annotations

import inspect
from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from troupe_envs.mpe.adversary import Adversary
from troupe_envs.mpe.env import MPEEnv
from troupe_envs.mpe.predator_prey import PredatorPrey
from troupe_envs.mpe.scenario import Scenario
from troupe_envs.mpe.speaker_listener import SpeakerListener
from troupe_envs.mpe.spread import Spread

SCENARIOS: dict[str, type[Scenario]] = {
    "spread": Spread,
    "speaker_listener": SpeakerListener,
    "adversary": Adversary,
    "predator_prey": PredatorPrey,
}
ENV_PARAMETERS = ("max_cycles", "continuous_actions", "opponent_policy")


def parallel_env(scenario: str, render_mode: str | None = None, task_id: str | None = None, **params: Any) -> MPEEnv:
    """An MPE ``ParallelEnv`` of ``scenario``; ``params`` are the env's and the scenario's parameters."""
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown MPE scenario {scenario!r}; scenarios are {sorted(SCENARIOS)}")
    cls = SCENARIOS[scenario]
    scenario_params = [p for p in inspect.signature(cls.__init__).parameters if p != "self"]
    unknown = [k for k in params if k not in ENV_PARAMETERS and k not in scenario_params]
    if unknown:
        raise TypeError(
            f"mpe {scenario}: unknown parameter {', '.join(map(repr, unknown))}; "
            f"parameters are: {', '.join((*ENV_PARAMETERS, *scenario_params))}"
        )
    env_kwargs = {k: params.pop(k) for k in ENV_PARAMETERS if k in params}
    return MPEEnv(cls(**params), render_mode=render_mode, task_id=task_id, **env_kwargs)


def raw_env(scenario: str, render_mode: str | None = None, **params: Any):
    """The AEC version of :func:`parallel_env` (PettingZoo's conversion)."""
    return parallel_to_aec(parallel_env(scenario, render_mode=render_mode, **params))


__all__ = ["SCENARIOS", "MPEEnv", "Scenario", "parallel_env", "raw_env"]
