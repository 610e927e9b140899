"""Where the curvature wave reverses at a > 10^3 on the (a, b) plane, and how much of Fig 4.6C's white area each
wavelength criterion leaves white.

The caption of Fig 4.6C reads "For a > 10^3, the curvature wave's propagation speed becomes negative in the
posterior part of the body, and no meaningful undulation wavelength can be determined (white area)"; §4.2
introduces the cutoff s_θ = 0.7 so that the anterior λ̄ exists despite that posterior reversal.  The headline
row counts the a > 10^3 points of sweep ``S2`` without λ̄ (band [0.9, 1]).  This script simulates those points
(config/config.yaml: a = 10^[3.1:0.1:4] × b = 10^[-3:0.1:0], 310 runs, the sweep's stored fields at the default
numerics, float32 as stored), runs the wave kinematics with the maps' cutoff s_cut = 0.5 (the code's), the
text's 0.7 and the whole window 0.9 (any reversal in s ∈ [0.1, 0.9] leaves λ̄ undefined), and prints the
fraction without λ̄ per b-decade and where the reversals sit.

Usage: python benchmarks/s2_wave_reversal.py      (about 35 CPU-seconds)
"""

import re

import numpy as np

from undulate.analysis import waves
from undulate.model.solver import simulate_batch
from undulate.pipeline.cache import load_config
from undulate.pipeline.point_contents import _select_fields
from undulate.pipeline.sweeps import expand_sweep

CUTS = (0.5, 0.7, 0.9)
A_ABOVE = 1e3


def stored_fields(result, spec):
    """The fields of one run as the sweep stores them (window, sampling, s-resampling, float32)."""
    full = result.to_dataset(fields=True)
    ds = _select_fields(full, spec)
    ds.attrs.update(full.attrs)
    for name, var in ds.data_vars.items():
        if var.ndim == 2:
            ds[name] = var.astype(spec.dtype).astype(float)
    return ds


def main():
    sweep = expand_sweep(load_config(["config/config.yaml"]), "S2")
    points = [p for p in sweep.points if p.coords["a"] > A_ABOVE * (1 + 1e-9)]
    b = np.array([p.coords["b"] for p in points])
    missing = {cut: [] for cut in CUTS}
    reversal = []
    for start in range(0, len(points), 32):
        batch = points[start : start + 32]
        for result in simulate_batch([p.params for p in batch]):
            ds = stored_fields(result, sweep.fields)
            for cut in CUTS:
                kin = waves.point_kinematics(ds, s_cut=cut)
                missing[cut].append(kin["lam_mean"] is None or not np.isfinite(kin["lam_mean"]))
                if cut == CUTS[-1]:
                    found = re.search(r"reverses sign at s ≈ ([0-9.]+)", str((kin.get("notes") or {}).get("lam_mean")))
                    reversal.append(float(found.group(1)) if found else np.nan)
    decades = ((-3, -2), (-2, -1), (-1, 0))
    print(f"{len(points)} points with a > 10^3; fraction without λ̄ (all, then per b-decade {decades}):")
    for cut in CUTS:
        m = np.array(missing[cut])
        per = [
            m[(np.log10(b) >= lo - 1e-9) & (np.log10(b) < hi - 1e-9 if hi < 0 else True)].mean() for lo, hi in decades
        ]
        print(f"  s_cut = {cut}: {m.mean():.3f}  " + "  ".join(f"{v:.2f}" for v in per))
    rev = np.array(reversal)
    for name, part in (("b < 10^-1", b < 0.1 * (1 - 1e-9)), ("b ≥ 10^-1", b >= 0.1 * (1 - 1e-9))):
        found = rev[part][np.isfinite(rev[part])]
        print(
            f"{name}: a reversal inside s ∈ [0.1, 0.9] at {found.size} of {int(part.sum())} points"
            + (f" (s from {found.min():.2f} to {found.max():.2f}, median {np.median(found):.2f})" if found.size else "")
        )
    print(
        f"reversal inside s ∈ [0.1, 0.9] at {np.isfinite(rev).mean():.3f} of the points; its position s (min, quartiles, max): "
        + ", ".join(f"{q:.2f}" for q in np.nanquantile(rev, [0, 0.25, 0.5, 0.75, 1]))
    )


if __name__ == "__main__":
    main()
