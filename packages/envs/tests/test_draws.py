"""``Draws`` gives what numpy's ``integers``/``permutation`` calls give and leaves the generator where they would."""

import numpy as np
import pytest

from troupe_envs._utils.draws import BatchDraws, Draws

BIT_GENERATORS = [np.random.PCG64, np.random.PCG64DXSM, np.random.MT19937, np.random.Philox, np.random.SFC64]
SPANS = [1, 2, 3, 7, 15, 100, 2**31 + 3, 2**32 - 5]  # large spans make Lemire's rejection likely


def state(rng):
    out = rng.bit_generator.state
    if not out.get("has_uint32", 1):
        out["uinteger"] = None  # numpy leaves a stale value behind once the buffered word is used
    return out


@pytest.mark.parametrize("bit_generator", BIT_GENERATORS, ids=lambda b: b.__name__)
def test_draws_replay_numpy_call_for_call(bit_generator):
    script = np.random.default_rng(0)
    for trial in range(60):
        seed = int(script.integers(1 << 40))
        numpy_rng, ours = np.random.Generator(bit_generator(seed)), np.random.Generator(bit_generator(seed))
        if trial % 2:  # start with a buffered half word
            numpy_rng.integers(0, 7), ours.integers(0, 7)
        for _ in range(3):  # blocks in a row, of up to 150 draws (more than one read-ahead block)
            with Draws(ours) as draw:
                for _ in range(int(script.integers(0, 150))):
                    kind = int(script.integers(3))
                    if kind == 0:
                        low = int(script.integers(-5, 5))
                        high = low + int(script.choice(SPANS))
                        assert draw.integers(low, high) == numpy_rng.integers(low, high)
                    elif kind == 1:
                        n = int(script.integers(0, 12))
                        assert draw.permutation(n) == numpy_rng.permutation(n).tolist()
                    else:
                        assert draw.integers(3, 4) == numpy_rng.integers(3, 4) == 3  # no word drawn
            np.testing.assert_equal(state(ours), state(numpy_rng))
        assert ours.random() == numpy_rng.random()


@pytest.mark.parametrize("bit_generator", [np.random.PCG64, np.random.MT19937], ids=lambda b: b.__name__)
def test_batch_draws_give_each_generator_its_own_numpy_calls(bit_generator):
    """Every call draws for a random subset of the generators, with spans per row; each row replays numpy."""
    script = np.random.default_rng(1)
    count = 9
    seeds = [int(s) for s in script.integers(1 << 40, size=count)]
    numpy_rngs = [np.random.Generator(bit_generator(s)) for s in seeds]
    ours = [np.random.Generator(bit_generator(s)) for s in seeds]
    for k in range(0, count, 2):  # some start with a buffered half word
        numpy_rngs[k].integers(0, 7), ours[k].integers(0, 7)
    for _ in range(4):  # blocks in a row, long enough to top up the read-ahead words
        with BatchDraws(ours) as draw:
            for _ in range(int(script.integers(0, 120))):
                rows = np.flatnonzero(script.random(count) < 0.7)
                kind = int(script.integers(3))
                if kind < 2:
                    low = int(script.integers(-5, 5))
                    high = low + int(script.choice(SPANS))
                    lows, highs = np.full(len(rows), low), np.full(len(rows), high)
                    if kind == 0:  # one range per row
                        lows = script.integers(-5, 5, size=len(rows))
                        highs = lows + script.choice(SPANS, size=len(rows))
                        got = draw.integers(rows, lows, highs)
                    else:  # one range for all rows, as Python ints
                        got = draw.integers(rows, low, high)
                    want = [numpy_rngs[k].integers(lo, hi) for k, lo, hi in zip(rows, lows, highs)]
                else:
                    n = int(script.integers(0, 12))
                    got = draw.permutation(rows, n)
                    want = [numpy_rngs[k].permutation(n) for k in rows]
                np.testing.assert_array_equal(got, np.array(want).reshape(got.shape))
        for mine, theirs in zip(ours, numpy_rngs):
            np.testing.assert_equal(state(mine), state(theirs))
    assert [r.random() for r in ours] == [r.random() for r in numpy_rngs]
