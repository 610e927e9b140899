"""The most cost-effective waveform of C. elegans in water (Fig A.2) and how flat its COT valley is (docs/CHOICES.md E33).

The Fig A.2 caption prints λ0,min = 1.61, A0,min = 3.8 at BMR = 0.5 W_c; the S7 grid gives λ0,min ≈ 1.553.  This
script runs the points of sweep ``S7`` (config/config.yaml: preset c_elegans at µ0 and f_c) directly, without
the shape grid's spline:

* ``W_c`` at the characteristic waveform (λ_c, A_c) of the Fang-Yen fits, so that BMR = 0.5 W_c;
* a line of constant A0 = 3.78 through our minimum and the caption's (1.61, 3.8), printing COT/COT_min − 1;
* with ``--grid``, a 17 × 14 grid around the minimum (λ0 step 0.025, c0 step 0.02) whose bicubic spline
  gives the refined minimiser.

``--numerics thesis`` runs the thesis's own discretisation (§3.5.2: N = 750, Δt = 1e-3, k = 3, no Picard
iteration) instead of the default one (about 0.8 s a run instead of 25 ms).

Usage: python benchmarks/a2_cheapest_valley.py [--grid] [--numerics default|thesis]
"""

import argparse
import copy

import numpy as np
from scipy.interpolate import RectBivariateSpline

from undulate.model.solver import simulate_batch
from undulate.pipeline.cache import load_config
from undulate.pipeline.sweeps import expand_sweep

#: the characteristic water waveform of the Fang-Yen fits (results/analysis/fang_yen_fits.nc)
LAM_C, A_C = 1.4568885457854373, 2.944639326982388
BETA = 0.5  # BMR/W_c of the Fig A.2 caption
THESIS = (1.61, 3.8)  # (λ0,min, A0,min) of the caption
LINE_A0 = 3.78  # the A0 of our valley floor
LINE_LAM0 = (1.45, 1.50, 1.553, 1.61, 1.65, 1.70)
THESIS_NUMERICS = {"N": 750, "dt": 1.0e-3, "k": 3, "iterate": False}


def run(config: dict, shapes: list[dict], numerics: dict) -> list[tuple[float, float]]:
    """(U*, W*) of the S7 swimmer at each shape ({"lam0": …, "A0" or "c0": …})."""
    cfg = copy.deepcopy(config)
    spec = cfg["sweeps"]["S7"]
    points = []
    for shape in shapes:
        spec["fixed"] = {**numerics, **shape}
        spec["axes"] = [{"name": "T", "values": [5.0]}]
        points += list(expand_sweep(cfg, "S7").points)
    results = simulate_batch([p.params for p in points])
    return [(r.U, r.W) for r in results]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", action="store_true", help="also the 17 x 14 grid around the minimum")
    parser.add_argument("--numerics", choices=("default", "thesis"), default="default")
    args = parser.parse_args()
    config = load_config(["config/config.yaml"])
    numerics = THESIS_NUMERICS if args.numerics == "thesis" else {}

    ((_, W_c),) = run(config, [{"lam0": LAM_C, "A0": A_C}], numerics)
    bmr = BETA * W_c
    print(f"W_c = {W_c:.4f} at (λ_c, A_c) = ({LAM_C:.4f}, {A_C:.4f}); BMR = {bmr:.4f}")

    line = [{"lam0": lam, "A0": LINE_A0} for lam in LINE_LAM0] + [{"lam0": THESIS[0], "A0": THESIS[1]}]
    values = run(config, line, numerics)
    cot = [(W + bmr) / U for U, W in values]
    best = min(cot)
    for shape, (U, W), c in zip(line, values, cot):
        print(
            f"λ0 = {shape['lam0']:.3f}, A0 = {shape['A0']:.2f}: U = {U:.6f}, W = {W:.4f}, COT/min − 1 = {c / best - 1:.2e}"
        )

    if args.grid:
        lams = np.round(np.arange(1.40, 1.801, 0.025), 4)
        cs = np.round(np.arange(0.82, 1.081, 0.02), 4)
        grid = np.array(run(config, [{"lam0": lam, "c0": c} for lam in lams for c in cs], numerics))
        U, W = grid[:, 0].reshape(len(lams), len(cs)), grid[:, 1].reshape(len(lams), len(cs))
        fl, fc = np.linspace(lams[0], lams[-1], 801), np.linspace(cs[0], cs[-1], 801)
        C = (RectBivariateSpline(lams, cs, W)(fl, fc) + bmr) / RectBivariateSpline(lams, cs, U)(fl, fc)
        i, j = np.unravel_index(np.argmin(C), C.shape)
        print(f"refined minimum: λ0 = {fl[i]:.4f}, c0 = {fc[j]:.4f}, A0 = {2 * np.pi * fc[j] / fl[i]:.4f}")


if __name__ == "__main__":
    main()
