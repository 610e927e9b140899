"""Where the COT* minimum of Fig 4.8F lies on the bottom row of the (a, b) plane, and how deep it is.

§4.3 reads "our model predicts that the swimmer's COT is minimal at the bottom right corner of the contour
plot"; the headline row counts the grid cells between our minimum and that corner.  On sweep ``S2``
(a = 10^[-2:0.1:4], b = 10^[-3:0.1:0], the thesis's grid, §3.5.2) the minimum lies on the bottom row
b = 10^-3, so this script runs that row for a ≥ 10^2.5 at λ0 = 1, c0 = 1 and prints, per discretisation,
COT*(a)/min COT* on the row, where the minimum sits, how far the corner a = 10^4 lies above it, and the a-range
within 1 % and 5 % of it.  Discretisations: the sweeps' default (config/config.yaml), a refined one (the
reference of benchmarks/default_discretisation.py) and the thesis's own (§3.5.2: N = 750, Δt = 1e-3, k = 3,
no Picard iteration).

Usage: python benchmarks/s2_cot_minimum.py      (16 points × 3 discretisations, about 1 CPU-minute)
"""

import numpy as np

from undulate.model.parameters import make_parameters
from undulate.model.solver import simulate_batch

LOG_A = np.round(np.arange(2.5, 4.0001, 0.1), 1)
B_ROW = 1e-3
DISCRETISATIONS = {
    "default (N = 129, dt = 1e-2, k = 4)": {},
    "refined (N = 513, dt = 1/800, k = 4, graded)": {"N": 513, "dt": 1 / 800, "k": 4, "mesh": "graded"},
    "thesis (N = 750, dt = 1e-3, k = 3, no Picard)": {"N": 750, "dt": 1e-3, "k": 3, "iterate": False},
}


def row_cot(numerics: dict) -> np.ndarray:
    params = [make_parameters(a=10**la, b=B_ROW, lam0=1.0, c0=1.0, **numerics) for la in LOG_A]
    results = simulate_batch(params)
    return np.array([r.W / r.U if r.status in ("ok", "retried") else np.nan for r in results])


def main():
    print("log10 a:", " ".join(f"{la:6.1f}" for la in LOG_A))
    for name, numerics in DISCRETISATIONS.items():
        cot = row_cot(numerics)
        rel = cot / np.nanmin(cot)
        i = int(np.nanargmin(cot))
        within = {tol: LOG_A[rel <= 1 + tol] for tol in (0.01, 0.05)}
        print(f"{name}\n  COT/COT_min: " + " ".join(f"{v:6.4f}" for v in rel))
        print(
            f"  minimum at a = 10^{LOG_A[i]:.1f} (COT* = {cot[i]:.5g}); corner a = 10^4 is {rel[-1] - 1:.2%} above; "
            f"a = 10^3 is {rel[LOG_A == 3.0][0] - 1:.2%} above; within 1 %: 10^[{within[0.01].min():.1f}, "
            f"{within[0.01].max():.1f}], within 5 %: 10^[{within[0.05].min():.1f}, {within[0.05].max():.1f}]"
        )


if __name__ == "__main__":
    main()
