"""Chapter 5 rows of the waveform over viscosity: Figs 5.5–5.8 (§5.3.2)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ...headline import compare, grid_limited, in_band, inconsistent
from .shared import as_float, slow_saving_rows, speed_cut_rows

__all__ = [
    "THESIS_FASTEST_5_5",
    "FASTEST_5_5_TOL",
    "THESIS_FASTEST_SPEED_1E4",
    "C0_MAX_RULED_OUT",
    "FLATNESS_RULED_OUT",
    "A_MAX_CHANGE_THESIS",
    "A_MAX_CHANGE",
    "rows_viscosity_waveform",
    "A_MAX_CHANGE_TOL",
]


#: the fastest waveforms (λ0, c0) of Fig 5.5 as §5.3.2 prints them, at µ/µ0 = 1 and 10⁴ (rows and figure)
THESIS_FASTEST_5_5 = {1.0: (1.13, 1.40), 1e4: (1.04, 1.75)}


#: tolerance of the rows λ0,max and c0,max of Fig 5.5
FASTEST_5_5_TOL = 0.1


#: U of the thesis's fastest waveform at 10⁴ µ0, (λ0, c0) = (1.04, 1.75), over our U_max there: direct runs at
#: the default numerics (docs/CHOICES.md, "E25 — shape ranges and the power limit"; benchmarks/s5_cot_flatness.py)
THESIS_FASTEST_SPEED_1E4 = 0.990


#: what the c0,max row at 10⁴ µ0 has ruled out (docs/CHOICES.md E25, E26)
C0_MAX_RULED_OUT = (
    "the grid edge (c0 ≤ 2.4, flag on_grid_edge); a direct 9 × 13 run at 10^4 µ0 (λ0 ∈ [0.7, 1.5], c0 ∈ "
    "[1.2, 2.4], default numerics) puts the maximum at (1.10, 1.99); the caption's adaptation (a0, b0) = "
    "(0.5, 0.02), θ = 2 (E26) moves it beyond c0 = 2.4, not to 1.75; the accuracy: the speed ridge is flat, but the "
    "thesis's (1.04, 1.75) swims at 0.990 of our U_max (benchmarks/s5_cot_flatness.py), ten times the error bound "
    "1e-3 of §3.5.2 below it"
)


#: what the flatness row of Fig 5.7F has ruled out (docs/CHOICES.md E26, "Fig 5.7F flatness"; full configuration,
#: benchmarks/s5_cot_flatness.py)
FLATNESS_RULED_OUT = (
    "branch switches (none at any level or µ, no rival within 2 %); the grid edge (every fastest waveform "
    "interior); the normalisation (COT_opt/COT_max = W_opt/(ℓ W_max) at one f; direct runs at 10^4 µ0 confirm "
    "U, W of the fastest); the caption's adaptation (a0, b0) = (0.5, 0.02), θ = 2 (E26), which gives a spread of "
    "0.18-0.20. About 0.10 is a hump between µ0 and ≈340 µ0 (ℓ = 0.3: 0.390 → 0.485; ℓ = 0.9: 0.624 → 0.722). The rest "
    "comes from the top two µ, where the fastest waveform moves along a flat speed ridge from (0.96, 1.47) to (1.10, "
    "1.99) (thesis 1.75, row c0,max at 1e4 µ0). At 10^4 µ0 the thesis's (1.04, 1.75) swims at 0.990 U_max with "
    "0.84 W_max, so normalised by it the spread is 0.104-0.109. No passage reads 'approximately horizontal' "
    "looser: the same paragraph calls changes of 10 % and 20 % 'minor to moderate'"
)


#: §5.3.2: "Amax and λmax exhibit minor to moderate relative changes of approximately 10% and 20%"; the row's
#: tolerance on the relative change (max − min)/mean of A_max over µ
A_MAX_CHANGE_THESIS, A_MAX_CHANGE_TOL = 0.10, 0.1


#: §5.3.2's A_max change contradicts its c_max and λ_max (docs/CHOICES.md E47)
A_MAX_CHANGE = inconsistent(
    "E47: §5.3.2 gives the emergent c_max ≈ 1.40 'in both limits' and c = Aλ/2π (§5.2.2), so A_max changes "
    "between the limits by the factor λ_max does, inversely; with λ_max changing ≈20 % A_max must change ≈20 % "
    "(1/0.8 = 1.25), not ≈10 %"
)


def _ends(vw: xr.Dataset) -> tuple[int, int]:
    """Indices of the lowest and the highest viscosity of the product."""
    mu = vw["mu_rel"].values
    return int(np.argmin(mu)), int(np.argmax(mu))


def _at(vw: xr.Dataset, name: str, i: int) -> float:
    return as_float(vw[name].isel(mu_rel=i))


def _middle_level(levels: np.ndarray) -> float:
    """U/Umax = 0.5 if the product has it, else its middle level (the optimal-waveform rows of Figs 5.7, 5.8)."""
    return 0.5 if np.isclose(levels, 0.5).any() else float(levels[len(levels) // 2])


def _spread(v) -> float:
    return float((np.nanmax(v) - np.nanmin(v)) / np.nanmean(v))


def _rows_fastest_5_5(vw: xr.Dataset) -> list:
    """Fig 5.5: the fastest waveform (λ0, c0, emergent c) at µ0 and 10⁴ µ0, and the count on a grid edge."""
    lo, hi = _ends(vw)
    at = lambda name, i: _at(vw, name, i)  # noqa: E731
    c0_range = f"S5 c0 ∈ [{vw['c0'].values.min():g}, {vw['c0'].values.max():g}]"

    def edge(i):
        """The grid-limited cause of a µ's fastest-waveform rows: applies when the product flags its edge."""
        where = str(vw["fastest_grid_edge"].isel(mu_rel=i).values) if "fastest_grid_edge" in vw else ""
        return grid_limited(
            f"the fastest waveform sits on the shape-grid edge {where} ({c0_range}; E25): the "
            "maximum lies beyond the grid",
            at("fastest_on_grid_edge", i),
        )

    (lam_lo, c0_lo), (lam_hi, c0_hi) = THESIS_FASTEST_5_5[1.0], THESIS_FASTEST_5_5[1e4]
    # the c0,max row at 1e4 µ0 alone has a note and says what it has ruled out
    c0_hi_extra = {"note": "§5.3.2: 'within the specified range'", "ruled_out": C0_MAX_RULED_OUT}
    # (quantity, variable, µ end, thesis number, as printed, tolerance, the row's note and ruled_out)
    fastest = (
        ("λ0,max at µ0", "fastest_lam0", lo, lam_lo, "1.13", FASTEST_5_5_TOL, {}),
        ("λ0,max at 1e4 µ0", "fastest_lam0", hi, lam_hi, "1.04", FASTEST_5_5_TOL, {}),
        ("c0,max at µ0", "fastest_c0", lo, c0_lo, "1.40", FASTEST_5_5_TOL, {}),
        ("c0,max at 1e4 µ0", "fastest_c0", hi, c0_hi, "1.75", FASTEST_5_5_TOL, c0_hi_extra),
        ("emergent c_max at µ0", "fastest_c_mean", lo, 1.40, "≈1.40", 0.1, {}),
        ("emergent c_max at 1e4 µ0", "fastest_c_mean", hi, 1.40, "≈1.40", 0.1, {}),
    )
    rows = [
        compare("5.5", quantity, value, at(variable, i), abs_tol=tol, thesis=text, cause=edge(i), **extra)
        for quantity, variable, i, value, text, tol, extra in fastest
    ]
    rows.append(
        in_band(
            "5.5",
            "fastest waveforms of the S5 µ grid on a shape-grid edge",
            float(np.nansum(vw["fastest_on_grid_edge"].values)) if "fastest_on_grid_edge" in vw else math.nan,
            0,
            0,
            thesis="interior maxima 'within the specified range' (§5.3.2)",
            note=c0_range,
            ruled_out="the count is over the product's on_grid_edge flags (analysis.optima.grid_edge)",
        )
    )
    return rows


def _rows_optimal_5_5(vw: xr.Dataset) -> list:
    """Fig 5.5: the optimal waveform at the slowest level at both ends of µ, and c0,opt against the level."""
    lo, hi = _ends(vw)
    levels = vw["level"].values
    rows = []
    slow = float(levels.min())
    # λ0,opt at the slowest level at both ends of µ: (where, µ end, thesis number, as printed)
    for where, i, value, text in (("µ0", lo, 1.6, "→ ≈1.6"), ("1e4 µ0", hi, 0.6, "→ ≈0.6")):
        rows.append(
            compare(
                "5.5",
                f"λ0,opt at {where} (U/Umax = {slow:g})",
                value,
                as_float(vw["opt_lam0"].isel(mu_rel=i).sel(level=slow)),
                abs_tol=0.2,
                thesis=text,
            )
        )
    c_opt = vw["opt_c0"].isel(mu_rel=lo).values
    ok = np.isfinite(c_opt)
    corr = float(np.corrcoef(levels[ok], c_opt[ok])[0, 1]) if ok.sum() >= 3 else math.nan
    rows.append(
        in_band(
            "5.5", "correlation of c0,opt with the speed level at µ0", corr, 0.5, 1.0, thesis="c0,opt falls with speed"
        )
    )
    return rows


def _rows_fastest_5_7(vw: xr.Dataset) -> list:
    """Fig 5.7: how the fastest waveform and its speed change over µ."""
    _, hi = _ends(vw)
    rows = []
    rows.append(
        compare(
            "5.7",
            "relative change of A_max over µ",
            A_MAX_CHANGE_THESIS,
            _spread(vw["fastest_A_mean"].values),
            abs_tol=A_MAX_CHANGE_TOL,
            thesis="≈10 %",
            cause=A_MAX_CHANGE,
        )
    )
    rows.append(
        compare(
            "5.7",
            "relative change of λ_max over µ",
            0.20,
            _spread(vw["fastest_lam_mean"].values),
            abs_tol=0.1,
            thesis="≈20 %",
        )
    )
    rows.append(
        compare(
            "5.7",
            "ψ̄ of the fastest waveform, mean over µ [deg]",
            50.0,
            float(np.nanmean(vw["fastest_psi_deg"].values)),
            abs_tol=5.0,
            thesis="≈50°",
        )
    )
    rows.append(
        in_band(
            "5.7", "U_max/U_0,max at 1e4 µ0", _at(vw, "U_max_rel", hi), 0.0, 0.5, thesis="U_max falls with µ (f falls)"
        )
    )
    return rows


def _rows_optimal_5_7(vw: xr.Dataset) -> list:
    """Fig 5.7: the optimal waveform over µ, the COT saving of a speed cut and the flatness of COT_opt/COT_max."""
    lo, hi = _ends(vw)
    levels = vw["level"].values
    mid = _middle_level(levels)
    rows = []
    A_opt = vw["opt_A_mean"].sel(level=mid).values
    lam_opt = vw["opt_lam_mean"].sel(level=mid).values
    rows.append(
        in_band(
            "5.7",
            f"A_opt({mid:g}) at 1e4 µ0 over µ0",
            float(A_opt[hi] / A_opt[lo]),
            1.0,
            np.inf,
            thesis="A_opt rises with µ",
        )
    )
    rows.append(
        in_band(
            "5.7",
            f"λ_opt({mid:g}) at 1e4 µ0 over µ0",
            float(lam_opt[hi] / lam_opt[lo]),
            0.0,
            1.0,
            thesis="λ_opt falls with µ",
        )
    )
    rows += speed_cut_rows(
        "5.7", vw, 0.1, 0.1, 0.35, 0.10, reduce=lambda v: v.mean(), note="COT_opt/COT_max averaged over µ (Fig 5.7F)"
    )
    flat = float(np.nanmax(vw["opt_COT_rel"].max("mu_rel") - vw["opt_COT_rel"].min("mu_rel")))
    rows.append(
        in_band(
            "5.7",
            "largest spread of COT_opt/COT_max over µ (any level)",
            flat,
            0.0,
            0.1,
            thesis="lines ~flat in µ",
            note="§5.3.2 'approximately horizontal': the spread max − min over µ, at most 0.1",
            ruled_out=FLATNESS_RULED_OUT,
        )
    )
    rows += slow_saving_rows(
        "5.7",
        "COT saving from U/Umax = 0.4 to 0.3",
        vw["opt_COT_rel"].mean("mu_rel"),
        thesis="negligible below 0.3 (U_min/U_max ≈ 0.3)",
    )
    return rows


def _rows_5_8(vw: xr.Dataset) -> list:
    """Fig 5.8: the internal share D_I/D of the optimal waveform falls from 1 to 0 with µ."""
    lo, hi = _ends(vw)
    mid = _middle_level(vw["level"].values)
    rows = []
    share = vw["opt_D_I_share"].sel(level=mid).values
    rows.append(
        in_band(
            "5.8", f"D_I/D of the optimal waveform ({mid:g}) at µ0", float(share[lo]), 0.7, 1.0, thesis="→ 1 at low µ"
        )
    )
    rows.append(
        in_band(
            "5.8",
            f"D_I/D of the optimal waveform ({mid:g}) at 1e4 µ0",
            float(share[hi]),
            0.0,
            0.3,
            thesis="→ 0 at high µ",
        )
    )
    monotone = float(np.all(np.diff(share[np.isfinite(share)]) <= 1e-3))
    rows.append(in_band("5.8", "D_I/D decreasing in µ (1 = yes)", monotone, 1, 1, thesis="sigmoid 1 → 0"))
    return rows


def rows_viscosity_waveform(vw: xr.Dataset) -> list:
    """Rows of Figs 5.5–5.8 from the ``viscosity_waveform`` product (S5)."""
    return _rows_fastest_5_5(vw) + _rows_optimal_5_5(vw) + _rows_fastest_5_7(vw) + _rows_optimal_5_7(vw) + _rows_5_8(vw)
