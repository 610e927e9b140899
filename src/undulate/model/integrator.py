"""The compiled time step: BDF-k + Newton for one rod, residual, exact banded Jacobian, banded LU.

Everything that runs once per time step or per Newton iteration lives here, compiled with numba
(``cache=True``: the machine code is kept on disk beside this file's ``__pycache__``, so only the
first process after an edit of this file pays the compilation; docs/CHOICES.md, "Compiled time
step").  The set-up (mesh, coefficient profiles, start configuration) and the bookkeeping of
batches, retries and results stay in :mod:`undulate.model.solver`, which calls :func:`advance`.

One system is advanced at a time, with its own Newton iterations and its own convergence test,
so a point gives the same bits alone, in any batch and in any process.

Unknowns (per system, n = 3N): q = (x_0, y_0, θ_0, x_1, y_1, θ_1, …, x_{N−1}, y_{N−1}, pad) with the
frame angle θ_e of edge e stored after node e and one padding slot (unit diagonal).  The Jacobian
has KL = KU = 4 diagonals below and above; it is stored as LAPACK stores a band matrix for a
pivoted LU, entry (i, j) at ``ab[j, KV + i − j]`` with ``KV = KL + KU`` and KL extra rows on top
for the fill-in of row interchanges.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .actuation import ramp_value, wave_value

__all__ = [
    "KL",
    "KU",
    "KV",
    "BAND_ROWS",
    "STATUS_RUNNING",
    "STATUS_NONFINITE",
    "STATUS_NOT_CONVERGED",
    "STATUS_RUNAWAY_STRAIN",
    "STATUS_SINGULAR",
    "advance",
    "assemble",
    "rebuild",
    "frame_trig",
    "strains",
    "state_strains",
    "band_lu",
    "band_solve",
    "combine",
]

#: Lower and upper bandwidth of the Jacobian in the interleaved ordering (x, y, θ per node).
KL = 4
KU = 4
#: Row of the main diagonal in LU band storage (KL rows of fill-in above the KU super-diagonals).
KV = KL + KU
BAND_ROWS = 2 * KL + KU + 1

#: Outcome of :func:`advance` (``status[0]``): still running / finished, or why the system failed.
STATUS_RUNNING = 0
STATUS_NONFINITE = 1
STATUS_NOT_CONVERGED = 2
STATUS_RUNAWAY_STRAIN = 3
STATUS_SINGULAR = 4


# -- geometry ------------------------------------------------------------------------------------
@njit(cache=True)
def frame_trig(q, cos_t, sin_t):
    """cos θ_e and sin θ_e of the frame angles of ``q``."""
    for e in range(cos_t.shape[0]):
        cos_t[e] = math.cos(q[3 * e + 2])
        sin_t[e] = math.sin(q[3 * e + 2])


@njit(cache=True)
def strains(q, h, hd, cos_t, sin_t, sigma2, sigma3, kappa):
    """The strains σ̄2 = d2·∂s r, σ̄3 = d3·∂s r − 1 (Eq. 3.19) on the edges and κ = ∂sθ on the
    interior nodes of configuration ``q``, given cos θ and sin θ of its frame angles."""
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
def state_strains(q, h, hd, cos_t, sin_t, sigma2, sigma3, kappa):
    """cos θ, sin θ (into ``cos_t``, ``sin_t``) and the strains of configuration ``q``."""
    frame_trig(q, cos_t, sin_t)
    strains(q, h, hd, cos_t, sin_t, sigma2, sigma3, kappa)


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


# -- residual and Jacobian -----------------------------------------------------------------------
@njit(cache=True)
def assemble(
    q,
    kappa0,
    rate_q,
    rate_s2,
    rate_s3,
    rate_k,
    alpha0,
    dt,
    h,
    hd,
    w,
    shear,
    stretch,
    bend,
    angular,
    b,
    Kc,
    res,
    ab,
    need_jacobian,
    cos_t,
    sin_t,
    sigma2,
    sigma3,
    kappa,
):
    """Residual R(q) of the weak form (Eqs. 3.83–3.84) and, if asked, its exact Jacobian in LU band
    storage ``ab`` (zeroed here).  ``rate_*`` are the BDF history parts Σ_{j≥1} α_j y_{n+1−j}, so
    ∂t y = (α0 y + rate_y)/Δt for y = q, σ̄2, σ̄3, κ.

    Terms: the Kelvin–Voigt force N̄ = S(σ̄ + b ∂tσ̄) (Eqs. 3.22, 3.54) on the edges, the torque
    M + L_A = B(κ − κ0 + b ∂tκ) (Eqs. 3.23, 3.43, 3.55) on the interior nodes, the RFT drag
    f = Kc u + (1 − Kc) d3 (d3·u) (Eq. 3.60) with trapezoid weights on the nodes and the angular drag
    (Eq. 3.61) on the edges.  ``cos_t``, ``sin_t`` must hold cos θ, sin θ of ``q`` (:func:`frame_trig`);
    its strains are left in ``sigma2``, ``sigma3``, ``kappa`` for the Newton update.
    """
    n_node = w.shape[0]
    n_edge = n_node - 1
    n = 3 * n_node
    rate = alpha0 / dt
    strains(q, h, hd, cos_t, sin_t, sigma2, sigma3, kappa)
    n2 = np.empty(n_edge)
    n3 = np.empty(n_edge)
    fx = np.empty(n_edge)
    fy = np.empty(n_edge)
    for e in range(n_edge):
        n2[e] = shear[e] * (sigma2[e] + b * ((alpha0 * sigma2[e] + rate_s2[e]) / dt))
        n3[e] = stretch[e] * (sigma3[e] + b * ((alpha0 * sigma3[e] + rate_s3[e]) / dt))
        fx[e] = n2[e] * cos_t[e] - n3[e] * sin_t[e]
        fy[e] = n2[e] * sin_t[e] + n3[e] * cos_t[e]
    moment = np.empty(n_edge - 1)
    for j in range(n_edge - 1):
        moment[j] = bend[j] * (kappa[j] - kappa0[j] + b * ((alpha0 * kappa[j] + rate_k[j]) / dt))
    one_minus = 1.0 - Kc
    # RFT drag on the nodes, d3 at the mean angle of the neighbouring edges
    d3x = np.empty(n_node)
    d3y = np.empty(n_node)
    du = np.empty(n_node)
    ux = np.empty(n_node)
    uy = np.empty(n_node)
    for i in range(n_node):
        left = i - 1 if i > 0 else 0
        right = i if i < n_edge else n_edge - 1
        th = 0.5 * (q[3 * left + 2] + q[3 * right + 2])
        d3x[i] = -math.sin(th)
        d3y[i] = math.cos(th)
        ux[i] = (alpha0 * q[3 * i] + rate_q[3 * i]) / dt
        uy[i] = (alpha0 * q[3 * i + 1] + rate_q[3 * i + 1]) / dt
        du[i] = d3x[i] * ux[i] + d3y[i] * uy[i]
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
    for e in range(n_edge):
        omega = (alpha0 * q[3 * e + 2] + rate_q[3 * e + 2]) / dt
        # torque on the edges: h[(1 + σ3) n2 − σ2 n3] (the ∂s r × N̄ term) + angular drag
        r = h[e] * ((1.0 + sigma3[e]) * n2[e] - sigma2[e] * n3[e]) + h[e] * angular[e] * omega
        if e < n_edge - 1:
            r -= moment[e]
        if e > 0:
            r += moment[e - 1]
        res[3 * e + 2] = r
    res[n - 1] = 0.0  # padding unknown
    if not need_jacobian:
        return

    ab[:, :] = 0.0
    visc = 1.0 + b * rate
    g2 = np.empty(5)
    g3 = np.empty(5)
    v = np.empty(5)
    edge = np.empty((5, 5))
    for e in range(n_edge):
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
    for j in range(n_edge - 1):
        # κ_j = (θ_{j+1} − θ_j)/ĥ_j
        curv = bend[j] * (1.0 + b * rate) / hd[j]
        lo = 3 * j + 2
        hi = 3 * j + 5
        ab[lo, KV] += curv
        ab[hi, KV] += curv
        ab[hi, KV - 3] -= curv  # row θ_j, column θ_{j+1}
        ab[lo, KV + 3] -= curv  # row θ_{j+1}, column θ_j
    for e in range(n_edge):
        ab[3 * e + 2, KV] += h[e] * angular[e] * rate
    ab[n - 1, KV] = 1.0  # padding unknown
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


# -- banded LU with partial pivoting (the algorithm of LAPACK's dgbtf2/dgbtrs) --------------------
@njit(cache=True)
def band_lu(ab, pivots):
    """Factorise the band matrix in ``ab`` in place (P A = L U); returns False if it is singular.

    Row interchanges are rare here (one or two per factorisation, near the free ends), so a
    column without one and without pending fill-in takes a loop of fixed length KL × KU.
    """
    n = ab.shape[0]
    last_col = 0  # last column touched by the row interchanges so far
    for j in range(n):
        km = min(KL, n - 1 - j)
        jp = 0
        best = abs(ab[j, KV])
        for i in range(1, km + 1):
            if abs(ab[j, KV + i]) > best:
                best = abs(ab[j, KV + i])
                jp = i
        pivots[j] = j + jp
        if ab[j, KV + jp] == 0.0:
            return False
        last_col = max(last_col, min(j + KU + jp, n - 1))
        if jp == 0 and km == KL and last_col == j + KU:
            inv = 1.0 / ab[j, KV]
            l1 = ab[j, KV + 1] * inv
            l2 = ab[j, KV + 2] * inv
            l3 = ab[j, KV + 3] * inv
            l4 = ab[j, KV + 4] * inv
            ab[j, KV + 1] = l1
            ab[j, KV + 2] = l2
            ab[j, KV + 3] = l3
            ab[j, KV + 4] = l4
            for c in range(1, KU + 1):
                col = j + c
                base = KV - c
                u = ab[col, base]
                if u != 0.0:
                    ab[col, base + 1] -= l1 * u
                    ab[col, base + 2] -= l2 * u
                    ab[col, base + 3] -= l3 * u
                    ab[col, base + 4] -= l4 * u
            continue
        if jp != 0:
            for col in range(j, last_col + 1):
                a = ab[col, KV + jp + j - col]
                ab[col, KV + jp + j - col] = ab[col, KV + j - col]
                ab[col, KV + j - col] = a
        if km > 0:
            inv = 1.0 / ab[j, KV]
            for i in range(1, km + 1):
                ab[j, KV + i] *= inv
            for col in range(j + 1, last_col + 1):
                u = ab[col, KV + j - col]
                if u != 0.0:
                    for i in range(1, km + 1):
                        ab[col, KV + j + i - col] -= ab[j, KV + i] * u
    return True


@njit(cache=True)
def band_solve(ab, pivots, x):
    """Solve with the factors of :func:`band_lu`; ``x`` holds the right-hand side and the solution."""
    n = ab.shape[0]
    for j in range(n - 1):
        lm = min(KL, n - 1 - j)
        p = pivots[j]
        if p != j:
            tmp = x[p]
            x[p] = x[j]
            x[j] = tmp
        xj = x[j]
        if xj != 0.0:
            for i in range(1, lm + 1):
                x[j + i] -= ab[j, KV + i] * xj
    for j in range(n - 1, -1, -1):
        if x[j] != 0.0:
            x[j] /= ab[j, KV]
            xj = x[j]
            for i in range(max(0, j - KV), j):
                x[i] -= ab[j, KV + i - j] * xj


# -- energetics ----------------------------------------------------------------------------------
@njit(cache=True)
def _powers(
    q,
    kappa0,
    rate_q,
    rate_s2,
    rate_s3,
    rate_k,
    alpha0,
    dt,
    h,
    hd,
    w,
    shear,
    stretch,
    bend,
    angular,
    b,
    Kc,
    sigma2,
    sigma3,
    kappa,
    out,
    column,
):
    """Ẇ, Ḋ_I, Ḋ_F, V, V̇ (Eqs. 3.69–3.72) in the residual's quadrature, into ``out[:, column]``."""
    n_node = w.shape[0]
    n_edge = n_node - 1
    w_dot = 0.0
    d_int_bend = 0.0
    v_bend = 0.0
    v_dot_bend = 0.0
    for j in range(n_edge - 1):
        k_dot = (alpha0 * kappa[j] + rate_k[j]) / dt
        w_dot += hd[j] * bend[j] * kappa0[j] * k_dot  # −∫ L_A ∂tκ with L_A = −B κ0
        d_int_bend += hd[j] * b * bend[j] * (k_dot * k_dot)
        v_bend += hd[j] * bend[j] * (kappa[j] * kappa[j])
        v_dot_bend += hd[j] * bend[j] * kappa[j] * k_dot
    d_int_edge = 0.0
    v_edge = 0.0
    v_dot_edge = 0.0
    d_angular = 0.0
    for e in range(n_edge):
        s2_dot = (alpha0 * sigma2[e] + rate_s2[e]) / dt
        s3_dot = (alpha0 * sigma3[e] + rate_s3[e]) / dt
        d_int_edge += h[e] * b * (shear[e] * (s2_dot * s2_dot) + stretch[e] * (s3_dot * s3_dot))
        v_edge += h[e] * (shear[e] * (sigma2[e] * sigma2[e]) + stretch[e] * (sigma3[e] * sigma3[e]))
        v_dot_edge += h[e] * (shear[e] * sigma2[e] * s2_dot + stretch[e] * sigma3[e] * s3_dot)
        omega = (alpha0 * q[3 * e + 2] + rate_q[3 * e + 2]) / dt
        d_angular += h[e] * angular[e] * (omega * omega)
    d_drag = 0.0
    for i in range(n_node):
        left = i - 1 if i > 0 else 0
        right = i if i < n_edge else n_edge - 1
        th = 0.5 * (q[3 * left + 2] + q[3 * right + 2])
        ux = (alpha0 * q[3 * i] + rate_q[3 * i]) / dt
        uy = (alpha0 * q[3 * i + 1] + rate_q[3 * i + 1]) / dt
        du = -math.sin(th) * ux + math.cos(th) * uy
        d_drag += w[i] * (Kc * (ux * ux + uy * uy) + (1.0 - Kc) * (du * du))
    out[0, column] = w_dot
    out[1, column] = -d_int_bend - d_int_edge
    out[2, column] = -d_drag - d_angular
    out[3, column] = 0.5 * (v_bend + v_edge)
    out[4, column] = v_dot_bend + v_dot_edge


@njit(cache=True)
def elastic_energy(q, h, hd, shear, stretch, bend):
    """V of Eq. 3.69 (without κ0) in the residual's quadrature."""
    n_edge = h.shape[0]
    cos_t = np.empty(n_edge)
    sin_t = np.empty(n_edge)
    sigma2 = np.empty(n_edge)
    sigma3 = np.empty(n_edge)
    kappa = np.empty(n_edge - 1)
    state_strains(q, h, hd, cos_t, sin_t, sigma2, sigma3, kappa)
    v = 0.0
    for j in range(n_edge - 1):
        v += hd[j] * bend[j] * (kappa[j] * kappa[j])
    v_edge = 0.0
    for e in range(n_edge):
        v_edge += h[e] * (shear[e] * (sigma2[e] * sigma2[e]) + stretch[e] * (sigma3[e] * sigma3[e]))
    return 0.5 * (v + v_edge)


@njit(cache=True)
def combine(weights, count, hist, out):
    """``out = Σ_{j=1}^{count} weights[j] hist[j − 1]``: a BDF history part or a polynomial predictor."""
    # j outer, i inner: each row of ``hist`` is read contiguously (SIMD); every out[i] still sums its
    # terms in the order j = 1, 2, …, so the bits are those of the i-outer loop
    w1 = weights[1]
    for i in range(out.shape[0]):
        out[i] = w1 * hist[0, i]
    for j in range(2, count + 1):
        wj = weights[j]
        for i in range(out.shape[0]):
            out[i] += wj * hist[j - 1, i]


# -- the time loop -------------------------------------------------------------------------------
@njit(cache=True)
def advance(
    step_start,
    step_stop,
    n_steps,
    every,
    last_period,
    dt,
    k,
    tol,
    max_iter,
    iterate,
    bdf,
    extrap,
    predictor_order,
    strain_limit,
    newton_refresh,
    newton_safety,
    contraction_floor,
    s_inner,
    amplitude,
    q0,
    ramp_on,
    ramp_time,
    ramp_width,
    h,
    hd,
    w,
    shear,
    stretch,
    bend,
    angular,
    b,
    Kc,
    hist_q,
    hist_s2,
    hist_s3,
    hist_k,
    counters,
    reals,
    out_q,
    out_qdot,
    out_s2,
    out_s3,
    powers,
):
    """Advance one system from step ``step_start`` to ``step_stop`` (inclusive) of ``n_steps``.

    The state between calls is entirely in the arrays: ``hist_*[j]`` the state j + 1 steps back
    (``hist_q[0]`` the current one), ``counters`` = (history length, Newton solves, status,
    failure step) and ``reals`` = (Newton contraction constant, |δq| at failure).  Outputs go to
    ``out_*[step // every]`` and ``powers[:, step]`` (rows Ẇ, Ḋ_I, Ḋ_F, V, V̇), which are needed at
    every step of the last period (energies, Eq. 3.98) and at the output samples.
    Returns the status (``STATUS_RUNNING`` unless the system failed).
    """
    n = hist_q.shape[1]
    n_edge = h.shape[0]
    res = np.empty(n)
    ab = np.zeros((n, BAND_ROWS))
    pivots = np.empty(n, dtype=np.int64)
    rate_q = np.empty(n)
    rate_s2 = np.empty(n_edge)
    rate_s3 = np.empty(n_edge)
    rate_k = np.empty(n_edge - 1)
    q = np.empty(n)
    pred_s2 = np.empty(n_edge)
    pred_s3 = np.empty(n_edge)
    cos_t = np.empty(n_edge)
    sin_t = np.empty(n_edge)
    sigma2 = np.empty(n_edge)
    sigma3 = np.empty(n_edge)
    kappa = np.empty(n_edge - 1)
    kappa0 = np.empty(n_edge - 1)
    qdot = np.empty(n)
    for step in range(step_start, step_stop + 1):
        t = step * dt
        order = min(k, step)
        n_hist = counters[0]
        # BDF history parts Σ_{j=1}^{order} α_j y_{n+1−j}
        combine(bdf[order], order, hist_q, rate_q)
        combine(bdf[order], order, hist_s2, rate_s2)
        combine(bdf[order], order, hist_s3, rate_s3)
        combine(bdf[order], order, hist_k, rate_k)
        # predictor: polynomial extrapolation of θ and the strains, r rebuilt from them
        m = min(predictor_order, order, n_hist) if step > k else 1
        combine(extrap[m], m, hist_q, q)
        if m > 1:
            combine(extrap[m], m, hist_s2, pred_s2)
            combine(extrap[m], m, hist_s3, pred_s3)
            rebuild(q, pred_s2, pred_s3, h, w, cos_t, sin_t)
        else:
            frame_trig(q, cos_t, sin_t)
        # κ0 at the interior nodes (Eq. 3.68); the switch-on factor is the same for every node
        ramp = ramp_value(t, ramp_time, ramp_width) if ramp_on else 1.0
        for j in range(n_edge - 1):
            kappa0[j] = wave_value(amplitude[j], q0, s_inner[j], t, ramp)
        alpha0 = bdf[order, 0]
        converged = False
        prev_err = math.nan
        err = 0.0
        for it in range(max_iter):
            assemble(
                q,
                kappa0,
                rate_q,
                rate_s2,
                rate_s3,
                rate_k,
                alpha0,
                dt,
                h,
                hd,
                w,
                shear,
                stretch,
                bend,
                angular,
                b,
                Kc,
                res,
                ab,
                True,
                cos_t,
                sin_t,
                sigma2,
                sigma3,
                kappa,
            )
            if not band_lu(ab, pivots):
                counters[2] = STATUS_SINGULAR
                counters[3] = step
                return STATUS_SINGULAR
            band_solve(ab, pivots, res)  # res now holds the Newton update δq
            # update that keeps the linearised strains exact (the g2, g3 rows of the Jacobian)
            for e in range(n_edge):
                dtx = (res[3 * e + 3] - res[3 * e]) / h[e]
                dty = (res[3 * e + 4] - res[3 * e + 1]) / h[e]
                dth = res[3 * e + 2]
                c = cos_t[e]
                s = sin_t[e]
                pred_s2[e] = sigma2[e] - (c * dtx + s * dty + (1.0 + sigma3[e]) * dth)
                pred_s3[e] = sigma3[e] - (-s * dtx + c * dty - sigma2[e] * dth)
            err = 0.0  # max |δq|, NaN if any entry is NaN (as numpy's max)
            nan_seen = False
            for i in range(n):
                q[i] -= res[i]
                a = abs(res[i])
                if a > err:
                    err = a
                elif a != a:
                    nan_seen = True
            if nan_seen:
                err = math.nan
            rebuild(q, pred_s2, pred_s3, h, w, cos_t, sin_t)
            counters[1] += 1
            if it == 0:
                # Newton converges quadratically, |δq_2| ≈ C |δq_1|²: with C measured on a recent
                # step, one solve suffices when the error it leaves, C |δq_1|², is below tol
                converged = err < tol
                if step % newton_refresh != 0:
                    converged = converged or newton_safety * reals[0] * err * err < tol
            else:
                if it == 1 and prev_err > contraction_floor:
                    reals[0] = err / prev_err**2
                # the error left after this update is ≈ |δq_k|²/|δq_{k−1}|
                converged = err < tol or (err * err < tol * prev_err and err < 0.1 * prev_err)
            prev_err = err
            if converged:
                break
        if not iterate:
            converged = True
        strains(q, h, hd, cos_t, sin_t, sigma2, sigma3, kappa)
        finite = True
        for i in range(n):
            if not math.isfinite(q[i]):
                finite = False
                break
        strain = 0.0
        for e in range(n_edge):
            strain = max(strain, abs(sigma2[e]), abs(sigma3[e]))
        status = STATUS_RUNNING
        if not finite:
            status = STATUS_NONFINITE
        elif not converged:
            status = STATUS_NOT_CONVERGED
        elif strain > strain_limit:
            status = STATUS_RUNAWAY_STRAIN
        if status != STATUS_RUNNING:
            counters[2] = status
            counters[3] = step
            reals[1] = err
            return status
        if step >= last_period or step % every == 0 or step == 1:
            for i in range(n):
                qdot[i] = (alpha0 * q[i] + rate_q[i]) / dt
            _powers(
                q,
                kappa0,
                rate_q,
                rate_s2,
                rate_s3,
                rate_k,
                alpha0,
                dt,
                h,
                hd,
                w,
                shear,
                stretch,
                bend,
                angular,
                b,
                Kc,
                sigma2,
                sigma3,
                kappa,
                powers,
                step,
            )
        if step == 1:
            # rates at t = 0 are reported as those of the first step
            powers[0, 0] = powers[0, 1]
            powers[1, 0] = powers[1, 1]
            powers[2, 0] = powers[2, 1]
            powers[4, 0] = powers[4, 1]
            out_qdot[0, :] = qdot
        # push the new state onto the history
        for j in range(k - 1, 0, -1):
            hist_q[j, :] = hist_q[j - 1, :]
            hist_s2[j, :] = hist_s2[j - 1, :]
            hist_s3[j, :] = hist_s3[j - 1, :]
            hist_k[j, :] = hist_k[j - 1, :]
        hist_q[0, :] = q
        hist_s2[0, :] = sigma2
        hist_s3[0, :] = sigma3
        hist_k[0, :] = kappa
        counters[0] = min(n_hist + 1, k)
        if step % every == 0:
            i_out = step // every
            out_q[i_out, :] = q
            out_qdot[i_out, :] = qdot
            out_s2[i_out, :] = sigma2
            out_s3[i_out, :] = sigma3
    return STATUS_RUNNING
