"""The rod's geometry in the compiled time step: the Newton update's frame rotation and the drag
direction without sines (model/rod.py), against the sines they replace."""

from __future__ import annotations

import math

import numpy as np
import pytest

from undulate.model import rod

EPS = np.finfo(float).eps


def _q_with_angles(theta):
    """Unknowns of a rod of len(theta) edges with these frame angles (positions arbitrary)."""
    q = np.zeros(3 * (len(theta) + 1))
    q[2:-1:3] = theta
    q[0::3] = np.linspace(0.0, 1.0, len(theta) + 1)
    return q


@pytest.mark.parametrize("size", [1e-9, 1e-6, 1e-3, 9.9e-3])
def test_a_small_newton_update_rotates_the_frame_to_the_sines_of_the_new_angles(size):
    rng = np.random.default_rng(1)
    theta = rng.uniform(-4.0, 4.0, 64)
    delta = np.zeros(3 * 65)
    delta[2:-1:3] = rng.uniform(-size, size, 64)
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    assert rod.rotate_frame(delta, cos_t, sin_t)
    new = theta - delta[2:-1:3]
    # a few units of rounding: the rotation of an exact frame, not a truncated series
    np.testing.assert_allclose(cos_t, np.cos(new), rtol=0, atol=4 * EPS)
    np.testing.assert_allclose(sin_t, np.sin(new), rtol=0, atol=4 * EPS)


@pytest.mark.parametrize("bad", [2 * rod.SMALL_ROTATION, -0.5, math.nan])
def test_a_large_or_nan_update_leaves_the_frame_for_the_sines(bad):
    theta = np.linspace(0.0, 1.0, 8)
    delta = np.full(27, 1e-6)
    delta[3 * 5 + 2] = bad
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    assert not rod.rotate_frame(delta, cos_t, sin_t)
    assert np.array_equal(cos_t, np.cos(theta)) and np.array_equal(sin_t, np.sin(theta))


def _drag_directions(q, n_edge, bisect):
    cos_t, sin_t = np.cos(q[2:-1:3]), np.sin(q[2:-1:3])
    out = []
    for i in range(n_edge + 1):
        if bisect:
            d3x, d3y, *_ = rod.node_drag_bisector(q, np.zeros_like(q), 1.0, 0.1, i, n_edge, cos_t, sin_t)
        else:
            d3x, d3y, *_ = rod.node_drag_frame(q, np.zeros_like(q), 1.0, 0.1, i, n_edge)
        out.append((d3x, d3y))
    return np.array(out)


def test_the_bisector_is_the_direction_at_the_mean_angle():
    rng = np.random.default_rng(2)
    theta = np.cumsum(rng.uniform(-0.9, 0.9, 40)) + 7.0  # neighbouring edges up to 0.9 rad apart
    q = _q_with_angles(theta)
    assert rod.gaps_are_small(q, 40)
    np.testing.assert_allclose(_drag_directions(q, 40, True), _drag_directions(q, 40, False), rtol=0, atol=4 * EPS)


def test_a_kink_wider_than_the_bisector_allows_is_detected():
    theta = np.zeros(10)
    theta[6:] = 3.5  # beyond π the bisector of the two directions points the other way
    q = _q_with_angles(theta)
    assert not rod.gaps_are_small(q, 10)
    flipped = _drag_directions(q, 10, True)[6]
    exact = _drag_directions(q, 10, False)[6]
    assert np.allclose(flipped, -exact)  # why the trigonometric path must be taken there
