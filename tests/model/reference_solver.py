"""The numpy solver of release cb4c10c, kept only as the reference the compiled time step is tested
against (tests/model/test_integrator.py): same discretisation, same Newton logic, vectorised over a
batch in numpy.  Not used by the package."""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.linalg import solve_banded

from undulate.model.actuation import curvature_wave
from undulate.model.parameters import Parameters
from undulate.model.results import RunRecord, SimulationFailure, SimulationResult

__all__ = ["simulate", "simulate_batch", "SimulationDiverged", "BDF_COEFFICIENTS"]

from undulate.model.solver import (  # the set-up both solvers share: mesh, coefficients, constants, retries
    BDF_COEFFICIENTS,
    CONTRACTION_FLOOR,
    ENERGY_BALANCE_LIMIT,
    NEWTON_REFRESH,
    NEWTON_SAFETY,
    PREDICTOR_ORDER,
    RETRY_DT_FACTORS,
    STRAIN_LIMIT,
    UNMEASURED_CONTRACTION,
    Mesh,
    SimulationDiverged,
    _Coefficients,
    _coefficients,
    _extrapolation_weights,
    _numerics_key,
    _safer,
)

BANDWIDTH = 4
#: Rebuild r from θ and σ̄ in the predictor and every Newton update.
GEOMETRIC_UPDATE = True
#: Edge-block dofs as (node offset, component): x_e, y_e, θ_e, x_{e+1}, y_{e+1}.
_EDGE_DOFS = ((0, 0), (0, 1), (0, 2), (1, 0), (1, 1))


def _kappa0(co: _Coefficients, s_inner: np.ndarray, t: float) -> np.ndarray:
    """Preferred curvature at the interior nodes of every system (actuation.curvature_wave)."""
    return curvature_wave(co.amplitude_mask, co.q0, s_inner[None, :], t, co.ramp_on > 0, co.ramp_time, co.ramp_width)


class _State:
    """Strains and curvature of a configuration."""

    __slots__ = ("r", "theta", "cos", "sin", "tangent", "sigma2", "sigma3", "kappa")

    def __init__(self, q: np.ndarray, mesh: "Mesh"):
        self.r = np.stack([q[:, 0::3], q[:, 1::3]], axis=-1)  # (B, N, 2)
        self.theta = q[:, 2:-1:3]  # (B, N−1)
        self.cos = np.cos(self.theta)
        self.sin = np.sin(self.theta)
        self.tangent = (self.r[:, 1:] - self.r[:, :-1]) / mesh.h_edge[:, None]  # ∂s r on edges
        tx, ty = self.tangent[..., 0], self.tangent[..., 1]
        self.sigma2 = self.cos * tx + self.sin * ty  # d2 · ∂s r
        self.sigma3 = -self.sin * tx + self.cos * ty - 1.0  # d3 · ∂s r − 1
        self.kappa = np.diff(self.theta, axis=1) / mesh.h_dual  # interior nodes


class _Integrator:
    """Advances B systems with identical numerics (N, Δt, k) by BDF-k + Newton."""

    def __init__(
        self,
        params: Sequence[Parameters],
        initial_angle: float = 0.0,
        initial_offset: tuple[float, float] = (0.0, 0.0),
        initial_curvature=None,
    ):
        p0 = params[0]
        self.initial = (initial_angle, initial_offset, initial_curvature)
        self.params = list(params)
        self.B, self.N = len(params), p0.N
        self.dt, self.k = p0.dt, p0.k
        self.mesh = Mesh(p0.N, p0.mesh, p0.s_head, p0.s_tail, p0.mask_width)
        self.s_node = self.mesh.s
        self.s_edge = 0.5 * (self.s_node[1:] + self.s_node[:-1])
        self.s_inner = self.s_node[1:-1]
        self.co = _coefficients(params, self.s_node, self.s_edge)
        nodes = np.arange(self.N)
        self.left_edge = np.maximum(nodes - 1, 0)
        self.right_edge = np.minimum(nodes, self.N - 2)
        self.weights = self.mesh.w_node

    # -- one Newton residual + Jacobian evaluation ---------------------------------
    def assemble(self, q, t, alpha0, hist_q, hist_s2, hist_s3, hist_k, need_jacobian=True, kappa0=None):
        """Residual (B, n) and banded Jacobian for configuration ``q`` at time ``t``.

        ``hist_*`` are the history parts Σ_{j≥1} α_j y_{n+1−j} of the BDF differences;
        ``kappa0`` is κ0 at the interior nodes at ``t`` (computed if not given; the time loop
        passes it, since it is the same for every Newton iteration of a step).
        """
        co, dt, mesh = self.co, self.dt, self.mesh
        h = mesh.h_edge
        st = _State(q, mesh)
        c, sn = st.cos, st.sin
        # BDF rates (Eq. 3.22–3.23 need ∂tσ̄, ∂tκ̄)
        rate = alpha0 / dt
        q_dot, s2_dot, s3_dot, k_dot = self.rates(q, st, alpha0, hist_q, hist_s2, hist_s3, hist_k)
        u = np.stack([q_dot[:, 0::3], q_dot[:, 1::3]], axis=-1)
        omega = q_dot[:, 2:-1:3]
        if kappa0 is None:
            kappa0 = _kappa0(co, self.s_inner, t)

        n2 = co.shear * (st.sigma2 + co.b * s2_dot)  # Eq. 3.22, 3.54
        n3 = co.stretch * (st.sigma3 + co.b * s3_dot)
        moment = co.bend * (st.kappa - kappa0 + co.b * k_dot)  # M + L_A, Eqs. 3.23, 3.43

        B, N = self.B, self.N
        res = np.zeros((B, 3 * N))  # the last slot (θ of the last node) is padding
        # internal force on nodes: ∓ (n2 d2 + n3 d3)
        fx = n2 * c - n3 * sn
        fy = n2 * sn + n3 * c
        res_x, res_y = res[:, 0::3], res[:, 1::3]  # views
        res_x[:, :-1] -= fx
        res_x[:, 1:] += fx
        res_y[:, :-1] -= fy
        res_y[:, 1:] += fy
        # torque on edges: h[(1+σ3) n2 − σ2 n3] (the ∂s r × N term) + angular drag (Eq. 3.61)
        res_theta = h * ((1.0 + st.sigma3) * n2 - st.sigma2 * n3) + h * co.angular * omega
        res_theta[:, :-1] -= moment
        res_theta[:, 1:] += moment
        res[:, 2:-1:3] = res_theta
        # RFT drag on nodes (Eq. 3.60): f = Kc u + (1 − Kc) d3 (d3·u)
        th_node = 0.5 * (st.theta[:, self.left_edge] + st.theta[:, self.right_edge])
        cn, sn_n = np.cos(th_node), np.sin(th_node)
        d3x, d3y = -sn_n, cn
        du = d3x * u[..., 0] + d3y * u[..., 1]
        one_minus = 1.0 - co.Kc
        w = self.weights
        res[:, 0::3] += w * (co.Kc * u[..., 0] + one_minus * d3x * du)
        res[:, 1::3] += w * (co.Kc * u[..., 1] + one_minus * d3y * du)
        if not need_jacobian:
            return res, None, st

        # -- Jacobian -------------------------------------------------------------
        visc = 1.0 + co.b * rate
        K2 = (h * co.shear * visc)[..., None, None]
        K3 = (h * co.stretch * visc)[..., None, None]
        inv_h = 1.0 / h[None, :]
        one = 1.0 + st.sigma3
        g2 = np.stack([-c * inv_h, -sn * inv_h, one, c * inv_h, sn * inv_h], axis=-1)
        g3 = np.stack([sn * inv_h, -c * inv_h, -st.sigma2, -sn * inv_h, c * inv_h], axis=-1)
        edge = K2 * g2[..., :, None] * g2[..., None, :] + K3 * g3[..., :, None] * g3[..., None, :]
        # geometric stiffness: ∂²σ2/∂θ∂q = g3, ∂²σ3/∂θ∂q = −g2
        v = h[:, None] * (n2[..., None] * g3 - n3[..., None] * g2)
        edge[..., 2, :] += v
        edge[..., :, 2] += v
        edge[..., 2, 2] -= v[..., 2]
        # scatter into LAPACK band storage ab[BANDWIDTH + i − j, j], viewed as (row, B, node, component)
        ab = np.zeros((2 * BANDWIDTH + 1, B, N, 3))
        E = N - 1
        for ia, (na, ca) in enumerate(_EDGE_DOFS):
            for ib, (nb, cb) in enumerate(_EDGE_DOFS):
                ab[BANDWIDTH + 3 * (na - nb) + ca - cb, :, nb : nb + E, cb] += edge[..., ia, ib]
        curv = co.bend * (1.0 + co.b * rate) / mesh.h_dual  # κ_i = (θ_i − θ_{i−1})/ĥ_i
        ab[BANDWIDTH, :, : N - 2, 2] += curv
        ab[BANDWIDTH, :, 1 : N - 1, 2] += curv
        ab[BANDWIDTH - 3, :, 1 : N - 1, 2] -= curv  # row θ_{i−1}, column θ_i
        ab[BANDWIDTH + 3, :, : N - 2, 2] -= curv  # row θ_i, column θ_{i−1}
        ab[BANDWIDTH, :, :E, 2] += h * co.angular * rate
        ab[BANDWIDTH, :, N - 1, 2] = 1.0  # padding unknown
        # fluid, w.r.t. r: rate w [Kc I + (1 − Kc) d3 d3ᵀ]
        d3 = (d3x, d3y)
        for ca in range(2):
            for cb in range(2):
                ab[BANDWIDTH + ca - cb, :, :, cb] += rate * w * (co.Kc * (ca == cb) + one_minus * d3[ca] * d3[cb])
        # fluid, w.r.t. the node angle ½(θ_left + θ_right): w (1 − Kc)[d3' (d3·u) + d3 (d3'·u)], d3' = −d2
        d3p = (-cn, -sn_n)
        dup = d3p[0] * u[..., 0] + d3p[1] * u[..., 1]
        for ca in range(2):
            half = 0.5 * w * one_minus * (d3p[ca] * du + d3[ca] * dup)
            right = half[:, :E].copy()
            right[:, 0] += half[:, 0]  # node 0: both halves act on θ_0
            left = half[:, 1:].copy()
            left[:, -1] += half[:, -1]  # last node: both halves act on θ_{N−2}
            ab[BANDWIDTH + ca - 2, :, :E, 2] += right  # row (i, ca), column θ_i
            ab[BANDWIDTH + ca + 1, :, :E, 2] += left  # row (i + 1, ca), column θ_i
        return res, ab.reshape(2 * BANDWIDTH + 1, B * 3 * N), st

    def update(self, q, dq, st):
        """Newton update that keeps the linearised strains exact (rotations are not linear).

        A plain update r ← r − δr after a rotation δθ of a stiff edge creates a spurious
        stretch O(δθ²) that the stiff stretch modulus (∝ 1/(a g)) magnifies and the next
        Newton iteration has to undo.  Instead the new θ is taken from the update, the
        edge strains from their linearisation, and the centreline is rebuilt from them,
        anchored at the linearly updated centroid.
        """
        h = self.mesh.h_edge
        new = q - dq
        d_r = np.stack([dq[:, 0::3], dq[:, 1::3]], axis=-1)
        d_t = (d_r[:, 1:] - d_r[:, :-1]) / h[:, None]
        dth = dq[:, 2:-1:3]
        c, sn = st.cos, st.sin
        # linearised strains after the step (the g2, g3 rows of the Jacobian)
        s2 = st.sigma2 - (c * d_t[..., 0] + sn * d_t[..., 1] + (1.0 + st.sigma3) * dth)
        s3 = st.sigma3 - (-sn * d_t[..., 0] + c * d_t[..., 1] - st.sigma2 * dth)
        return self.rebuild(new, s2, s3)

    def rebuild(self, q, sigma2, sigma3):
        """Replace the centreline of ``q`` by the one with frame angles θ(q) and strains σ,
        keeping the centroid of ``q``."""
        h = self.mesh.h_edge
        theta = q[:, 2:-1:3]
        cn, snn = np.cos(theta), np.sin(theta)
        tan_x = sigma2 * cn - (1.0 + sigma3) * snn
        tan_y = sigma2 * snn + (1.0 + sigma3) * cn
        x = np.concatenate([np.zeros((self.B, 1)), np.cumsum(tan_x * h, axis=1)], axis=1)
        y = np.concatenate([np.zeros((self.B, 1)), np.cumsum(tan_y * h, axis=1)], axis=1)
        w = self.weights
        x += (np.sum(w * q[:, 0::3], axis=1) - np.sum(w * x, axis=1))[:, None]
        y += (np.sum(w * q[:, 1::3], axis=1) - np.sum(w * y, axis=1))[:, None]
        q[:, 0::3], q[:, 1::3] = x, y
        return q

    def elastic_energy(self, st):
        """V of Eq. 3.69 (without κ0) in the discretisation's quadrature."""
        co, h, hd = self.co, self.mesh.h_edge, self.mesh.h_dual
        edge_energy = co.shear * st.sigma2**2 + co.stretch * st.sigma3**2
        return 0.5 * (np.sum(hd * co.bend * st.kappa**2, axis=1) + np.sum(h * edge_energy, axis=1))

    def rates(self, q, st, alpha0, hist_q, hist_s2, hist_s3, hist_k):
        """BDF-k rates (∂t q, ∂tσ̄2, ∂tσ̄3, ∂tκ) of state ``st`` = _State(q)."""
        dt = self.dt
        q_dot = (alpha0 * q + hist_q) / dt
        return (
            q_dot,
            (alpha0 * st.sigma2 + hist_s2) / dt,
            (alpha0 * st.sigma3 + hist_s3) / dt,
            (alpha0 * st.kappa + hist_k) / dt,
        )

    def powers(self, st, kappa0, q_dot, s2_dot, s3_dot, k_dot):
        """Ẇ, Ḋ_I, Ḋ_F, V, V̇ of Eqs. 3.69–3.72 in the discretisation's quadrature."""
        co, h, hd = self.co, self.mesh.h_edge, self.mesh.h_dual
        u = np.stack([q_dot[:, 0::3], q_dot[:, 1::3]], axis=-1)
        omega = q_dot[:, 2:-1:3]
        w_dot = np.sum(hd * co.bend * kappa0 * k_dot, axis=1)  # −∫ L_A ∂tκ, L_A = −Bκ0
        edge_visc = co.shear * s2_dot**2 + co.stretch * s3_dot**2
        d_int = -np.sum(hd * co.b * co.bend * k_dot**2, axis=1) - np.sum(h * co.b * edge_visc, axis=1)
        th_node = 0.5 * (st.theta[:, self.left_edge] + st.theta[:, self.right_edge])
        d3x, d3y = -np.sin(th_node), np.cos(th_node)
        du = d3x * u[..., 0] + d3y * u[..., 1]
        drag = co.Kc * (u[..., 0] ** 2 + u[..., 1] ** 2) + (1.0 - co.Kc) * du**2
        d_fluid = -np.sum(self.weights * drag, axis=1) - np.sum(h * co.angular * omega**2, axis=1)
        energy = self.elastic_energy(st)
        edge_rate = co.shear * st.sigma2 * s2_dot + co.stretch * st.sigma3 * s3_dot
        v_dot = np.sum(hd * co.bend * st.kappa * k_dot, axis=1) + np.sum(h * edge_rate, axis=1)
        return w_dot, d_int, d_fluid, energy, v_dot

    def initial_state(self) -> np.ndarray:
        """Unstretched rod, by default straight along e3 with the head at the origin (§0.2).

        ``initial_angle``/``initial_offset`` place it rigidly; ``initial_curvature(s)`` bends it
        (a released, pre-bent rod: its stress-free shape is still straight).
        """
        angle, offset, curvature = self.initial
        theta = np.full(self.N - 1, float(angle))
        if curvature is not None:
            kappa = np.asarray(curvature(self.s_node), dtype=float)
            # θ on edges = angle + ∫_0^{s_e} κ ds (trapezoid to the edge midpoints)
            nodal = cumulative_trapezoid(kappa, self.s_node, initial=0.0)
            theta = theta + 0.5 * (nodal[1:] + nodal[:-1])
        q = np.zeros((self.B, 3 * self.N))
        q[:, 2:-1:3] = theta
        zeros = np.zeros((self.B, self.N - 1))
        q = self.rebuild(q, zeros, zeros)
        head = np.stack([q[:, 0], q[:, 1]], axis=-1)
        q[:, 0::3] += offset[0] - head[:, :1]
        q[:, 1::3] += offset[1] - head[:, 1:]
        return q

    # -- time loop ----------------------------------------------------------------
    def run(self):
        p0 = self.params[0]
        B, N, k, dt = self.B, self.N, self.k, self.dt
        n_steps = int(round(p0.T / dt))
        every = int(round(p0.dt_report / dt))
        n_out = n_steps // every + 1
        n = 3 * N
        q = self.initial_state()
        st = _State(q, self.mesh)

        out_q = np.empty((n_out, B, n))
        out_qdot = np.empty((n_out, B, n))
        out_s2 = np.empty((n_out, B, N - 1))
        out_s3 = np.empty((n_out, B, N - 1))
        powers = np.full((5, n_steps + 1, B), np.nan)
        out_q[0] = q
        out_s2[0], out_s3[0] = st.sigma2, st.sigma3
        powers[3, 0] = self.elastic_energy(st)

        hist = [(q.copy(), st.sigma2.copy(), st.sigma3.copy(), st.kappa.copy())]
        alive = np.ones(B, dtype=bool)
        t_fail = np.full(B, np.nan)
        reason = [""] * B
        newton_iters = 0
        tol = p0.newton_tol
        max_iter = p0.max_newton if p0.iterate else 1
        last_period = n_steps - int(round(1.0 / dt))
        contraction = np.full(
            B, UNMEASURED_CONTRACTION
        )  # Newton's C in |δq_{k+1}| ≈ C |δq_k|², per system (unknown yet)
        for step in range(1, n_steps + 1):
            t = step * dt
            order = min(k, step)
            alpha = BDF_COEFFICIENTS[order]
            hq = sum(alpha[j] * hist[-j][0] for j in range(1, order + 1))
            hs2 = sum(alpha[j] * hist[-j][1] for j in range(1, order + 1))
            hs3 = sum(alpha[j] * hist[-j][2] for j in range(1, order + 1))
            hk = sum(alpha[j] * hist[-j][3] for j in range(1, order + 1))
            # predictor: extrapolate (start-up steps start from the previous state)
            m = min(PREDICTOR_ORDER, order, len(hist)) if step > k else 1
            wts = _extrapolation_weights(m) if m > 1 else np.array([1.0])
            q = sum(wts[j - 1] * hist[-j][0] for j in range(1, m + 1))
            if GEOMETRIC_UPDATE and m > 1:
                q = self.rebuild(
                    q,
                    sum(wts[j - 1] * hist[-j][1] for j in range(1, m + 1)),
                    sum(wts[j - 1] * hist[-j][2] for j in range(1, m + 1)),
                )
            k0 = _kappa0(self.co, self.s_inner, t)
            converged = np.zeros(B, dtype=bool)
            prev_err = np.full(B, np.nan)
            for it in range(max_iter):
                res, band, st = self.assemble(q, t, alpha[0], hq, hs2, hs3, hk, kappa0=k0)
                res[~alive] = 0.0
                dq = solve_banded(
                    (BANDWIDTH, BANDWIDTH), band, res.ravel(), overwrite_ab=True, overwrite_b=True, check_finite=False
                )
                dq = dq.reshape(B, n)
                q = self.update(q, dq, st) if GEOMETRIC_UPDATE else q - dq
                newton_iters += 1
                err = np.max(np.abs(dq), axis=1)
                if it == 0:
                    # Newton converges quadratically, |δq_2| ≈ C |δq_1|²: with C measured on a recent
                    # step, one solve suffices when the error it leaves, C |δq_1|², is below tol
                    converged = err < tol
                    if step % NEWTON_REFRESH:
                        converged |= NEWTON_SAFETY * contraction * err * err < tol
                else:
                    if it == 1:
                        measured = prev_err > CONTRACTION_FLOOR
                        contraction = np.where(measured, err / np.where(measured, prev_err, 1.0) ** 2, contraction)
                    # the error left after this update is ≈ |δq_k|²/|δq_{k−1}|
                    converged = (err < tol) | ((err * err < tol * prev_err) & (err < 0.1 * prev_err))
                prev_err = err
                if np.all(converged | ~alive):
                    break
            st = _State(q, self.mesh)
            if not p0.iterate:
                converged[:] = True
            bad = ~np.isfinite(q).all(axis=1) | ~converged
            bad |= np.maximum(np.abs(st.sigma2).max(axis=1), np.abs(st.sigma3).max(axis=1)) > STRAIN_LIMIT
            newly = bad & alive
            if newly.any():
                for i in np.flatnonzero(newly):
                    t_fail[i] = t
                    if not np.isfinite(q[i]).all():
                        reason[i] = "non-finite state"
                    elif not converged[i]:
                        reason[i] = f"Newton did not converge in {max_iter} iterations (|dq| = {err[i]:.2e})"
                    else:
                        reason[i] = f"runaway strain (max |sigma| > {STRAIN_LIMIT})"
                alive &= ~newly
                # frozen systems keep a harmless finite state
                q[~alive] = hist[-1][0][~alive]
                st = _State(q, self.mesh)
                if not alive.any():
                    break
            # powers are needed at every step of the last period (energies) and at output samples
            if step >= last_period or step % every == 0 or step == 1:
                q_dot, s2d, s3d, kd = self.rates(q, st, alpha[0], hq, hs2, hs3, hk)
                pw = self.powers(st, k0, q_dot, s2d, s3d, kd)
                for j in range(5):
                    powers[j, step] = pw[j]
            if step == 1:
                # rates at t = 0 are reported as those of the first step
                for j in (0, 1, 2, 4):
                    powers[j, 0] = pw[j]
                out_qdot[0] = q_dot
            hist.append((q, st.sigma2, st.sigma3, st.kappa))
            if len(hist) > k:
                hist.pop(0)
            if step % every == 0:
                i_out = step // every
                out_q[i_out], out_qdot[i_out] = q, q_dot
                out_s2[i_out], out_s3[i_out] = st.sigma2, st.sigma3
        return dict(
            q=out_q,
            q_dot=out_qdot,
            sigma2=out_s2,
            sigma3=out_s3,
            powers=powers,
            alive=alive,
            t_fail=t_fail,
            reason=reason,
            newton_iters=newton_iters,
            n_steps=n_steps,
            every=every,
        )


def _run_group(params: list[Parameters], retries: int, **initial) -> list[SimulationResult | SimulationFailure]:
    start = time.perf_counter()
    integ = _Integrator(params, **initial)
    raw = integ.run()
    wall = (time.perf_counter() - start) / len(params)
    out: list[SimulationResult | SimulationFailure] = []
    solves_per_step = raw["newton_iters"] / max(1, raw["n_steps"])
    for i, p in enumerate(params):
        if raw["alive"][i]:
            record = RunRecord(
                params=p,
                s=integ.s_node,
                h_dual=integ.mesh.h_dual,
                q=raw["q"][:, i],
                q_dot=raw["q_dot"][:, i],
                sigma2=raw["sigma2"][:, i],
                sigma3=raw["sigma3"][:, i],
                powers=raw["powers"][:, :, i],
                n_steps=raw["n_steps"],
                every=raw["every"],
                newton_per_step=solves_per_step,
                wall_time=wall,
                retries=retries,
            )
            out.append(SimulationResult.from_record(record))
        else:
            out.append(
                SimulationFailure(
                    p,
                    status="diverged",
                    message=raw["reason"][i],
                    t_reached=float(raw["t_fail"][i]),
                    wall_time=wall,
                    retries=retries,
                )
            )
    return out


def _check_result(result):
    """Divergence that stays finite shows up as a broken energy balance (docs/ARCHITECTURE.md, "Failure detection")."""
    if isinstance(result, SimulationResult) and not (result.energy_balance_error < ENERGY_BALANCE_LIMIT):
        return SimulationFailure(
            result.params,
            status="diverged",
            message=f"energy balance violated ({result.energy_balance_error:.2e})",
            t_reached=result.params.T,
            wall_time=result.wall_time,
            retries=result.retries,
        )
    return result


def simulate_batch(
    params: Sequence[Parameters], max_batch: int = 64, **initial
) -> list[SimulationResult | SimulationFailure]:
    """Simulate many parameter points; points with identical numerics are advanced together.

    Never raises for a diverged point: it comes back as a :class:`SimulationFailure`.
    If a point diverges and its ``retry`` flag is set, it is rerun with smaller time
    steps (factors :data:`RETRY_DT_FACTORS`); a success then has status ``retried``
    and records the step it used (``dt_used``) and the number of retries.
    ``initial`` (``initial_angle``, ``initial_offset``, ``initial_curvature``) changes the
    start configuration of every point (see ``_Integrator.initial_state``).
    """
    params = list(params)
    results: list = [None] * len(params)
    groups: dict = {}
    for i, p in enumerate(params):
        groups.setdefault(_numerics_key(p), []).append(i)
    for idx in groups.values():
        for start in range(0, len(idx), max_batch):
            chunk = idx[start : start + max_batch]
            for i, res in zip(chunk, _run_group([params[i] for i in chunk], retries=0, **initial)):
                results[i] = _check_result(res)
    for i, res in enumerate(results):
        p = params[i]
        if isinstance(res, SimulationFailure) and p.retry:
            for attempt, factor in enumerate(RETRY_DT_FACTORS, start=1):
                safer = _safer(p, factor)
                if safer is None:
                    continue
                retry = _check_result(_run_group([safer], retries=attempt, **initial)[0])
                if isinstance(retry, SimulationResult):
                    retry.status = "retried"
                    retry.requested = p
                    retry.message = f"first attempt failed ({res.message}); succeeded with dt = {safer.dt:g}"
                    results[i] = retry
                    break
                res = SimulationFailure(
                    p,
                    status="diverged",
                    message=f"{res.message}; retry dt={safer.dt:g}: {retry.message}",
                    t_reached=retry.t_reached,
                    retries=attempt,
                    wall_time=res.wall_time + retry.wall_time,
                )
                results[i] = res
    return results


def simulate(params: Parameters, **initial) -> SimulationResult:
    """Simulate one parameter point; raise :class:`SimulationDiverged` if it fails."""
    result = simulate_batch([params], **initial)[0]
    if isinstance(result, SimulationFailure):
        raise SimulationDiverged(params, result.t_reached, result.message)
    return result
