"""How flat the COT_opt/COT_max lines of Fig 5.7F are across viscosity, and what sets their spread.

§5.3.2 calls the lines "approximately horizontal"; the headline row tests the largest spread over µ (any
level) against 0.1.  This script simulates the scalars of sweep ``S5`` (config/config.yaml, 6720 points,
about 2 min on one core at the default numerics, no fields) and prints, per viscosity, COT_opt/COT_max at
each speed level with the fastest waveform (``undulate.analysis.optima.shape_optima``), the spread per level,
the spread without the two highest viscosities, and the spread when the fastest waveform at 10^4 µ0 is
replaced by the thesis's (λ0, c0) = (1.04, 1.75) as the normalisation.

``--caption`` uses the frequency adaptation of the Fig 5.4 caption, (a0, b0) = (0.5, 0.02), θ = 2, instead
of the code's (0.1, 0.02), θ = 2.5 (docs/CHOICES.md E26).

Usage: python benchmarks/s5_cot_flatness.py [--caption]
"""

import argparse

import numpy as np
import xarray as xr

from undulate.analysis import optima
from undulate.model.solver import simulate_scalars
from undulate.pipeline.cache import load_config
from undulate.pipeline.sweeps import expand_sweep

THESIS_FASTEST_HIGH_MU = (1.04, 1.75)  # (λ0,max, c0,max) at 10^4 µ0, §5.3.2
CAPTION_ADAPTATION = {"a0": 0.5, "b0": 0.02, "theta": 2.0, "alpha": 3.0, "f_min": 0.1}


def s5_scalars(config: dict) -> xr.Dataset:
    """U and W of every S5 point over (mu_rel, lam0, c0); failed points NaN."""
    points = list(expand_sweep(config, "S5").points)
    scalars = simulate_scalars([p.params for p in points])
    axes = {name: sorted({p.coords[name] for p in points}) for name in ("mu_rel", "lam0", "c0")}
    shape = tuple(len(v) for v in axes.values())
    U, W = np.full(shape, np.nan), np.full(shape, np.nan)
    for p, s in zip(points, scalars):
        index = tuple(axes[name].index(p.coords[name]) for name in axes)
        if s["status"] in ("ok", "retried"):
            U[index], W[index] = s["U"], s["W"]
    dims = tuple(axes)
    return xr.Dataset({"U": (dims, U), "W": (dims, W)}, coords=axes)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--caption", action="store_true", help="the Fig 5.4 caption's frequency adaptation")
    args = parser.parse_args()
    config = load_config(["config/config.yaml"])
    if args.caption:
        config["sweeps"]["S5"]["derived"] = [{"rule": "frequency_adaptation", "args": CAPTION_ADAPTATION}]
    ds = s5_scalars(config)
    out = optima.track_optimal_branch(optima.shape_optima(ds, "lam0", "c0"), "mu_rel")
    rel = out["opt_COT_rel"].transpose("mu_rel", "level").values
    np.set_printoptions(precision=3, suppress=True, linewidth=160)
    print("levels", out["level"].values)
    for i, mu in enumerate(out["mu_rel"].values):
        edge = str(out["fastest_grid_edge"].values[i]) or "interior"
        print(
            f"µ/µ0 = {mu:8.1f}: {rel[i]}  fastest ({float(out['fastest_lam0'][i]):.3f}, "
            f"{float(out['fastest_c0'][i]):.3f}) {edge}"
        )
    print("spread over µ            ", rel.max(0) - rel.min(0))
    print("spread without the top 2 ", rel[:-2].max(0) - rel[:-2].min(0))
    print("branch switches per level", out["opt_switch"].transpose("mu_rel", "level").values.sum(0))

    # the thesis's fastest waveform at 10^4 µ0 as the normalisation of that viscosity
    top = ds.isel(mu_rel=-1).transpose("lam0", "c0")
    surface = optima.ShapeSurface(top["lam0"].values, top["c0"].values, {"U": top["U"].values, "W": top["W"].values})
    U_ref, W_ref = (float(surface(name, *THESIS_FASTEST_HIGH_MU)) for name in ("U", "W"))
    print(
        f"10^4 µ0: the thesis's fastest {THESIS_FASTEST_HIGH_MU} swims at U/Umax = "
        f"{U_ref / float(out['fastest_U'][-1]):.4f} with W/Wmax = {W_ref / float(out['fastest_W'][-1]):.3f}"
    )
    levels = out["level"].values
    ref = np.array([surface.optimal_on_level(lv, U_ref)["W"] / (lv * W_ref) for lv in levels])
    print("spread with it           ", np.maximum(rel[:-1].max(0), ref) - np.minimum(rel[:-1].min(0), ref))


if __name__ == "__main__":
    main()
