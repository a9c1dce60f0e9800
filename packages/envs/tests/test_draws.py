"""``Draws`` gives what numpy's ``integers``/``permutation`` calls give and leaves the generator where they would."""

import numpy as np
import pytest

from troupe_envs._utils.draws import Draws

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
