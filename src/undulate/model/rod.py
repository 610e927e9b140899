"""The discrete rod of one system, compiled: its constants, the geometry of a configuration, BDF rates.

Unknowns (per system, n = 3N): q = (x_0, y_0, θ_0, x_1, y_1, θ_1, …, x_{N−1}, y_{N−1}, pad) with the
frame angle θ_e of edge e stored after node e and one padding slot (unit diagonal of the Jacobian), so
that the Jacobian is banded (:mod:`undulate.model.banded`).  Nodes carry r and the drag, edges θ and the
strains σ̄2, σ̄3, interior nodes κ (the staggering of :mod:`undulate.model.solver`).

The constants and work arrays travel as named tuples, so a compiled function names what it reads
(``rod.shear``, ``past.kappa``); the hot functions take the arrays out of them once per call
(docs/CHOICES.md, "Compiled time step").
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

from .compile_flags import FASTMATH, NO_ALLOCATION

__all__ = [
    "Rod",
    "State",
    "Frame",
    "bdf_rate",
    "frame_trig",
    "strains",
    "state_strains",
    "rebuild",
    "centreline",
    "rotate_frame",
    "NodeDrag",
    "node_drag",
    "node_edges",
    "mean_angle_direction",
    "bisector_direction",
]

#: One system's rod on its mesh: edge lengths ``h``, dual lengths ``hd`` of the interior nodes, trapezoid
#: weights ``w`` of the nodes; the shear and stretch moduli on the edges and the bending modulus on the
#: interior nodes (Eqs. 3.54–3.55), the angular drag K∥Kγφ² on the edges (Eq. 3.61), the ratio ``b`` of
#: the Kelvin–Voigt viscosity to the elasticity and the drag ratio ``Kc`` (Eq. 3.60).
Rod = namedtuple("Rod", "h hd w shear stretch bend angular b Kc")
#: The variables a BDF step differentiates: q, σ̄2, σ̄3 (edges), κ (interior nodes).  As 2-d arrays it is
#: the history (row j the state j + 1 steps back); as 1-d arrays the history parts Σ_{j≥1} α_j y_{n+1−j}.
State = namedtuple("State", "q sigma2 sigma3 kappa")
#: cos θ and sin θ of a configuration's frame angles and its strains σ̄2, σ̄3, κ.
Frame = namedtuple("Frame", "cos_t sin_t sigma2 sigma3 kappa")
#: What the RFT drag of each node depends on (:func:`node_drag`): d3 at the node, u = ∂t r and d3·u.
NodeDrag = namedtuple("NodeDrag", "d3x d3y ux uy du")
#: below this |θl − θr| (rad) the mean direction is the normalised sum of the two edge directions
MEAN_DIRECTION_GAP = 1.0
#: below this |δθ| (rad) a Newton update rotates the frame by the series of cos δθ, sin δθ
SMALL_ROTATION = 1.0e-2


@njit(cache=True, fastmath=FASTMATH)
def bdf_rate(alpha0, y, past, dt):
    """∂t y = (α0 y + Σ_{j≥1} α_j y_{n+1−j})/Δt of BDF-k, given the history part ``past`` of y."""
    return (alpha0 * y + past) / dt


@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def frame_trig(q, cos_t, sin_t):
    """cos θ_e and sin θ_e of the frame angles of ``q``."""
    for e in range(cos_t.shape[0]):
        cos_t[e] = math.cos(q[3 * e + 2])
        sin_t[e] = math.sin(q[3 * e + 2])


@njit(cache=True, inline="always", fastmath=FASTMATH)  # inlined into assemble: measured 1–2 % faster there
def strains(q, rod, frame):
    """The strains σ̄2 = d2·∂s r, σ̄3 = d3·∂s r − 1 (Eq. 3.19) on the edges and κ = ∂sθ on the
    interior nodes of configuration ``q`` into ``frame``, given cos θ and sin θ of its frame angles there."""
    h, hd = rod.h, rod.hd
    cos_t, sin_t, sigma2, sigma3, kappa = frame.cos_t, frame.sin_t, frame.sigma2, frame.sigma3, frame.kappa
    n_edge = h.shape[0]
    for e in range(n_edge):
        c = cos_t[e]
        s = sin_t[e]
        tx = (q[3 * e + 3] - q[3 * e]) / h[e]
        ty = (q[3 * e + 4] - q[3 * e + 1]) / h[e]
        sigma2[e] = c * tx + s * ty
        sigma3[e] = -s * tx + c * ty - 1.0
    for j in range(n_edge - 1):
        kappa[j] = (q[3 * j + 5] - q[3 * j + 2]) / hd[j]


@njit(cache=True, fastmath=FASTMATH)
def state_strains(q, rod, frame):
    """cos θ, sin θ and the strains of configuration ``q``, all into ``frame``."""
    frame_trig(q, frame.cos_t, frame.sin_t)
    strains(q, rod, frame)


@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def rebuild(q, sigma2, sigma3, h, w, cos_t, sin_t, x, y):
    """Replace the centreline of ``q`` (in place) by the one with the frame angles of ``q`` and the
    strains σ̄ (:func:`centreline`); cos θ and sin θ of the frame angles are left in ``cos_t``, ``sin_t``.
    ``x``, ``y``: work arrays of the nodes."""
    n_node = w.shape[0]
    x[0] = 0.0
    y[0] = 0.0
    for e in range(n_node - 1):
        # the sines in the loop that integrates: their latency overlaps the sums (2.1 µs against 3.0 µs
        # as frame_trig and then centreline, N = 129)
        th = q[3 * e + 2]
        c = math.cos(th)
        s = math.sin(th)
        cos_t[e] = c
        sin_t[e] = s
        dx, dy = _tangent_step(sigma2[e], sigma3[e], c, s, h[e])
        x[e + 1] = x[e] + dx
        y[e + 1] = y[e] + dy
    _place(q, x, y, w)


@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def centreline(q, sigma2, sigma3, h, w, cos_t, sin_t, x, y):
    """Replace the centreline of ``q`` (in place) by the one with the frame directions ``cos_t``, ``sin_t``
    (cos θ, sin θ of the frame angles of ``q``) and the strains σ̄: ∂s r = σ̄2 d2 + (1 + σ̄3) d3,
    integrated along s, keeping the weighted centroid of ``q``.

    Rebuilding r from θ and σ̄ (instead of a linear update of r) keeps a rotation from creating a
    stretch O(δθ²) that the stiff stretch modulus would amplify (docs/ARCHITECTURE.md, "Numerics").
    ``x``, ``y``: work arrays of the nodes.
    """
    n_node = w.shape[0]
    x[0] = 0.0
    y[0] = 0.0
    for e in range(n_node - 1):
        dx, dy = _tangent_step(sigma2[e], sigma3[e], cos_t[e], sin_t[e], h[e])
        x[e + 1] = x[e] + dx
        y[e + 1] = y[e] + dy
    _place(q, x, y, w)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _tangent_step(sigma2, sigma3, c, s, h):
    """∂s r h = (σ̄2 d2 + (1 + σ̄3) d3) h over one edge, d2 = (cos θ, sin θ), d3 = (−sin θ, cos θ)."""
    return (sigma2 * c - (1.0 + sigma3) * s) * h, (sigma2 * s + (1.0 + sigma3) * c) * h


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _place(q, x, y, w):
    """The centreline (x, y) into ``q``, shifted to the weighted centroid ``q`` had."""
    n_node = w.shape[0]
    mean_qx = 0.0
    mean_qy = 0.0
    mean_x = 0.0
    mean_y = 0.0
    for i in range(n_node):
        mean_qx += w[i] * q[3 * i]
        mean_qy += w[i] * q[3 * i + 1]
        mean_x += w[i] * x[i]
        mean_y += w[i] * y[i]
    shift_x = mean_qx - mean_x
    shift_y = mean_qy - mean_y
    for i in range(n_node):
        q[3 * i] = x[i] + shift_x
        q[3 * i + 1] = y[i] + shift_y


@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def rotate_frame(delta, cos_t, sin_t):
    """cos and sin of θ − δθ into ``cos_t``, ``sin_t`` (which hold those of θ), δθ the θ entries of the
    Newton update ``delta``: by the angle-difference formulas with the Taylor series of cos δθ and
    sin δθ, exact to rounding for |δθ| < :data:`SMALL_ROTATION`.  Returns False, leaving both
    untouched, if some |δθ| is not that small (or is NaN); then the caller takes the sines again."""
    small = True
    for e in range(cos_t.shape[0]):
        small = small and abs(delta[3 * e + 2]) < SMALL_ROTATION  # False for NaN too
    if not small:
        return False
    for e in range(cos_t.shape[0]):
        d = delta[3 * e + 2]
        d2 = d * d
        # the series to d⁷ and d⁸: the first term left out is below 3e-22 of sin δθ at |δθ| = 1e-2
        sin_d = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)))
        cos_d = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)))
        c = cos_t[e]
        s = sin_t[e]
        cos_t[e] = c * cos_d + s * sin_d
        sin_t[e] = s * cos_d - c * sin_d
    return True


@njit(cache=True, inline="always", fastmath=FASTMATH)
def gaps_are_small(q, n_edge):
    """Whether every pair of neighbouring edges turns by less than :data:`MEAN_DIRECTION_GAP`, so that
    :func:`bisector_direction` may stand in for :func:`mean_angle_direction`.  :func:`node_drag` tests
    it once and runs one of two loops over the nodes: a loop that branches per node and keeps the sines in it ran
    assemble in 10.5 µs against 7.8 µs (N = 129)."""
    widest = 0.0
    for e in range(n_edge - 1):
        widest = max(widest, abs(q[3 * e + 5] - q[3 * e + 2]))
    return widest < MEAN_DIRECTION_GAP


@njit(cache=True, inline="always", fastmath=FASTMATH)
def node_drag(q, past_q, alpha0, dt, cos_t, sin_t, drag):
    """What the RFT drag (Eq. 3.60) of every node depends on, into ``drag`` (:class:`NodeDrag`): d3 at
    the mean angle of the node's neighbouring edges (its one edge at a free end), the velocity
    u = ∂t r and d3·u.  d3 is the bisector of the edges' directions where :func:`gaps_are_small`
    (no sine), else the sine and cosine of the mean angle.  The residual (:func:`assemble`
    in :mod:`undulate.model.integrator`) and the energy rates both take it from here."""
    d3x, d3y, ux, uy, du = drag.d3x, drag.d3y, drag.ux, drag.uy, drag.du
    n_node = d3x.shape[0]
    n_edge = n_node - 1
    if gaps_are_small(q, n_edge):  # two loops, not one branching per node (gaps_are_small)
        for i in range(n_node):
            left, right = node_edges(i, n_edge)
            d3x[i], d3y[i] = bisector_direction(cos_t[left], sin_t[left], cos_t[right], sin_t[right])
    else:
        for i in range(n_node):
            left, right = node_edges(i, n_edge)
            d3x[i], d3y[i] = mean_angle_direction(q[3 * left + 2], q[3 * right + 2])
    for i in range(n_node):
        ux[i] = bdf_rate(alpha0, q[3 * i], past_q[3 * i], dt)
        uy[i] = bdf_rate(alpha0, q[3 * i + 1], past_q[3 * i + 1], dt)
        du[i] = d3x[i] * ux[i] + d3y[i] * uy[i]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def node_edges(i, n_edge):
    """The edges left and right of node ``i``; at a free end, its one edge twice."""
    return (i - 1 if i > 0 else 0), (i if i < n_edge else n_edge - 1)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def mean_angle_direction(theta_left, theta_right):
    """d3 = (−sin θ, cos θ) at the mean angle θ = ½(θl + θr) of two edges."""
    th = 0.5 * (theta_left + theta_right)
    return -math.sin(th), math.cos(th)


@njit(cache=True, inline="always", fastmath=FASTMATH)
def bisector_direction(cos_left, sin_left, cos_right, sin_right):
    """:func:`mean_angle_direction` without its sine and cosine, valid where :func:`gaps_are_small`:
    d3 at ½(θl + θr), |θl − θr| < π, is the bisector of d3(θl) and d3(θr), their normalised sum."""
    sx = sin_left + sin_right
    sy = cos_left + cos_right
    inv = 1.0 / math.sqrt(sx * sx + sy * sy)
    return -sx * inv, sy * inv
