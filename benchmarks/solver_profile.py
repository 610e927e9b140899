"""Where a time step of the compiled solver goes (prints numbers; not a test).

The showcase (Fig 3.5 swimmer) at the default numerics (N = 129, Δt = 0.01, k = 4, Newton, T = 5,
500 steps) is run once to get a realistic state; then each part of a time step is called
``--calls`` times from a compiled loop (so Python's call overhead is not in the numbers) on the
final state:

  combine ×5      the four BDF history parts and the predictor (undulate.model.integrator.combine)
  rebuild         r from θ and the strains (one per Newton iteration and one for the predictor)
  wave κ0         the preferred curvature at the N − 2 interior nodes (actuation.wave_value)
  assemble        residual and exact banded Jacobian (Eqs. 3.83–3.84)
  band LU + solve the pivoted banded LU and the two triangular solves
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

from undulate.model import integrator
from undulate.model.actuation import wave_value
from undulate.model.parameters import make_parameters
from undulate.model.solver import _BDF_TABLE, _Integrator


@njit(cache=False)
def _combine_loop(calls, weights, count, hist, out):
    for _ in range(calls):
        integrator.combine(weights, count, hist, out)


@njit(cache=False)
def _rebuild_loop(calls, q, s2, s3, h, w, cos_t, sin_t):
    for _ in range(calls):
        integrator.rebuild(q, s2, s3, h, w, cos_t, sin_t)


@njit(cache=False)
def _wave_loop(calls, amplitude, q0, s_inner, t, kappa0):
    for c in range(calls):
        for j in range(kappa0.shape[0]):
            kappa0[j] = wave_value(amplitude[j], q0, s_inner[j], t + 1e-9 * c, 1.0)


@njit(cache=False)
def _assemble_loop(
    calls, q, kappa0, rq, rs2, rs3, rk, alpha0, dt, h, hd, w, sh, st, be, an, b, Kc, res, ab, c, s, a2, a3, ak
):
    for _ in range(calls):
        integrator.assemble(
            q, kappa0, rq, rs2, rs3, rk, alpha0, dt, h, hd, w, sh, st, be, an, b, Kc, res, ab, True, c, s, a2, a3, ak
        )


@njit(cache=False)
def _lu_loop(calls, ab0, ab, pivots, rhs, x):
    for _ in range(calls):
        ab[:, :] = ab0
        x[:] = rhs
        integrator.band_lu(ab, pivots)
        integrator.band_solve(ab, pivots, x)


@njit(cache=False)
def _copy_loop(calls, ab0, ab, rhs, x):  # the copies _lu_loop makes, timed alone and subtracted
    for _ in range(calls):
        ab[:, :] = ab0
        x[:] = rhs


@njit(cache=False)
def _strains_loop(calls, q, h, hd, cos_t, sin_t, s2, s3, k):
    for _ in range(calls):
        integrator.strains(q, h, hd, cos_t, sin_t, s2, s3, k)


@njit(cache=False)
def _powers_loop(calls, q, kappa0, rq, rs2, rs3, rk, alpha0, dt, h, hd, w, sh, st, be, an, b, Kc, s2, s3, k, out):
    for _ in range(calls):
        integrator._powers(q, kappa0, rq, rs2, rs3, rk, alpha0, dt, h, hd, w, sh, st, be, an, b, Kc, s2, s3, k, out, 0)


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
    N, k, n = setup.N, setup.k, 3 * setup.N
    q = run["q"][-1].copy()
    cos_t, sin_t = np.empty(N - 1), np.empty(N - 1)
    s2, s3, kap = np.empty(N - 1), np.empty(N - 1), np.empty(N - 2)
    integrator.state_strains(q, sys["h"], sys["hd"], cos_t, sin_t, s2, s3, kap)
    alpha0 = float(_BDF_TABLE[k, 0])
    hist_q = np.stack([run["q"][-1 - j] for j in range(k)])
    rate_q, rate_s2, rate_s3, rate_k = np.empty(n), np.empty(N - 1), np.empty(N - 1), np.empty(N - 2)
    integrator.combine(_BDF_TABLE[k], k, hist_q, rate_q)
    rate_s2[:] = -alpha0 * s2
    rate_s3[:] = -alpha0 * s3
    rate_k[:] = -alpha0 * kap
    kappa0 = np.empty(N - 2)
    res, ab = np.empty(n), np.zeros((n, integrator.BAND_ROWS))
    common = (
        sys["h"],
        sys["hd"],
        sys["w"],
        sys["shear"],
        sys["stretch"],
        sys["bend"],
        sys["angular"],
        sys["b"],
        sys["Kc"],
    )
    assemble_args = (q, kappa0, rate_q, rate_s2, rate_s3, rate_k, alpha0, params.dt, *common, res, ab)
    integrator.assemble(*assemble_args, True, cos_t, sin_t, s2, s3, kap)
    ab0, rhs = ab.copy(), res.copy()
    pivots, x, work = np.empty(n, dtype=np.int64), np.empty(n), np.empty_like(ab)

    # the same system for LAPACK: the general band storage dgbsv wants, ab_lapack[KL + KU + i − j, j]
    KL, KU = integrator.KL, integrator.KU
    full = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - KU), min(n, j + KL + 1)):
            full[i, j] = ab0[j, integrator.KV + i - j]
    band = np.zeros((2 * KL + KU + 1, n))
    for j in range(n):
        for i in range(max(0, j - KU), min(n, j + KL + 1)):
            band[KL + KU + i - j, j] = full[i, j]

    def lapack_calls(calls):
        for _ in range(calls):
            lapack.dgbsv(KL, KU, band, rhs)

    mine = x.copy()
    integrator.band_lu(work := ab0.copy(), pivots)
    mine[:] = rhs
    integrator.band_solve(work, pivots, mine)
    theirs = lapack.dgbsv(KL, KU, band, rhs)[2]

    parts = {
        "combine (one of 5)": _median_us(
            lambda c: _combine_loop(c, _BDF_TABLE[k], k, hist_q, rate_q.copy()), args.calls, args.repeats
        ),
        "rebuild": _median_us(
            lambda c: _rebuild_loop(c, q.copy(), s2, s3, sys["h"], sys["w"], cos_t.copy(), sin_t.copy()),
            args.calls,
            args.repeats,
        ),
        "wave κ0": _median_us(
            lambda c: _wave_loop(c, sys["amplitude"], sys["q0"], sys["s_inner"], 4.5, kappa0.copy()),
            args.calls,
            args.repeats,
        ),
        "assemble": _median_us(
            lambda c: _assemble_loop(c, *assemble_args, cos_t, sin_t, s2.copy(), s3.copy(), kap.copy()),
            args.calls,
            args.repeats,
        ),
        "band LU + solve": _median_us(lambda c: _lu_loop(c, ab0, work, pivots, rhs, x), args.calls, args.repeats)
        - _median_us(lambda c: _copy_loop(c, ab0, work, rhs, x), args.calls, args.repeats),
        "strains": _median_us(
            lambda c: _strains_loop(c, q, sys["h"], sys["hd"], cos_t, sin_t, s2.copy(), s3.copy(), kap.copy()),
            args.calls,
            args.repeats,
        ),
        "powers": _median_us(
            lambda c: _powers_loop(
                c,
                q,
                kappa0,
                rate_q,
                rate_s2,
                rate_s3,
                rate_k,
                alpha0,
                params.dt,
                *common,
                s2,
                s3,
                kap,
                np.empty((5, 1)),
            ),
            args.calls,
            args.repeats,
        ),
    }
    lapack_us = _median_us(lapack_calls, args.calls, args.repeats)
    per_newton = parts["assemble"] + parts["band LU + solve"] + parts["rebuild"]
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
