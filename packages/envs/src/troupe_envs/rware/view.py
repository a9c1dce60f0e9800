"""One copy of a batch of warehouses read as plain Python values: for tests, tools and rendering."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from troupe_envs.rware.game import WarehouseGame


class GameCopy:
    """One copy of a :class:`WarehouseGame` read as Python values (cells are flat ``y * cols + x``), and
    ``set_state``: for tests, tools and rendering."""

    def __init__(self, game: WarehouseGame, index: int) -> None:
        self.batch, self.index = game, index
        self.config, self.layout, self.n, self.n_shelves = game.config, game.layout, game.n, game.n_shelves
        self.rows, self.cols, self.goal_cells = game.rows, game.cols, game.goal_cells

    def _row(self, name: str) -> list:
        return getattr(self.batch, name)[self.index].tolist()

    cell = property(lambda self: self._row("cell"), doc="Each robot's cell.")
    dir = property(lambda self: self._row("dir"), doc="Each robot's heading (UP, DOWN, LEFT_DIR, RIGHT_DIR).")
    carrying = property(lambda self: self._row("carrying"), doc="Each robot's shelf id, or -1.")
    has_delivered = property(lambda self: self._row("has_delivered"), doc="Two-stage rewards: delivered, not back.")
    message = property(lambda self: self._row("message"), doc="Each robot's message bits.")
    shelf_cell = property(lambda self: self._row("shelf_cell"), doc="Each shelf's cell.")
    requests = property(lambda self: self._row("requests"), doc="The requested shelf ids, in queue order.")

    @property
    def requested(self) -> list[bool]:
        """Whether each shelf is requested."""
        return self.batch.requested[self.index, 1:].tolist()

    @property
    def highway(self) -> list[bool]:
        """Whether each cell is a corridor."""
        return self.batch.highway.tolist()

    @property
    def current_step(self) -> int:
        return int(self.batch.steps[self.index])

    @property
    def inactive_steps(self) -> int:
        return int(self.batch.inactive_steps[self.index])

    @property
    def last_tie(self) -> bool:
        """Whether the last step broke a tie between equally long chains of moves."""
        return bool(self.batch.last_tie[self.index])

    def set_state(self, *args: Any, **kwargs: Any) -> None:
        """:meth:`WarehouseGame.set_state` of this copy."""
        self.batch.set_state(self.index, *args, **kwargs)

    def observations(self) -> list[Any]:
        """Every agent's observation, as the single env hands them out."""
        return self.batch.agent_observations(self.index)
