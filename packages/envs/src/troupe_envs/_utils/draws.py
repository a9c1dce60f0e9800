"""The draws of ``Generator.integers`` and ``Generator.permutation``, made cheaply and exactly.

A game's reset makes a few dozen small draws (cells, levels, orders) in an
order that must replay the original packages' calls one for one, so that a
seeded reset spawns what the original spawns.  A numpy call costs about 2 us
each, most of it call overhead; :class:`Draws` reads a block of the
generator's 32-bit words at once and computes from them exactly what those
calls would return (numpy's algorithms: Lemire's bounded integers, and the
Fisher-Yates shuffle with masked rejection behind ``permutation``).  When the
block is closed the generator is left precisely where the numpy calls would
have left it, so everything after a reset, in this env or after a saved
``bit_generator.state`` is restored, is unchanged by this shortcut.

PCG64 and PCG64DXSM (numpy's and Gymnasium's defaults) are read through
``random_raw``, whose 64-bit outputs split into the 32-bit words that numpy's
``next_uint32`` hands out low half first; other bit generators through
``integers(..., dtype=uint32)``, slower but the same words.
"""

from __future__ import annotations

from types import TracebackType
from typing import TypeVar

import numpy as np

_BLOCK = 16  # 64-bit outputs read at a time (32 words, about what a reset of the shipped tasks needs)
_MASK32 = 0xFFFFFFFF
_RAW_SPLIT = (np.random.PCG64, np.random.PCG64DXSM)  # advance() can rewind what was read ahead


_B = TypeVar("_B", bound="_Block")


class _Block:
    """``with ...:`` closes the block on the way out, leaving the generators as numpy's calls would."""

    def __enter__(self: _B) -> _B:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self.close()

    def close(self) -> None:
        raise NotImplementedError


class Draws(_Block):
    """``with Draws(rng) as draw:`` then ``draw.integers(low, high)`` and ``draw.permutation(n)``.

    Each call returns what the same call on ``rng`` would; leaving the block
    puts ``rng`` where those calls would have put it.  Ranges must be below
    ``2**32`` (numpy takes another path above).
    """

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._bits = rng.bit_generator
        self._split = type(self._bits) in _RAW_SPLIT
        self._start = self._bits.state
        # a word left over from an odd number of earlier 32-bit draws comes first (the other
        # generators' integers() call hands it out itself)
        leftover = self._split and self._start["has_uint32"]
        self._words: list[int] = [int(self._start["uinteger"])] if leftover else []
        self._buffered = len(self._words)
        self._outputs = 0  # 64-bit outputs read ahead (PCG64)
        self._used = 0

    def _read(self, outputs: int = _BLOCK) -> np.ndarray:
        """The next ``2 * outputs`` words of the generator, read ahead (``uint32``)."""
        if self._split:
            self._outputs += outputs
            return self._bits.random_raw(outputs).view(np.uint32)
        return self._rng.integers(0, 1 << 32, size=2 * outputs, dtype=np.uint32)

    def _more(self) -> None:
        self._words += self._read().tolist()

    def _word(self) -> int:
        if self._used == len(self._words):
            self._more()
        word = self._words[self._used]
        self._used += 1
        return word

    def integers(self, low: int, high: int) -> int:
        """``rng.integers(low, high)``: Lemire's method on 32-bit words (no word when ``high - low == 1``)."""
        span = high - low
        if span == 1:
            return low
        used = self._used
        if used == len(self._words):
            self._more()
        self._used = used + 1
        product = self._words[used] * span
        if product & _MASK32 < span:  # rarely: the low part may call for another word
            threshold = ((1 << 32) - span) % span
            while product & _MASK32 < threshold:
                product = self._word() * span
        return low + (product >> 32)

    def permutation(self, n: int) -> list[int]:
        """``rng.permutation(n).tolist()``: numpy's shuffle of ``arange(n)`` from the back."""
        out = list(range(n))
        for i in range(n - 1, 0, -1):
            mask = (1 << i.bit_length()) - 1
            j = self._word() & mask
            while j > i:
                j = self._word() & mask
            out[i], out[j] = out[j], out[i]
        return out

    def close(self) -> None:
        """Leave the generator as the numpy calls would have: only the words used are consumed."""
        if not self._used:
            return
        if not self._split:
            self._bits.state = self._start
            self._rng.integers(0, 1 << 32, size=self._used, dtype=np.uint32)
            return
        read = self._used - self._buffered  # words used of those read ahead
        if not read:  # only the left-over word was used: empty the buffer (advance does)
            self._bits.advance(0)
            return
        # rewind what was read ahead (which empties the buffer); an odd count leaves the high half of the
        # last output used buffered, as a 32-bit draw of that output (a float32) does
        outputs = (read + 1) // 2
        self._bits.advance((outputs - read % 2 - self._outputs) % (1 << 128))
        if read % 2:
            self._rng.random(dtype=np.float32)


class BatchDraws(_Block):
    """The draws of many generators at once: row ``k`` of every call is what ``Draws(rngs[k])`` gives.

    ``with BatchDraws(rngs) as draw:`` then ``draw.integers(rows, low, high)``
    and ``draw.permutation(rows, n)``, where ``rows`` are the indices (into
    ``rngs``) of the generators that make this call, each once, and ``low``,
    ``high`` scalars or arrays of one value per row.  A game's reset loops
    over its few draws with numpy across the copies instead of over the
    copies; each generator keeps its own word cursor, so a rejection in one
    copy does not shift the others.  Closing leaves every generator where its
    own numpy calls would have (:meth:`Draws.close`).
    """

    def __init__(self, rngs: list[np.random.Generator], words: int = 2 * _BLOCK) -> None:
        """``words``: how many words a generator is expected to need (read ahead at once; more on demand)."""
        self._draws = [Draws(rng) for rng in rngs]
        self._outputs = max(1, (words + 1) // 2)
        # column 0 holds a generator's left-over word, if it has one; its cursor starts past it if not
        self._words = np.zeros((len(rngs), 1 + 2 * self._outputs), np.uint64)
        if rngs:
            self._words[:, 1:] = np.stack([one._read(self._outputs) for one in self._draws])
            self._words[:, 0] = [one._words[0] if one._buffered else 0 for one in self._draws]
        self._first = np.array([1 - one._buffered for one in self._draws], np.int64)
        self._cursor = self._first.copy()
        self._avail = np.full(len(rngs), self._words.shape[1], np.int64)

    def _take(self, rows: np.ndarray) -> np.ndarray:
        """The next word of each generator in ``rows`` (as ``uint64``)."""
        cursor = self._cursor[rows]
        short = cursor >= self._avail[rows]
        if short.any():
            self._top_up(rows[short])
        self._cursor[rows] = cursor + 1
        return self._words[rows, cursor]

    def _top_up(self, rows: np.ndarray) -> None:
        for k in rows.tolist():
            more = self._draws[k]._read(self._outputs)
            end = self._avail[k] + len(more)
            if end > self._words.shape[1]:
                wider = np.zeros((len(self._draws), 2 * end), np.uint64)
                wider[:, : self._words.shape[1]] = self._words
                self._words = wider
            self._words[k, self._avail[k] : end] = more
            self._avail[k] = end

    def integers(self, rows: np.ndarray, low: np.ndarray | int, high: np.ndarray | int) -> np.ndarray:
        """``rngs[k].integers(low, high)`` for each ``k`` in ``rows`` (Lemire's method, as :meth:`Draws.integers`)."""
        if isinstance(low, int) and isinstance(high, int):  # one range for every row
            if high - low == 1:  # a span of one draws no word
                return np.full(len(rows), low, np.int64)
            return low + self._bounded(rows, np.uint64(high - low))
        low = np.broadcast_to(np.asarray(low, np.int64), rows.shape)
        span = np.broadcast_to(np.asarray(high, np.int64), rows.shape) - low
        drawn = span > 1
        if drawn.all():
            return low + self._bounded(rows, span.astype(np.uint64))
        out = low.copy()
        out[drawn] += self._bounded(rows[drawn], span[drawn].astype(np.uint64))
        return out

    def _bounded(self, rows: np.ndarray, span: np.ndarray | np.uint64) -> np.ndarray:
        """Lemire's ``[0, span)`` for each row, spans above one (a scalar or one per row)."""
        product = self._take(rows) * span
        low_part = product & np.uint64(_MASK32)
        maybe = np.flatnonzero(low_part < span)  # rarely: the low part may call for another word
        if len(maybe):
            span = np.broadcast_to(span, rows.shape)
            threshold = (np.uint64(1 << 32) - span[maybe]) % span[maybe]
            again = low_part[maybe] < threshold
            while again.any():
                redo = maybe[again]
                product[redo] = self._take(rows[redo]) * span[redo]
                again[again] = (product[redo] & np.uint64(_MASK32)) < threshold[again]
        return (product >> np.uint64(32)).astype(np.int64)

    def permutation(self, rows: np.ndarray, n: int) -> np.ndarray:
        """``rngs[k].permutation(n)`` for each ``k`` in ``rows``: an ``[len(rows), n]`` array."""
        out = np.tile(np.arange(n, dtype=np.int64), (len(rows), 1))
        at = np.arange(len(rows))
        for i in range(n - 1, 0, -1):
            mask = np.uint64((1 << i.bit_length()) - 1)
            j = self._take(rows) & mask
            again = j > i
            while again.any():
                j[again] = self._take(rows[again]) & mask
                again[again] = j[again] > i
            j = j.astype(np.int64)
            swapped = out[at, j]
            out[at, j] = out[:, i]
            out[:, i] = swapped
        return out

    def close(self) -> None:
        """Leave every generator as its own numpy calls would have."""
        for one, used in zip(self._draws, (self._cursor - self._first).tolist()):
            one._used = used
            one.close()
