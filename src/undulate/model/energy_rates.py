"""The energy rates of a time step, compiled: Ẇ, Ḋ_I, Ḋ_F, V, V̇ (Eqs. 3.69–3.72).

They use the residual's quadrature (edges, interior nodes, trapezoid weights on the nodes), so the
energy balance W + D_I + D_F = ΔV holds to the scheme's own accuracy (:mod:`undulate.model.energetics`
integrates them over the last period).
"""

from __future__ import annotations

from numba import njit

from .compile_flags import FASTMATH, NO_ALLOCATION
from .rod import bdf_rate, node_drag

__all__ = ["powers", "elastic_energy"]


@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def powers(q, kappa0, past, alpha0, dt, rod, frame, drag, out, column):
    """Ẇ, Ḋ_I, Ḋ_F, V, V̇ of configuration ``q`` with strains ``frame`` into ``out[:, column]``;
    ``past`` holds the BDF history parts of the state (:class:`~undulate.model.rod.State`), ``drag``
    is work space for the nodes' drag (:class:`~undulate.model.rod.NodeDrag`)."""
    h, hd, w, b, Kc = rod.h, rod.hd, rod.w, rod.b, rod.Kc
    shear, stretch, bend, angular = rod.shear, rod.stretch, rod.bend, rod.angular
    sigma2, sigma3, kappa = frame.sigma2, frame.sigma3, frame.kappa
    past_q, past_s2, past_s3, past_k = past.q, past.sigma2, past.sigma3, past.kappa
    n_node = w.shape[0]
    n_edge = n_node - 1
    w_dot = 0.0
    d_int_bend = 0.0
    v_bend = 0.0
    v_dot_bend = 0.0
    for j in range(n_edge - 1):
        k_dot = bdf_rate(alpha0, kappa[j], past_k[j], dt)
        w_dot += hd[j] * bend[j] * kappa0[j] * k_dot  # −∫ L_A ∂tκ with L_A = −B κ0
        d_int_bend += hd[j] * b * bend[j] * (k_dot * k_dot)
        v_bend += _bending_energy(hd[j], bend[j], kappa[j])
        v_dot_bend += hd[j] * bend[j] * kappa[j] * k_dot
    d_int_edge = 0.0
    v_edge = 0.0
    v_dot_edge = 0.0
    d_angular = 0.0
    for e in range(n_edge):
        s2_dot = bdf_rate(alpha0, sigma2[e], past_s2[e], dt)
        s3_dot = bdf_rate(alpha0, sigma3[e], past_s3[e], dt)
        d_int_edge += h[e] * b * (shear[e] * (s2_dot * s2_dot) + stretch[e] * (s3_dot * s3_dot))
        v_edge += _edge_energy(h[e], shear[e], stretch[e], sigma2[e], sigma3[e])
        v_dot_edge += h[e] * (shear[e] * sigma2[e] * s2_dot + stretch[e] * sigma3[e] * s3_dot)
        omega = bdf_rate(alpha0, q[3 * e + 2], past_q[3 * e + 2], dt)
        d_angular += h[e] * angular[e] * (omega * omega)
    node_drag(q, past_q, alpha0, dt, frame.cos_t, frame.sin_t, drag)
    ux, uy, du = drag.ux, drag.uy, drag.du
    d_drag = 0.0
    for i in range(n_node):
        d_drag += _drag_dissipation(w[i], Kc, ux[i], uy[i], du[i])
    out[0, column] = w_dot
    out[1, column] = -d_int_bend - d_int_edge
    out[2, column] = -d_drag - d_angular
    out[3, column] = 0.5 * (v_bend + v_edge)
    out[4, column] = v_dot_bend + v_dot_edge


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _drag_dissipation(weight, Kc, ux, uy, du):
    """The RFT drag's dissipation at one node, w [Kc |u|² + (1 − Kc)(d3·u)²] (Eq. 3.60 times u)."""
    return weight * (Kc * (ux * ux + uy * uy) + (1.0 - Kc) * (du * du))


# the per-node and per-edge terms of the energy, functions of numbers shared by powers and elastic_energy
@njit(cache=True, fastmath=FASTMATH, inline="always")
def _bending_energy(hd, bend, kappa):
    """Twice the bending energy of an interior node, B κ² ĥ (Eq. 3.69 without κ0)."""
    return hd * bend * (kappa * kappa)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _edge_energy(h, shear, stretch, sigma2, sigma3):
    """Twice the shear and stretch energy of an edge, (S2 σ̄2² + S3 σ̄3²) h (Eq. 3.69)."""
    return h * (shear * (sigma2 * sigma2) + stretch * (sigma3 * sigma3))


@njit(cache=True, fastmath=FASTMATH)
def elastic_energy(frame, rod):
    """V of Eq. 3.69 (without κ0) of a configuration whose strains ``frame`` holds
    (:func:`~undulate.model.rod.state_strains`), in the quadrature of :func:`powers`."""
    h, hd, shear, stretch, bend = rod.h, rod.hd, rod.shear, rod.stretch, rod.bend
    sigma2, sigma3, kappa = frame.sigma2, frame.sigma3, frame.kappa
    n_edge = h.shape[0]
    v_bend = 0.0
    for j in range(n_edge - 1):
        v_bend += _bending_energy(hd[j], bend[j], kappa[j])
    v_edge = 0.0
    for e in range(n_edge):
        v_edge += _edge_energy(h[e], shear[e], stretch[e], sigma2[e], sigma3[e])
    return 0.5 * (v_bend + v_edge)
