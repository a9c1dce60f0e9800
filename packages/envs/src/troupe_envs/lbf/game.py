"""The rules of Level-Based Foraging over a batch of copies: movement, loading, rewards, the end.

Every array has the copies on its first axis; each rule is a handful of
numpy operations over the whole batch (loops run only over the few agents,
where the original resolves load groups one agent after another).  The
single env is the batch of one copy (:class:`~troupe_envs.lbf.env.LBFEnv`),
the vector env the same rules with many (:class:`~troupe_envs.lbf.env.LBFVectorEnv`).

Positions are flat cell indices ``row * cols + col``; ``field`` holds each
copy's food levels per cell plus one last cell, "nowhere", that is always
empty and pads the food slots.  What depends only on the food (the legal
actions at every cell, the food's rows in the observations and the state)
is recomputed when food appears or goes, not every step.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from troupe_envs._utils.batched import ALL, BatchedGame, Envs
from troupe_envs.lbf import observations
from troupe_envs.lbf.config import LBFConfig
from troupe_envs.lbf.spawn import Spawner

NONE, NORTH, SOUTH, WEST, EAST, LOAD = range(6)
ACTION_NAMES = ("NONE", "NORTH", "SOUTH", "WEST", "EAST", "LOAD")
_MOVE_BITS = np.array([1 << NORTH, 1 << SOUTH, 1 << WEST, 1 << EAST], np.int64)
# indexed by 6 * (the legal-action bits of an agent) + its action: does it load, which way it moves
_LEGAL = np.array([(bits >> a) & 1 for bits in range(64) for a in range(6)], bool)
_LOADS = _LEGAL & (np.arange(6 * 64) % 6 == LOAD)
_MOVES = np.array([NONE, NORTH, SOUTH, WEST, EAST, NONE] * 64) * _LEGAL  # NONE where illegal
# what food marks on the cells north, south, west and east of it: the way onto it is blocked, LOAD allowed
_MARKS = np.array([1 << SOUTH, 1 << NORTH, 1 << EAST, 1 << WEST], np.int64) | (1 << LOAD)


class ForagingGame(BatchedGame):
    """``num_envs`` LBF games: ``reset(envs, rngs)`` spawns, ``step(actions)`` applies the rules."""

    def __init__(self, config: LBFConfig, num_envs: int = 1) -> None:
        super().__init__(num_envs)
        self.config = config
        self.rows, self.cols = rows, cols = config.shape
        self.n = n = config.players
        self.cells = cells = rows * cols
        self.max_cycles = config.max_cycles
        self.agents = tuple(f"agent_{i}" for i in range(n))
        self.observation_space = observations.observation_space(config)
        self.action_space = spaces.Discrete(6)
        self.state_space = observations.state_space(config)
        self._spawn = Spawner(config)
        self._observe = observations.Observer(config)
        r, c = np.divmod(np.arange(cells), cols)
        #: each cell's neighbours north, south, west and east ("nowhere" off the field, and around "nowhere")
        self.neighbours = np.stack(
            [
                np.where(r > 0, np.arange(cells) - cols, cells),
                np.where(r < rows - 1, np.arange(cells) + cols, cells),
                np.where(c > 0, np.arange(cells) - 1, cells),
                np.where(c < cols - 1, np.arange(cells) + 1, cells),
            ],
            axis=1,
        )
        self._on_field = 1 | (self.neighbours < cells) @ _MOVE_BITS  # NONE and the moves that stay on the field
        self.neighbours = np.concatenate([self.neighbours, np.full((1, 4), cells)])
        self._step_of = np.array([0, -cols, cols, -1, 1, 0], np.int64)[_MOVES]  # the cell offset of a move
        self._rc = np.concatenate([np.stack([r, c], axis=1), [[-1, -1]]]).astype(np.float32)  # "nowhere": (-1, -1)
        self._cell_offset = np.arange(num_envs)[:, None] * cells
        self._agent_places = (slice(None), slice(config.max_num_food, config.max_num_food + n), slice(0, 2))
        slots = config.max_num_food
        # the state of every copy
        self.pos = np.zeros((num_envs, n), np.int64)
        self.levels = np.zeros((num_envs, n), np.int64)
        self.field = np.zeros((num_envs, cells + 1), np.int64)
        self.food = np.full((num_envs, slots), cells, np.int64)  # this episode's food, sorted
        self.food_spawned = np.zeros(num_envs, np.int64)  # the sum of its levels: the reward's normaliser
        self.food_left = np.zeros(num_envs, np.int64)
        #: every food slot's (row, col, level) ((-1, -1, 0) once gone), then every agent's (the global state),
        #: then a padding row (-1, -1, 0) for the observations
        self.entities = np.zeros((num_envs, slots + n + 1, 3), np.float32)
        self.entities[:, -1] = (-1, -1, 0)
        #: 6 * the legal-action bits (bit a: action a is legal) at each cell, and of each agent now
        self.cell_legal = np.zeros((num_envs, cells), np.int64)
        self.legal = np.zeros((num_envs, n), np.int64)
        self.view_order = self._observe.view_order(num_envs)  # full sight: each observer's order of the entities

    # ----------------------------------------------------------------- reset
    def reset(self, envs: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        if not len(envs):
            return
        spawns = self._spawn.many(list(rngs))
        self.pos[envs] = spawns.cells
        self.levels[envs] = spawns.levels
        self.food[envs] = spawns.food_cells
        field = np.zeros((len(envs), self.cells + 1), np.int64)
        field[np.arange(len(envs))[:, None], spawns.food_cells] = spawns.food_levels  # padding: "nowhere", 0
        self.field[envs] = field
        self.food_spawned[envs] = spawns.food_levels.sum(axis=1)
        self.steps[envs] = 0
        self._placed(envs)

    def set_state(
        self,
        index: int,
        players: list[tuple[int, int, int]],
        food: dict[tuple[int, int], int],
        current_step: int = 0,
        food_spawned: int | None = None,
    ) -> None:
        """Place copy ``index``'s players as ``(row, col, level)`` and its food as ``{(row, col): level}``.

        For tests, curricula and hand-made scenarios.  ``food_spawned`` (the
        normaliser of the rewards) defaults to the sum of the given food levels.
        """
        if len(players) != self.n:
            raise ValueError(f"expected {self.n} players as (row, col, level), got {len(players)}")
        if len(food) > self.config.max_num_food:
            raise ValueError(f"at most max_num_food={self.config.max_num_food} food items, got {len(food)}")
        field = np.zeros(self.cells + 1, np.int64)
        for (r, c), level in food.items():
            self._check_cell(r, c, "food")
            if level < 1:
                raise ValueError(f"food level at {(r, c)} must be >= 1, got {level}")
            field[r * self.cols + c] = level
        for i, (r, c, level) in enumerate(players):
            self._check_cell(r, c, f"player {i}")
            if field[r * self.cols + c]:
                raise ValueError(f"player {i} at {(r, c)} stands on food; players and food need separate cells")
            if level < 1:
                raise ValueError(f"player {i} level must be >= 1, got {level}")
        cells = sorted(r * self.cols + c for r, c in food)
        self.pos[index] = [r * self.cols + c for r, c, _ in players]
        self.levels[index] = [level for _, _, level in players]
        self.field[index] = field
        self.food[index] = cells + [self.cells] * (self.config.max_num_food - len(cells))
        self.food_spawned[index] = sum(food.values()) if food_spawned is None else food_spawned
        self.steps[index] = current_step
        self._placed(np.array([index]))

    @property
    def agent_rows(self) -> np.ndarray:
        """The agents' part of :attr:`entities` (a view)."""
        return self.entities[:, self.config.max_num_food : -1]

    def _check_cell(self, r: int, c: int, what: str) -> None:
        if not (0 <= r < self.rows and 0 <= c < self.cols):
            raise ValueError(f"{what} at {(r, c)} is off the {self.rows}x{self.cols} field")

    def _placed(self, envs: np.ndarray) -> None:
        """After copies ``envs`` got new players and food: their rows, and what follows from the food."""
        self.agent_rows[envs, :, :2] = self._rc[self.pos[envs]]
        self.agent_rows[envs, :, 2] = self.levels[envs]
        self._food_changed(envs)

    def _food_changed(self, envs: np.ndarray) -> None:
        """Recompute what follows from the food of copies ``envs``: legal actions, food rows, food left."""
        cells, n_food = self.cells, self.config.max_num_food
        slots = self.food[envs]
        level = self.field[envs[:, None], slots]
        alive = level > 0
        self.food_left[envs] = alive.sum(axis=1)
        there = np.where(alive, slots, cells)  # gone food is "nowhere"
        self.entities[envs, :n_food, :2] = self._rc[there]
        self.entities[envs, :n_food, 2] = level
        if self.view_order is not None:
            self.view_order[envs, :, : 3 * n_food] = self._observe.food_order(envs, alive)
        # next to food an agent may load and may not step onto it
        marks = np.zeros((len(envs), cells + 1), np.int64)
        np.bitwise_or.at(marks, (np.arange(len(envs))[:, None, None], self.neighbours[there]), _MARKS)
        marks = marks[:, :cells]
        self.cell_legal[envs] = 6 * ((self._on_field & ~marks) | (marks & (1 << LOAD)))
        self.legal[envs] = self.cell_legal[envs[:, None], self.pos[envs]]

    # ------------------------------------------------------------------ step
    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Apply one joint action per copy (ints in 0..5).

        Actions the rules forbid this step (moving off the grid or onto food,
        loading with no adjacent food) become NONE, judged on the state
        before anyone moves.  A cell claimed by two or more agents (staying
        ones claim their own) stops all of them; everyone else moves at once.
        """
        pos = self.pos
        code = self.legal + actions
        target = pos + self._step_of[code]
        claims = (target == target[:, :1]).astype(np.int16)
        for j in range(1, self.n):
            claims += target == target[:, j : j + 1]
        np.copyto(pos, target, where=claims == 1)
        self.entities[self._agent_places] = self._rc[pos]
        rewards = np.zeros(pos.shape)
        loading = _LOADS[code]
        if np.count_nonzero(loading):
            self._load(loading, rewards)
        self.legal = self.cell_legal.ravel()[pos + self._cell_offset]
        terminated = self.food_left == 0
        return rewards, terminated, self.time_limit(terminated)

    def _load(self, loading: np.ndarray, rewards: np.ndarray) -> None:
        """Resolve the load groups of the copies where someone loads, writing their rewards.

        Loading agents are taken in index order (the original pops them from
        an unordered set): each one still unassigned forms a group with every
        unassigned loading agent next to the first food north, south, west or
        east of it; the group collects it if its levels add up to the food's.
        """
        envs = np.flatnonzero(loading.any(axis=1))
        pending = loading[envs]
        pos, levels, field = self.pos[envs], self.levels[envs], self.field[envs]
        copies = np.arange(len(envs))
        neighbours = self.neighbours[pos]  # [copies, agents, 4]
        has_food = field[copies[:, None, None], neighbours] > 0
        food = np.take_along_axis(neighbours, has_food.argmax(axis=2)[..., None], axis=2)[..., 0]
        rows, cols = np.divmod(pos, self.cols)
        penalty, normalize = self.config.penalty, self.config.normalize_reward
        spawned = self.food_spawned[envs]
        share = np.zeros(pos.shape)
        collected = np.zeros(len(envs), bool)
        for i in range(self.n):
            leads = pending[:, i]
            if not leads.any():
                continue
            cell = food[:, i]
            food_row, food_col = np.divmod(cell, self.cols)
            distance = np.abs(rows - food_row[:, None]) + np.abs(cols - food_col[:, None])
            group = pending & (distance == 1) & leads[:, None]
            group_level = (levels * group).sum(axis=1)
            food_level = field[copies, cell]
            done = leads & (group_level >= food_level)
            value = levels * food_level[:, None]
            if normalize:
                value = value / np.maximum(group_level * spawned, 1)[:, None]
            share = np.where(group & done[:, None], value, share)
            share = np.where(group & ~done[:, None], share - penalty, share)
            pending &= ~group
            field[copies[done], cell[done]] = 0
            collected |= done
        rewards[envs] = share
        if collected.any():
            self.field[envs[collected]] = field[collected]
            self._food_changed(envs[collected])

    # ------------------------------------------------------------ what is seen
    def observations(self, envs: Envs = ALL) -> np.ndarray:
        return self._observe(self, envs)

    def action_masks(self, envs: Envs = ALL) -> np.ndarray:
        return observations.MASKS[self.legal[envs]]

    def states(self, envs: Envs = ALL) -> np.ndarray:
        entities = self.entities[envs, :-1]
        return entities.reshape(len(entities), self.state_space.shape[0]).copy()  # not a view of the live state

    def render_rgb(self, index: int) -> np.ndarray:
        from troupe_envs.lbf.rendering import render_rgb

        return render_rgb(self.view(index), self._observe.sight, self._observe.full_view)

    def render_ansi(self, index: int) -> str:
        from troupe_envs.lbf.rendering import render_ansi

        return render_ansi(self.view(index), self.max_cycles)

    def view(self, index: int) -> GameCopy:
        """Copy ``index`` of the batch, read as plain Python values."""
        return GameCopy(self, index)


class GameCopy:
    """One copy of a :class:`ForagingGame` read as Python values (cells are flat ``row * cols + col``), and
    ``set_state``: for tests, tools and rendering."""

    def __init__(self, game: ForagingGame, index: int) -> None:
        self.batch, self.index = game, index
        self.config, self.rows, self.cols, self.n = game.config, game.rows, game.cols, game.n

    @property
    def pos_r(self) -> list[int]:
        return (self.batch.pos[self.index] // self.cols).tolist()

    @property
    def pos_c(self) -> list[int]:
        return (self.batch.pos[self.index] % self.cols).tolist()

    @property
    def levels(self) -> list[int]:
        return self.batch.levels[self.index].tolist()

    @property
    def field(self) -> list[int]:
        """The food level at each cell (0: none)."""
        return self.batch.field[self.index, : self.batch.cells].tolist()

    @property
    def spawned_cells(self) -> tuple[int, ...]:
        """Every food cell of this episode, row-major."""
        return tuple(c for c in self.batch.food[self.index].tolist() if c < self.batch.cells)

    @property
    def food_cells(self) -> list[int]:
        """The food cells still there, row-major."""
        return [c for c in self.spawned_cells if self.batch.field[self.index, c]]

    @property
    def food_spawned(self) -> int:
        return int(self.batch.food_spawned[self.index])

    @property
    def current_step(self) -> int:
        return int(self.batch.steps[self.index])

    @property
    def valid(self) -> list[int]:
        """Each agent's legal actions now, as bits (bit a: action a)."""
        return (self.batch.legal[self.index] // 6).tolist()

    def set_state(self, *args: Any, **kwargs: Any) -> None:
        """:meth:`ForagingGame.set_state` of this copy."""
        self.batch.set_state(self.index, *args, **kwargs)

    def observations(self) -> np.ndarray:
        """Every agent's observation, stacked."""
        return self.batch.observations(np.array([self.index]))[0]
