"""SMAC-lite's pair axis: every pair once, exact offsets, unit sums whose bits do not depend on the batch; the hot
loop's unwrapped einsum."""

import numpy as np
import pytest

from troupe_envs.smaclite.pairs import PairLayout


@pytest.mark.parametrize("n_agents, n_enemies", [(3, 3), (2, 1), (6, 24), (10, 12)])
def test_every_pair_of_units_once_with_the_opponent_block_first(n_agents, n_enemies):
    layout = PairLayout(n_agents, n_enemies)
    U = n_agents + n_enemies
    pairs = set(zip(layout.first.tolist(), layout.second.tolist()))
    assert len(pairs) == layout.n_pairs == U * (U - 1) // 2
    assert (layout.first < layout.second).all()
    block = np.stack([layout.first, layout.second])[:, : layout.n_opponent_pairs].reshape(2, n_agents, n_enemies)
    assert (block[0] == np.arange(n_agents)[:, None]).all()
    assert (block[1] == n_agents + np.arange(n_enemies)[None, :]).all()
    i, j = np.triu_indices(U, 1)
    assert (layout.index[i, j] == layout.index[j, i]).all()
    assert (layout.first[layout.index[i, j]] == i).all() and (layout.second[layout.index[i, j]] == j).all()
    assert (layout.towards[i, j] == 1).all() and (layout.towards[j, i] == -1).all()


def test_offsets_are_one_exact_subtraction_each():
    layout = PairLayout(6, 24)
    x = (np.random.default_rng(0).random((64, 2, 30)) * 32).astype(np.float32)
    expected = x[..., layout.second] - x[..., layout.first]
    np.testing.assert_array_equal(layout.offsets(x), expected)
    np.testing.assert_array_equal(layout.offsets(x[5:6]), expected[5:6])


@pytest.mark.parametrize("n_agents, n_enemies", [(8, 8), (6, 24), (10, 12)])
def test_unit_sums_on_the_grid_are_exact_and_the_same_for_any_batch(n_agents, n_enemies):
    """BLAS orders a row's sum by the shape of the whole product; on the grid every order gives the same bits."""
    layout = PairLayout(n_agents, n_enemies)
    rng = np.random.default_rng(1)
    scale, dtype = layout.grid(1.5, 1e-4)
    assert dtype is np.float32 and 1 / scale <= 1e-4
    share = rng.choice([0.0, 0.5, 1.0], (2, layout.n_pairs))
    matrix = layout.scatter_matrix(-share[0], share[1], dtype)
    terms = rng.uniform(-1.5, 1.5, (257, 2, layout.n_pairs)) * (rng.random((257, 2, layout.n_pairs)) < 0.5)
    terms = np.rint((terms * scale).astype(np.float32))
    sums = layout.to_units(terms, matrix)
    exact = np.zeros((257, 2, layout.n_units))  # float64 sums of the same integers, one pair at a time
    np.add.at(exact, (slice(None), slice(None), layout.first), -share[0] * terms)
    np.add.at(exact, (slice(None), slice(None), layout.second), share[1] * terms)
    np.testing.assert_array_equal(sums, exact)
    one_by_one = np.concatenate([layout.to_units(terms[e : e + 1], matrix) for e in range(257)])
    np.testing.assert_array_equal(sums, one_by_one)


def test_the_grid_falls_back_to_float64_and_refuses_what_no_float_sums():
    big = PairLayout(60, 60)
    scale, dtype = big.grid(2.0, 1e-5)  # float32 would need a grid of 2**-15 here
    assert dtype is np.float64 and 1 / scale <= 1e-5
    with pytest.raises(ValueError, match="no float type"):
        big.grid(2.0, 1e-14)
    assert repr(big) == "PairLayout(60 allies, 60 enemies: 7140 pairs)"


@pytest.mark.parametrize("subscripts", ["ekp,ekp->ep", "eki,eki->ei", "ekij,ekij->eij"])
def test_the_unwrapped_einsum_is_numpys(subscripts):
    """The hot loop's ``einsum`` (numpy's C function, called without the wrapper) gives ``np.einsum``'s bits."""
    from troupe_envs._utils.einsum import einsum

    rng = np.random.default_rng(2)
    shape = (7, 2, 5, 9) if subscripts.startswith("ekij") else (7, 2, 13)
    for dtype in (np.float32, np.float64):
        a, b = rng.standard_normal(shape).astype(dtype), rng.standard_normal(shape).astype(dtype)
        np.testing.assert_array_equal(einsum(subscripts, a, b), np.einsum(subscripts, a, b))
        assert einsum(subscripts, a, b).dtype == dtype
