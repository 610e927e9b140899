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
        left, right = rod.node_edges(i, n_edge)
        if bisect:
            out.append(rod.bisector_direction(cos_t[left], sin_t[left], cos_t[right], sin_t[right]))
        else:
            out.append(rod.mean_angle_direction(q[3 * left + 2], q[3 * right + 2]))
    return np.array(out)


def _node_drag(q, past_q, alpha0, dt):
    n_node = (len(q) + 1) // 3
    cos_t, sin_t = np.cos(q[2:-1:3]), np.sin(q[2:-1:3])
    drag = rod.NodeDrag(*(np.full(n_node, np.nan) for _ in range(5)))
    rod.node_drag(q, past_q, alpha0, dt, cos_t, sin_t, drag)
    return drag


@pytest.mark.parametrize("kink", [0.0, 3.5])
def test_node_drag_is_d3_at_the_mean_angle_and_the_bdf_velocity(kink):
    """Eq. 3.60's inputs at every node, both loops of node_drag (small gaps: the bisector; a kink
    beyond 1 rad: the sines), against numpy: d3 at the mean of the neighbouring edges' angles (the one
    edge at a free end), u = (α0 r + past)/Δt and d3·u."""
    rng = np.random.default_rng(5)
    theta = np.cumsum(rng.uniform(-0.3, 0.3, 12))
    theta[7:] += kink
    q = _q_with_angles(theta)
    q[0::3] = rng.normal(size=13)
    q[1::3] = rng.normal(size=13)
    past_q = rng.normal(size=q.shape)
    alpha0, dt = 25.0 / 12.0, 0.01
    drag = _node_drag(q, past_q, alpha0, dt)
    edge_angles = q[2:-1:3]
    node_angle = 0.5 * (np.r_[edge_angles[0], edge_angles] + np.r_[edge_angles, edge_angles[-1]])
    ux = (alpha0 * q[0::3] + past_q[0::3]) / dt
    uy = (alpha0 * q[1::3] + past_q[1::3]) / dt
    np.testing.assert_allclose(drag.d3x, -np.sin(node_angle), rtol=0, atol=8 * EPS)
    np.testing.assert_allclose(drag.d3y, np.cos(node_angle), rtol=0, atol=8 * EPS)
    np.testing.assert_allclose(drag.ux, ux, rtol=1e-14)
    np.testing.assert_allclose(drag.uy, uy, rtol=1e-14)
    np.testing.assert_allclose(drag.du, drag.d3x * ux + drag.d3y * uy, rtol=1e-13, atol=1e-13 * np.abs(ux).max())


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
