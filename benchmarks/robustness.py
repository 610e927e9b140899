"""Robustness scan of the default discretisation over the thesis's parameter ranges.

Runs every combination of a ∈ 10^{-2, -1, 0, 1, 2, 3, 4}, b ∈ 10^{-3, -2, -1, 0} and waveform
(λ0, c0) ∈ {(1, 1), (0.5, 0.4), (0.5, 2.0), (2.0, 0.4), (2.0, 2.0)} (A0 up to 25) at the default
numerics and prints how many points succeeded first time, needed a retry, or failed, with the
worst energy-balance error.  Usage: python benchmarks/robustness.py
"""

import itertools
import time

from undulate.model.parameters import make_parameters
from undulate.model.solver import simulate_batch

A = [1e-2, 1e-1, 1.0, 10.0, 100.0, 1e3, 1e4]
B = [1e-3, 1e-2, 1e-1, 1.0]
SHAPES = [(1.0, 1.0), (0.5, 0.4), (0.5, 2.0), (2.0, 0.4), (2.0, 2.0)]


def main():
    points = list(itertools.product(A, B, SHAPES))
    params = [make_parameters(a=a, b=b, lam0=lam, c0=c) for a, b, (lam, c) in points]
    start = time.perf_counter()
    results = simulate_batch(params)
    elapsed = time.perf_counter() - start
    counts = {}
    for (a, b, shape), r in zip(points, results):
        counts[r.status] = counts.get(r.status, 0) + 1
        if r.status != "ok":
            print(f"a={a:g} b={b:g} (lam0, c0)={shape}: {r.status}: {r.message}")
    worst = max((r.scalars()["energy_balance_error"] for r in results if r.status != "diverged"), default=float("nan"))
    print(
        f"{len(points)} points in {elapsed:.1f} s ({elapsed / len(points):.3f} s each): {counts}; "
        f"worst energy-balance error {worst:.2e}"
    )


if __name__ == "__main__":
    main()
