"""Parameters of a warehouse, validated once at construction."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

REWARD_TYPES = ("individual", "global", "two_stage")
OBSERVATION_TYPES = ("flattened", "dict", "image", "image_dict")
IMAGE_LAYERS = ("shelves", "requests", "agents", "agent_direction", "agent_load", "goals", "accessible")
DEFAULT_IMAGE_LAYERS = ("shelves", "requests", "agents", "goals", "accessible")


@dataclass(frozen=True)
class RWAREConfig:
    """All parameters of the original ``rware.Warehouse`` (2.0.0), with its names.

    ``layout`` (rows of ``x`` shelf, ``.`` corridor, ``g`` goal) replaces
    ``shelf_columns``/``shelf_rows``/``column_height``.  ``request_queue_size``
    defaults to ``n_agents`` (the "normal" difficulty).  ``max_cycles`` is the
    time limit (the original's ``max_steps``); like ``max_inactivity_steps``
    it ends the episode by truncation.
    """

    n_agents: int = 2
    shelf_columns: int = 3
    shelf_rows: int = 1
    column_height: int = 8
    layout: str | None = None
    request_queue_size: int | None = None
    sensor_range: int = 1
    msg_bits: int = 0
    max_cycles: int = 500
    max_inactivity_steps: int | None = None
    reward_type: str = "individual"
    observation_type: str = "flattened"
    image_observation_layers: tuple[str, ...] = DEFAULT_IMAGE_LAYERS
    image_observation_directional: bool = True
    normalised_coordinates: bool = False

    def __post_init__(self) -> None:
        def positive(name: str, minimum: int = 1) -> None:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
                raise ValueError(f"{name} must be an int >= {minimum}, got {value!r}")

        for name in ("n_agents", "shelf_columns", "shelf_rows", "column_height", "sensor_range", "max_cycles"):
            positive(name)
        positive("msg_bits", 0)
        if self.layout is None and self.shelf_columns % 2 != 1:
            raise ValueError(
                f"shelf_columns must be odd (the goals sit below the middle column), got {self.shelf_columns}"
            )
        if self.request_queue_size is not None:
            positive("request_queue_size")
        if self.max_inactivity_steps is not None:
            positive("max_inactivity_steps")
        if self.reward_type not in REWARD_TYPES:
            raise ValueError(f"reward_type {self.reward_type!r} is not one of {REWARD_TYPES}")
        if self.observation_type not in OBSERVATION_TYPES:
            raise ValueError(f"observation_type {self.observation_type!r} is not one of {OBSERVATION_TYPES}")
        layers = tuple(self.image_observation_layers)
        bad = [layer for layer in layers if layer not in IMAGE_LAYERS]
        if bad or not layers:
            raise ValueError(f"image_observation_layers {layers!r}: each must be one of {IMAGE_LAYERS}")
        object.__setattr__(self, "image_observation_layers", layers)

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    @property
    def queue_size(self) -> int:
        return self.n_agents if self.request_queue_size is None else self.request_queue_size
