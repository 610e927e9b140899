"""Convergence study behind the default discretisation (N, Δt, k).

For a set of (a, b) points spanning the thesis's regimes, compare U and W at candidate
discretisations with a refined reference (graded N = 513, Δt = 1/800, k = 4, iterated) and print
the relative errors.  Usage: python benchmarks/default_discretisation.py [--quick]
"""

import argparse
import time

from undulate.model.parameters import make_parameters
from undulate.model.solver import simulate_batch

POINTS = [
    (0.0338, 0.01),
    (1e-2, 1e-3),
    (1e-1, 1e-3),
    (1.0, 10**-2.5),
    (10.0, 0.01),
    (300.0, 0.01),
    (1e3, 1e-3),
    (1e4, 1e-3),
    (1e-2, 1.0),
    (1.0, 0.1),
]
REFERENCE = dict(N=513, dt=1 / 800, k=4, mesh="graded")
CANDIDATES = [
    dict(N=97, dt=0.01, k=4, mesh="uniform"),
    dict(N=129, dt=0.01, k=4, mesh="uniform"),
    dict(N=257, dt=0.01, k=4, mesh="uniform"),
    dict(N=129, dt=0.01, k=4, mesh="uniform", iterate=False),
    dict(N=65, dt=0.01, k=4, mesh="graded"),
    dict(N=97, dt=0.01, k=4, mesh="graded"),
    dict(N=129, dt=0.01, k=4, mesh="graded"),
    dict(N=97, dt=0.01, k=3, mesh="graded"),
    dict(N=97, dt=0.02, k=4, mesh="graded"),
    dict(N=97, dt=0.01, k=4, mesh="graded", iterate=False),
    dict(N=97, dt=0.005, k=3, mesh="graded"),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="only the first three (a, b) points")
    args = parser.parse_args()
    points = POINTS[:3] if args.quick else POINTS
    ref = simulate_batch([make_parameters(a=a, b=b, c0=1, lam0=1, **REFERENCE) for a, b in points])
    print(f"reference: {REFERENCE}")
    u_max = max(r.U for r in ref)
    swimming = [r.U >= 0.05 * u_max for r in ref]  # regimes I and II (U/Umax > 0.05, thesis §4.2)
    print(
        "points (a, b): reference U/Umax: "
        + ", ".join(f"({a:g}, {b:.3g}): {r.U / u_max:.3f}" for (a, b), r in zip(points, ref))
    )
    print(
        f"{'candidate':60s} {'max rel err U':>14s} {'max rel err W':>14s} {'(U/Umax>0.05)':>14s} "
        f"{'s/sim (batched)':>16s}  worst point"
    )
    for cand in CANDIDATES:
        params = [make_parameters(a=a, b=b, c0=1, lam0=1, **cand) for a, b in points]
        start = time.perf_counter()
        res = simulate_batch(params)
        per_sim = (time.perf_counter() - start) / len(params)
        errs = []
        for (a, b), r, rr in zip(points, res, ref):
            if r.status == "diverged":
                errs.append((float("inf"), float("inf"), (a, b)))
                continue
            eu = abs(r.U - rr.U) / abs(rr.U)
            ew = abs(r.W - rr.W) / abs(rr.W)
            errs.append((eu, ew, (a, b)))
        worst = max(errs, key=lambda e: max(e[0], e[1]))
        in_regime = max(max(e[0], e[1]) for e, keep in zip(errs, swimming) if keep)
        print(
            f"{str(cand):60s} {max(e[0] for e in errs):14.2e} {max(e[1] for e in errs):14.2e} {in_regime:14.2e} "
            f"{per_sim:16.3f}  {worst[2]}"
        )


if __name__ == "__main__":
    main()
