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

import numpy as np

_BLOCK = 16  # 64-bit outputs read at a time (32 words, about what a reset of the shipped tasks needs)
_MASK32 = 0xFFFFFFFF
_RAW_SPLIT = (np.random.PCG64, np.random.PCG64DXSM)  # advance() can rewind what was read ahead


class Draws:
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

    def __enter__(self) -> Draws:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self.close()

    def _more(self) -> None:
        if self._split:
            self._words += self._bits.random_raw(_BLOCK).view(np.uint32).tolist()
            self._outputs += _BLOCK
        else:
            self._words += self._rng.integers(0, 1 << 32, size=2 * _BLOCK, dtype=np.uint32).tolist()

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
