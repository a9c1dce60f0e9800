"""A particle scenario as a PettingZoo ``ParallelEnv``.

| | |
|---|---|
| Import | `troupe_envs.make("mpe/spread-v0")`, or `from troupe_envs import mpe_spread_v0` |
| Actions | `Discrete(5)`: 0 none, 1 -x, 2 +x, 3 -y, 4 +y (speaker: `Discrete(3)`); `Box(0, 1)` if continuous |
| Observations | `Box(-inf, inf)` float32 vectors (layout in each scenario's docstring) |
| State | the learning agents' observations, concatenated |
| Episode | truncated after `max_cycles` (25) steps; never terminates |
| Rules | `rules="original"` (the original MPE's, which the paper played) or `"mpe2"` |

``opponent_policy={"adversary_0": fn}`` hands agents to fixed policies: each
``fn(observation) -> action`` is called inside ``step()`` with that agent's
observation, and the agent no longer appears in ``possible_agents``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from troupe_envs._utils.actions import ActionChecker
from troupe_envs._utils.base import TroupeParallelEnv
from troupe_envs.mpe.rendering import render_rgb
from troupe_envs.mpe.scenario import Layout, Scenario

# Discrete move i -> unit force direction, as the original's integer actions.
MOVES = np.array([[0.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])


class MPEEnv(TroupeParallelEnv):
    """A Multi-Agent Particle Environment scenario; build one with ``troupe_envs.make``."""

    metadata: ClassVar[dict[str, Any]] = {
        "name": "mpe_v0",
        "render_modes": ["human", "rgb_array"],
        "render_fps": 10,
        "is_parallelizable": True,
    }

    def __init__(self, scenario: Scenario, render_mode: str | None = None, task_id: str | None = None) -> None:
        """Play ``scenario``; its ``config`` also holds the env's parameters (time limit, action kind, opponents)."""
        super().__init__(render_mode, task_id)
        self.config = config = scenario.config
        self.scenario = scenario
        self.metadata = {**self.metadata, "name": f"mpe_{scenario.name}_v0"}
        self.max_cycles = config.max_cycles
        self.continuous_actions = continuous_actions = config.continuous_actions
        names = [a.name for a in scenario.agents]
        opponents = dict(config.opponent_policy or {})
        unknown = [k for k in opponents if k not in names]
        if unknown:
            raise ValueError(
                f"{config.label}: opponent_policy names unknown agents {unknown}; this scenario's agents are {names}"
            )
        if len(opponents) == len(names):
            raise ValueError(f"{config.label}: opponent_policy cannot take every agent; leave at least one to learn")
        self._opponents = [(names.index(k), k, p) for k, p in opponents.items()]
        self._learners = np.array([i for i, n in enumerate(names) if n not in opponents])
        self.possible_agents = [names[i] for i in self._learners]

        self.world = scenario.make_world()
        self._layout = Layout(self.world.n_entities, scenario.n_agents, scenario.dim_c)
        self._colours = np.array([lm.color for lm in scenario.landmarks], dtype=np.float64).ravel()
        self._speaks = np.array([a.utterances > 0 for a in scenario.agents])
        self._speaker_ids = np.flatnonzero(self._speaks).tolist()
        self._symbols = np.eye(scenario.dim_c)
        self._all_agents = np.arange(scenario.n_agents)
        self._n_actions = [a.utterances if a.utterances else 5 for a in scenario.agents]
        # per agent, the force of each discrete action (zero for speakers)
        accel = np.array([a.accel if a.movable else 0.0 for a in scenario.agents])
        self._force_table = MOVES[None, :, :] * accel[:, None, None]
        self._accel = accel

        self.world.pos[:] = 0.0
        self._index = scenario.observation_indices(self._layout)
        sizes = [len(ix) for ix in self._index]
        all_obs_spaces = [spaces.Box(-np.inf, np.inf, (d,), np.float32) for d in sizes]
        #: every scenario agent's observation space, fixed-policy agents included
        self.all_observation_spaces = dict(zip(names, all_obs_spaces))
        if continuous_actions:
            all_action_spaces = [spaces.Box(0.0, 1.0, (n,), np.float32) for n in self._n_actions]
        else:
            all_action_spaces = [spaces.Discrete(n) for n in self._n_actions]
        self._actions = ActionChecker(dict(zip(names, all_action_spaces)))
        self.observation_spaces = {names[i]: all_obs_spaces[i] for i in self._learners}
        self.action_spaces = {names[i]: all_action_spaces[i] for i in self._learners}
        state_size = sum(sizes[i] for i in self._learners)
        self.state_space = spaces.Box(-np.inf, np.inf, (state_size,), np.float32)
        self._masks = [np.ones(n, np.int8) for n in self._n_actions]
        self._obs: list[np.ndarray] = []
        self.steps = 0

    # ------------------------------------------------------------- PettingZoo
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        rng = self._seed(seed)
        world = self.world
        world.vel[:] = 0.0
        world.comm[:] = 0.0
        self.scenario.reset(rng, world)
        self._index = self.scenario.observation_indices(self._layout)
        self.steps = 0
        self.agents = self.possible_agents[:]
        self._observe()
        if self.render_mode == "human":
            self.render()
        return self._learner_obs(), self._infos()

    def step(self, actions: dict[str, Any]):
        chosen = self._checked_actions(actions)
        n = self.scenario.n_agents
        world = self.world
        if self._opponents:
            learned = chosen
            chosen = [None] * n
            for i, value in zip(self._learners, learned):
                chosen[i] = value
            for i, name, policy in self._opponents:
                chosen[i] = self._check_opponent_action(name, policy(self._obs[i]))
        if self.continuous_actions:
            u = np.zeros((n, 2))
            for i, a in enumerate(chosen):
                if self._speaks[i]:
                    world.comm[i] = a
                else:
                    u[i] = (a[2] - a[1], a[4] - a[3])
            u *= self._accel[:, None]
        else:
            for i in self._speaker_ids:
                world.comm[i] = self._symbols[chosen[i]]
                chosen[i] = 0  # speakers do not move
            u = self._force_table[self._all_agents, chosen]
        world.step(u)
        self.steps += 1
        self._observe()
        rewards = self.scenario.rewards(world)
        agents = self.possible_agents
        if self.scenario.shared_reward:
            reward_dict = dict.fromkeys(agents, float(rewards.sum()))
        else:
            reward_dict = dict(zip(agents, rewards[self._learners].tolist()))
        truncated = self.steps >= self.max_cycles
        if truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return (
            self._learner_obs(),
            reward_dict,
            dict.fromkeys(agents, False),
            dict.fromkeys(agents, truncated),
            self._infos(),
        )

    def state(self) -> np.ndarray:
        self._require_started("state()")
        return np.concatenate([self._obs[i] for i in self._learners])

    def _render_frame(self) -> np.ndarray:
        return render_rgb(self.world, self.scenario.entity_colors())

    def set_world_state(
        self,
        pos: np.ndarray,
        vel: np.ndarray | None = None,
        comm: np.ndarray | None = None,
        goal: int | None = None,
    ) -> None:
        """Put the world in a given state (for tests and hand-made scenarios).

        ``pos``/``vel`` are ``(n_entities, 2)`` (agents first, then landmarks),
        ``comm`` is ``(n_agents, dim_c)``; ``goal`` picks the goal landmark of
        scenarios that have one.  Observations are recomputed.
        """
        self._require_started("set_world_state()")
        world = self.world
        shape = (world.n_entities, 2)
        for name, value in (("pos", pos), ("vel", vel)):
            if value is not None and np.shape(value) != shape:
                raise ValueError(f"{name} must have shape {shape} (agents, then landmarks), got {np.shape(value)}")
        world.pos[:] = pos
        if vel is not None:
            world.vel[:] = vel
        if comm is not None:
            world.comm[:] = comm
        if goal is not None:
            if not hasattr(self.scenario, "goal") or not 0 <= goal < len(self.scenario.landmarks):
                raise ValueError(f"goal {goal!r} is not a landmark index of scenario {self.scenario.name!r}")
            self.scenario.goal = goal
        self._index = self.scenario.observation_indices(self._layout)
        self._observe()

    # ---------------------------------------------------------------- helpers
    def _observe(self) -> None:
        """Recompute the pairwise geometry and every agent's observation."""
        world = self.world
        world.update_pairwise()
        features = np.concatenate(
            (world.vel.ravel(), world.pos.ravel(), world.delta.ravel(), world.comm.ravel(), self._colours),
            dtype=np.float32,
            casting="same_kind",
        )
        self._obs = [features[ix] for ix in self._index]

    def _learner_obs(self) -> dict[str, np.ndarray]:
        obs = self._obs
        if not self._opponents:
            return dict(zip(self.possible_agents, obs))
        return {name: obs[i] for name, i in zip(self.possible_agents, self._learners)}

    def _infos(self) -> dict[str, dict[str, np.ndarray]]:
        if self.continuous_actions:
            return {a: {} for a in self.possible_agents}
        masks = self._masks
        return {name: {"action_mask": masks[i].copy()} for name, i in zip(self.possible_agents, self._learners)}

    def _check_opponent_action(self, name: str, value: Any) -> Any:
        try:
            return self._actions.one(name, value)
        except ValueError as err:
            raise ValueError(f"opponent_policy[{name!r}] returned a bad action: {err}") from None

    def __repr__(self) -> str:
        head = self.task_id or self.scenario.name
        extra = []
        if self.continuous_actions:
            extra.append("continuous_actions=True")
        if self.max_cycles != 25:
            extra.append(f"max_cycles={self.max_cycles}")
        if self._opponents:
            extra.append(f"opponents={[name for _, name, _ in self._opponents]}")
        return f"<MPEEnv {head}{': ' + ', '.join(extra) if extra else ''}>"
