"""What warehouse robots see: flattened vectors, dicts, images, and the global state.

Flattened layout (per agent, as the original; 71 values for sensor range 1):
``[x, y, carrying, heading one-hot (4), on_highway]``, then for each cell of
the ``(2r+1) x (2r+1)`` window, row by row: ``[has_agent, its heading one-hot
(4; [1, 0, 0, 0] when empty), its message (msg_bits), has_shelf,
shelf_requested]``.  Cells off the floor read as empty.  The observing robot
and any carried shelf are in the window too.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from troupe_envs.rware.config import RWAREConfig
from troupe_envs.rware.game import DOWN, LEFT_DIR, RIGHT_DIR, WarehouseGame

_HEADING = tuple(tuple(float(d == k) for k in range(4)) for d in range(4))
_ROTATIONS = {DOWN: 2, LEFT_DIR: 3, RIGHT_DIR: 1}  # np.rot90 turns per heading, as the original


def observation_space(config: RWAREConfig, rows: int, cols: int) -> spaces.Space:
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
    return spaces.Box(0.0, 1.0, (7 * n_agents + 3 * n_shelves,), np.float32)


def global_state(game: WarehouseGame) -> np.ndarray:
    """Per agent ``[x, y, heading one-hot (4), carrying]``, then per shelf ``[x, y, requested]``.

    Coordinates are normalised to ``[0, 1]`` by the floor size.
    """
    sx, sy = 1.0 / max(game.cols - 1, 1), 1.0 / max(game.rows - 1, 1)
    values: list[float] = []
    for i in range(game.n):
        y, x = divmod(game.cell[i], game.cols)
        values += (x * sx, y * sy, *_HEADING[game.dir[i]], float(game.carrying[i] >= 0))
    for s, cell in enumerate(game.shelf_cell):
        y, x = divmod(cell, game.cols)
        values += (x * sx, y * sy, float(game.requested[s]))
    return np.array(values, dtype=np.float32)


class ObservationBuilder:
    """Builds every agent's observation from a :class:`WarehouseGame`."""

    def __init__(self, config: RWAREConfig, rows: int, cols: int) -> None:
        self.config = config
        self.rows, self.cols = rows, cols
        r = self.r = config.sensor_range
        # window offsets as flat cells of the floor padded by r on every side
        self.padded_cols = cols + 2 * r
        self.window = [dy * self.padded_cols + dx for dy in range(2 * r + 1) for dx in range(2 * r + 1)]
        self.empty_agent = [0.0, 1.0, 0.0, 0.0, 0.0] + [0.0] * config.msg_bits
        self.kind = config.observation_type

    def __call__(self, game: WarehouseGame) -> list:
        if self.kind == "flattened":
            return list(self._flattened(game))
        if self.kind == "dict":
            return [self._dict(game, i) for i in range(game.n)]
        images = self._images(game)
        if self.kind == "image":
            return images
        return [
            {"image": images[i], "features": np.array([*_HEADING[game.dir[i]], *self._self_bits(game, i)], np.float32)}
            for i in range(game.n)
        ]

    # ------------------------------------------------------------ shared
    def _padded(self, game: WarehouseGame) -> tuple[list[int], list[int]]:
        """Agent and shelf layers on the floor padded with ``r`` empty cells."""
        r, cols, pc = self.r, self.cols, self.padded_cols
        size = (self.rows + 2 * r) * pc
        agents, shelves = [0] * size, [0] * size
        for i, cell in enumerate(game.cell):
            y, x = divmod(cell, cols)
            agents[(y + r) * pc + x + r] = i + 1
        for s, cell in enumerate(game.shelf_cell):
            y, x = divmod(cell, cols)
            shelves[(y + r) * pc + x + r] = s + 1
        return agents, shelves

    def _self_bits(self, game: WarehouseGame, i: int) -> tuple[float, float]:
        return float(game.highway[game.cell[i]]), float(game.carrying[i] >= 0)

    def _location(self, game: WarehouseGame, i: int) -> tuple[float, float]:
        y, x = divmod(game.cell[i], self.cols)
        if self.config.normalised_coordinates:
            return x / (self.cols - 1), y / (self.rows - 1)
        return float(x), float(y)

    # ------------------------------------------------------------ flattened
    def _flattened(self, game: WarehouseGame) -> np.ndarray:
        agents, shelves = self._padded(game)
        cols, pc = self.cols, self.padded_cols
        requested, dirs, messages = game.requested, game.dir, game.message
        empty, with_msg = self.empty_agent, self.config.msg_bits > 0
        rows_out = []
        for i in range(game.n):
            y, x = divmod(game.cell[i], cols)
            corner = y * pc + x  # top-left of the window in padded coordinates
            highway, carrying = self._self_bits(game, i)
            values = [*self._location(game, i), carrying, *_HEADING[dirs[i]], highway]
            for offset in self.window:
                a = agents[corner + offset]
                if a:
                    values.append(1.0)
                    values += _HEADING[dirs[a - 1]]
                    if with_msg:
                        values += messages[a - 1]
                else:
                    values += empty
                s = shelves[corner + offset]
                if s:
                    values += (1.0, float(requested[s - 1]))
                else:
                    values += (0.0, 0.0)
            rows_out.append(values)
        return np.array(rows_out, dtype=np.float32)

    # ------------------------------------------------------------- dict
    def _dict(self, game: WarehouseGame, i: int) -> dict:
        agents, shelves = self._padded(game)
        y, x = divmod(game.cell[i], self.cols)
        corner = y * self.padded_cols + x
        loc = self._location(game, i)
        location = np.array(loc, np.float32 if self.config.normalised_coordinates else np.int32)
        highway, carrying = self._self_bits(game, i)
        sensors = []
        for offset in self.window:
            a, s = agents[corner + offset], shelves[corner + offset]
            sensor = {"has_agent": np.array([int(a > 0)], np.int8), "direction": game.dir[a - 1] if a else 0}
            if self.config.msg_bits:
                msg = game.message[a - 1] if a else [0] * self.config.msg_bits
                sensor["local_message"] = np.array(msg, np.int8)
            sensor["has_shelf"] = np.array([int(s > 0)], np.int8)
            sensor["shelf_requested"] = np.array([int(s > 0 and game.requested[s - 1])], np.int8)
            sensors.append(sensor)
        return {
            "self": {
                "location": location,
                "carrying_shelf": np.array([int(carrying)], np.int8),
                "direction": game.dir[i],
                "on_highway": np.array([int(highway)], np.int8),
            },
            "sensors": tuple(sensors),
        }

    # ------------------------------------------------------------ images
    def _images(self, game: WarehouseGame) -> list[np.ndarray]:
        r, rows, cols = self.r, self.rows, self.cols
        layers = []
        agent_cells = np.array(game.cell)
        ay, ax = np.divmod(agent_cells, cols)
        for name in self.config.image_observation_layers:
            layer = np.zeros((rows, cols), np.float32)
            if name == "shelves":
                sy, sx = np.divmod(np.array(game.shelf_cell), cols)
                layer[sy, sx] = 1.0
            elif name == "requests":
                req = np.array([game.shelf_cell[s] for s in game.requests])
                layer[req // cols, req % cols] = 1.0
            elif name == "agents":
                layer[ay, ax] = 1.0
            elif name == "agent_direction":  # the original writes this layer transposed; we do not
                layer[ay, ax] = np.array(game.dir, np.float32) + 1.0
            elif name == "agent_load":  # likewise
                loaded = np.array(game.carrying) >= 0
                layer[ay[loaded], ax[loaded]] = 1.0
            elif name == "goals":
                for gx, gy in game.layout.goals:
                    layer[gy, gx] = 1.0
            else:  # "accessible": everything but robots (and, by the padding, the outside)
                layer[:] = 1.0
                layer[ay, ax] = 0.0
            layers.append(np.pad(layer, r))
        stack = np.stack(layers)
        side = 2 * r + 1
        out = []
        for i in range(game.n):
            window = stack[:, ay[i] : ay[i] + side, ax[i] : ax[i] + side]
            turns = _ROTATIONS.get(game.dir[i]) if self.config.image_observation_directional else None
            out.append(np.ascontiguousarray(np.rot90(window, k=turns, axes=(1, 2)) if turns else window))
        return out
