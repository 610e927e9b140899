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

import numpy as np
from numba import njit

__all__ = [
    "Rod",
    "State",
    "Frame",
    "bdf_rate",
    "frame_trig",
    "strains",
    "state_strains",
    "rebuild",
    "node_drag_frame",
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


@njit(cache=True)
def bdf_rate(alpha0, y, past, dt):
    """∂t y = (α0 y + Σ_{j≥1} α_j y_{n+1−j})/Δt of BDF-k, given the history part ``past`` of y."""
    return (alpha0 * y + past) / dt


@njit(cache=True)
def frame_trig(q, cos_t, sin_t):
    """cos θ_e and sin θ_e of the frame angles of ``q``."""
    for e in range(cos_t.shape[0]):
        cos_t[e] = math.cos(q[3 * e + 2])
        sin_t[e] = math.sin(q[3 * e + 2])


@njit(cache=True, inline="always")  # inlined into assemble: measured 1–2 % faster there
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


@njit(cache=True)
def state_strains(q, rod, frame):
    """cos θ, sin θ and the strains of configuration ``q``, all into ``frame``."""
    frame_trig(q, frame.cos_t, frame.sin_t)
    strains(q, rod, frame)


@njit(cache=True)
def rebuild(q, sigma2, sigma3, h, w, cos_t, sin_t):
    """Replace the centreline of ``q`` (in place) by the one with the frame angles of ``q`` and the
    strains σ̄: ∂s r = σ̄2 d2 + (1 + σ̄3) d3, integrated along s, keeping the weighted centroid of ``q``;
    cos θ and sin θ of the frame angles are left in ``cos_t``, ``sin_t``.

    Rebuilding r from θ and σ̄ (instead of a linear update of r) keeps a rotation from creating a
    stretch O(δθ²) that the stiff stretch modulus would amplify (docs/ARCHITECTURE.md, "Numerics").
    """
    n_node = w.shape[0]
    x = np.empty(n_node)
    y = np.empty(n_node)
    x[0] = 0.0
    y[0] = 0.0
    for e in range(n_node - 1):
        th = q[3 * e + 2]
        c = math.cos(th)
        s = math.sin(th)
        cos_t[e] = c
        sin_t[e] = s
        x[e + 1] = x[e] + (sigma2[e] * c - (1.0 + sigma3[e]) * s) * h[e]
        y[e + 1] = y[e] + (sigma2[e] * s + (1.0 + sigma3[e]) * c) * h[e]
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


@njit(cache=True, inline="always")  # as strains: called per node from assemble
def node_drag_frame(q, past_q, alpha0, dt, i, n_edge):
    """What the RFT drag (Eq. 3.60) of node ``i`` depends on: d3 = (−sin θ, cos θ) at the mean angle of
    its neighbouring edges (its one edge at a free end), the velocity u = ∂t r and d3·u."""
    left = i - 1 if i > 0 else 0
    right = i if i < n_edge else n_edge - 1
    th = 0.5 * (q[3 * left + 2] + q[3 * right + 2])
    d3x = -math.sin(th)
    d3y = math.cos(th)
    ux = bdf_rate(alpha0, q[3 * i], past_q[3 * i], dt)
    uy = bdf_rate(alpha0, q[3 * i + 1], past_q[3 * i + 1], dt)
    return d3x, d3y, ux, uy, d3x * ux + d3y * uy
