"""f_max of C. elegans in water as a function of the damping time ξ (docs/CHOICES.md E45).

The thesis reads f_max = 11 Hz off Fig 6.2B (§6.2) while it adopts ξ = 0.005 s (§6.1, Tab 6.1).  This
script runs the water frequency line of sweep ``S6_diag`` (config/config.yaml: preset c_elegans, λ0 =
1.457, A0 = 2.945, f = f_c x with f_c = 1.7125 Hz, the default numerics) for several ξ, on a log grid of x
around the peak, and prints the frequency of maximum physical speed U* f, refined by a cubic spline in
log f (the refinement of ``undulate.analysis.optima``), and b = ξ f_max at the peak.

Usage: python benchmarks/water_f_max_xi.py [xi,xi,...]   (default 0.005,0.01,0.0125,0.015,0.0154,0.0175,0.0185)
About 2 s per run on one core; the default is 7 ξ × 25 frequencies.
"""

import copy
import sys

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar

from undulate.model.solver import simulate_batch
from undulate.pipeline.cache import load_config
from undulate.pipeline.sweeps import expand_sweep

F_C = 1.7125  # Hz, the S6_diag pairing f = F_C x (Fang-Yen fit at µ0, Fig 6.1)
X = np.logspace(0.5, 1.5, 25)  # f/f_c from 3.2 to 32: brackets the peak for ξ in [0.005, 0.02] s


def f_max(xi: float, config: dict) -> tuple[float, float]:
    """(f_max [Hz], U*(f_max) f_max [L0/s]) on the water line at damping time ``xi`` (s)."""
    cfg = copy.deepcopy(config)
    spec = cfg["sweeps"]["S6_diag"]
    spec["fixed"] = {"xi": xi}
    spec["axes"] = [
        {
            "name": "x",
            "param": None,
            "values": X.tolist(),
            "paired": {"f": F_C},
            "units": "1",
            "long_name": "frequency relative to f_c",
        }
    ]
    points = list(expand_sweep(cfg, "S6_diag").points)
    results = simulate_batch([p.params for p in points])
    x = np.array([p.coords["x"] for p in points])
    speed = np.array([r.U * xx * F_C if r.status in ("ok", "retried") else np.nan for r, xx in zip(results, x)])
    order = np.argsort(x)
    lf, v = np.log10(x[order]), speed[order]
    ok = np.isfinite(v)
    lf, v = lf[ok], v[ok]
    k = int(np.argmax(v))
    if k in (0, len(v) - 1):
        return float("nan"), float(v[k])  # the peak is outside the scanned line
    spline = CubicSpline(lf, v)
    res = minimize_scalar(lambda t: -float(spline(t)), bounds=(lf[k - 1], lf[k + 1]), method="bounded")
    return float(10**res.x * F_C), float(-res.fun)


def main():
    xis = (
        [float(v) for v in sys.argv[1].split(",")]
        if len(sys.argv) > 1
        else [0.005, 0.01, 0.0125, 0.015, 0.0154, 0.0175, 0.0185]
    )
    config = load_config(["config/config.yaml"])
    print(f"{'xi [s]':>8} {'f_max [Hz]':>11} {'b = xi f_max':>13}")
    for xi in xis:
        fm, _ = f_max(xi, config)
        print(f"{xi:8.4g} {fm:11.2f} {xi * fm:13.4f}", flush=True)


if __name__ == "__main__":
    main()
