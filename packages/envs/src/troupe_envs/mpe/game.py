"""A particle scenario over a batch of copies: actions to forces, the world's step, rewards, observations, opponents.

The single env (:class:`~troupe_envs.mpe.env.MPEEnv`) plays the batch of one
copy, the vector env (:class:`~troupe_envs.mpe.env.MPEVectorEnv`) the same
rules with many.  The learning agents are the scenario's agents less those
handed to ``opponent_policy``; the fixed policies act inside :meth:`ParticleGame.step`,
on their observation before the step.

Where the learning agents' spaces differ (speaker-listener's speaker sees 3
values and says one of 3 symbols, the listener sees 11 and has 5 moves;
predator-prey's prey sees 14 values, the predators 16), the game presents
them padded to the largest: observations ``[copies, agents, widest]`` with
zeros after each agent's own values, action masks with 0 for the actions an
agent does not have, continuous actions ``[copies, agents, 5]`` of which an
agent reads its own first entries.  ``agent_observation_spaces`` and
``agent_action_spaces`` give each agent's own spaces (the single env's).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from troupe_envs._utils.actions import ActionChecker, BatchActionChecker
from troupe_envs._utils.batched import ALL, BatchedGame, Envs
from troupe_envs.mpe.scenario import Scenario
from troupe_envs.mpe.world import World, WorldCopy, ordered_sum

# Discrete move i -> unit force direction, as the original's integer actions.
MOVES = np.array([[0.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])


class ParticleGame(BatchedGame):
    """``num_envs`` copies of ``scenario`` (its ``config`` holds the time limit, action kind and opponents)."""

    def __init__(self, scenario: Scenario, num_envs: int = 1) -> None:
        super().__init__(num_envs)
        self.scenario = scenario
        self.config = config = scenario.config
        self.max_cycles = config.max_cycles
        self.continuous = config.continuous_actions
        names = [a.name for a in scenario.agents]
        opponents = dict(config.opponent_policy or {})
        unknown = [k for k in opponents if k not in names]
        if unknown:
            raise ValueError(
                f"{config.label}: opponent_policy names unknown agents {unknown}; this scenario's agents are {names}"
            )
        if len(opponents) == len(names):
            raise ValueError(f"{config.label}: opponent_policy cannot take every agent; leave at least one to learn")
        #: ``(agent index, name, policy)`` of each fixed-policy agent
        self.opponents = [(names.index(k), k, p) for k, p in opponents.items()]
        self.learners = np.array([i for i, n in enumerate(names) if n not in opponents])
        self.agents = tuple(names[i] for i in self.learners)
        self.world = world = scenario.make_world(num_envs)

        # each agent's own spaces, then the learners' padded ones
        sizes = scenario.observation_sizes()
        n_actions = [a.utterances if a.utterances else 5 for a in scenario.agents]
        if self.continuous:
            action_spaces = [spaces.Box(0.0, 1.0, (n,), np.float32) for n in n_actions]
        else:
            action_spaces = [spaces.Discrete(n) for n in n_actions]
        #: every scenario agent's spaces, fixed-policy agents included
        self.all_observation_spaces = {n: spaces.Box(-np.inf, np.inf, (d,), np.float32) for n, d in zip(names, sizes)}
        self.all_action_spaces = dict(zip(names, action_spaces))
        self.agent_observation_spaces = {n: self.all_observation_spaces[n] for n in self.agents}
        self.agent_action_spaces = {n: self.all_action_spaces[n] for n in self.agents}
        self._sizes = [sizes[i] for i in self.learners]
        width = max(self._sizes)
        most = max(n_actions[i] for i in self.learners)
        self.observation_space = spaces.Box(-np.inf, np.inf, (width,), np.float32)
        self.action_space = spaces.Box(0.0, 1.0, (most,), np.float32) if self.continuous else spaces.Discrete(most)
        self.state_space = spaces.Box(-np.inf, np.inf, (sum(sizes[i] for i in self.learners),), np.float32)

        # where each agent's observation sits in a copy's features, for each goal: [goals, ...]
        layout = world.layout
        by_goal = [scenario.observation_indices(layout, goal) for goal in scenario.goals]
        pad = layout.zero
        self._obs_reader = _Reader(
            [[np.pad(ix[i], (0, width - len(ix[i])), constant_values=pad) for i in self.learners] for ix in by_goal]
        )
        self._state_reader = _Reader([np.concatenate([ix[i] for i in self.learners]) for ix in by_goal])
        self._agent_readers = [_Reader([ix[j] for ix in by_goal]) for j in range(len(names))]

        self._mask = np.zeros((len(self.learners), most), np.int8)
        for row, i in enumerate(self.learners):
            self._mask[row, : n_actions[i]] = 1
        self._speakers = np.array([i for i, a in enumerate(scenario.agents) if a.utterances > 0], np.int64)
        self._symbols = np.eye(scenario.dim_c)
        self._all_agents = np.arange(len(names))[:, None]
        self._accel = np.array([a.accel if a.movable else 0.0 for a in scenario.agents])[:, None]
        self._force_table = MOVES[None, :, :] * self._accel[:, :, None]  # per agent, each discrete move's force
        self._check_one = ActionChecker(self.all_action_spaces)
        self._check_all = {
            name: BatchActionChecker({name: self.all_action_spaces[name]}, num_envs) for name in opponents
        }

    # ----------------------------------------------------------------- reset
    def reset(self, envs: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        if not len(envs):
            return
        world = self.world
        world.vel[..., envs] = 0.0
        world.comm[..., envs] = 0.0
        self.scenario.reset(world, envs, rngs)
        self.steps[envs] = 0

    def set_state(
        self,
        index: int,
        pos: np.ndarray,
        vel: np.ndarray | None = None,
        comm: np.ndarray | None = None,
        goal: int | None = None,
    ) -> None:
        """Put copy ``index`` in a given state (for tests and hand-made scenarios).

        ``pos``/``vel`` are ``(n_entities, 2)`` (agents first, then landmarks),
        ``comm`` is ``(n_agents, dim_c)``; ``goal`` picks the goal landmark of
        scenarios that have one.
        """
        world = self.world
        shape = (world.n_entities, 2)
        for name, value in (("pos", pos), ("vel", vel)):
            if value is not None and np.shape(value) != shape:
                raise ValueError(f"{name} must have shape {shape} (agents, then landmarks), got {np.shape(value)}")
        if goal is not None and (not self.scenario.has_goal or not 0 <= goal < len(self.scenario.landmarks)):
            raise ValueError(f"goal {goal!r} is not a landmark index of scenario {self.scenario.name!r}")
        if vel is not None:
            world.vel[..., index] = vel
        if comm is not None:
            world.comm[..., index] = comm
        if goal is not None:
            world.goal[index] = goal
        world.place(np.array([index]), np.asarray(pos)[None])

    # ------------------------------------------------------------------ step
    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Apply the learners' checked actions (``[num_envs, n_learners]`` ints, or ``[..., 5]`` floats) and the
        fixed policies' actions, step the world and score it."""
        joint = self._joint(actions)
        world = self.world
        speakers = self._speakers
        if self.continuous:
            if len(speakers):
                world.comm[speakers] = joint[:, speakers, : world.dim_c].transpose(1, 2, 0)
            a = joint.transpose(1, 2, 0)  # [agents, 5, copies]
            u = np.stack((a[:, 2] - a[:, 1], a[:, 4] - a[:, 3]), axis=1)
            u *= self._accel[:, None]
        else:
            if len(speakers):
                world.comm[speakers] = self._symbols[joint[:, speakers]].transpose(1, 2, 0)
            # [agents, 2, copies]; speakers do not move: their force is 0
            u = self._force_table[self._all_agents, joint.T].transpose(0, 2, 1)
        world.step(u)
        rewards = self.scenario.rewards(world)  # [agents, copies]
        if self.scenario.shared_reward:
            rewards = np.repeat(ordered_sum(rewards)[:, None], len(self.learners), axis=1)
        else:
            rewards = np.ascontiguousarray(rewards[self.learners].T)
        terminated = np.zeros(self.num_envs, bool)
        return rewards, terminated, self.time_limit(terminated)

    def _joint(self, actions: np.ndarray) -> np.ndarray:
        """Every agent's action: the learners' ``actions`` and the fixed policies'."""
        if not self.opponents:
            return actions
        joint = np.zeros((self.num_envs, len(self._all_agents), *actions.shape[2:]), actions.dtype)
        joint[:, self.learners] = actions
        for j, name, policy in self.opponents:  # all checked before any is applied
            chosen = self._opponent_actions(j, name, policy)
            if self.continuous:
                joint[:, j, : chosen.shape[1]] = chosen
            else:
                joint[:, j] = chosen
        return joint

    def _opponent_actions(self, j: int, name: str, policy: Any) -> np.ndarray:
        """Agent ``j``'s actions from its fixed policy, checked against its space, on its observation now."""
        obs = self.observations_of(j)
        if hasattr(policy, "batch"):
            chosen = np.asarray(policy.batch(obs))
            try:
                return self._check_all[name](chosen[:, None])[:, 0]
            except ValueError as err:
                raise ValueError(f"opponent_policy[{name!r}] returned bad actions: {err}") from None
        checked = []
        for env, o in enumerate(obs):
            value = policy(o)
            try:
                checked.append(self._check_one.one(name, value))
            except ValueError as err:
                where = f" in env {env}" if self.num_envs > 1 else ""
                raise ValueError(f"opponent_policy[{name!r}] returned a bad action{where}: {err}") from None
        return np.array(checked)

    # ------------------------------------------------------------ what is seen
    def observations(self, envs: Envs = ALL) -> np.ndarray:
        return self._obs_reader(self.world, envs)

    def observations_of(self, j: int, envs: Envs = ALL) -> np.ndarray:
        """Scenario agent ``j``'s own observation (fixed-policy agents too), ``[len(envs), its size]``."""
        return self._agent_readers[j](self.world, envs)

    def agent_observations(self) -> list[np.ndarray]:
        return [row[:size] for row, size in zip(self.observations()[0], self._sizes)]

    def action_masks(self, envs: Envs = ALL) -> np.ndarray | None:
        """All ones but for padding (None with continuous actions, which have no masks)."""
        if self.continuous:
            return None
        return np.broadcast_to(self._mask, (len(self.steps[envs]), *self._mask.shape)).copy()

    def agent_action_masks(self) -> list[np.ndarray] | None:
        if self.continuous:
            return None
        return [mask[: space.n].copy() for mask, space in zip(self._mask, self.agent_action_spaces.values())]

    def one_copy_actions(self, chosen: list[Any]) -> np.ndarray:
        if not self.continuous:
            return np.array((chosen,), np.int64)
        batch = np.zeros((1, len(chosen), *self.action_space.shape))
        for j, action in enumerate(chosen):
            batch[0, j, : len(action)] = action
        return batch

    def states(self, envs: Envs = ALL) -> np.ndarray:
        return self._state_reader(self.world, envs)

    def render_rgb(self, index: int) -> np.ndarray:
        from troupe_envs.mpe.rendering import render_rgb

        world = self.world.view(index)
        return render_rgb(world, self.scenario.entity_colors(world.goal))

    def view(self, index: int) -> tuple[WorldCopy, ScenarioCopy]:
        """Copy ``index``'s world and scenario, seen without the copy axis."""
        world = self.world.view(index)
        return world, ScenarioCopy(self.scenario, world)


class _Reader:
    """Reads the features at positions ``index[goal]`` of a world's copies (``index`` ``[goals, *shape]``): float32
    ``[copies, *shape]``; only the few positions that depend on the goal are gathered copy by copy."""

    def __init__(self, index: Sequence[Any]) -> None:
        index = np.array(index)
        self.base = index[0]
        flat = index.reshape(len(index), -1)
        self.varying = np.flatnonzero((flat != flat[0]).any(axis=0))
        self.by_goal = flat[:, self.varying]

    def __call__(self, world: World, envs: Envs) -> np.ndarray:
        features = world.features
        out = features.T[envs][:, self.base].astype(np.float32)
        if len(self.varying):
            picked = self.by_goal[world.goal[envs]] * world.num_envs + world.copies[envs][:, None]
            out.reshape(len(out), -1)[:, self.varying] = features.ravel()[picked]
        return out


class ScenarioCopy:
    """The scenario as one copy plays it: its entities and parameters, that copy's ``goal`` (an int) and
    ``rewards(world)`` of that copy's :class:`~troupe_envs.mpe.world.WorldCopy` (``[n_agents]``)."""

    def __init__(self, scenario: Scenario, world: WorldCopy) -> None:
        self.scenario, self._world = scenario, world
        self.name, self.config, self.shared_reward = scenario.name, scenario.config, scenario.shared_reward
        self.agents, self.landmarks, self.n_agents = scenario.agents, scenario.landmarks, scenario.n_agents
        self.landmark_ids = scenario.landmark_ids

    @property
    def goal(self) -> int:
        return self._world.goal

    def rewards(self, world: WorldCopy) -> np.ndarray:
        """Each agent's reward in the state of ``world`` (this scenario's copy)."""
        return self.scenario.rewards(world.world)[:, world.index]

    def entity_colors(self) -> list[tuple[float, float, float]]:
        return self.scenario.entity_colors(self.goal)
