"""Every pair of a map's units once, as the last axis of the batch's pair arrays, and the products over it.

A tick's geometry is about pairs of units: their offsets and distances, who
would walk into whom, who overlaps.  Each unordered pair is one entry of a
pair axis (``[copy, pair]`` and ``[copy, axis, pair]`` arrays, half of a
units-by-units matrix), pair ``p`` joining unit ``first[p]`` to the later
unit ``second[p]``.  The opponent pairs come first, as an ``[allies,
enemies]`` block (target choice reads it as a matrix), then the allies'
pairs, then the enemies'.

Numbers move between the unit axis and the pair axis of a whole batch in one
matrix product with a constant matrix: :meth:`PairLayout.offsets` (``x[second]
- x[first]`` of every pair) and :meth:`PairLayout.to_units` (each unit's sum
of its pairs' terms).  A copy's numbers must not depend on how many copies
share the product, and BLAS adds up a row in an order that depends on the
shape of the whole product; so every operation in those products is exact.
The matrices' entries are 0, a power of two or its negative; an offset has a
single rounding (the subtraction), and the terms summed for the units are
first rounded to a grid (:meth:`PairLayout.grid`) on which every partial sum
is exact, in any order.
"""

from __future__ import annotations

import numpy as np


class PairLayout:
    """The pairs of ``n_agents`` allies (units ``0..n_agents-1``) and ``n_enemies`` enemies (the units after)."""

    def __init__(self, n_agents: int, n_enemies: int) -> None:
        nA, U = n_agents, n_agents + n_enemies
        allies, enemies = np.arange(nA), np.arange(nA, U)
        opp_first, opp_second = np.repeat(allies, n_enemies), np.tile(enemies, nA)
        ally_first, ally_second = np.triu_indices(nA, 1)
        enemy_first, enemy_second = np.triu_indices(n_enemies, 1)
        self.n_units, self.n_agents, self.n_enemies = U, nA, n_enemies
        #: the two units of each pair (``first < second``)
        self.first = np.concatenate([opp_first, ally_first, enemy_first + nA])
        self.second = np.concatenate([opp_second, ally_second, enemy_second + nA])
        self.n_pairs = P = len(self.first)
        #: the opponent pairs: ``pair_array[..., :n_opponent_pairs]`` reshapes to ``[..., allies, enemies]``
        self.n_opponent_pairs = nA * n_enemies
        #: ``index[i, j]``: the pair of units i and j (0 where ``i == j``: no pair)
        self.index = np.zeros((U, U), np.int64)
        self.index[self.first, self.second] = self.index[self.second, self.first] = np.arange(P)
        #: ``towards[i, j]``: +1 where the pair's offset points from i to j (i is its first unit), -1 where it
        #: points from j to i
        self.towards = np.where(np.arange(U)[:, None] < np.arange(U)[None, :], 1.0, -1.0).astype(np.float32)
        rows = np.arange(P)
        self._offsets = np.zeros((U, P), np.float32)
        self._offsets[self.second, rows], self._offsets[self.first, rows] = 1.0, -1.0

    def __repr__(self) -> str:
        return f"PairLayout({self.n_agents} allies, {self.n_enemies} enemies: {self.n_pairs} pairs)"

    def offsets(self, x: np.ndarray) -> np.ndarray:
        """``x[..., second] - x[..., first]`` for every pair (``x``: float32 ``[..., units]``), each one rounding."""
        if x.size <= 2 * self.n_units:  # one copy: two gathers cost less than the product's set-up, same bits
            return x.take(self.second, axis=-1) - x.take(self.first, axis=-1)
        return np.dot(x.reshape(-1, self.n_units), self._offsets).reshape((*x.shape[:-1], self.n_pairs))

    def scatter_matrix(self, first_share: np.ndarray, second_share: np.ndarray, dtype: type) -> np.ndarray:
        """The ``[pairs, units]`` matrix for :meth:`to_units` that gives pair p's first unit ``first_share[p]``
        times its term and its second unit ``second_share[p]`` times it (shares: 0 or ± powers of two)."""
        matrix = np.zeros((self.n_pairs, self.n_units), dtype)
        rows = np.arange(self.n_pairs)
        matrix[rows, self.first], matrix[rows, self.second] = first_share, second_share
        return matrix

    def grid(self, bound: float, resolution: float) -> tuple[float, type]:
        """A power-of-two ``scale`` and a float type in which terms up to ``bound`` in magnitude, times ``scale``
        and rounded to integers (``resolution`` or finer), sum exactly over any unit's pairs through a
        :meth:`scatter_matrix` whose shares are 0 or ±1 or ±1/2 (or those divided by ``scale``, which takes the
        sums off the grid): float32 where it can, else float64."""
        for dtype, mantissa in ((np.float32, 24), (np.float64, 53)):
            # (units - 1) terms, and halves of them (entries of 1/2): all partial sums below 2**(mantissa - 1)
            scale = 2.0 ** np.floor(np.log2(2.0 ** (mantissa - 2) / (max(self.n_units - 1, 1) * bound)))
            if 1.0 / scale <= resolution:
                return float(scale), dtype
        raise ValueError(f"{self!r}: no float type sums terms up to {bound} at a resolution of {resolution}")

    @staticmethod
    def to_units(terms: np.ndarray, matrix: np.ndarray) -> np.ndarray:
        """Each unit's sum of its pairs' integer-valued ``terms`` (``[..., pairs]``, rounded to a :meth:`grid`)
        through a :meth:`scatter_matrix` of the grid's float type."""
        rows = terms.reshape(-1, matrix.shape[0])
        if rows.dtype != matrix.dtype:
            rows = rows.astype(matrix.dtype)
        return np.dot(rows, matrix).reshape((*terms.shape[:-1], matrix.shape[1]))
