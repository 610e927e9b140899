"""The cumulative trapezoid against scipy's and the trapezoid against numpy's, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid as scipys

from undulate.model.quadrature import cumulative_trapezoid, trapezoid


@pytest.mark.parametrize("n", [1, 2, 3, 101, 4001])
def test_equally_spaced_samples_give_scipys_bits(n):
    """As the energies of the last period are integrated (energetics.last_period_energies)."""
    rng = np.random.default_rng(n)
    for dt in (0.01, 1e-4, 0.37):
        rate = rng.normal(size=n) * 10.0 ** rng.uniform(-6, 6, size=n)
        ours, theirs = cumulative_trapezoid(rate, dx=dt), scipys(rate, dx=dt, initial=0.0)
        assert ours.dtype == theirs.dtype and ours.shape == theirs.shape
        assert np.array_equal(ours.view(np.uint64), theirs.view(np.uint64))


@pytest.mark.parametrize("axis", [0, 1, -1])
def test_samples_at_points_along_any_axis_give_scipys_bits(axis):
    rng = np.random.default_rng(7)
    y = rng.standard_normal((17, 23))
    x = np.sort(rng.uniform(0.0, 1.0, y.shape[axis]))
    assert np.array_equal(cumulative_trapezoid(y, x, axis=axis), scipys(y, x, axis=axis, initial=0.0))


def test_the_integral_of_a_line_is_exact():
    s = np.linspace(0.0, 2.0, 9) ** 2  # uneven spacing; the trapezoid rule is exact for a line
    np.testing.assert_allclose(cumulative_trapezoid(np.full_like(s, 3.0), s), 3.0 * s, rtol=1e-15)
    np.testing.assert_allclose(cumulative_trapezoid(2.0 * s + 1.0, s), s**2 + s, rtol=1e-14)


@pytest.mark.parametrize("bad", [np.empty(0), np.float64(1.0)])
def test_no_samples_is_refused(bad):
    with pytest.raises(ValueError, match="at least one sample"):
        cumulative_trapezoid(bad)


def test_points_of_the_wrong_length_are_refused():
    with pytest.raises(ValueError, match="x must be 1-d with the axis's 5 samples"):
        cumulative_trapezoid(np.ones(5), np.arange(4.0))


@pytest.mark.parametrize("shape", [(2,), (5,), (501, 129), (3, 4, 33)])
def test_the_trapezoid_gives_numpys_bits_on_strided_samples(shape):
    """As the centroid integrates a run's centreline: every third column of the state, uneven s."""
    rng = np.random.default_rng(len(shape))
    y = (rng.standard_normal((*shape[:-1], 3 * shape[-1])) * 10.0 ** rng.uniform(-6, 6))[..., 1::3]
    s = np.cumsum(rng.uniform(0.1, 1.0, shape[-1]))
    ours, numpys = trapezoid(y, s), np.trapezoid(y, s, axis=-1)
    assert ours.shape == numpys.shape and np.array_equal(
        np.asarray(ours).view(np.uint64), np.asarray(numpys).view(np.uint64)
    )


def test_the_trapezoid_of_a_line_is_exact_and_a_mismatched_x_is_refused():
    s = np.linspace(0.0, 2.0, 9) ** 2
    np.testing.assert_allclose(trapezoid(2.0 * s + 1.0, s), s[-1] ** 2 + s[-1], rtol=1e-14)
    with pytest.raises(ValueError, match="last axis"):
        trapezoid(np.ones((3, 4)), np.ones(3))
