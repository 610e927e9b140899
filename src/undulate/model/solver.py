"""Implicit solver for the planar, inertia-less, viscoelastic Cosserat rod in RFT fluid.

Discretisation (equivalent to the P1 scheme of thesis §3.4, staggered):

* N nodes s_0 = 0 < … < s_{N−1} = 1 (uniform by default, see :class:`Mesh`) carry the
  centreline r_i = (r2, r3) and the RFT drag force (Eq. 3.60) with trapezoid weights;
* the N−1 edges carry the frame angle θ_e (rotation about e1, d3 = (−sin θ, cos θ)),
  the shear and stretch strains σ̄ = (d2·∂s r, d3·∂s r − 1) (Eq. 3.19 in the plane),
  the Kelvin–Voigt force N̄ = S σ̄ + S̃ ∂tσ̄ (Eqs. 3.22, 3.54) and the angular drag (Eq. 3.61);
* the N−2 interior nodes carry the curvature κ = ∂sθ and the internal torque
  M + L_A = B(κ − κ0) + B̃ ∂tκ (Eqs. 3.23, 3.43, 3.55); the free ends carry no torque
  and no force (Eqs. 3.80–3.81).

The discrete balance equations are the weak form (Eqs. 3.83–3.84) with the nodal basis:
``R(q) = W C(θ) ∂t r ⊕ K∥Kγ ∂tθ + (∂σ/∂q)ᵀ N̄ + (∂κ/∂q)ᵀ (M + L_A) = 0``.
Time derivatives (of q, σ and κ) are backward differences of order k (BDF-k) with a
constant step; each step is solved by Newton's method with the exact Jacobian, assembled in
banded form (unknowns interleaved as (x_i, y_i, θ_i) with one padding slot after the last node,
four diagonals below and above) and solved by a banded LU with partial pivoting.  Predictor and
Newton updates rebuild the centreline from the frame angles and strains, which keeps the stiff
shear/stretch modes from being excited by linearised rotations.

The time loop, the assembly, the LU and the energy rates are compiled (:mod:`.integrator` and the
modules it calls: :mod:`.rod`, :mod:`.banded`, :mod:`.energy_rates`); this module sets up the mesh,
the coefficient profiles and the start configuration, advances each point of a batch with its own
Newton iterations (so a point gives the same numbers alone or in any batch), retries diverged points
with smaller steps and hands the results over as
:class:`~undulate.model.results.RunRecord`.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from . import integrator
from .actuation import mask, radius_profile
from .parameters import Parameters
from .quadrature import cumulative_trapezoid
from .results import RunRecord, SimulationFailure, SimulationResult
from .rod import Frame, Rod, State

__all__ = ["simulate", "simulate_batch", "simulate_scalars", "SimulationDiverged", "BDF_COEFFICIENTS"]

#: BDF-k coefficients α_j of  ∂t y(t_{n+1}) ≈ (1/Δt) Σ_j α_j y_{n+1−j}.
BDF_COEFFICIENTS = {
    1: np.array([1.0, -1.0]),
    2: np.array([3 / 2, -2.0, 1 / 2]),
    3: np.array([11 / 6, -3.0, 3 / 2, -1 / 3]),
    4: np.array([25 / 12, -4.0, 3.0, -4 / 3, 1 / 4]),
    5: np.array([137 / 60, -5.0, 5.0, -10 / 3, 5 / 4, -1 / 5]),
}

#: Strains beyond this magnitude mean the run has blown up (physical |σ| ≲ 1e-2).
STRAIN_LIMIT = 0.5
#: A finite blow-up breaks the energy balance; accurate runs stay below 1e-3 (Fig. 3.7D level).
ENERGY_BALANCE_LIMIT = 1.0
#: Highest order of the polynomial predictor (limited further by k and the history available).
PREDICTOR_ORDER = 5
#: ``mesh: graded``: node density 1 + strength at s_H, s_T, decaying over width·Δs.
GRADING_STRENGTH = 3.0
GRADING_WIDTH = 4.0
#: Every NEWTON_REFRESH-th step runs at least two Newton iterations to re-measure the
#: contraction constant; in between one iteration is accepted if NEWTON_SAFETY·C·|δq|² < tol.
NEWTON_REFRESH = 10
NEWTON_SAFETY = 10.0
#: Newton's contraction constant before it was ever measured: large, so no step is accepted early.
UNMEASURED_CONTRACTION = 1e30
#: |δq| below this carries no information about the contraction (round-off of the first update).
CONTRACTION_FLOOR = 1e-12
#: Quadrature points of the node-density integral that places a graded mesh (much finer than any N).
GRADING_QUADRATURE = 20001

#: Safer settings tried, in order, after a divergence when ``retry`` is on.
RETRY_DT_FACTORS = (0.5, 0.25, 0.1)


class SimulationDiverged(RuntimeError):
    """A simulation blew up: NaN/inf, runaway strain or a failed Newton solve."""

    def __init__(self, params: Parameters, t_reached: float, reason: str):
        self.params = params
        self.t_reached = t_reached
        self.reason = reason
        super().__init__(
            f"simulation diverged at t = {t_reached:.4g} ({reason}); "
            f"a={params.a:.4g} b={params.b:.4g} A0={params.A0:.4g} lam0={params.lam0:.4g} "
            f"N={params.N} dt={params.dt:g} k={params.k}"
        )


def _extrapolation_weights(order: int) -> np.ndarray:
    """Weights of the polynomial extrapolation y_{n+1} ≈ Σ_j w_j y_{n+1−j}."""
    return np.array([(-1) ** (j + 1) * math.comb(order, j) for j in range(1, order + 1)], dtype=float)


class Mesh:
    """Nodes s_0 = 0 < … < s_{N−1} = 1, edge lengths, and dual lengths of nodes.

    ``graded`` concentrates nodes where the head/tail masks switch on (s_H, s_T, width Δs),
    the features that dominate the spatial error with the thesis's sharp Δs = 0.01; the
    node density is 1 + GRADING_STRENGTH at those points, decaying over GRADING_WIDTH·Δs,
    and the map from a uniform grid is smooth, so the scheme stays second order.
    """

    def __init__(
        self, N: int, kind: str = "uniform", s_head: float = 0.05, s_tail: float = 0.95, mask_width: float = 0.01
    ):
        if kind == "uniform":
            s = np.linspace(0.0, 1.0, N)
        elif kind == "graded":
            fine = np.linspace(0.0, 1.0, GRADING_QUADRATURE)
            width = GRADING_WIDTH * mask_width
            density = 1.0 + GRADING_STRENGTH * (
                np.exp(-(((fine - s_head) / width) ** 2)) + np.exp(-(((fine - s_tail) / width) ** 2))
            )
            cumulative = cumulative_trapezoid(density, fine)
            cumulative /= cumulative[-1]
            s = np.interp(np.linspace(0.0, 1.0, N), cumulative, fine)
            s[0], s[-1] = 0.0, 1.0
        else:
            raise ValueError(f"unknown mesh {kind!r}")
        self.s = s
        self.h_edge = np.diff(s)
        self.h_dual = 0.5 * (self.h_edge[1:] + self.h_edge[:-1])  # interior nodes
        self.w_node = np.concatenate([[0.5 * self.h_edge[0]], self.h_dual, [0.5 * self.h_edge[-1]]])


@dataclass
class _Coefficients:
    """Per-system parameters as (B, 1) arrays plus per-node/edge stiffness profiles."""

    a: np.ndarray
    b: np.ndarray
    shear: np.ndarray  # p φ²/(a g) on edges
    stretch: np.ndarray  # φ²/(a g) on edges
    bend: np.ndarray  # φ⁴/a on interior nodes
    Kc: np.ndarray
    angular: np.ndarray  # K∥ Kγ φ² on edges
    amplitude_mask: np.ndarray  # A0 σ_H σ_T at interior nodes
    q0: np.ndarray
    ramp_on: np.ndarray
    ramp_time: np.ndarray
    ramp_width: np.ndarray


def _coefficients(params: Sequence[Parameters], s_node: np.ndarray, s_edge: np.ndarray) -> _Coefficients:
    col = lambda name: np.array([getattr(p, name) for p in params], dtype=float)[:, None]  # noqa: E731
    a, b, g, pp = col("a"), col("b"), col("g"), col("p")
    phi_edge = np.stack([radius_profile(p.phi, s_edge) for p in params])
    phi_node = np.stack([radius_profile(p.phi, s_node[1:-1]) for p in params])
    amp = np.stack([p.A0 * mask(s_node[1:-1], p.s_head, p.s_tail, p.mask_width) for p in params])
    return _Coefficients(
        a=a,
        b=b,
        shear=pp * phi_edge**2 / (a * g),  # Eq. 3.54 with α_c = 1
        stretch=phi_edge**2 / (a * g),
        bend=phi_node**4 / a,  # Eq. 3.55
        Kc=col("Kc"),
        angular=col("Kpar") * col("Kgamma") * phi_edge**2,  # Eq. 3.61, transverse rotation
        amplitude_mask=amp,
        q0=col("q0"),
        ramp_on=col("ramp"),
        ramp_time=col("ramp_time"),
        ramp_width=col("ramp_width"),
    )


def _table(rows: dict[int, np.ndarray]) -> np.ndarray:
    """Rows of coefficients as one (6, 6) array for the compiled loop, ``table[order, j]``."""
    table = np.zeros((PREDICTOR_ORDER + 1, PREDICTOR_ORDER + 1))
    for order, row in rows.items():
        table[order, : len(row)] = row
    return table


#: BDF coefficients ``[order, j]`` and extrapolation weights ``[order, j]`` (j ≥ 1) for integrator.advance
_BDF_TABLE = _table(BDF_COEFFICIENTS)
_EXTRAPOLATION_TABLE = _table(
    {m: np.concatenate([[0.0], _extrapolation_weights(m)]) for m in range(1, PREDICTOR_ORDER + 1)}
)

#: integrator status → the failure message of a diverged point
_FAILURE_REASONS = {
    integrator.STATUS_NONFINITE: "non-finite state",
    integrator.STATUS_NOT_CONVERGED: "Newton did not converge in {max_iter} iterations (|dq| = {err:.2e})",
    integrator.STATUS_RUNAWAY_STRAIN: f"runaway strain (max |sigma| > {STRAIN_LIMIT})",
    integrator.STATUS_SINGULAR: "singular Jacobian",
}

#: A long run is advanced in segments of about this many unknown-steps (3N × steps), so that a
#: progress callback can report between segments; the call overhead per segment is ~10 µs.
SEGMENT_WORK = 3 * 129 * 2000


class _Integrator:
    """Set-up of B systems with identical numerics (N, Δt, k): mesh, coefficient profiles, start
    configuration.  Each system is then advanced by the compiled loop :func:`integrator.advance`."""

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
        self.weights = self.mesh.w_node

    def system(self, i: int) -> dict:
        """Keyword arguments of :func:`integrator.advance` that describe system ``i``: its ``rod`` (on the
        mesh) and its ``gait``."""
        co, mesh = self.co, self.mesh
        rod = Rod(
            h=mesh.h_edge,
            hd=mesh.h_dual,
            w=self.weights,
            shear=co.shear[i],
            stretch=co.stretch[i],
            bend=co.bend[i],
            angular=co.angular[i],
            b=float(co.b[i, 0]),
            Kc=float(co.Kc[i, 0]),
        )
        gait = integrator.Gait(
            s_inner=self.s_inner,
            amplitude=co.amplitude_mask[i],
            q0=float(co.q0[i, 0]),
            ramp_on=bool(co.ramp_on[i, 0] > 0),
            ramp_time=float(co.ramp_time[i, 0]),
            ramp_width=float(co.ramp_width[i, 0]),
        )
        return dict(rod=rod, gait=gait)

    def initial_angles(self) -> np.ndarray:
        """Frame angles of the start configuration: an unstretched rod, by default straight along e3
        (§0.2); ``initial_angle`` turns it, ``initial_curvature(s)`` bends it (a released, pre-bent
        rod: its stress-free shape is still straight).  Its centreline, placed with the head at
        ``initial_offset``, is built with its strains by :func:`integrator.start_configuration`."""
        angle, _, curvature = self.initial
        theta = np.full(self.N - 1, float(angle))
        if curvature is not None:
            kappa = np.asarray(curvature(self.s_node), dtype=float)
            # θ on edges = angle + ∫_0^{s_e} κ ds (trapezoid to the edge midpoints)
            nodal = cumulative_trapezoid(kappa, self.s_node)
            theta = theta + 0.5 * (nodal[1:] + nodal[:-1])
        return theta

    def run_system(self, i: int, progress=None) -> dict:
        """Advance system ``i`` over the whole run; ``progress(t_reached, T)`` is called between
        segments of about :data:`SEGMENT_WORK` unknown-steps."""
        p = self.params[i]
        n_steps = int(round(p.T / self.dt))
        every = int(round(p.dt_report / self.dt))
        system = self.system(i)
        history, out = self._start(system["rod"], n_steps // every + 1, n_steps)
        counters = np.array([1, 0, integrator.STATUS_RUNNING, -1, 0], dtype=np.int64)
        reals = np.array([UNMEASURED_CONTRACTION, np.nan])
        scheme = self._scheme(p)
        last_period = n_steps - int(round(1.0 / self.dt))
        segment = max(1, SEGMENT_WORK // (3 * self.N))
        # the run's time is that of its time steps: a call of no steps first loads the compiled code (or
        # compiles it, 17 s without a cache), a cost of the process that its first run measured (Fig 3.9)
        integrator.advance(
            1, 0, every, last_period, scheme, **system, history=history, counters=counters, reals=reals, out=out
        )
        start_wall, start_cpu = time.perf_counter(), time.process_time()
        status = integrator.STATUS_RUNNING
        for first in range(1, n_steps + 1, segment):
            last = min(n_steps, first + segment - 1)
            status = integrator.advance(
                first,
                last,
                every,
                last_period,
                scheme,
                **system,
                history=history,
                counters=counters,
                reals=reals,
                out=out,
            )
            if status != integrator.STATUS_RUNNING:
                break
            if progress is not None:
                progress(last * self.dt, p.T)
        reason = ""
        if status != integrator.STATUS_RUNNING:
            reason = _FAILURE_REASONS[status].format(max_iter=scheme.max_iter, err=reals[1])
        return dict(
            q=out.q,
            q_dot=out.qdot,
            sigma2=out.sigma2,
            sigma3=out.sigma3,
            powers=out.powers,
            alive=status == integrator.STATUS_RUNNING,
            t_fail=counters[3] * self.dt if counters[3] >= 0 else np.nan,
            reason=reason,
            newton_iters=int(counters[1]),
            n_steps=n_steps,
            every=every,
            wall_time=time.perf_counter() - start_wall,
            cpu_time=time.process_time() - start_cpu,
        )

    def _start(self, rod: Rod, n_out: int, n_steps: int) -> tuple[State, integrator.Outputs]:
        """The history (k rows, the start configuration in the first) and the outputs at t = 0 of a run."""
        N, k, n = self.N, self.k, 3 * self.N
        history = State(np.zeros((k, n)), np.zeros((k, N - 1)), np.zeros((k, N - 1)), np.zeros((k, N - 2)))
        q = history.q[0]
        q[2:-1:3] = self.initial_angles()
        frame = Frame(np.empty(N - 1), np.empty(N - 1), history.sigma2[0], history.sigma3[0], history.kappa[0])
        offset_x, offset_y = (float(c) for c in self.initial[1])
        energy = integrator.start_configuration(q, offset_x, offset_y, rod, frame)
        out = integrator.Outputs(
            q=np.empty((n_out, n)),
            qdot=np.empty((n_out, n)),
            sigma2=np.empty((n_out, N - 1)),
            sigma3=np.empty((n_out, N - 1)),
            powers=np.full((5, n_steps + 1), np.nan),
        )
        out.q[0], out.sigma2[0], out.sigma3[0] = q, history.sigma2[0], history.sigma3[0]
        out.powers[3, 0] = energy
        return history, out

    def _scheme(self, p: Parameters) -> integrator.Scheme:
        """The numerics of :func:`integrator.advance` for point ``p`` (one linearised solve per step unless
        it iterates)."""
        return integrator.Scheme(
            dt=self.dt,
            k=self.k,
            tol=p.newton_tol,
            max_iter=p.max_newton if p.iterate else 1,
            iterate=p.iterate,
            bdf=_BDF_TABLE,
            extrap=_EXTRAPOLATION_TABLE,
            predictor_order=PREDICTOR_ORDER,
            strain_limit=STRAIN_LIMIT,
            newton_refresh=NEWTON_REFRESH,
            newton_safety=NEWTON_SAFETY,
            contraction_floor=CONTRACTION_FLOOR,
        )


def _numerics_key(p: Parameters):
    return (
        p.mesh,
        p.N,
        p.dt,
        p.k,
        p.T,
        p.iterate,
        p.newton_tol,
        p.max_newton,
        p.dt_report,
        p.s_head,
        p.s_tail,
        p.mask_width,
    )


def _run_group(
    params: list[Parameters], retries: int, progress=None, indices=None, **initial
) -> list[SimulationResult | SimulationFailure]:
    integ = _Integrator(params, **initial)
    out: list[SimulationResult | SimulationFailure] = []
    for i, p in enumerate(params):
        report = None if progress is None else functools.partial(progress, indices[i] if indices else i)
        raw = integ.run_system(i, progress=report)
        if raw["alive"]:
            record = RunRecord(
                params=p,
                s=integ.s_node,
                h_dual=integ.mesh.h_dual,
                q=raw["q"],
                q_dot=raw["q_dot"],
                sigma2=raw["sigma2"],
                sigma3=raw["sigma3"],
                powers=raw["powers"],
                n_steps=raw["n_steps"],
                every=raw["every"],
                newton_per_step=raw["newton_iters"] / max(1, raw["n_steps"]),
                wall_time=raw["wall_time"],
                retries=retries,
                cpu_time=raw["cpu_time"],
            )
            out.append(SimulationResult.from_record(record))
        else:
            out.append(
                SimulationFailure(
                    p,
                    status="diverged",
                    message=raw["reason"],
                    t_reached=float(raw["t_fail"]),
                    wall_time=raw["wall_time"],
                    retries=retries,
                    cpu_time=raw["cpu_time"],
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
            cpu_time=result.scalars()["cpu_time_s"],
        )
    return result


def simulate_batch(
    params: Sequence[Parameters], max_batch: int = 64, progress=None, **initial
) -> list[SimulationResult | SimulationFailure]:
    """Simulate many parameter points; points with identical numerics are advanced together.

    Never raises for a diverged point: it comes back as a :class:`SimulationFailure`.
    If a point diverges and its ``retry`` flag is set, it is rerun with smaller time
    steps (factors :data:`RETRY_DT_FACTORS`); a success then has status ``retried``
    and records the step it used (``dt_used``) and the number of retries.
    ``initial`` (``initial_angle``, ``initial_offset``, ``initial_curvature``) changes the
    start configuration of every point (see ``_Integrator.initial_angles``).
    ``progress(index, t_reached, T)``, if given, is called while the point ``params[index]`` runs,
    about every :data:`SEGMENT_WORK` unknown-steps (every ~2000 steps at N = 129), so a long point
    can report how far it has got.
    """
    params = list(params)
    results: list = [None] * len(params)
    groups: dict = {}
    for i, p in enumerate(params):
        groups.setdefault(_numerics_key(p), []).append(i)
    for idx in groups.values():
        for start in range(0, len(idx), max_batch):
            chunk = idx[start : start + max_batch]
            group = _run_group([params[i] for i in chunk], retries=0, progress=progress, indices=chunk, **initial)
            for i, res in zip(chunk, group):
                results[i] = _check_result(res)
    for i, res in enumerate(results):
        p = params[i]
        if isinstance(res, SimulationFailure) and p.retry:
            for attempt, factor in enumerate(RETRY_DT_FACTORS, start=1):
                safer = _safer(p, factor)
                if safer is None:
                    continue
                retry = _check_result(
                    _run_group([safer], retries=attempt, progress=progress, indices=[i], **initial)[0]
                )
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
                    cpu_time=res.cpu_time + retry.cpu_time,
                )
                results[i] = res
    return results


def _safer(p: Parameters, factor: float) -> Parameters | None:
    dt = p.dt * factor
    steps = 1.0 / dt
    if abs(steps - round(steps)) > 1e-6:
        return None
    report = max(p.dt_report, dt)
    return p.replace(dt=dt, dt_report=report, iterate=True, max_newton=max(p.max_newton, 20))


#: points simulated together by :func:`simulate_scalars`: their state histories are what it holds in
#: memory (about 2 MB a point at the default numerics, T = 5)
SCALARS_CHUNK = 64


def simulate_scalars(params: Sequence[Parameters], chunk: int = SCALARS_CHUNK, **initial) -> list[dict[str, Any]]:
    """``scalars()`` (U, W, D_I, …, status, message) of every point, for analyses that need no fields.

    The points are simulated ``chunk`` at a time and only their scalars kept, so memory holds one
    chunk's histories, not all of them (6,171 resimulated points at the default numerics would hold
    ~12 GB as results).  The numbers are those of :func:`simulate_batch`: a point does not depend on
    its batch.
    """
    params = list(params)
    out: list[dict[str, Any]] = []
    for start in range(0, len(params), chunk):
        out.extend(r.scalars() for r in simulate_batch(params[start : start + chunk], **initial))
    return out


def simulate(params: Parameters, **initial) -> SimulationResult:
    """Simulate one parameter point; raise :class:`SimulationDiverged` if it fails."""
    result = simulate_batch([params], **initial)[0]
    if isinstance(result, SimulationFailure):
        raise SimulationDiverged(params, result.t_reached, result.message)
    return result
