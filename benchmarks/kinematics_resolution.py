"""Are the Chapter 4 kinematics resolved at the numerics the (a, b) maps use?

Every Chapter 4–6 map is computed at the default numerics (N = 129, Δt = 0.01, k = 4; config/config.yaml)
and its wave kinematics (analysis.waves.point_kinematics) from fields stored every 0.02 periods on 65 nodes
from t = 1 (the S2 sweep's field storage).  This benchmark simulates points in every regime of the (a, b)
plane (I, IIa, IIb, III, classified as in analysis.regimes from U/U_ref, U_ref the speed at the grid's
smallest (a, b), and σA/Ā) and compares those kinematics with

* ``sampled``: the same run, fields every Δt_report = 0.01 on all 129 nodes (is the storage enough?);
* ``refined``: N = 257, fields every 0.01 on all 257 nodes (is the discretisation enough?);
* to locate a difference, ``t only`` (every 0.02 periods, all 129 nodes) and ``s only`` (every 0.01, 65 nodes).

Tolerances, fixed before running (they are what a reader of a map can resolve: the maps' contour bands
are ≥ 2 % of their ranges): 1 % relative for f, Ā, λ̄, ψ̄, u_T,max and c; 0.02 rad for φ̄ and σφ;
0.01 absolute for σA/Ā and σλ/λ̄.  Usage: python benchmarks/kinematics_resolution.py

Measured (5 points, 11 runs, 87 s): 44 of 50 comparisons within tolerance.  f, φ̄ in I/II, λ̄, σλ, ψ̄ and
u_T,max agree everywhere (≤ 0.8 %, ≤ 0.008 rad).  The exceedances are the storage on 65 nodes, not the
discretisation (N = 257 moves every quantity by as much as the 129-node fields of the same run do, and the
0.02-period sampling alone by ≤ 5e-4): Ā −1 % and c −1.1 % at IIb (300, 0.01); Ā −3.8 % / −3.1 %,
σA/Ā −0.017 / −0.024 at the two regime-III points, and φ̄ −0.014 rad (−0.028 against N = 257) at
(10^3.4, 10^-3), where the amplitude nearly vanishes near s ≈ 0.72.
"""

from __future__ import annotations

import math
import time

import numpy as np

from undulate.analysis import regimes, waves
from undulate.model.parameters import make_parameters
from undulate.model.solver import simulate_batch
from undulate.pipeline.point_contents import _select_fields  # the pipeline's own field reduction of a point file
from undulate.pipeline.sweeps import FieldSpec

#: one (a, b) per regime of Fig 4.6E: I (pass-through), IIa/IIb (low-pass, homogeneous / not), III (struggling)
POINTS = [(0.1, 1e-3), (1.0, 0.1), (300.0, 0.01), (10**3.4, 1e-3), (1e4, 1.0)]
REFERENCE_POINT = (1e-2, 1e-3)
DEFAULT = dict(N=129, dt=0.01, k=4)
REFINED = dict(N=257, dt=0.01, k=4)
FIELDS = ["kappa", "r2", "r3", "u2", "u3"]
#: the S2 sweep's storage (config/config.yaml): t >= 1, every 0.02 periods, 65 nodes
STORED = FieldSpec(variables=FIELDS, window=1.0, s_report=65, dt=0.02)
FULL = FieldSpec(variables=FIELDS, window=1.0, s_report=None, dt=None)
TIME_ONLY = FieldSpec(variables=FIELDS, window=1.0, s_report=None, dt=0.02)
SPACE_ONLY = FieldSpec(variables=FIELDS, window=1.0, s_report=65, dt=None)
#: (key, kind, tolerance): kind "rel" compares |x − x_ref| / |x_ref|, "abs" compares |x − x_ref|
CHECKS = [
    ("f", "rel", 0.01),
    ("A_mean", "rel", 0.01),
    ("sigma_A_rel", "abs", 0.01),
    ("phase_lag_mean", "abs", 0.02),
    ("phase_lag_std", "abs", 0.02),
    ("lam_mean", "rel", 0.01),
    ("sigma_lam_rel", "abs", 0.01),
    ("psi_mean", "rel", 0.01),
    ("uT_max", "rel", 0.01),
    ("c_mean", "rel", 0.01),
]


def kinematics(result, params, spec: FieldSpec) -> dict:
    ds = _select_fields(result.to_dataset(), spec)
    k = waves.point_kinematics(ds)
    k["sigma_A_rel"] = k["A_std"] / k["A_mean"] if k["A_mean"] else math.nan
    k["sigma_lam_rel"] = k["lam_std"] / k["lam_mean"] if k["lam_mean"] else math.nan
    return k


def difference(value, ref, kind) -> float:
    if not (math.isfinite(value) and math.isfinite(ref)):
        return 0.0 if math.isnan(value) and math.isnan(ref) else math.inf  # both absent agrees
    if kind == "abs":
        return abs(value - ref)
    if kind == "phase":
        return abs(math.remainder(value - ref, 2 * math.pi))
    return abs(value - ref) / abs(ref) if ref else abs(value - ref)


def main() -> int:
    ab = list(POINTS) + [REFERENCE_POINT]
    tic = time.perf_counter()
    default = simulate_batch([make_parameters(a=a, b=b, c0=1, lam0=1, **DEFAULT) for a, b in ab])
    refined = simulate_batch([make_parameters(a=a, b=b, c0=1, lam0=1, **REFINED) for a, b in ab[:-1]])
    print(f"simulated {len(ab) + len(ab) - 1} runs in {time.perf_counter() - tic:.1f} s")
    U_ref = default[-1].U
    failures = 0
    print(
        f"{'regime':6s} {'(a, b)':>16s} {'U/U_ref':>8s}  {'quantity':15s} {'default':>10s} {'sampled':>10s} "
        f"{'refined':>10s} {'d_sampled':>10s} {'d_refined':>10s} {'d_t_only':>10s} {'d_s_only':>10s} {'tol':>6s}"
    )
    for (a, b), d, r in zip(ab, default, refined):
        base = kinematics(d, d.params, STORED)
        sampled = kinematics(d, d.params, FULL)
        fine = kinematics(r, r.params, FULL)
        t_only, s_only = kinematics(d, d.params, TIME_ONLY), kinematics(d, d.params, SPACE_ONLY)
        speed = int(regimes.classify_speed(np.array([d.U / U_ref]))[0])
        name = regimes.REGIMES[speed]
        if name == "II":
            name += "a" if regimes.classify_homogeneity(np.array([sampled["sigma_A_rel"]]))[0] == 1 else "b"
        for key, kind, tol in CHECKS:
            compare = "phase" if key == "phase_lag_mean" else kind
            ds_, dr = difference(base[key], sampled[key], compare), difference(base[key], fine[key], compare)
            dt_, dss = difference(t_only[key], sampled[key], compare), difference(s_only[key], sampled[key], compare)
            ok = ds_ <= tol and dr <= tol
            failures += not ok
            print(
                f"{name:6s} {f'({a:.3g}, {b:.3g})':>16s} {d.U / U_ref:8.3f}  {key:15s} {base[key]:10.4g} "
                f"{sampled[key]:10.4g} {fine[key]:10.4g} {ds_:10.2e} {dr:10.2e} {dt_:10.2e} {dss:10.2e} {tol:6g}"
                f"{'' if ok else '  EXCEEDS'}"
            )
    print(
        f"{failures} of {len(CHECKS) * len(POINTS)} comparisons exceed their tolerance "
        "(d_t_only, d_s_only: 0.02-period or 65-node storage alone against 'sampled')"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
