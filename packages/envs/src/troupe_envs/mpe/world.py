"""The physics of the Multi-Agent Particle Environments over a batch of copies, in numpy.

Entities are discs: the agents first, then the landmarks.  One step follows
the original MPE (openai/multiagent-particle-envs ``core.py``) that the paper
used: forces are the agents' scaled actions plus soft contact forces between
every pair of colliding entities, then for movable entities
``v <- v * (1 - damping) + F / m * dt``, the speed is clipped to
``max_speed``, and ``p <- p + v * dt`` (velocity before position).  mpe2
moves the position with the old velocity first (``position_first``).

A :class:`World` holds ``num_envs`` copies and steps them all with the same
few numpy operations.  Its arrays have the copies on their *last* axis, so
that every operation runs over the copies in memory order (fast for
thousands of copies), and each copy's numbers depend only on that copy, so
copy ``i`` of a batch computes exactly what a world of one copy computes.
A copy's state is one float64 column of :attr:`World.features`, laid out as
:class:`Layout` says, so that every observation is a gather from it.
:class:`WorldCopy` reads one copy without the copy axis (the single env's
``world``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

DT = 0.1
DAMPING = 0.25
CONTACT_FORCE = 100.0
CONTACT_MARGIN = 1e-3
#: pairs further apart than this beyond touching push with less than 1e-19 and are taken not to push
_CONTACT_REACH = 50.0 * CONTACT_MARGIN


def _index(indices: np.ndarray) -> slice | np.ndarray:
    """A slice when ``indices`` are consecutive (cheaper to index with), else the array."""
    if len(indices) and np.array_equal(indices, np.arange(indices[0], indices[0] + len(indices))):
        return slice(int(indices[0]), int(indices[0]) + len(indices))
    return indices


class Layout:
    """Where each value sits in a copy's column of features::

        [vel (E x 2) | pos (E x 2) | rel (N x E x 2) | comm (N x dim_c) | colours (L x 3) | 0]

    with ``rel[i, j] = pos[j] - pos[i]`` for the ``N`` agents ``i`` only
    (nobody observes a landmark's view).  The trailing zero pads the
    observations of agents that see fewer values than others.
    """

    def __init__(self, n_entities: int, n_agents: int, dim_c: int, n_colours: int = 0) -> None:
        self.e, self.n, self.dim_c = n_entities, n_agents, dim_c
        self.pos0 = 2 * n_entities
        self.rel0 = 4 * n_entities
        self.comm0 = self.rel0 + 2 * n_agents * n_entities
        self.colour0 = self.comm0 + n_agents * dim_c
        self.zero = self.colour0 + 3 * n_colours
        self.size = self.zero + 1

    def vel(self, e: int) -> list[int]:
        return [2 * e, 2 * e + 1]

    def pos(self, e: int) -> list[int]:
        return [self.pos0 + 2 * e, self.pos0 + 2 * e + 1]

    def rel(self, i: int, j: int) -> list[int]:
        """``pos[j] - pos[i]`` (``i`` an agent)."""
        k = self.rel0 + 2 * (i * self.e + j)
        return [k, k + 1]

    def rels(self, i: int, js) -> list[int]:
        """``pos[j] - pos[i]`` for each ``j`` in ``js``, concatenated."""
        return [k for j in js for k in self.rel(i, j)]

    def comm(self, a: int) -> list[int]:
        k = self.comm0 + a * self.dim_c
        return list(range(k, k + self.dim_c))

    def colour(self, landmark: int) -> list[int]:
        k = self.colour0 + 3 * landmark
        return [k, k + 1, k + 2]


class World:
    """Positions, velocities, messages and goals of ``num_envs`` copies, and the entities' static properties.

    ``pos`` and ``vel`` are ``[n_entities, 2, num_envs]``, ``comm``
    ``[n_agents, dim_c, num_envs]``, ``delta[i, j] = pos[j] - pos[i]`` for
    agents ``i`` (``[n_agents, n_entities, 2, num_envs]``), all views of
    :attr:`features`; ``goal`` is each copy's goal landmark (an index among
    the landmarks) in the scenarios that have one.  ``delta`` (and ``dist``,
    ``[n_agents, n_entities, num_envs]``, on demand) describe the current
    positions once :meth:`update_pairwise` ran, which :meth:`step` and
    :meth:`place` do themselves.
    """

    def __init__(
        self,
        sizes: list[float],
        movable: list[bool],
        collide: list[bool],
        max_speed: list[float | None],
        n_agents: int,
        dim_c: int,
        colours: list[tuple[float, float, float]] = (),
        num_envs: int = 1,
        position_first: bool = False,
    ) -> None:
        self.num_envs = num_envs
        self.n_entities = len(sizes)
        #: mpe2's order: ``p <- p + v dt`` with the old velocity, then the velocity update
        self.position_first = position_first
        self.n_agents = n_agents
        self.dim_c = dim_c
        self.size = np.array(sizes, dtype=np.float64)
        self.mass = 1.0
        movable_ids = np.flatnonzero(movable)
        if len(movable_ids) and movable_ids.max() >= n_agents:
            raise ValueError("only agents can be movable: landmarks never move")
        self.movable = _index(movable_ids)
        speeds = np.array([np.inf if s is None else s for s in max_speed], dtype=np.float64)
        self.max_speed = speeds[movable_ids][:, None]
        self.clip_speed = bool(np.isfinite(self.max_speed).any())
        # contact forces push the movable colliders (agents) away from every other collider
        colliders = np.flatnonzero(collide)
        pushed = colliders[np.isin(colliders, movable_ids)]
        self._any_contact = len(colliders) > 1 and len(pushed) > 0
        self._pushed, self._colliders = _index(pushed), _index(colliders)
        self._pushed_ids, self._collider_ids = pushed, colliders
        self._min_dist = self.size[pushed][:, None] + self.size[colliders][None, :]
        self._min_dist[pushed[:, None] == colliders[None, :]] = -1.0  # an entity never touches itself
        self._min_dist = self._min_dist[..., None]
        self.layout = Layout(self.n_entities, n_agents, dim_c, len(colours))
        self.features = np.zeros((self.layout.size, num_envs))
        self.features[self.layout.colour0 : self.layout.zero] = np.ravel(colours)[:, None]
        self.goal = np.zeros(num_envs, np.int64)
        self.copies = np.arange(num_envs)
        self._bind()

    def _bind(self) -> None:
        """Make ``vel``, ``pos``, ``delta`` and ``comm`` the views of :attr:`features` that they are."""
        layout, e, n = self.layout, self.n_entities, self.n_agents
        self.vel = self._view(0, (e, 2))
        self.pos = self._view(layout.pos0, (e, 2))
        self.delta = self._view(layout.rel0, (n, e, 2))
        self.comm = self._view(layout.comm0, (n, self.dim_c))
        self._dist: np.ndarray | None = None

    def _view(self, start: int, shape: tuple[int, ...]) -> np.ndarray:
        view = self.features[start : start + int(np.prod(shape))].reshape(*shape, self.num_envs)
        if not np.may_share_memory(view, self.features):  # rows of a C-ordered array reshape without a copy
            raise RuntimeError("a world's arrays must be views of its features")
        return view

    def place(self, envs: np.ndarray, pos: np.ndarray) -> None:
        """Set the positions of copies ``envs`` to ``pos`` (``[len(envs), n_entities, 2]``)."""
        self.pos[..., envs] = np.moveaxis(np.asarray(pos, dtype=np.float64), 0, -1)
        self.update_pairwise(envs)

    def update_pairwise(self, envs: slice | np.ndarray = slice(None)) -> None:
        """Recompute ``delta`` (and ``dist``) of copies ``envs`` after their positions changed."""
        n = self.n_agents
        if isinstance(envs, slice):
            np.subtract(self.pos[None, :], self.pos[:n, None], out=self.delta)
            self._dist = None
            return
        pos = self.pos[..., envs]
        self.delta[..., envs] = pos[None, :] - pos[:n, None]
        if self._dist is not None:
            self._dist[..., envs] = _norm(self.delta[..., envs])

    @property
    def dist(self) -> np.ndarray:
        """The distances of the agents' centres to every entity's, ``[n_agents, n_entities, num_envs]``."""
        if self._dist is None:
            self._dist = _norm(self.delta)
        return self._dist

    def step(self, u: np.ndarray) -> None:
        """Advance every copy one step; ``u`` holds each agent's force (already scaled), ``[n_agents, 2, num_envs]``."""
        m = self.movable
        force = np.zeros(self.pos.shape)
        force[: self.n_agents] = u
        if self._any_contact:
            self._add_contacts(force)
        if self.position_first:
            self.pos[m] += self.vel[m] * DT
        vel = self.vel[m] * (1.0 - DAMPING) + force[m] * (DT / self.mass)
        if self.clip_speed:
            speed = _norm(vel)
            fast = speed > self.max_speed
            if fast.any():
                vel *= np.divide(self.max_speed, speed, out=np.ones_like(speed), where=fast)[:, None]
        self.vel[m] = vel
        if not self.position_first:
            self.pos[m] += vel * DT
        self.update_pairwise()

    def _add_contacts(self, force: np.ndarray) -> None:
        """Add the soft contact forces of the colliding pairs within reach (the others push with < 1e-19).

        Few pairs are within reach, so only theirs are computed: the force on
        ``i`` is ``sum_j scale_ij (p_i - p_j) = -sum_j scale_ij delta_ij``,
        summed over ``j`` in order for each copy.
        """
        rows, cols = self._pushed, self._colliders
        dist = self.dist[rows][:, cols]
        i, j, env = np.nonzero(self._min_dist - dist > -_CONTACT_REACH)
        if not len(env):
            return
        d = dist[i, j, env]
        gap = self._min_dist[i, j, 0] - d
        penetration = np.logaddexp(0.0, gap * (1.0 / CONTACT_MARGIN)) * CONTACT_MARGIN
        scale = CONTACT_FORCE * penetration / np.where(d > 0.0, d, 1.0)
        entity, other, at = self._pushed_ids[i], self._collider_ids[j], i * self.num_envs + env
        push = np.zeros((2, len(self._pushed_ids), self.num_envs))
        for axis in (0, 1):
            np.add.at(push[axis].reshape(-1), at, scale * self.delta[entity, other, axis, env])
        force[rows] -= push.transpose(1, 0, 2)

    def view(self, index: int) -> WorldCopy:
        """Copy ``index`` seen without the copy axis."""
        return WorldCopy(self, index)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        for name in ("vel", "pos", "delta", "comm", "_dist"):
            del state[name]  # views of features: made again on unpickling
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind()


def ordered_sum(values: np.ndarray) -> np.ndarray:
    """The sum over the first axis, added in index order.

    numpy adds 8 or more values pairwise when they lie side by side in
    memory, as one copy's do along the copy axis and many copies' do not, so
    its last bits would depend on the number of copies; this order does not.
    """
    total = values[0].copy()
    for row in values[1:]:
        total += row
    return total


def _norm(vectors: np.ndarray) -> np.ndarray:
    """The lengths of vectors ``[..., 2, num_envs]`` (mpe2's ``sqrt(x^2 + y^2)``)."""
    x, y = vectors[..., 0, :], vectors[..., 1, :]
    length = x * x
    length += y * y
    return np.sqrt(length, out=length)


class WorldCopy:
    """Copy ``index`` of a :class:`World`: its arrays without the copy axis (views: writing them writes the world).

    ``pos``, ``vel`` ``(n_entities, 2)``, ``comm`` ``(n_agents, dim_c)``,
    ``delta`` ``(n_agents, n_entities, 2)``, ``dist`` ``(n_agents,
    n_entities)`` and ``goal`` (an int), and the entities' properties.  For
    tests, tools and rendering; after writing positions call
    :meth:`World.update_pairwise`.
    """

    def __init__(self, world: World, index: int) -> None:
        self.world, self.index = world, index
        self.n_entities, self.n_agents, self.dim_c = world.n_entities, world.n_agents, world.dim_c
        self.size, self.position_first = world.size, world.position_first

    @property
    def pos(self) -> np.ndarray:
        return self.world.pos[..., self.index]

    @property
    def vel(self) -> np.ndarray:
        return self.world.vel[..., self.index]

    @property
    def comm(self) -> np.ndarray:
        return self.world.comm[..., self.index]

    @property
    def delta(self) -> np.ndarray:
        return self.world.delta[..., self.index]

    @property
    def dist(self) -> np.ndarray:
        return self.world.dist[..., self.index]

    @property
    def goal(self) -> int:
        return int(self.world.goal[self.index])

    def step(self, u: np.ndarray) -> None:
        """Step a world of one copy (the single env's) with the agents' forces ``u`` ``(n_agents, 2)``."""
        if self.world.num_envs != 1:
            raise ValueError(
                f"WorldCopy.step steps a world of one copy; this one has {self.world.num_envs}: "
                "call World.step with the forces of every copy"
            )
        self.world.step(np.asarray(u, dtype=np.float64)[..., None])
