"""The rules of the multi-robot warehouse over a batch of copies: moving, turning, loading, delivering.

Every array has the copies on its first axis.  Cells are flat indices
``y * cols + x``; the grids ``agent_at`` (robot index + 1, or 0) and
``shelf_at`` (shelf id + 1, or 0; carried shelves included) have one more
cell, off the floor, that is always empty, and ``requested`` one more shelf
in front, column 0, "no shelf", that is never requested, so that both are
indexed by what the grids hold.  The single env is the batch of one copy
(:class:`~troupe_envs.rware.env.RWAREEnv`), the vector env the same rules with
many (:class:`~troupe_envs.rware.env.RWAREVectorEnv`).  Random draws replay the
original ``rware`` 2.0.0 call for call, each copy from its own generator, so
the same seed gives the same start and the same requests.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from troupe_envs._utils.batched import ALL, BatchedGame, Envs
from troupe_envs.rware import observations
from troupe_envs.rware.config import RWAREConfig
from troupe_envs.rware.layout import Layout
from troupe_envs.rware.moves import resolve_moves
from troupe_envs.rware.view import GameCopy

NOOP, FORWARD, LEFT, RIGHT, TOGGLE_LOAD = range(5)
ACTION_NAMES = ("NOOP", "FORWARD", "LEFT", "RIGHT", "TOGGLE_LOAD")
UP, DOWN, LEFT_DIR, RIGHT_DIR = range(4)  # headings, as the original's Direction
# turning: the clockwise order of headings
_CLOCKWISE = (UP, RIGHT_DIR, DOWN, LEFT_DIR)
TURN_RIGHT = tuple(_CLOCKWISE[(_CLOCKWISE.index(d) + 1) % 4] for d in range(4))
TURN_LEFT = tuple(_CLOCKWISE[(_CLOCKWISE.index(d) - 1) % 4] for d in range(4))
# the heading after each action, by [action, heading]
_TURN = np.array([TURN_LEFT if a == LEFT else TURN_RIGHT if a == RIGHT else tuple(range(4)) for a in range(5)])


class WarehouseGame(BatchedGame):
    """``num_envs`` warehouses: ``reset(envs, rngs)`` spawns, ``step(actions)`` applies the rules."""

    def __init__(self, config: RWAREConfig, num_envs: int = 1) -> None:
        super().__init__(num_envs)
        self.config = config
        if config.layout is not None:
            self.layout = layout = Layout.parse(config.layout)
        else:
            self.layout = layout = Layout.generate(config.shelf_columns, config.shelf_rows, config.column_height)
        self.rows, self.cols = rows, cols = layout.rows, layout.cols
        self.cells = cells = rows * cols
        self.n = n = config.n_agents
        home = np.array([y * cols + x for x, y in layout.shelf_cells], np.int64)  # shelf id -> start cell
        self.n_shelves = shelves = len(home)
        if n > cells:
            raise ValueError(f"rware: n_agents={n} robots do not fit in a {rows}x{cols} warehouse")
        if config.queue_size >= shelves:
            raise ValueError(
                f"rware: request_queue_size {config.queue_size} must be below the {shelves} shelves, "
                "so that a delivered request can be replaced by an unrequested shelf"
            )
        self.max_cycles = config.max_cycles
        self.agents = tuple(f"agent_{i}" for i in range(n))
        bits = config.msg_bits
        self.action_space = spaces.MultiDiscrete([5] + [2] * bits) if bits else spaces.Discrete(5)
        self.observation_space = observations.observation_space(config, rows, cols)
        self._array_space = observations.array_space(config, rows, cols)
        self.state_space = observations.state_space(n, shelves)
        self._observe = observations.Observer(config, layout)
        self.highway = np.array(layout.highway).ravel()  # whether each cell is a corridor
        self.goal_cells = [y * cols + x for x, y in layout.goals]
        self._goal_array = np.array(self.goal_cells)
        y, x = np.divmod(np.arange(cells), cols)
        #: the cell ahead of each (cell, heading), clamped to the floor as the original
        up, down = np.maximum(y - 1, 0) * cols + x, np.minimum(y + 1, rows - 1) * cols + x
        left, right = y * cols + np.maximum(x - 1, 0), y * cols + np.minimum(x + 1, cols - 1)
        self.ahead = np.stack([up, down, left, right], axis=1)
        self.home_cells = home
        self._mask_width = 5 + 2 * bits  # MultiDiscrete masks side by side
        #: where each copy's row starts in the flattened grids and in the flattened ``requested``
        self.grid_offsets = np.arange(num_envs) * (cells + 1)
        self.shelf_offsets = np.arange(num_envs) * (shelves + 1)
        self._robot_offsets = (np.arange(num_envs) * n)[:, None]
        # the state of every copy
        self.cell = np.zeros((num_envs, n), np.int64)
        self.dir = np.zeros((num_envs, n), np.int64)
        self.carrying = np.full((num_envs, n), -1, np.int64)  # shelf id or -1
        self.has_delivered = np.zeros((num_envs, n), bool)
        self.message = np.zeros((num_envs, n, bits), np.int64)
        self.shelf_cell = np.tile(home, (num_envs, 1))
        self.requests = np.zeros((num_envs, config.queue_size), np.int64)  # requested shelf ids, in queue order
        self.requested = np.zeros((num_envs, shelves + 1), bool)
        self.agent_at = np.zeros((num_envs, cells + 1), np.int64)
        self.shelf_at = np.zeros((num_envs, cells + 1), np.int64)
        self.inactive_steps = np.zeros(num_envs, np.int64)
        #: whether the last step broke a tie between equally long chains of moves
        self.last_tie = np.zeros(num_envs, bool)

    # ----------------------------------------------------------------- reset
    def reset(self, envs: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        if not len(envs):
            return
        n, queue = self.n, self.config.queue_size
        cells, shelves = self.cells, self.n_shelves
        draws = [
            (rng.choice(cells, size=n, replace=False), rng.choice(4, size=n), rng.choice(shelves, queue, replace=False))
            for rng in rngs
        ]
        self.cell[envs] = [spots for spots, _, _ in draws]
        self.dir[envs] = [headings for _, headings, _ in draws]
        self.requests[envs] = [requests for _, _, requests in draws]
        self.carrying[envs] = -1
        self.has_delivered[envs] = False
        self.message[envs] = 0
        self.shelf_cell[envs] = self.home_cells
        self.steps[envs] = 0
        self.inactive_steps[envs] = 0
        self._placed(envs)

    def _placed(self, envs: np.ndarray) -> None:
        """The grids and the request flags of copies ``envs`` from their robots, shelves and requests."""
        at = np.arange(len(envs))[:, None]
        agent_at = np.zeros((len(envs), self.cells + 1), np.int64)
        agent_at[at, self.cell[envs]] = np.arange(1, self.n + 1)
        self.agent_at[envs] = agent_at
        shelf_at = np.zeros((len(envs), self.cells + 1), np.int64)
        shelf_at[at, self.shelf_cell[envs]] = np.arange(1, self.n_shelves + 1)
        self.shelf_at[envs] = shelf_at
        requested = np.zeros((len(envs), self.n_shelves + 1), bool)
        requested[at, self.requests[envs] + 1] = True
        self.requested[envs] = requested

    # ------------------------------------------------------------------ step
    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Apply one joint action per copy (ints in 0..4; with message bits ``[..., 1 + msg_bits]``, the move
        first).  Moves resolve on the state before the step (:mod:`~troupe_envs.rware.moves`), and so does
        loading: TOGGLE_LOAD picks up the shelf under an unloaded robot and puts a carried one down off the
        corridors.  Then requested shelves on goals are delivered."""
        if self.config.msg_bits:
            self.message[:] = actions[..., 1:]
            actions = actions[..., 0]
        cell, carrying = self.cell, self.carrying
        rewards = np.zeros(cell.shape)
        target = np.where(actions == FORWARD, self.ahead[cell, self.dir], cell)
        there = target + self.grid_offsets[:, None]
        ahead = self.agent_at.take(there) - 1  # the robot in each target cell, or -1
        loaded = carrying >= 0
        if np.count_nonzero(loaded):  # a loaded robot cannot drive under a standing shelf
            ahead_loaded = (ahead >= 0) & (carrying.take(np.maximum(ahead, 0) + self._robot_offsets) >= 0)
            blocked = loaded & (target != cell) & (self.shelf_at.take(there) > 0) & ~ahead_loaded
            target = np.where(blocked, cell, target)
        moving, self.last_tie = resolve_moves(cell, target, ahead, self.cols)
        toggles = actions == TOGGLE_LOAD
        if np.count_nonzero(toggles):
            self._toggle(toggles, loaded, rewards)
        if np.count_nonzero(moving):
            self._move(moving, target)
        self.dir = _TURN[actions, self.dir]
        delivered = self._deliver(rewards)
        self.inactive_steps += 1
        if delivered is not None:
            self.inactive_steps[delivered] = 0
        terminated = np.zeros(self.num_envs, bool)
        truncated = self.time_limit(terminated)
        if self.config.max_inactivity_steps is not None:
            truncated |= self.inactive_steps >= self.config.max_inactivity_steps
        return rewards, terminated, truncated

    def _toggle(self, toggles: np.ndarray, loaded: np.ndarray, rewards: np.ndarray) -> None:
        under = self.shelf_at.take(self.cell + self.grid_offsets[:, None])  # toggling robots stay where they are
        pick = toggles & ~loaded & (under > 0)
        drop = toggles & loaded & ~self.highway[self.cell]
        if self.config.reward_type == "two_stage":
            rewards += 0.5 * (drop & self.has_delivered)
        self.has_delivered &= ~drop
        self.carrying = np.where(pick, under - 1, np.where(drop, -1, self.carrying))

    def _move(self, moving: np.ndarray, target: np.ndarray) -> None:
        """Move the robots that move, and the shelves they carry, and update the grids."""
        envs, robots = np.nonzero(moving)
        old, new = self.cell[envs, robots], target[envs, robots]
        self.agent_at[envs, old] = 0
        self.agent_at[envs, new] = robots + 1
        self.cell[envs, robots] = new
        shelf = self.carrying[envs, robots]
        loaded = shelf >= 0
        if loaded.any():
            envs, old, new, shelf = envs[loaded], old[loaded], new[loaded], shelf[loaded]
            self.shelf_at[envs, old] = 0
            self.shelf_at[envs, new] = shelf + 1
            self.shelf_cell[envs, shelf] = new

    def _deliver(self, rewards: np.ndarray) -> np.ndarray | None:
        """Fulfil the requests whose shelves stand on goals, goal by goal, each replaced by a uniformly drawn
        unrequested shelf (the copy's generator, as the original: ``rng.choice`` of the unrequested count); which
        copies delivered, None when none did."""
        on_goals = self.shelf_at[:, self._goal_array] + self.shelf_offsets[:, None]
        if not np.count_nonzero(self.requested.take(on_goals)):  # (a delivery can only follow another)
            return None
        delivered = np.zeros(self.num_envs, bool)
        reward_type = self.config.reward_type
        for goal in self.goal_cells:
            shelf = self.shelf_at[:, goal]  # id + 1, or 0
            hit = self.requested.take(shelf + self.shelf_offsets)
            if not np.count_nonzero(hit):
                continue
            envs = np.flatnonzero(hit)
            shelf = shelf[envs]
            free = ~self.requested[envs, 1:]
            counts = free.sum(axis=1).tolist()
            picks = np.array([int(self.rngs[e].choice(c)) for e, c in zip(envs.tolist(), counts)])
            new = (np.cumsum(free, axis=1) > picks[:, None]).argmax(axis=1) + 1
            slot = (self.requests[envs] == (shelf - 1)[:, None]).argmax(axis=1)
            self.requests[envs, slot] = new - 1
            self.requested[envs, shelf] = False
            self.requested[envs, new] = True
            agent = self.agent_at[envs, goal] - 1
            if reward_type == "global":
                rewards[envs] += 1.0
            elif reward_type == "individual":
                rewards[envs, agent] += 1.0
            else:
                self.has_delivered[envs, agent] = True
                rewards[envs, agent] += 0.5
            delivered[envs] = True
        return delivered

    # ------------------------------------------------------------ what is seen
    def observations(self, envs: Envs = ALL) -> np.ndarray | dict[str, Any]:
        return self._observe(self, envs)

    @property
    def array_observation_space(self) -> spaces.Space:
        return self._array_space

    def agent_observations(self, index: int = 0) -> list[Any]:
        return self._observe.agent_observations(self.observations(ALL if self.num_envs == 1 else np.array([index])))

    def action_masks(self, envs: Envs = ALL) -> np.ndarray:
        """All ones: every action is always allowed (with message bits, the masks of ``[5, 2, ...]`` side by side)."""
        return np.ones((len(self.cell[envs]), self.n, self._mask_width), np.int8)

    def agent_action_masks(self) -> Sequence[Any]:
        """Copy 0's masks as the single env hands them out; with message bits a tuple per agent, a mask for each
        part of ``MultiDiscrete([5, 2, ...])``."""
        masks = self.action_masks()[0]
        if not self.config.msg_bits:
            return masks
        return [tuple(np.split(mask, np.arange(5, self._mask_width, 2))) for mask in masks]

    def states(self, envs: Envs = ALL) -> np.ndarray:
        return self._observe.state(self, envs)

    def render_rgb(self, index: int) -> np.ndarray:
        from troupe_envs.rware.rendering import render_rgb

        return render_rgb(self.view(index))

    def view(self, index: int) -> GameCopy:
        """Copy ``index`` of the batch, read as plain Python values."""
        return GameCopy(self, index)

    # --------------------------------------------------------------- set_state
    def set_state(
        self,
        index: int,
        agents: list[tuple[int, int, int]],
        carrying: list[int | None] | None = None,
        shelves: dict[int, tuple[int, int]] | None = None,
        requests: list[int] | None = None,
    ) -> None:
        """Place copy ``index``'s agents as ``(x, y, heading)``; ``carrying[i]`` a shelf id or None (None: nobody
        carries); ``shelves`` moves shelves ``{id: (x, y)}``; ``requests`` sets the queue (``request_queue_size``
        distinct shelf ids).

        For tests and hand-made situations.  A carried shelf is moved under its agent.
        """
        if len(agents) != self.n:
            raise ValueError(f"expected {self.n} agents as (x, y, heading), got {len(agents)}")
        cells = []
        for i, (x, y, d) in enumerate(agents):
            if not (0 <= x < self.cols and 0 <= y < self.rows) or d not in range(4):
                raise ValueError(
                    f"agent {i}: ({x}, {y}, {d}) is off the {self.cols}x{self.rows} floor or not a heading"
                )
            cells.append(y * self.cols + x)
        if len(set(cells)) != len(cells):
            raise ValueError("two agents share a cell")
        shelf_cell = self.shelf_cell[index].tolist()
        for s, (x, y) in (shelves or {}).items():
            shelf_cell[s] = y * self.cols + x
        held = [-1 if c is None else c for c in (carrying or [None] * self.n)]
        for i, s in enumerate(held):
            if s >= 0:
                shelf_cell[s] = cells[i]
        if len(set(shelf_cell)) != len(shelf_cell):
            raise ValueError("two shelves share a cell")
        queue, shelves = self.config.queue_size, self.n_shelves
        if requests is not None and (
            len(set(requests)) != len(requests) or len(requests) != queue or not set(requests) <= set(range(shelves))
        ):
            raise ValueError(
                f"requests must be {queue} distinct shelf ids in 0..{shelves - 1} (request_queue_size), got {requests}"
            )
        self.cell[index] = cells
        self.dir[index] = [d for _, _, d in agents]
        self.carrying[index] = held
        self.shelf_cell[index] = shelf_cell
        if requests is not None:
            self.requests[index] = requests
        self._placed(np.array([index]))
