"""Where units may stand and how they move over a batch of copies: walls, map edges, collisions.

A unit's centre stays inside the map, and a ground unit's disc clear of walls:
on a map whose open ground (the part the units start on) is a rectangle that
is a box per unit; otherwise a look-up in a clearance field (the distance
from each point to the nearest wall), a unit that would enter a wall sliding
along it on one axis.  Medivacs fly over walls.  A walking unit slides along
the ground units it would run into instead of pressing into them; after the steps,
every pair of ground units that overlaps is pushed apart (by half the overlap
each, all of it for a unit against a spine crawler), with extra passes in the
copies where a dense crowd remains.
"""

from __future__ import annotations

import functools
from collections import deque
from typing import TYPE_CHECKING

import numpy as np

from troupe_envs._utils.batched import ALL, Envs
from troupe_envs._utils.einsum import einsum
from troupe_envs.smaclite.maps import MapSpec

if TYPE_CHECKING:
    from troupe_envs.smaclite.battle import Battle

OVERLAP = 4e-5  # discs closer than this overlap (twice the push's grid: :meth:`PairLayout.grid`)
DIRECTION_RESOLUTION = 1e-4  # the grid of the directions a unit walks around
CROWDED = 0.1  # an overlap this deep gets another separation pass in the same tick ...
MAX_PASSES = 3  # ... up to this many
_NONE = np.zeros(0, np.int64)
FIELD_RES = 4  # clearance samples per map unit


def clearance_field(pathable: np.ndarray) -> np.ndarray:
    """Distance from each sample point (``1/FIELD_RES`` apart) to the nearest wall cell (0 inside walls)."""
    h, w = pathable.shape
    ys, xs = np.nonzero(~pathable)
    py = (np.arange(h * FIELD_RES) + 0.5) / FIELD_RES
    px = (np.arange(w * FIELD_RES) + 0.5) / FIELD_RES
    field = np.full((len(py), len(px)), np.inf)
    for start in range(0, len(ys), 256):  # nearest point of each wall square, in chunks
        cy, cx = ys[start : start + 256], xs[start : start + 256]
        dy = np.maximum(np.maximum(cy[:, None] - py[None, :], py[None, :] - (cy[:, None] + 1)), 0.0)
        dx = np.maximum(np.maximum(cx[:, None] - px[None, :], px[None, :] - (cx[:, None] + 1)), 0.0)
        d = np.sqrt(dy[:, :, None] ** 2 + dx[:, None, :] ** 2).min(axis=0)
        np.minimum(field, d, out=field)
    return field


@functools.lru_cache(maxsize=32)
def _cached_clearance(pathable: bytes, shape: tuple[int, int]) -> np.ndarray:
    field = clearance_field(np.frombuffer(pathable, bool).reshape(shape))
    field.setflags(write=False)
    return field


def open_box(pathable: np.ndarray, starts: np.ndarray) -> tuple[float, float, float, float] | None:
    """``(x0, y0, x1, y1)`` when the open cells reachable from ``starts`` form that rectangle, else None."""
    h, w = pathable.shape
    seen = np.zeros_like(pathable)
    todo = deque({(int(y), int(x)) for x, y in starts})
    for y, x in todo:
        seen[y, x] = True
    while todo:
        y, x = todo.popleft()
        for ny, nx in ((y + 1, x), (y - 1, x), (y, x + 1), (y, x - 1)):
            if 0 <= ny < h and 0 <= nx < w and pathable[ny, nx] and not seen[ny, nx]:
                seen[ny, nx] = True
                todo.append((ny, nx))
    ys, xs = np.nonzero(seen)
    y0, y1, x0, x1 = ys.min(), ys.max() + 1, xs.min(), xs.max() + 1
    return (float(x0), float(y0), float(x1), float(y1)) if seen[y0:y1, x0:x1].all() else None


class Terrain:
    """Where each unit of a map may stand: ``lower``/``upper`` bounds of its centre, and walls where needed."""

    def __init__(self, spec: MapSpec, radius: np.ndarray, flying: np.ndarray) -> None:
        n = len(radius)
        lower, upper = np.zeros((2, n)), np.tile([[spec.width], [spec.height]], (1, n))
        starts = np.concatenate([spec.ally_pos, spec.enemy_pos])[~flying]
        box = None if spec.pathable.all() else open_box(spec.pathable, starts)
        if box is not None:  # walls only at the sides of the open rectangle: keep the ground units inside it
            lower[:, ~flying], upper[:, ~flying] = np.array(box[:2])[:, None], np.array(box[2:])[:, None]
        #: whether ground units need the clearance field (walls inside the open ground)
        self.walls = box is None and not spec.pathable.all()
        self.lower, self.upper = lower + radius, upper - radius
        self.radius, self.flying = radius, flying
        self.clearance = _cached_clearance(spec.pathable.tobytes(), spec.pathable.shape) if self.walls else None

    def place(self, old: np.ndarray, new: np.ndarray) -> np.ndarray:
        """``new`` positions (``[copies, 2, units]``, changed in place) kept on the ground, sliding along walls."""
        np.minimum(np.maximum(new, self.lower, out=new), self.upper, out=new)
        if not self.walls:
            return new
        ok = self._clear(new[:, 0], new[:, 1], self.radius, self.flying)
        if np.count_nonzero(ok) == ok.size:
            return new
        # a blocked unit keeps the axis that is clear (x first), or stays
        copy, unit = np.nonzero(~ok)
        x, y, old_x, old_y = new[copy, 0, unit], new[copy, 1, unit], old[copy, 0, unit], old[copy, 1, unit]
        x_ok = self._clear(x, old_y, self.radius[unit], self.flying[unit])
        y_ok = self._clear(old_x, y, self.radius[unit], self.flying[unit]) & ~x_ok
        new[copy, 1, unit] = np.where(y_ok, y, old_y)
        new[copy, 0, unit] = np.where(x_ok, x, old_x)
        return new

    def _clear(self, x: np.ndarray, y: np.ndarray, radius: np.ndarray, flying: np.ndarray) -> np.ndarray:
        """Whether discs of ``radius`` centred at ``x``, ``y`` stand clear of walls (``flying`` ones always do)."""
        field = self.clearance
        col = np.minimum((x * FIELD_RES).astype(np.int64), field.shape[1] - 1)
        row = np.minimum((y * FIELD_RES).astype(np.int64), field.shape[0] - 1)
        row *= field.shape[1]
        row += col
        return (field.take(row) >= radius) | flying


def slide(b: Battle, step: np.ndarray, target_cell: np.ndarray, target_pair: np.ndarray, has: np.ndarray) -> np.ndarray:
    """``step`` (``[copies, 2, units]``) without its part towards the ground units it would run into.

    A pair would collide when the two close in on each other (along the line
    between them) by more than their gap in this step; each unit of such a pair
    drops the part of its step towards the other (its target aside: chasers stop
    at weapon range by themselves), and so walks around instead of pushing.
    ``target_cell`` and ``target_pair`` are each unit's entry ``(unit, target)``
    in a flat units-by-units array (target 0 where it ``has`` none) and the pair
    it makes with its target.
    """
    dist, pairs = b.dist, b.pairs
    # how much faster the first unit walks towards the second than the second does towards the first
    approach = pairs.offsets(np.negative(step, dtype=np.float32))
    closing = einsum("ekp,ekp->ep", approach, b.diff)  # ... times the distance
    gap = dist - b.pair_radius32
    np.maximum(gap, b.pair_zeros, out=gap)
    gap *= dist
    blocking = closing > gap
    blocking &= b.solid_pairs
    if not np.count_nonzero(blocking):
        return step
    weight = np.divide(blocking, dist)
    weight *= b.slide_scale
    ahead = weight[:, None, :] * b.diff  # each blocking pair's direction from its first unit, on the grid
    np.rint(ahead, out=ahead)
    towards = pairs.to_units(ahead, b.slide_matrix)
    chasing = blocking.take(b.pair_rows + target_pair) & has
    if np.count_nonzero(chasing):  # a unit does not walk around its own target
        own = ahead.take(b.pair_planes + target_pair[:, None, :])
        own *= (pairs.towards.take(target_cell) * chasing)[:, None, :]
        towards -= own
    towards = towards.astype(np.float64)
    towards /= np.maximum(np.sqrt(einsum("eki,eki->ei", towards, towards)), 1e-9)[:, None]
    into = np.maximum(einsum("eki,eki->ei", step, towards), 0.0)
    step -= into[:, None] * towards
    return step


def move(b: Battle, step: np.ndarray | None) -> None:
    """Every copy's units take ``step`` (``[copies, 2, units]``, None: nobody walks), then overlaps are pushed apart.

    The pairwise distances kept for the next tick are those measured before a
    copy's last push (off by that push, a small fraction of a unit).
    """
    if step is not None:
        np.copyto(b.xy, b.terrain.place(b.xy, b.xy + step))
    moved, depth = _push(b, ALL, *b.measure())
    for _ in range(MAX_PASSES - 1):
        crowded = moved[depth > CROWDED]  # another pass where a crowd remains
        if not crowded.size:
            return
        again, depth = _push(b, crowded, *b.measure(crowded))
        moved = crowded[again]


def _push(b: Battle, envs: Envs, diff: np.ndarray, dist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One separation pass over copies ``envs``, whose offsets and distances were just measured: the ones it moved
    (indices into ``envs``) and their deepest overlaps before the push."""
    solid = b.solid_pairs if envs is ALL else b.solid_pairs[envs]
    overlap = b.pair_radius32 - dist
    overlap *= solid
    deepest = np.maximum.reduce(overlap, axis=1)
    overlapping = deepest > OVERLAP
    b.overlapping[envs] = overlapping
    n_overlapping = np.count_nonzero(overlapping)
    if not n_overlapping:
        return _NONE, _NONE
    np.maximum(overlap, b.pair_zeros[: len(overlap)], out=overlap)
    overlap *= b.push_scale
    overlap /= dist
    if n_overlapping < len(overlapping):
        overlap[~overlapping] = 0.0
    push = overlap[:, None, :] * diff  # each pair's overlap along its offset, on the grid
    np.rint(push, out=push)
    push = b.pairs.to_units(push, b.push_matrix)
    old = b.xy[envs]
    b.xy[envs] = b.terrain.place(old, old + push)
    moved = overlapping.nonzero()[0]
    return moved, deepest[moved]
