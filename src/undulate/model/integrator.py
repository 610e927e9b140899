"""The compiled time step: BDF-k + Newton for one rod, the residual and its exact banded Jacobian.

Everything that runs once per time step or per Newton iteration is compiled with numba
(``cache=True``: the machine code is kept on disk in the ``__pycache__`` beside each file, so only
the first process after an edit pays the compilation; docs/CHOICES.md, "Compiled time step").  This
module holds the time loop, the Newton iterations and the residual; the rod's geometry is in
:mod:`undulate.model.rod`, the banded LU in :mod:`undulate.model.banded` and the energy rates in
:mod:`undulate.model.energy_rates`.  The set-up (mesh, coefficient profiles, start configuration) and
the bookkeeping of batches, retries and results stay in :mod:`undulate.model.solver`, which calls
:func:`advance`.

One system is advanced at a time, with its own Newton iterations and its own convergence test,
so a point gives the same bits alone, in any batch and in any process.
"""

from __future__ import annotations

import math
import sys
from collections import namedtuple

import numpy as np
from numba import njit

from . import actuation, banded, compile_flags, energy_rates, rod
from .actuation import ramp_value, wave_from_phases, wave_phases
from .banded import BAND_ROWS, KV, factor_and_solve
from .compile_flags import FASTMATH, NO_ALLOCATION
from .energy_rates import elastic_energy, powers
from .numba_cache import drop_stale_machine_code
from .rod import (
    Frame,
    NodeDrag,
    State,
    bdf_rate,
    centreline,
    frame_trig,
    node_drag,
    rebuild,
    rotate_frame,
    state_strains,
    strains,
)

__all__ = [
    "STATUS_RUNNING",
    "STATUS_NONFINITE",
    "STATUS_NOT_CONVERGED",
    "STATUS_RUNAWAY_STRAIN",
    "STATUS_SINGULAR",
    "Scheme",
    "Gait",
    "Outputs",
    "advance",
    "assemble",
    "start_configuration",
    "combine",
    "target_curvature",
]

#: Outcome of :func:`advance` (``status[0]``): still running / finished, or why the system failed.
STATUS_RUNNING = 0
STATUS_NONFINITE = 1
STATUS_NOT_CONVERGED = 2
STATUS_RUNAWAY_STRAIN = 3
STATUS_SINGULAR = 4

#: The numerics of a run, the same for every system of a batch: step Δt, BDF order k, Newton tolerance
#: on |δq| and iteration limit, whether Newton iterates to convergence, the tables of BDF coefficients
#: and extrapolation weights ``[order, j]``, the predictor's highest order, the strain that means a
#: blow-up, and the one-solve acceptance (:data:`undulate.model.solver.NEWTON_REFRESH`, ``NEWTON_SAFETY``,
#: ``CONTRACTION_FLOOR``).
Scheme = namedtuple(
    "Scheme",
    "dt k tol max_iter iterate bdf extrap predictor_order strain_limit newton_refresh newton_safety contraction_floor",
)
#: One system's gait, κ0 = m_t(t) A(s) sin(q0 s − 2πt) at the interior nodes ``s_inner`` (Eq. 3.68): the
#: amplitude A = A0 σ_H σ_T there and the switch-on m_t (docs/CHOICES.md E5), if ``ramp_on``.
Gait = namedtuple("Gait", "s_inner amplitude q0 ramp_on ramp_time ramp_width")
#: Where :func:`advance` writes: q, ∂t q, σ̄2, σ̄3 at the output samples and the powers (rows Ẇ, Ḋ_I,
#: Ḋ_F, V, V̇) at the steps.
Outputs = namedtuple("Outputs", "q qdot sigma2 sigma3 powers")
#: Work arrays of :func:`assemble` (:func:`assembly_work`): the edge forces N̄ in the frame (n2, n3) and
#: in the lab (fx, fy), the moments, what the drag of each node depends on
#: (:class:`~undulate.model.rod.NodeDrag`), and the 5 × 5 stiffness block of an edge with its rows.
AssemblyWork = namedtuple("AssemblyWork", "n2 n3 fx fy moment drag g2 g3 v edge")


@njit(cache=True, fastmath=FASTMATH)
def assembly_work(n_node):
    """Work arrays of :func:`assemble` for a rod of ``n_node`` nodes, allocated once per call of
    :func:`advance` rather than 14 arrays per Newton iteration (docs/CHOICES.md, "Compiled time step")."""
    n_edge = n_node - 1
    edges = (np.empty(n_edge), np.empty(n_edge), np.empty(n_edge), np.empty(n_edge))
    nodes = (np.empty(n_node), np.empty(n_node), np.empty(n_node), np.empty(n_node), np.empty(n_node))
    return AssemblyWork(
        *edges, np.empty(n_edge - 1), NodeDrag(*nodes), np.empty(5), np.empty(5), np.empty(5), np.empty((5, 5))
    )


# -- residual and Jacobian -----------------------------------------------------------------------
@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def assemble(q, kappa0, past, alpha0, dt, rod, frame, work, res, ab, need_jacobian):
    """Residual R(q) of the weak form (Eqs. 3.83–3.84) and, if asked, its exact Jacobian in LU band
    storage ``ab`` (zeroed here).  ``past`` holds the BDF history parts Σ_{j≥1} α_j y_{n+1−j} of the
    state (:class:`~undulate.model.rod.State`), so ∂t y = (α0 y + past.y)/Δt.

    Terms: the Kelvin–Voigt force N̄ = S(σ̄ + b ∂tσ̄) (Eqs. 3.22, 3.54) on the edges, the torque
    M + L_A = B(κ − κ0 + b ∂tκ) (Eqs. 3.23, 3.43, 3.55) on the interior nodes, the RFT drag
    f = Kc u + (1 − Kc) d3 (d3·u) (Eq. 3.60) with trapezoid weights on the nodes and the angular drag
    (Eq. 3.61) on the edges.  ``frame`` must hold cos θ, sin θ of ``q`` (:func:`~undulate.model.rod.frame_trig`);
    its strains are left there for the Newton update.  ``work``: :func:`assembly_work`.
    """
    # each array taken out of a tuple once: every name bound to an array costs numba a reference count
    h, hd, w, shear, stretch, bend, angular = rod.h, rod.hd, rod.w, rod.shear, rod.stretch, rod.bend, rod.angular
    cos_t, sin_t, sigma2, sigma3, kappa = frame.cos_t, frame.sin_t, frame.sigma2, frame.sigma3, frame.kappa
    n2, n3, fx, fy, moment = work.n2, work.n3, work.fx, work.fy, work.moment
    drag = work.drag
    d3x, d3y, ux, uy, du = drag.d3x, drag.d3y, drag.ux, drag.uy, drag.du
    past_q, past_s2, past_s3, past_k = past.q, past.sigma2, past.sigma3, past.kappa
    b, Kc = rod.b, rod.Kc
    strains(q, rod, frame)
    _edge_forces(n2, n3, fx, fy, shear, stretch, b, cos_t, sin_t, sigma2, sigma3, past_s2, past_s3, alpha0, dt)
    node_drag(q, past_q, alpha0, dt, cos_t, sin_t, drag)
    _force_residual(res, fx, fy, w, Kc, d3x, d3y, ux, uy, du)
    _moments(moment, kappa, kappa0, past_k, bend, b, alpha0, dt)
    _torque_residual(res, q, past_q, alpha0, dt, h, angular, sigma2, sigma3, n2, n3, moment)
    res[res.shape[0] - 1] = 0.0  # padding unknown
    if not need_jacobian:
        return
    ab[:, :] = 0.0
    rate = alpha0 / dt
    g2, g3, v, edge = work.g2, work.g3, work.v, work.edge
    _add_edge_stiffness(ab, 1.0 + b * rate, h, shear, stretch, cos_t, sin_t, sigma2, sigma3, n2, n3, g2, g3, v, edge)
    _add_bending_and_angular_drag(ab, rate, h, hd, bend, angular, b)
    _add_drag_jacobian(ab, rate, w, Kc, d3x, d3y, ux, uy, du)


# the helpers of assemble are inlined into it (numba IR): handed assemble's own arrays they add no call
# and no reference counting (measured: assemble 10.1 µs with them called, 9.6 µs inlined)
@njit(cache=True, inline="always", fastmath=FASTMATH)
def _edge_forces(n2, n3, fx, fy, shear, stretch, b, cos_t, sin_t, sigma2, sigma3, past_s2, past_s3, alpha0, dt):
    """N̄ = S(σ̄ + b ∂tσ̄) (Eqs. 3.22, 3.54) on the edges: in the frame (n2, n3) and in the lab (fx, fy)."""
    for e in range(n2.shape[0]):
        n2[e] = shear[e] * (sigma2[e] + b * bdf_rate(alpha0, sigma2[e], past_s2[e], dt))
        n3[e] = stretch[e] * (sigma3[e] + b * bdf_rate(alpha0, sigma3[e], past_s3[e], dt))
        fx[e] = n2[e] * cos_t[e] - n3[e] * sin_t[e]
        fy[e] = n2[e] * sin_t[e] + n3[e] * cos_t[e]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _force_residual(res, fx, fy, w, Kc, d3x, d3y, ux, uy, du):
    """The x, y rows: the jump of the edge force N̄ at each node plus its RFT drag."""
    n_node = w.shape[0]
    n_edge = n_node - 1
    one_minus = 1.0 - Kc
    for i in range(n_node):
        rx = 0.0
        ry = 0.0
        if i < n_edge:
            rx -= fx[i]
            ry -= fy[i]
        if i > 0:
            rx += fx[i - 1]
            ry += fy[i - 1]
        rx += w[i] * (Kc * ux[i] + one_minus * d3x[i] * du[i])
        ry += w[i] * (Kc * uy[i] + one_minus * d3y[i] * du[i])
        res[3 * i] = rx
        res[3 * i + 1] = ry


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _moments(moment, kappa, kappa0, past_k, bend, b, alpha0, dt):
    """M + L_A = B(κ − κ0 + b ∂tκ) (Eqs. 3.23, 3.43, 3.55) on the interior nodes."""
    for j in range(moment.shape[0]):
        moment[j] = bend[j] * (kappa[j] - kappa0[j] + b * bdf_rate(alpha0, kappa[j], past_k[j], dt))


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _torque_residual(res, q, past_q, alpha0, dt, h, angular, sigma2, sigma3, n2, n3, moment):
    """The θ rows: the jump of the moment across each edge, ∂s r × N̄ and the angular drag."""
    n_edge = h.shape[0]
    for e in range(n_edge):
        omega = bdf_rate(alpha0, q[3 * e + 2], past_q[3 * e + 2], dt)
        # torque on the edges: h[(1 + σ3) n2 − σ2 n3] (the ∂s r × N̄ term) + angular drag
        r = h[e] * ((1.0 + sigma3[e]) * n2[e] - sigma2[e] * n3[e]) + h[e] * angular[e] * omega
        if e < n_edge - 1:
            r -= moment[e]
        if e > 0:
            r += moment[e - 1]
        res[3 * e + 2] = r


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _add_edge_stiffness(ab, visc, h, shear, stretch, cos_t, sin_t, sigma2, sigma3, n2, n3, g2, g3, v, edge):
    """∂N̄/∂q of every edge into ``ab``: the 5 × 5 block ``edge`` over (x_e, y_e, θ_e, x_{e+1}, y_{e+1}),
    ``visc`` = 1 + b α0/Δt the factor the viscosity adds to the stiffness; ``g2``, ``g3``, ``v`` rows of it."""
    for e in range(h.shape[0]):
        c = cos_t[e]
        s = sin_t[e]
        inv_h = 1.0 / h[e]
        k2 = h[e] * shear[e] * visc
        k3 = h[e] * stretch[e] * visc
        # ∂σ̄2/∂(x_e, y_e, θ_e, x_{e+1}, y_{e+1}) and ∂σ̄3/∂(…)
        g2[0] = -c * inv_h
        g2[1] = -s * inv_h
        g2[2] = 1.0 + sigma3[e]
        g2[3] = c * inv_h
        g2[4] = s * inv_h
        g3[0] = s * inv_h
        g3[1] = -c * inv_h
        g3[2] = -sigma2[e]
        g3[3] = -s * inv_h
        g3[4] = c * inv_h
        # K2 g2 g2ᵀ + K3 g3 g3ᵀ, symmetric: the upper triangle, mirrored
        for ia in range(5):
            a2 = k2 * g2[ia]
            a3 = k3 * g3[ia]
            for ib in range(ia, 5):
                edge[ia, ib] = a2 * g2[ib] + a3 * g3[ib]
                edge[ib, ia] = edge[ia, ib]
        # geometric stiffness: ∂²σ̄2/∂θ∂q = g3, ∂²σ̄3/∂θ∂q = −g2 (row and column of θ_e)
        for ia in range(5):
            v[ia] = h[e] * (n2[e] * g3[ia] - n3[e] * g2[ia])
        for ia in range(5):
            edge[2, ia] += v[ia]
            if ia != 2:
                edge[ia, 2] += v[ia]
        base = 3 * e
        for ia in range(5):
            row = base + ia  # (x_e, y_e, θ_e, x_{e+1}, y_{e+1}) are consecutive unknowns
            for ib in range(5):
                col = base + ib
                ab[col, KV + row - col] += edge[ia, ib]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _add_bending_and_angular_drag(ab, rate, h, hd, bend, angular, b):
    """The θ–θ entries of the torque B(κ + b ∂tκ), κ_j = (θ_{j+1} − θ_j)/ĥ_j, and of the angular drag."""
    n_edge = h.shape[0]
    for j in range(n_edge - 1):
        curv = bend[j] * (1.0 + b * rate) / hd[j]
        lo = 3 * j + 2
        hi = 3 * j + 5
        ab[lo, KV] += curv
        ab[hi, KV] += curv
        ab[hi, KV - 3] -= curv  # row θ_j, column θ_{j+1}
        ab[lo, KV + 3] -= curv  # row θ_{j+1}, column θ_j
    for e in range(n_edge):
        ab[3 * e + 2, KV] += h[e] * angular[e] * rate
    ab[3 * n_edge + 2, KV] = 1.0  # padding unknown


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _add_drag_jacobian(ab, rate, w, Kc, d3x, d3y, ux, uy, du):
    """∂f/∂q of the RFT drag on the nodes (Eq. 3.60), with respect to r and to the node angles."""
    n_node = w.shape[0]
    n_edge = n_node - 1
    one_minus = 1.0 - Kc
    for i in range(n_node):
        # fluid w.r.t. r: rate w [Kc I + (1 − Kc) d3 d3ᵀ]
        rw = rate * w[i]
        d3a = (d3x[i], d3y[i])
        for ca in range(2):
            for cb in range(2):
                delta = Kc if ca == cb else 0.0
                ab[3 * i + cb, KV + ca - cb] += rw * (delta + one_minus * d3a[ca] * d3a[cb])
    for i in range(n_node):
        # fluid w.r.t. the node angle ½(θ_left + θ_right): w (1 − Kc)[d3' (d3·u) + d3 (d3'·u)], d3' = −d2
        d3px = -d3y[i]
        d3py = d3x[i]
        dup = d3px * ux[i] + d3py * uy[i]
        for ca in range(2):
            d3p_a = d3px if ca == 0 else d3py
            d3_a = d3x[i] if ca == 0 else d3y[i]
            half = 0.5 * w[i] * one_minus * (d3p_a * du[i] + d3_a * dup)
            row = 3 * i + ca
            if i < n_edge:  # θ_i is this node's right edge
                col = 3 * i + 2
                ab[col, KV + row - col] += half + half if i == 0 else half
            if i > 0:  # θ_{i−1} is its left edge
                col = 3 * (i - 1) + 2
                ab[col, KV + row - col] += half + half if i == n_node - 1 else half


# -- the start of a run --------------------------------------------------------------------------
@njit(cache=True, fastmath=FASTMATH)
def start_configuration(q, offset_x, offset_y, rod, frame):
    """The start configuration into ``q``, whose frame angles are set: its centreline unstretched
    (:func:`~undulate.model.rod.rebuild` with zero strains), translated to put the head at the offset,
    and its cos θ, sin θ and strains into ``frame``; returns its elastic energy V (Eq. 3.69).

    One compiled call for what a run does once before its steps: loading each compiled function a
    process calls costs it 4–5 ms the first time (three such calls were 13 ms of a single run's 70).
    """
    h, w = rod.h, rod.w
    zeros = np.zeros(h.shape[0])
    rebuild(q, zeros, zeros, h, w, frame.cos_t, frame.sin_t, np.empty(w.shape[0]), np.empty(w.shape[0]))
    head_x, head_y = q[0], q[1]
    for i in range(w.shape[0]):
        q[3 * i] += offset_x - head_x
        q[3 * i + 1] += offset_y - head_y
    state_strains(q, rod, frame)
    return elastic_energy(frame, rod)


# -- history, predictor, actuation ---------------------------------------------------------------
@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def combine(weights, count, hist, newest, out):
    """``out = Σ_{j=1}^{count} weights[j] y_{n+1−j}``: a BDF history part or a polynomial predictor, the
    state j steps back in row ``(newest + j − 1) mod rows`` of the ring ``hist`` (:func:`_push`)."""
    # j outer, i inner: each row of ``hist`` is read contiguously (SIMD); every out[i] still sums its
    # terms in the order j = 1, 2, …, so the bits are those of the i-outer loop
    rows = hist.shape[0]
    w1 = weights[1]
    first = hist[newest]
    for i in range(out.shape[0]):
        out[i] = w1 * first[i]
    for j in range(2, count + 1):
        wj = weights[j]
        row = _ring_row(newest, j - 1, rows)
        for i in range(out.shape[0]):
            out[i] += wj * hist[row, i]


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _ring_row(newest, back, rows):
    """The row of the ring that holds the state ``back`` steps before the one in row ``newest``."""
    row = newest + back
    return row - rows if row >= rows else row


@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def _history_parts(weights, order, history, newest, past):
    """The BDF history parts Σ_{j=1}^{order} α_j y_{n+1−j} of every variable of the state."""
    combine(weights, order, history.q, newest, past.q)
    combine(weights, order, history.sigma2, newest, past.sigma2)
    combine(weights, order, history.sigma3, newest, past.sigma3)
    combine(weights, order, history.kappa, newest, past.kappa)


@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def _predict(weights, m, hist_q, hist_s2, hist_s3, newest, q, s2, s3, h, w, cos_t, sin_t, x, y):
    """Newton's start ``q``: the polynomial extrapolation of the last ``m`` states (``weights``) of θ and
    the strains, r rebuilt from them; the last q itself for m = 1.  cos θ, sin θ of q into ``cos_t``, ``sin_t``.
    ``newest``: the history ring's newest row (:func:`combine`); ``x``, ``y``: work arrays of the nodes."""
    combine(weights, m, hist_q, newest, q)
    if m > 1:
        combine(weights, m, hist_s2, newest, s2)
        combine(weights, m, hist_s3, newest, s3)
        rebuild(q, s2, s3, h, w, cos_t, sin_t, x, y)
    else:
        frame_trig(q, cos_t, sin_t)


@njit(cache=True, fastmath=FASTMATH)
def space_phases(gait):
    """sin q0 s and cos q0 s at the interior nodes, the part of the wave that does not change in time."""
    s_inner, q0 = gait.s_inner, gait.q0
    sin_space, cos_space = np.empty(s_inner.shape[0]), np.empty(s_inner.shape[0])
    for j in range(s_inner.shape[0]):
        space, _ = wave_phases(q0, s_inner[j], 0.0)
        sin_space[j] = math.sin(space)
        cos_space[j] = math.cos(space)
    return sin_space, cos_space


@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def target_curvature(gait, t, sin_space, cos_space, kappa0):
    """κ0 at the interior nodes at time ``t`` (Eq. 3.68) from the spatial phases of :func:`space_phases`;
    the switch-on factor and the temporal phase are the same for every node."""
    amplitude = gait.amplitude
    ramp = ramp_value(t, gait.ramp_time, gait.ramp_width) if gait.ramp_on else 1.0
    _, time = wave_phases(gait.q0, 0.0, t)
    sin_time, cos_time = math.sin(time), math.cos(time)
    for j in range(kappa0.shape[0]):
        kappa0[j] = wave_from_phases(amplitude[j], sin_space[j], cos_space[j], sin_time, cos_time, ramp)


# -- Newton's iterations -------------------------------------------------------------------------
@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def _update(q, delta, new_s2, new_s3, h, cos_t, sin_t, sigma2, sigma3):
    """q −= δq, and into ``new_s2``, ``new_s3`` the strains linearised exactly (the g2, g3 rows of the
    Jacobian), which the centreline is then rebuilt from; returns max |δq|, NaN if any entry is NaN."""
    for e in range(h.shape[0]):
        dtx = (delta[3 * e + 3] - delta[3 * e]) / h[e]
        dty = (delta[3 * e + 4] - delta[3 * e + 1]) / h[e]
        dth = delta[3 * e + 2]
        c = cos_t[e]
        s = sin_t[e]
        new_s2[e] = sigma2[e] - (c * dtx + s * dty + (1.0 + sigma3[e]) * dth)
        new_s3[e] = sigma3[e] - (-s * dtx + c * dty - sigma2[e] * dth)
    err = 0.0  # as numpy's max: NaN wins
    nan_seen = False
    for i in range(q.shape[0]):
        q[i] -= delta[i]
        a = abs(delta[i])
        if a > err:
            err = a
        elif a != a:
            nan_seen = True
    if nan_seen:
        err = math.nan
    return err


@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def _converged(it, err, prev_err, step, scheme, reals):
    """Whether Newton's iteration ``it`` (0-based) with update |δq| = ``err`` ends the step; measures
    the contraction constant (``reals[0]``) on the second iteration."""
    if it == 0:
        # Newton converges quadratically, |δq_2| ≈ C |δq_1|²: with C measured on a recent
        # step, one solve suffices when the error it leaves, C |δq_1|², is below tol
        converged = err < scheme.tol
        if step % scheme.newton_refresh != 0:
            converged = converged or scheme.newton_safety * reals[0] * err * err < scheme.tol
        return converged
    if it == 1 and prev_err > scheme.contraction_floor:
        reals[0] = err / prev_err**2
    # the error left after this update is ≈ |δq_k|²/|δq_{k−1}|
    return err < scheme.tol or (err * err < scheme.tol * prev_err and err < 0.1 * prev_err)


@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def _step_status(q, sigma2, sigma3, converged, strain_limit):
    """Why the step's state is unusable, or ``STATUS_RUNNING``."""
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return STATUS_NONFINITE
    if not converged:
        return STATUS_NOT_CONVERGED
    strain = 0.0
    for e in range(sigma2.shape[0]):
        strain = max(strain, abs(sigma2[e]), abs(sigma3[e]))
    if strain > strain_limit:
        return STATUS_RUNAWAY_STRAIN
    return STATUS_RUNNING


# -- the time loop -------------------------------------------------------------------------------
@njit(cache=True, fastmath=FASTMATH)
def _push(hist_q, hist_s2, hist_s3, hist_k, newest, q, sigma2, sigma3, kappa):
    """Store the new state in the ring's row before ``newest`` (the oldest state's), which becomes the
    newest; returns that row.  Nothing is shifted: a ring instead of moving k − 1 rows back each step
    (their copies were 6 % of a run's time, N = 129, k = 4)."""
    row = _ring_row(newest, hist_q.shape[0] - 1, hist_q.shape[0])
    hist_q[row, :] = q
    hist_s2[row, :] = sigma2
    hist_s3[row, :] = sigma3
    hist_k[row, :] = kappa
    return row


@njit(cache=True, fastmath=FASTMATH)
def _record_rates(step, q, qdot, kappa0, past, alpha0, dt, rod, frame, drag, out_qdot, out_powers):
    """∂t q into ``qdot`` and the energy rates into ``out_powers[:, step]`` (``drag``: work arrays of
    :class:`~undulate.model.rod.NodeDrag`); the rates at t = 0 are reported as those of the first step."""
    past_q = past.q
    for i in range(q.shape[0]):
        qdot[i] = bdf_rate(alpha0, q[i], past_q[i], dt)
    powers(q, kappa0, past, alpha0, dt, rod, frame, drag, out_powers, step)
    if step == 1:
        for row in (0, 1, 2, 4):  # not V (row 3), which the start configuration has
            out_powers[row, 0] = out_powers[row, 1]
        out_qdot[0, :] = qdot


@njit(cache=True, fastmath=FASTMATH)
def advance(step_start, step_stop, every, last_period, scheme, gait, rod, history, counters, reals, out):
    """Advance one system from step ``step_start`` to ``step_stop`` (inclusive).

    ``scheme``, ``gait`` and ``rod`` (:class:`Scheme`, :class:`Gait`, :class:`~undulate.model.rod.Rod`)
    describe the run.  The state between calls is entirely in the arrays: ``history`` (a
    :class:`~undulate.model.rod.State` of 2-d arrays, a ring: the state j steps back in row
    (newest + j − 1) mod k), ``counters`` = (history length, Newton solves, status, failure step, the
    ring's newest row) and ``reals`` = (Newton contraction
    constant, |δq| at failure).  Outputs (:class:`Outputs`) go to ``out.q[step // every]`` etc. and
    ``out.powers[:, step]``, which are needed at every step of the last period (energies, Eq. 3.98)
    and at the output samples.  Returns the status (``STATUS_RUNNING`` unless the system failed).
    """
    # the arrays the loop uses are taken out of the tuples once per call: numba counts a reference for
    # every array a compiled function takes out of a tuple, and doing that per step cost 3–5 % of a run
    dt, k, bdf, extrap, h, w = scheme.dt, scheme.k, scheme.bdf, scheme.extrap, rod.h, rod.w
    hist_q, hist_s2, hist_s3, hist_k = history.q, history.sigma2, history.sigma3, history.kappa
    out_q, out_qdot, out_s2, out_s3, out_powers = out.q, out.qdot, out.sigma2, out.sigma3, out.powers
    n, n_edge = hist_q.shape[1], h.shape[0]
    past = State(np.empty(n), np.empty(n_edge), np.empty(n_edge), np.empty(n_edge - 1))
    frame = Frame(np.empty(n_edge), np.empty(n_edge), np.empty(n_edge), np.empty(n_edge), np.empty(n_edge - 1))
    cos_t, sin_t, sigma2, sigma3, kappa = frame.cos_t, frame.sin_t, frame.sigma2, frame.sigma3, frame.kappa
    work = assembly_work(n_edge + 1)
    drag = work.drag  # the energy rates' work space, taken out of the tuple once
    res, ab, pivots, inv_pivots = np.empty(n), np.zeros((n, BAND_ROWS)), np.empty(n, dtype=np.int64), np.empty(n)
    new_s2, new_s3 = np.empty(n_edge), np.empty(n_edge)  # strains of the predictor and the Newton update
    q, qdot, kappa0 = np.empty(n), np.empty(n), np.empty(n_edge - 1)
    node_x, node_y = np.empty(n_edge + 1), np.empty(n_edge + 1)  # work arrays of the centreline
    sin_space, cos_space = space_phases(gait)
    for step in range(step_start, step_stop + 1):
        order = min(k, step)
        n_hist, newest = counters[0], counters[4]
        alpha0 = bdf[order, 0]
        _history_parts(bdf[order], order, history, newest, past)
        # predictor order: plain q during the first k steps, then as far back as the history reaches
        m = min(scheme.predictor_order, order, n_hist) if step > k else 1
        _predict(extrap[m], m, hist_q, hist_s2, hist_s3, newest, q, new_s2, new_s3, h, w, cos_t, sin_t, node_x, node_y)
        target_curvature(gait, step * dt, sin_space, cos_space, kappa0)
        # Newton with the exact Jacobian and the geometric update (r rebuilt from θ and the strains)
        converged = False
        prev_err = math.nan
        err = 0.0
        for it in range(scheme.max_iter):
            assemble(q, kappa0, past, alpha0, dt, rod, frame, work, res, ab, True)
            if not factor_and_solve(ab, pivots, inv_pivots, res):  # res now holds the Newton update δq
                counters[2] = STATUS_SINGULAR
                counters[3] = step
                return STATUS_SINGULAR
            err = _update(q, res, new_s2, new_s3, h, cos_t, sin_t, sigma2, sigma3)
            if not rotate_frame(res, cos_t, sin_t):
                frame_trig(q, cos_t, sin_t)
            centreline(q, new_s2, new_s3, h, w, cos_t, sin_t, node_x, node_y)
            counters[1] += 1
            converged = _converged(it, err, prev_err, step, scheme, reals)
            prev_err = err
            if converged:
                break
        strains(q, rod, frame)
        status = _step_status(q, sigma2, sigma3, converged or not scheme.iterate, scheme.strain_limit)
        if status != STATUS_RUNNING:
            counters[2] = status
            counters[3] = step
            reals[1] = err
            return status
        if step >= last_period or step % every == 0 or step == 1:
            _record_rates(step, q, qdot, kappa0, past, alpha0, dt, rod, frame, drag, out_qdot, out_powers)
        counters[4] = _push(hist_q, hist_s2, hist_s3, hist_k, newest, q, sigma2, sigma3, kappa)
        counters[0] = min(n_hist + 1, k)
        if step % every == 0:
            i_out = step // every
            out_q[i_out, :] = q
            out_qdot[i_out, :] = qdot
            out_s2[i_out, :] = sigma2
            out_s3[i_out, :] = sigma3
    return STATUS_RUNNING


# the time step's machine code contains what it calls from these files: recompile them all together
drop_stale_machine_code((compile_flags, actuation, rod, banded, energy_rates, sys.modules[__name__]), advance)
