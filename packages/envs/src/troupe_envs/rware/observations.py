"""What warehouse robots see: flattened vectors, dicts, images, and the global state, for a batch of copies.

Flattened layout (per agent, as the original; 71 values for sensor range 1):
``[x, y, carrying, heading one-hot (4), on_highway]``, then for each cell of
the ``(2r+1) x (2r+1)`` window, row by row: ``[has_agent, its heading one-hot
(4; [1, 0, 0, 0] when empty), its message (msg_bits), has_shelf,
shelf_requested]``.  Cells off the floor read as empty.  The observing robot
and any carried shelf are in the window too.

Every observation type reads the same two things of each window cell: which
robot and which shelf is there (the game's ``agent_at`` and ``shelf_at`` grids,
whose last cell, off the floor, is always empty), gathered for all copies and
robots at once through a table of each cell's window.  In the vector env a
dict observation is a dict of arrays ``[copies, agents, ...]``, the window's
``Tuple`` of sensor dicts one dict of arrays with a window axis
(:func:`array_space`); the single env hands out the nested dicts of
:func:`observation_space`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces

from troupe_envs.rware.config import RWAREConfig
from troupe_envs.rware.layout import Layout

if TYPE_CHECKING:
    from troupe_envs._utils.batched import Envs
    from troupe_envs.rware.game import WarehouseGame

_EYE = np.eye(4, dtype=np.float32)
# a window cell's robot, by code (0: none, 1 + heading): has_agent, heading one-hot (UP when empty)
_AGENT_CELL = np.concatenate([[[0, 1, 0, 0, 0]], np.concatenate([np.ones((4, 1)), np.eye(4)], 1)]).astype(np.float32)
# its shelf, by code (0: none, 1: a shelf, 2: a requested shelf): has_shelf, shelf_requested
_SHELF_CELL = np.array([[0, 0], [1, 0], [1, 1]], np.float32)
_TURNS = (0, 2, 3, 1)  # np.rot90 turns of an image per heading (UP, DOWN, LEFT, RIGHT), as the original


def observation_space(config: RWAREConfig, rows: int, cols: int) -> spaces.Space:
    """One agent's observation in the single env."""
    r = config.sensor_range
    cells = (2 * r + 1) ** 2
    kind = config.observation_type
    if kind == "flattened":
        high = np.ones(8 + cells * (7 + config.msg_bits), np.float32)
        high[:2] = 1.0 if config.normalised_coordinates else max(rows, cols) - 1
        return spaces.Box(np.zeros_like(high), high, dtype=np.float32)
    if kind == "dict":
        return _dict_space(config, rows, cols)
    image = _image_space(config)
    if kind == "image":
        return image
    return spaces.Dict({"image": image, "features": spaces.Box(0.0, 1.0, (6,), np.float32)})


def array_space(config: RWAREConfig, rows: int, cols: int) -> spaces.Space:
    """One agent's observation as the vector env's arrays hold it: a dict observation's window of sensor dicts
    becomes one dict whose arrays have the window's cells on their first axis."""
    if config.observation_type != "dict":
        return observation_space(config, rows, cols)
    cells = (2 * config.sensor_range + 1) ** 2
    location = _dict_space(config, rows, cols)["self"]["location"]

    def binary(*shape: int) -> spaces.Box:
        return spaces.Box(0, 1, shape, np.int8)

    sensors = {"has_agent": binary(cells, 1), "direction": spaces.Box(0, 3, (cells,), np.int64)}
    if config.msg_bits:
        sensors["local_message"] = binary(cells, config.msg_bits)
    sensors.update(has_shelf=binary(cells, 1), shelf_requested=binary(cells, 1))
    own = {"location": location, "carrying_shelf": binary(1), "direction": spaces.Box(0, 3, (), np.int64)}
    return spaces.Dict({"self": spaces.Dict({**own, "on_highway": binary(1)}), "sensors": spaces.Dict(sensors)})


def _image_space(config: RWAREConfig) -> spaces.Box:
    side = 2 * config.sensor_range + 1
    high = np.stack(
        [
            np.full((side, side), 4.0 if layer == "agent_direction" else 1.0, np.float32)
            for layer in config.image_observation_layers
        ]
    )
    return spaces.Box(np.zeros_like(high), high, dtype=np.float32)


def _dict_space(config: RWAREConfig, rows: int, cols: int) -> spaces.Dict:
    if config.normalised_coordinates:
        location = spaces.Box(0.0, 1.0, (2,), np.float32)
    else:
        location = spaces.Box(0, max(rows, cols), (2,), np.int32)
    sensor = {"has_agent": spaces.MultiBinary(1), "direction": spaces.Discrete(4)}
    if config.msg_bits:
        sensor["local_message"] = spaces.MultiBinary(config.msg_bits)
    sensor.update(has_shelf=spaces.MultiBinary(1), shelf_requested=spaces.MultiBinary(1))
    cells = (2 * config.sensor_range + 1) ** 2
    return spaces.Dict(
        {
            "self": spaces.Dict(
                {
                    "location": location,
                    "carrying_shelf": spaces.MultiBinary(1),
                    "direction": spaces.Discrete(4),
                    "on_highway": spaces.MultiBinary(1),
                }
            ),
            "sensors": spaces.Tuple(tuple(spaces.Dict(dict(sensor)) for _ in range(cells))),
        }
    )


def state_space(n_agents: int, n_shelves: int) -> spaces.Box:
    """Per agent ``[x, y, heading one-hot (4), carrying]``, then per shelf ``[x, y, requested]``, coordinates
    divided by the floor size."""
    return spaces.Box(0.0, 1.0, (7 * n_agents + 3 * n_shelves,), np.float32)


class _Rows:
    """A table of float32 rows read by row index: ``rows[index]`` is ``table[index]`` (``[*index.shape, width]``),
    gathered as whole rows at once (a table of raw records, which numpy copies far faster than row slices)."""

    def __init__(self, table: np.ndarray) -> None:
        table = np.ascontiguousarray(table, np.float32)
        self.width = table.shape[1]
        self._records = table.view(np.dtype((np.void, 4 * self.width))).ravel()

    def __getitem__(self, index: np.ndarray) -> np.ndarray:
        return self._records.take(index).view(np.float32).reshape(*index.shape, self.width)


class Observer:
    """Every agent's observation of copies ``envs`` of a :class:`WarehouseGame`: ``observer(game, envs)``.

    What depends on a robot's cell, heading and load alone (its own part of
    each observation type, its row of the state) is read from tables indexed
    by ``own = 8 * cell + 2 * heading + loaded``; what a window cell shows from
    one indexed by its robot's code (0: none, 1 + heading) and its shelf's (0:
    none, 1: a shelf, 2: a requested shelf).
    """

    def __init__(self, config: RWAREConfig, layout: Layout) -> None:
        self.config = config
        self.kind = config.observation_type
        rows, cols = layout.rows, layout.cols
        cells = rows * cols
        r = config.sensor_range
        self.side = side = 2 * r + 1
        y, x = np.divmod(np.arange(cells), cols)
        dy, dx = np.divmod(np.arange(side * side), side)
        wy, wx = y[:, None] + dy - r, x[:, None] + dx - r
        inside = (wy >= 0) & (wy < rows) & (wx >= 0) & (wx < cols)
        #: each cell's window, row by row, as cells (``cells``: off the floor)
        self.window = np.where(inside, wy * cols + wx, cells)
        grid = self.window.reshape(cells, side, side)
        turns = _TURNS if config.image_observation_directional else (0,) * 4
        #: the window as the image shows it to a robot of each heading
        self.turned = np.stack([np.rot90(grid, k=k, axes=(1, 2)).reshape(cells, side * side) for k in turns])
        self.highway = np.array(layout.highway).ravel()
        self.goal = np.zeros(cells + 1, np.float32)
        self.goal[[gy * cols + gx for gx, gy in layout.goals]] = 1.0
        self.on_floor = np.arange(cells + 1) < cells
        # the tables of (cell, heading, loaded), in the order of `own`
        c, heading, loaded = (a.ravel() for a in np.meshgrid(np.arange(cells), np.arange(4), [0, 1], indexing="ij"))
        if config.normalised_coordinates:
            self.location = np.stack([x / max(cols - 1, 1), y / max(rows - 1, 1)], 1).astype(np.float32)
        else:
            self.location = np.stack([x, y], 1).astype(np.float32)
        at, faces, load, on_highway = self.location[c], _EYE[heading], loaded[:, None], self.highway[c][:, None]
        self._flat_own = _Rows(np.concatenate([at, load, faces, on_highway], 1))
        self._features = _Rows(np.concatenate([faces, on_highway, load], 1))
        state_xy = np.stack([x * (1.0 / max(cols - 1, 1)), y * (1.0 / max(rows - 1, 1))], 1).astype(np.float32)
        self._state_robot = _Rows(np.concatenate([state_xy[c], faces, load], 1))
        # by 2 * cell + requested
        self._state_shelf = _Rows(np.concatenate([np.repeat(state_xy, 2, 0), np.tile([[0], [1]], (cells, 1))], 1))
        # a window cell by 3 * its robot's code + its shelf's
        self._cell_view = _Rows(np.concatenate([_AGENT_CELL.repeat(3, 0), np.tile(_SHELF_CELL, (5, 1))], 1))

    def __call__(self, game: WarehouseGame, envs: Envs) -> np.ndarray | dict[str, Any]:
        """``[copies, agents, ...]`` float32 (a dict of such arrays for the dict types), fresh arrays."""
        cell, heading = game.cell[envs], game.dir[envs]
        if self.kind in ("image", "image_dict"):
            image = self._image(game, envs, cell, heading)
            if self.kind == "image":
                return image
            return {"image": image, "features": self._features[self._own(game, envs)]}
        robot, shelf, requested = self._seen(game, envs, self.window[cell])
        code = self._robot_codes(heading, robot)
        if self.kind == "dict":
            return self._dict(game, envs, cell, heading, robot, shelf, requested, code)
        shelf_code = (shelf > 0).view(np.int8) + requested
        copies, n = heading.shape
        if self.config.msg_bits:
            parts = [
                _AGENT_CELL.take(code, axis=0),
                self._messages(game, envs, robot).astype(np.float32),
                _SHELF_CELL.take(shelf_code, axis=0),
            ]
            seen = np.concatenate(parts, axis=3)
        else:
            seen = self._cell_view[3 * code + shelf_code]
        return np.concatenate([self._flat_own[self._own(game, envs)], seen.reshape(copies, n, -1)], axis=2)

    def agent_observations(self, batch: np.ndarray | dict[str, Any]) -> list[Any]:
        """The observation of each agent of one copy, ``batch`` being :meth:`__call__`'s for that copy alone,
        as the single env hands them out (elements of :func:`observation_space`)."""
        if self.kind == "image_dict":
            return [{"image": image, "features": own} for image, own in zip(batch["image"][0], batch["features"][0])]
        if self.kind != "dict":
            return list(batch[0])
        own, sensors = {k: v[0] for k, v in batch["self"].items()}, {k: v[0] for k, v in batch["sensors"].items()}
        headings, looks = own.pop("direction").tolist(), sensors.pop("direction").tolist()
        out = []
        for i, heading in enumerate(headings):
            seen = tuple(
                {
                    "has_agent": sensors["has_agent"][i, j],
                    "direction": look,
                    **({"local_message": sensors["local_message"][i, j]} if "local_message" in sensors else {}),
                    "has_shelf": sensors["has_shelf"][i, j],
                    "shelf_requested": sensors["shelf_requested"][i, j],
                }
                for j, look in enumerate(looks[i])
            )
            me = own["location"][i], own["carrying_shelf"][i], heading, own["on_highway"][i]
            out.append(
                {"self": dict(zip(("location", "carrying_shelf", "direction", "on_highway"), me)), "sensors": seen}
            )
        return out

    def state(self, game: WarehouseGame, envs: Envs) -> np.ndarray:
        robots = self._state_robot[self._own(game, envs)]
        shelves = self._state_shelf[2 * game.shelf_cell[envs] + game.requested[envs, 1:]]
        return np.concatenate([robots.reshape(len(robots), -1), shelves.reshape(len(shelves), -1)], axis=1)

    # ---------------------------------------------------------------- helpers
    @staticmethod
    def _own(game: WarehouseGame, envs: Envs) -> np.ndarray:
        """``8 * cell + 2 * heading + loaded`` of each robot of copies ``envs``."""
        own = 8 * game.cell[envs] + 2 * game.dir[envs]
        own += game.carrying[envs] >= 0
        return own

    def _seen(self, game: WarehouseGame, envs: Envs, window: np.ndarray) -> tuple[np.ndarray, ...]:
        """Robot (index + 1, or 0), shelf (id + 1, or 0) and whether it is requested at every cell of ``window``
        (``[copies, agents, cells]``)."""
        flat = window + game.grid_offsets[envs][:, None, None]
        robot, shelf = game.agent_at.take(flat), game.shelf_at.take(flat)
        requested = game.requested.take(shelf + game.shelf_offsets[envs][:, None, None])
        return robot, shelf, requested

    @staticmethod
    def _robot_codes(heading: np.ndarray, robot: np.ndarray) -> np.ndarray:
        """The code (0: none, 1 + heading) of each seen robot."""
        copies, n = heading.shape
        codes = np.zeros((copies, n + 1), np.int64)
        codes[:, 1:] = heading + 1
        return codes.take(robot + (np.arange(copies) * (n + 1))[:, None, None])

    @staticmethod
    def _messages(game: WarehouseGame, envs: Envs, robot: np.ndarray) -> np.ndarray:
        message = game.message[envs]
        copies, n, bits = message.shape
        padded = np.zeros((copies, n + 1, bits), message.dtype)
        padded[:, 1:] = message
        return padded.reshape(-1, bits)[robot + (np.arange(copies) * (n + 1))[:, None, None]]

    def _dict(
        self,
        game: WarehouseGame,
        envs: Envs,
        cell: np.ndarray,
        heading: np.ndarray,
        robot: np.ndarray,
        shelf: np.ndarray,
        requested: np.ndarray,
        code: np.ndarray,
    ) -> dict[str, Any]:
        location = self.location[cell]
        own = {
            "location": location if self.config.normalised_coordinates else location.astype(np.int32),
            "carrying_shelf": (game.carrying[envs] >= 0)[..., None].view(np.int8),
            "direction": heading.copy(),
            "on_highway": self.highway[cell][..., None].view(np.int8),
        }
        sensors = {"has_agent": (robot > 0)[..., None].view(np.int8), "direction": np.maximum(code - 1, 0)}
        if self.config.msg_bits:
            sensors["local_message"] = self._messages(game, envs, robot).astype(np.int8)
        sensors["has_shelf"] = (shelf > 0)[..., None].view(np.int8)
        sensors["shelf_requested"] = requested[..., None].view(np.int8)
        return {"self": own, "sensors": sensors}

    def _image(self, game: WarehouseGame, envs: Envs, cell: np.ndarray, heading: np.ndarray) -> np.ndarray:
        window = self.turned[heading, cell]
        robot, shelf, requested = self._seen(game, envs, window)
        copies, n = heading.shape
        layers = []
        for name in self.config.image_observation_layers:
            if name == "shelves":
                layers.append(shelf > 0)
            elif name == "requests":
                layers.append(requested)
            elif name == "agents":
                layers.append(robot > 0)
            elif name == "agent_direction":  # the original writes this layer transposed; we do not
                layers.append(self._robot_codes(heading, robot))
            elif name == "agent_load":  # likewise
                loaded = np.zeros((copies, n + 1), bool)
                loaded[:, 1:] = game.carrying[envs] >= 0
                layers.append(loaded.take(robot + (np.arange(copies) * (n + 1))[:, None, None]))
            elif name == "goals":
                layers.append(self.goal[window])
            else:  # "accessible": everything but robots (and the outside)
                layers.append(self.on_floor[window] & (robot == 0))
        image = np.stack(layers, axis=2, dtype=np.float32)
        return image.reshape(copies, n, len(layers), self.side, self.side)
