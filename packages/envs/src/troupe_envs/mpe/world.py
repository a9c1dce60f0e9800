"""The physics of the Multi-Agent Particle Environments, in numpy.

Entities are discs: the agents first, then the landmarks.  One step follows
the original MPE (openai/multiagent-particle-envs ``core.py``) that the paper
used: forces are the agents' scaled actions plus soft contact forces between
every pair of colliding entities, then for movable entities
``v <- v * (1 - damping) + F / m * dt``, the speed is clipped to
``max_speed``, and ``p <- p + v * dt`` (velocity before position).  mpe2
moves the position with the old velocity first (``position_first``).
"""

from __future__ import annotations

import numpy as np

DT = 0.1
DAMPING = 0.25
CONTACT_FORCE = 100.0
CONTACT_MARGIN = 1e-3


def _index(indices: np.ndarray) -> slice | np.ndarray:
    """A slice when ``indices`` are consecutive (cheaper to index with), else the array."""
    if len(indices) and np.array_equal(indices, np.arange(indices[0], indices[0] + len(indices))):
        return slice(int(indices[0]), int(indices[0]) + len(indices))
    return indices


class World:
    """Positions, velocities and static properties of every entity, as arrays.

    ``delta[i, j] = pos[j] - pos[i]`` (and ``dist``, on demand) describe the
    current positions once :meth:`update_pairwise` ran, which the env does
    after every change of positions; :meth:`step` reuses them.
    """

    def __init__(
        self,
        sizes: list[float],
        movable: list[bool],
        collide: list[bool],
        max_speed: list[float | None],
        n_agents: int,
        dim_c: int,
        position_first: bool = False,
    ) -> None:
        self.n_entities = len(sizes)
        #: mpe2's order: ``p <- p + v dt`` with the old velocity, then the velocity update
        self.position_first = position_first
        self.n_agents = n_agents
        self.dim_c = dim_c
        self.size = np.array(sizes, dtype=np.float64)
        self.mass = 1.0
        movable_ids = np.flatnonzero(movable)
        collider_ids = np.flatnonzero(collide)
        self.movable = _index(movable_ids)
        self.colliders = _index(collider_ids)
        self._any_contact = len(collider_ids) > 1
        speeds = np.array([np.inf if s is None else s for s in max_speed], dtype=np.float64)
        self.max_speed = speeds[movable_ids]
        self.clip_speed = bool(np.isfinite(self.max_speed).any())
        c = collider_ids
        self._min_dist = self.size[c][:, None] + self.size[c][None, :]
        np.fill_diagonal(self._min_dist, -1.0)  # an entity never touches itself
        # contact forces act on the movable colliders only
        self._pushed = np.isin(c, movable_ids)[:, None].astype(np.float64)
        self.pos = np.zeros((self.n_entities, 2))
        self.vel = np.zeros((self.n_entities, 2))
        self.comm = np.zeros((n_agents, dim_c))
        self.delta = np.zeros((self.n_entities, self.n_entities, 2))
        self._dist: np.ndarray | None = None

    def update_pairwise(self) -> None:
        self.delta = self.pos[None, :, :] - self.pos[:, None, :]
        self._dist = None

    @property
    def dist(self) -> np.ndarray:
        """Pairwise centre distances ``(n_entities, n_entities)``, computed on first use."""
        if self._dist is None:
            delta = self.delta
            self._dist = np.hypot(delta[..., 0], delta[..., 1])
        return self._dist

    def step(self, u: np.ndarray) -> None:
        """Advance one step; ``u`` holds each agent's force (already scaled), shape ``(n_agents, 2)``."""
        m = self.movable
        force = np.zeros((self.n_entities, 2))
        force[: self.n_agents] = u
        if self._any_contact:
            c = self.colliders
            dist = self.dist[c, c] if isinstance(c, slice) else self.dist[np.ix_(c, c)]
            gap = self._min_dist - dist
            # softplus(gap / margin) is below 1e-21 for every pair further apart than 0.05 beyond
            # contact: such forces cannot change a float64 position, so the work is skipped
            if gap.max() > -50.0 * CONTACT_MARGIN:
                penetration = np.logaddexp(0.0, gap * (1.0 / CONTACT_MARGIN)) * CONTACT_MARGIN
                scale = CONTACT_FORCE * penetration / np.where(dist > 0.0, dist, 1.0)
                p = self.pos[c]
                # force on i: sum_j scale_ij (p_i - p_j)
                push = scale.sum(axis=1)[:, None] * p - scale @ p
                force[c] += push * self._pushed
        if self.position_first:
            self.pos[m] += self.vel[m] * DT
        vel = self.vel[m] * (1.0 - DAMPING) + force[m] * (DT / self.mass)
        if self.clip_speed:
            speed = np.hypot(vel[:, 0], vel[:, 1])
            fast = speed > self.max_speed
            if fast.any():
                vel[fast] *= (self.max_speed[fast] / speed[fast])[:, None]
        self.vel[m] = vel
        if not self.position_first:
            self.pos[m] += vel * DT
