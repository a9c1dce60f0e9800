"""Parameters of a warehouse, validated once at construction."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from troupe_envs._utils.params import Params, param

ImageLayer = Literal["shelves", "requests", "agents", "agent_direction", "agent_load", "goals", "accessible"]


@dataclass(frozen=True)
class RWAREConfig(Params):
    """All parameters of the original ``rware.Warehouse`` (2.0.0), with its names.

    ``layout`` (rows of ``x`` shelf, ``.`` corridor, ``g`` goal) replaces
    ``shelf_columns``/``shelf_rows``/``column_height``.  ``request_queue_size``
    defaults to ``n_agents`` (the "normal" difficulty).  ``max_cycles`` is the
    time limit (the original's ``max_steps``); like ``max_inactivity_steps``
    it ends the episode by truncation.
    """

    label = "rware"
    n_agents: int = param(2, ge=1)
    shelf_columns: int = param(3, ge=1)
    shelf_rows: int = param(1, ge=1)
    column_height: int = param(8, ge=1)
    layout: str | None = None
    request_queue_size: int | None = param(None, ge=1, note="None: n_agents")
    sensor_range: int = param(1, ge=1)
    msg_bits: int = param(0, ge=0)
    max_cycles: int = param(500, ge=1)
    max_inactivity_steps: int | None = param(None, ge=1, note="None: no limit")
    reward_type: Literal["individual", "global", "two_stage"] = "individual"
    observation_type: Literal["flattened", "dict", "image", "image_dict"] = "flattened"
    image_observation_layers: tuple[ImageLayer, ...] = ("shelves", "requests", "agents", "goals", "accessible")
    image_observation_directional: bool = True
    normalised_coordinates: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.layout is None and self.shelf_columns % 2 != 1:
            raise ValueError(
                f"rware: shelf_columns must be odd (the goals sit below the middle column), got {self.shelf_columns}"
            )
        if not self.image_observation_layers:
            raise ValueError("rware: image_observation_layers must name at least one layer")

    @property
    def queue_size(self) -> int:
        return self.n_agents if self.request_queue_size is None else self.request_queue_size
