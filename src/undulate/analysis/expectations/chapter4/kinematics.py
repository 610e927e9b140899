"""Chapter 4 rows of single runs: the example profiles (Figs 4.3D, 4.4C/D) and the regime snapshots (Fig 4.7)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ... import waves
from ...headline import Row, in_band

__all__ = ["MIDPOINT", "rows_example_profiles", "rows_regime_snapshots"]


#: body position of the A(s) middle of Fig 4.3D
MIDPOINT = 0.5


def _example(ex: xr.Dataset, variable: str, a: float, b: float) -> float:
    d = np.hypot(np.log10(ex["a"].values / a), np.log10(ex["b"].values / b))
    i = int(np.argmin(d))
    return float(ex[variable].values[i]) if d[i] < 0.05 else math.nan


def rows_example_profiles(ex: xr.Dataset) -> list[Row]:
    A_star = ex["A_profile"].isel(point=int(np.argmin(np.abs(np.log10(ex["a"].values / 300.0)))))
    ends = 0.5 * float(A_star.interp(s=0.1) + A_star.interp(s=0.9))
    lam0 = float(ex.attrs["lam0"])
    s_cut = float(ex.attrs.get("s_cut", waves.S_CUT_TEXT))
    return [
        in_band(
            "4.3D",
            "A(s) ends/middle at (300, 0.01): ½(A(0.1)+A(0.9))/A(0.5)",
            ends / float(A_star.interp(s=MIDPOINT)),
            1.0,
            math.inf,
            thesis="A largest at head and tail, smallest mid-body",
            note="an ordering ('largest', 'smallest'), no amount: open above",
        ),
        in_band("4.4C", "λ̄/λ0 at (1, 0.01)", _example(ex, "lam_mean", 1.0, 0.01) / lam0, 0.95, 1.05, thesis="λ ≈ λ0"),
        in_band(
            "4.4C",
            "σλ/λ̄ at (1, 0.01)",
            _example(ex, "lam_std", 1.0, 0.01) / _example(ex, "lam_mean", 1.0, 0.01),
            0.0,
            0.05,
            thesis="λ(s) constant",
            note="constant read as a spread below 5 %",
        ),
        in_band(
            "4.4D",
            f"λ̄/λ0 at (300, 0.01), s ≤ {s_cut:g}",
            _example(ex, "lam_mean", 300.0, 0.01) / lam0,
            0.0,
            1.0 - 1e-9,
            thesis="λ̄ < λ0",
            note="an inequality, no amount (§4.2: 'smaller than the preferred "
            "wavelength'); docs/CHOICES.md E15, E19 (a = 300 run directly)",
        ),
    ]


def rows_regime_snapshots(snap: xr.Dataset) -> list[Row]:
    by_label = {str(lab): i for i, lab in enumerate(snap["label"].values)}

    def value(var, label):
        return float(snap[var].values[by_label[label]]) if label in by_label else math.nan

    def ratio(var, label, other):
        return value(var, label) / value(var, other)

    return [
        in_band(
            "4.7",
            "body half-width III / I",
            ratio("half_width", "III", "I"),
            0.0,
            0.1,
            thesis="almost no motion in III",
            note="an order of magnitude",
        ),
        in_band(
            "4.7",
            "body half-width IIa / I",
            ratio("half_width", "IIa", "I"),
            0.0,
            1.0,
            thesis="amplitude damped in IIa",
            note="'damped' without an amount: any ratio below 1",
        ),
        in_band(
            "4.7",
            "body half-width IIb / I",
            ratio("half_width", "IIb", "I"),
            0.0,
            1.0,
            thesis="amplitude damped in IIb",
            note="'damped' without an amount: any ratio below 1",
        ),
        in_band(
            "4.7",
            "end/middle amplitude ratio IIb / IIa",
            ratio("end_ratio", "IIb", "IIa"),
            1.0,
            math.inf,
            thesis="IIb more curved at head and tail than IIa",
            note="a comparison ('larger'): open above",
        ),
    ]
