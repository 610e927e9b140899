"""Where a time step of the compiled solver goes (prints numbers; not a test).

The showcase (Fig 3.5 swimmer) at the default numerics (N = 129, Δt = 0.01, k = 4, Newton, T = 5,
500 steps) is run once to get a realistic state; then each part of a time step is called
``--calls`` times from a compiled loop (so Python's call overhead is not in the numbers) on the
final state:

  combine ×5      the four BDF history parts and the predictor (undulate.model.integrator.combine)
  rebuild         the predictor's frame (cos θ, sin θ) and r from θ and the strains (rod.rebuild)
  Newton frame    the same after a Newton update: the frame rotated by δθ (rod.rotate_frame), r rebuilt
  wave κ0         the preferred curvature at the N − 2 interior nodes (integrator.target_curvature)
  assemble        residual and exact banded Jacobian (Eqs. 3.83–3.84)
  band LU + solve the pivoted banded LU with the forward elimination, and the back substitution
  LAPACK dgbsv    the same solve through scipy.linalg.lapack from Python (what a call costs there)
  strains         σ̄2, σ̄3, κ of the accepted state
  powers          the energy rates (Eqs. 3.69–3.72), evaluated only in the last period and at outputs

It prints µs per call, the cost per time step they add up to with the measured Newton solves per
step, the measured whole-run time per step, and what is left unexplained (the step's own loops:
history shift, update, checks).  Every figure is the median of --repeats.

Usage: python benchmarks/solver_profile.py [--calls 2000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from numba import njit
from scipy.linalg import lapack

from undulate.model import banded, energy_rates, integrator, rod
from undulate.model.parameters import make_parameters
from undulate.model.solver import _BDF_TABLE, _Integrator


@njit(cache=False)
def _combine_loop(calls, weights, count, hist, out):  # the ring's newest state in row 0
    for _ in range(calls):
        integrator.combine(weights, count, hist, 0, out)


@njit(cache=False)
def _rebuild_loop(calls, q, s2, s3, h, w, cos_t, sin_t):
    x, y = np.empty(w.shape[0]), np.empty(w.shape[0])
    for _ in range(calls):
        rod.rebuild(q, s2, s3, h, w, cos_t, sin_t, x, y)


@njit(cache=False)
def _newton_frame_loop(calls, q, delta, s2, s3, h, w, cos_t, sin_t):
    x, y = np.empty(w.shape[0]), np.empty(w.shape[0])
    for _ in range(calls):
        if not rod.rotate_frame(delta, cos_t, sin_t):
            rod.frame_trig(q, cos_t, sin_t)
        rod.centreline(q, s2, s3, h, w, cos_t, sin_t, x, y)


@njit(cache=False)
def _wave_loop(calls, gait, t, sin_space, cos_space, kappa0):
    for c in range(calls):
        integrator.target_curvature(gait, t + 1e-9 * c, sin_space, cos_space, kappa0)


@njit(cache=False)
def _assemble_loop(calls, q, kappa0, past, alpha0, dt, system, frame, work, res, ab):
    for _ in range(calls):
        integrator.assemble(q, kappa0, past, alpha0, dt, system, frame, work, res, ab, True)


@njit(cache=False)
def _lu_loop(calls, ab0, ab, pivots, inv_pivots, rhs, x):
    for _ in range(calls):
        ab[:, :] = ab0
        x[:] = rhs
        banded.factor_and_solve(ab, pivots, inv_pivots, x)


@njit(cache=False)
def _copy_loop(calls, ab0, ab, rhs, x):  # the copies _lu_loop makes, timed alone and subtracted
    for _ in range(calls):
        ab[:, :] = ab0
        x[:] = rhs


@njit(cache=False)
def _strains_loop(calls, q, system, frame):
    for _ in range(calls):
        rod.strains(q, system, frame)


@njit(cache=False)
def _powers_loop(calls, q, kappa0, past, alpha0, dt, system, frame, drag, out):
    for _ in range(calls):
        energy_rates.powers(q, kappa0, past, alpha0, dt, system, frame, drag, out, 0)


def _median_us(fn, calls: int, repeats: int) -> float:
    fn(1)  # compile
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn(calls)
        times.append((time.perf_counter() - start) / calls * 1e6)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    params = make_parameters("showcase")
    setup = _Integrator([params])
    run = setup.run_system(0)  # also compiles advance (or loads it from the cache)
    runs = [setup.run_system(0) for _ in range(args.repeats)]
    n_steps = runs[0]["n_steps"]
    per_step_run = statistics.median(r["cpu_time"] for r in runs) / n_steps * 1e6
    newton_per_step = run["newton_iters"] / n_steps
    last_share = (n_steps - (n_steps - int(round(1.0 / params.dt)))) / n_steps
    out_share = 1.0 / int(round(params.dt_report / params.dt))
    powers_share = min(1.0, last_share + out_share)

    sys = setup.system(0)
    rod_, gait = sys["rod"], sys["gait"]
    N, k, n = setup.N, setup.k, 3 * setup.N
    q = run["q"][-1].copy()
    frame = rod.Frame(np.empty(N - 1), np.empty(N - 1), np.empty(N - 1), np.empty(N - 1), np.empty(N - 2))
    rod.state_strains(q, rod_, frame)
    cos_t, sin_t, s2, s3, kap = frame.cos_t, frame.sin_t, frame.sigma2, frame.sigma3, frame.kappa
    alpha0 = float(_BDF_TABLE[k, 0])
    hist_q = np.stack([run["q"][-1 - j] for j in range(k)])
    past = rod.State(np.empty(n), -alpha0 * s2, -alpha0 * s3, -alpha0 * kap)
    integrator.combine(_BDF_TABLE[k], k, hist_q, 0, past.q)
    kappa0 = np.empty(N - 2)
    sin_space, cos_space = integrator.space_phases(gait)
    integrator.target_curvature(gait, 4.5, sin_space, cos_space, kappa0)  # a finite κ0 (np.empty could hold NaN)
    res, ab = np.empty(n), np.zeros((n, banded.BAND_ROWS))
    work = integrator.assembly_work(N)
    integrator.assemble(q, kappa0, past, alpha0, params.dt, rod_, frame, work, res, ab, True)
    ab0, rhs = ab.copy(), res.copy()
    pivots, x, lu = np.empty(n, dtype=np.int64), np.empty(n), np.empty_like(ab)

    # the same system for LAPACK: the general band storage dgbsv wants, ab_lapack[KL + KU + i − j, j]
    KL, KU = banded.KL, banded.KU
    full = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - KU), min(n, j + KL + 1)):
            full[i, j] = ab0[j, banded.KV + i - j]
    band = np.zeros((2 * KL + KU + 1, n))
    for j in range(n):
        for i in range(max(0, j - KU), min(n, j + KL + 1)):
            band[KL + KU + i - j, j] = full[i, j]

    def lapack_calls(calls):
        for _ in range(calls):
            lapack.dgbsv(KL, KU, band, rhs)

    mine = x.copy()
    lu = ab0.copy()
    mine[:] = rhs
    banded.factor_and_solve(lu, pivots, np.empty(n), mine)
    theirs = lapack.dgbsv(KL, KU, band, rhs)[2]

    parts = {
        "combine (one of 5)": _median_us(
            lambda c: _combine_loop(c, _BDF_TABLE[k], k, hist_q, past.q.copy()), args.calls, args.repeats
        ),
        "rebuild": _median_us(
            lambda c: _rebuild_loop(c, q.copy(), s2, s3, rod_.h, rod_.w, cos_t.copy(), sin_t.copy()),
            args.calls,
            args.repeats,
        ),
        "Newton frame": _median_us(
            # a Newton update of the size a converged step makes (|δθ| ~ 1e-6): the frame rotated, r rebuilt
            lambda c: _newton_frame_loop(
                c, q.copy(), np.full(n, 1e-6), s2, s3, rod_.h, rod_.w, cos_t.copy(), sin_t.copy()
            ),
            args.calls,
            args.repeats,
        ),
        "wave κ0": _median_us(
            lambda c: _wave_loop(c, gait, 4.5, sin_space, cos_space, kappa0.copy()),
            args.calls,
            args.repeats,
        ),
        "assemble": _median_us(
            lambda c: _assemble_loop(
                c,
                q,
                kappa0,
                past,
                alpha0,
                params.dt,
                rod_,
                rod.Frame(cos_t, sin_t, s2.copy(), s3.copy(), kap.copy()),
                work,
                res,
                ab,
            ),
            args.calls,
            args.repeats,
        ),
        "band LU + solve": _median_us(
            lambda c: _lu_loop(c, ab0, lu, pivots, np.empty(n), rhs, x), args.calls, args.repeats
        )
        - _median_us(lambda c: _copy_loop(c, ab0, lu, rhs, x), args.calls, args.repeats),
        "strains": _median_us(
            lambda c: _strains_loop(c, q, rod_, rod.Frame(cos_t, sin_t, s2.copy(), s3.copy(), kap.copy())),
            args.calls,
            args.repeats,
        ),
        "powers": _median_us(
            lambda c: _powers_loop(c, q, kappa0, past, alpha0, params.dt, rod_, frame, work.drag, np.empty((5, 1))),
            args.calls,
            args.repeats,
        ),
    }
    lapack_us = _median_us(lapack_calls, args.calls, args.repeats)
    per_newton = parts["assemble"] + parts["band LU + solve"] + parts["Newton frame"]
    per_step = 5 * parts["combine (one of 5)"] + parts["rebuild"] + parts["wave κ0"] + newton_per_step * per_newton
    per_step += parts["strains"] + powers_share * parts["powers"]

    print(
        f"showcase, default numerics: N = {N}, dt = {params.dt}, k = {k}, Newton tol {params.newton_tol:g}, {n_steps} steps"
    )
    print(
        f"{n} unknowns, band KL = KU = {KL}; Newton solves per step {newton_per_step:.3f}; energy rates on {powers_share:.0%} of steps"
    )
    print(f"median of {args.repeats} x {args.calls} calls in a compiled loop")
    for name, us in parts.items():
        print(f"  {name:22s} {us:8.2f} us")
    print(
        f"  {'LAPACK dgbsv (Python)':22s} {lapack_us:8.2f} us   (compiled LU + solve: {lapack_us / parts['band LU + solve']:.1f}x faster; "
        f"max |difference| of the solutions {np.max(np.abs(mine - theirs)):.1e})"
    )
    print(f"parts per step:   {per_step:8.2f} us  (a Newton iteration {per_newton:.2f} us)")
    print(
        f"whole run / step: {per_step_run:8.2f} us  (CPU, median of {args.repeats} runs: {per_step_run * n_steps / 1e3:.1f} ms per run)"
    )
    print(
        f"unexplained:      {per_step_run - per_step:8.2f} us per step (history shift, Newton update, checks, outputs)"
    )


if __name__ == "__main__":
    main()
