"""Chapter 6 expectations (§6.1–6.3, Figs 6.1–6.4): C. elegans.

Row builders ``rows_<product>`` read one analysis product each (``fang_yen_fits``, ``c_elegans_water``,
``material_inference``, ``gait_transition``); :func:`headline` is the registry's ``headline_ch6``.
Tolerances: 1e-3 for the fit parameters; half a grid step (0.1 decade) for quantities read off the S8
grid; bands stated in each row (docs/CHOICES.md, Chapter 6 "Headline tolerances").  The thesis's own
contradictions (β_max, MET_min, the manifold slope): "Errata of the headline table" (E43, E44); the
ξ behind f_max = 11 Hz: E45.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Iterable, Mapping

import numpy as np
import xarray as xr

from ..headline import Row, compare, grid_limited, grid_note, in_band, inconsistent, rows_dataset, with_note
from ..regimes import REGIME_UPPER

__all__ = [
    "headline",
    "rows_fang_yen_fits",
    "rows_c_elegans_water",
    "rows_material_inference",
    "rows_gait_transition",
    "with_grid",
    "rows_with_grids",
    "scalar",
    "BETA_MAX_DERIVED",
    "PAIRS_SLOPE",
]

_THESIS_FIT = {
    "wavelength": (0.651, -0.324, -2.552, 0.807),
    "frequency": (-1.633, -0.229, 1.812, 1.723),
    "amplitude": (3.949, 0.125, 2.134, 2.940),
}
_SYMBOL = {"wavelength": "λ", "frequency": "f", "amplitude": "A"}


#: β_max implied by the thesis's f_c = 1.71 Hz and f_min(β = 0.5) = 1.20 Hz under f_min = f_c √β (§5.2.1)
BETA_MAX_DERIVED = 0.5 * (1.71 / 1.20) ** 2
#: its band from the printed digits (±0.005 Hz on each frequency)
BETA_MAX_DERIVED_BAND = (0.5 * (1.705 / 1.205) ** 2, 0.5 * (1.715 / 1.195) ** 2)
BETA_MAX = inconsistent(
    "E43: §6.2 prints f_min(β = 0.5) = 1.20 Hz and β_max = 1.44 at f_min = f_c = 1.71 Hz; where C. elegans sits "
    "(pass-through for f ≤ f_c, §6.2) f_min = f_c √β (§5.2.1: MET ≈ 2 at f_min), so 1.20 Hz gives "
    "β_max = 0.5 (1.71/1.20)² = 1.02, and β_max = 1.44 would give f_min(0.5) = 1.01 Hz"
)
MET_MIN = inconsistent(
    "E43: MET_min = 1 + 1/β_max follows the printed β_max = 1.44; in the pass-through regime MET at f_min is 2 "
    "(§5.2.1, 'approximately two'), i.e. MET_min = 1 + 1/1.02 = 1.98 from the thesis's own f_min(0.5)"
)
#: slope of the line through the thesis's two zero-error points (log E, log ξ) = (5.42, −2) and (5, −1.7), §6.3
PAIRS_SLOPE = (-1.7 - -2.0) / (5.0 - 5.42)
PAIRS_SLOPE_BAND = tuple(sorted(((-1.7 - 0.05 - -2.0) / (5.0 - 5.425), (-1.7 + 0.05 - -2.0) / (5.0 - 5.415))))
MANIFOLD_SLOPE = inconsistent(
    "E44: §6.2 (Fig 6.3E) draws the zero-error manifold with slope −1 (constant η) through its own points "
    "E = 10^5.42 Pa at ξ = 10^-2 s and ξ = 10^-1.7 s at E = 10^5 Pa, whose slope is 0.3/(−0.42) = −0.71 "
    "(−0.84 to −0.59 within their printed digits); log10 ξE = 3.42 and 3.30 at the two points"
)
#: §6.2: the fastest frequency of C. elegans in water
THESIS_F_MAX_HZ = 11.0
#: the ξ at which the water line's f_max is the thesis's 11 Hz (the peak sits at b = ξ f_max ≈ 0.169 for every ξ
#: run; docs/CHOICES.md, "E45 — f_max = 11 Hz in water and ξ"; benchmarks/water_f_max_xi.py)
XI_FOR_THESIS_F_MAX = 0.0154
#: what the f_max row has ruled out (docs/CHOICES.md E45)
F_MAX_RULED_OUT = (
    "E45: along the water line the peak sits at b = ξ f_max ≈ 0.169 in our solver (N = 129, k = 4, Newton), "
    "so 11 Hz needs ξ ≈ 0.0154 s; the thesis's ξ = 0.005 s (Tab 6.1, §6.1) gives 33.5 Hz, 0.01 s (Fig 3.5, "
    "code) 16.9 Hz, 10^-1.73 s (Fig 6.4) 9.1 Hz; the peak does not move from N = 65, k = 2 to N = 129, k = 4 "
    "(E6); f_max is refined inside the line (analysis.optima, flag f_max_on_line_end)"
)


def scalar(ds: xr.Dataset, name: str) -> float:
    """A scalar variable of an analysis product as a float."""
    return float(ds[name].values)


def with_grid(rows: list[Row], product: xr.Dataset) -> list[Row]:
    """Each row's note names the grid it was measured on (a smoke grid explains a miss)."""
    grid = product.attrs.get("grid")
    return [with_note(r, f"grid {grid}") for r in rows] if grid else rows


def rows_with_grids(
    inputs: Mapping[str, Any], builders: Iterable[tuple[str, Callable[[xr.Dataset], list[Row]]]]
) -> list[Row]:
    """The rows of each (input, its row builder) of ``builders`` in turn, each noted with its input's grid."""
    return [row for key, make in builders for row in with_grid(make(inputs[key]), inputs[key])]


def rows_fang_yen_fits(ds: xr.Dataset) -> list[Row]:
    rows = []
    for q, values in _THESIS_FIT.items():
        for p, thesis in zip("abcd", values):
            rows.append(
                compare(
                    "6.1",
                    f"Eq. 6.1 fit of {_SYMBOL[q]}: {p}",
                    thesis,
                    float(ds["estimate"].sel(quantity=q, parameter=p)),
                    abs_tol=1e-3,
                    note="E38 (scipy default seeds for λ, f)",
                )
            )
    rows.append(compare("6.1", "log10 µ̄_ip (mean inflection)", -0.143, scalar(ds, "log10_mu_ip_mean"), abs_tol=1e-3))
    rows.append(compare("6.1", "f_c = f_fit(µ0) [Hz]", 1.71, scalar(ds, "frequency_water"), abs_tol=0.005))
    rows.append(compare("6.1", "λ_c = λ_fit(µ0) [L0]", 1.46, scalar(ds, "wavelength_water"), abs_tol=0.005))
    rows.append(compare("6.1", "A_c = A_fit(µ0) [1/L0]", 2.94, scalar(ds, "amplitude_water"), abs_tol=0.005))
    rows.append(compare("6.1", "c_c = A_c λ_c/2π", 0.683, scalar(ds, "shape_factor_water"), abs_tol=1e-3))
    rows.append(
        in_band(
            "6.1",
            "|log10 µ where the λ and A transitions meet − log10 µ̄_ip|",
            abs(scalar(ds, "log10_mu_cross") - scalar(ds, "log10_mu_ip_mean")),
            0.0,
            0.25,
            thesis="curves cross near f(µ̄_ip) (Fig 6.1B)",
            note="crossing of the fractions (y − d)/a; band: a quarter decade",
        )
    )
    return rows


def rows_c_elegans_water(ds: xr.Dataset) -> list[Row]:
    note_xi = f"ξ = {scalar(ds, 'xi'):g} s (E6)"
    f_max_note = note_xi + ("; " + str(ds["f_max_reason"].values) if str(ds["f_max_reason"].values) else "")
    return [
        compare("6.2", "a_c = τ f_c", 0.0575, scalar(ds, "a_c"), rel=0.01),
        compare(
            "6.2",
            "b_c = ξ f_c",
            0.0171 if abs(scalar(ds, "xi") - 0.01) < 1e-9 else 0.0086,
            scalar(ds, "b_c"),
            rel=0.01,
            note=note_xi,
        ),
        in_band(
            "6.2",
            "U*/U*max at (a_c, b_c)",
            scalar(ds, "U_rel_c"),
            ds.attrs.get("upper", REGIME_UPPER),
            1.0,
            thesis="C. elegans operates in regime I",
            note="regime I: U/Umax ≥ 0.95 (E21)",
        ),
        in_band(
            "6.2",
            "distance of (a_c, b_c) to the I|II boundary [decades]",
            scalar(ds, "distance_c_upper"),
            0.0,
            0.5,
            thesis="close to the boundary of regime II",
            note="band: half a decade",
        ),
        compare(
            "6.2",
            "f_max [Hz]",
            THESIS_F_MAX_HZ,
            scalar(ds, "f_max"),
            rel=0.1,
            note=f_max_note,
            ruled_out=F_MAX_RULED_OUT,
        ),
        compare("6.2", "f_min at β = 0.5 [Hz]", 1.20, scalar(ds, "f_min"), abs_tol=0.05, note=note_xi),
        compare("6.2", "β_max (f_min = f_c)", 1.44, scalar(ds, "beta_max"), abs_tol=0.05, note=note_xi, cause=BETA_MAX),
        in_band(
            "6.2",
            "β_max against the thesis's own f_c = 1.71 Hz and f_min(0.5) = 1.20 Hz",
            scalar(ds, "beta_max"),
            *BETA_MAX_DERIVED_BAND,
            thesis="0.5 (1.71/1.20)² = 1.02",
            thesis_value=BETA_MAX_DERIVED,
            note="E43: f_min = f_c √β in regime I (§5.2.1); band from the printed digits of 1.71 and 1.20",
            ruled_out="β_max is the crossing f_min(β) = f_c on 61 log-spaced β (docs/CHOICES.md)",
        ),
        compare(
            "6.2",
            "MET_min = 1 + 1/β_max",
            1.70,
            scalar(ds, "MET_min"),
            abs_tol=0.02,
            note="thesis 1.70 = 1 + 1/1.44",
            cause=MET_MIN,
        ),
        in_band(
            "6.2",
            "MET_min against §5.2.1's MET(f_min) ≈ 2 in regime I",
            scalar(ds, "MET_min"),
            1 + 1 / BETA_MAX_DERIVED_BAND[1],
            1 + 1 / BETA_MAX_DERIVED_BAND[0],
            thesis="2 (regime I) = 1 + 1/β_max",
            thesis_value=2.0,
            note="E43: 1 + 1/β over the derived β_max band",
            ruled_out="Eq. 4.13 with the β_max of the previous rows",
        ),
    ]


def _rows_material_6_3(ds: xr.Dataset) -> list[Row]:
    """Fig 6.3: E and ξ of the zero-error set on the two slices, B = E I, the slope of the manifold."""
    grid = "tolerance: half the 0.2-decade grid step"
    slope_note = (
        f"free least-squares slope {scalar(ds, 'slope'):.3f} ± {scalar(ds, 'slope_stderr'):.3f}; log10(ξE) along "
        f"the zero set varies by {scalar(ds, 'log10_eta_spread'):.2f} (s.d.): η is not exactly constant on it"
    )
    return [
        compare("6.3", "log10 E [Pa] at ξ = 1e-2 s", 5.42, scalar(ds, "log10_E_at_xi"), abs_tol=0.1, note=grid),
        compare(
            "6.3",
            "B = E I [N m²] at ξ = 1e-2 s",
            2.15e-13,
            scalar(ds, "B_at_xi"),
            rel=0.26,
            note="±0.1 decade in E; thesis value from 10^5.42 (computed 2.17e-13)",
        ),
        compare(
            "6.3",
            "log10 ξ [s] at E = 1e5 Pa",
            -1.7,
            scalar(ds, "log10_xi_at_E"),
            abs_tol=0.1,
            note=grid + "; E7: E = 1e5 (caption)",
        ),
        compare(
            "6.3",
            "slope of the zero-error manifold",
            -1.0,
            scalar(ds, "slope"),
            abs_tol=0.1,
            note=slope_note,
            cause=MANIFOLD_SLOPE,
        ),
        in_band(
            "6.3",
            "slope of the zero-error manifold against the thesis's own two points",
            scalar(ds, "slope"),
            *PAIRS_SLOPE_BAND,
            thesis="(5.42 − 5, −2 + 1.7) → −0.71",
            thesis_value=PAIRS_SLOPE,
            note="E44: the slope through (log E, log ξ) = (5.42, −2) and (5, −1.7); band from the printed "
            "digits (±0.005 on 5.42, ±0.05 on −1.7)",
            ruled_out="the zero set is found per E row, fitted by least squares (docs/CHOICES.md)",
        ),
    ]


def _rows_internal_viscosity_6_3(ds: xr.Dataset) -> list[Row]:
    """Fig 6.3: η of the manifold, B̃ = η I, ξ at the thesis's E, how µ_ip moves with E and ξ, panel F."""
    return [
        compare(
            "6.3",
            "log10 η [Pa s] of the manifold",
            3.35,
            scalar(ds, "log10_eta"),
            abs_tol=0.1,
            note=f"slope fixed at −1; ± {scalar(ds, 'log10_eta_stderr'):.3f} (spread "
            f"{scalar(ds, 'log10_eta_spread'):.3f})",
        ),
        compare(
            "6.3", "B̃ = η I [N m² s]", 1.84e-15, scalar(ds, "B_tilde"), rel=0.26, note="E8: §6.3/§7.1 say 2.00e-15"
        ),
        compare(
            "6.3",
            "log10 ξ [s] at E = 1.21e5 Pa (η fixed)",
            -1.73,
            scalar(ds, "log10_xi_at_reference_E"),
            abs_tol=0.1,
            note="E7: thesis E = 10^5.08 ≈ 1.21e5",
        ),
        in_band(
            "6.3",
            "fraction of E steps moving µ_ip right",
            scalar(ds, "monotone_in_E"),
            0.95,
            1.0,
            thesis="stiffer E moves µ_ip right",
        ),
        in_band(
            "6.3",
            "fraction of ξ steps moving µ_ip right",
            scalar(ds, "monotone_in_xi"),
            0.95,
            1.0,
            thesis="larger ξ moves µ_ip right",
        ),
        compare(
            "6.3",
            "log10 µ_ip − log10 µ̄_ip of the panel-F body",
            0.0,
            scalar(ds, "example_log10_mu_ip") - scalar(ds, "log10_mu_ip_bar"),
            abs_tol=0.1,
            note=f"E = {scalar(ds, 'example_E'):.3g} Pa, ξ = {scalar(ds, 'example_xi'):.3g} s (nearest grid body)",
        ),
    ]


def rows_material_inference(ds: xr.Dataset) -> list[Row]:
    """Rows of Fig 6.3 from the ``material_inference`` product (S8)."""
    return _rows_material_6_3(ds) + _rows_internal_viscosity_6_3(ds)


def _rows_bands_6_4(ds: xr.Dataset) -> list[Row]:
    """Fig 6.4: the grid-edge check, the widths of the optimal bands and λ_max against the λ fit."""
    what = f"{ds.attrs.get('waveform', 'preferred')} waveform"
    n_edge = float(np.nansum(ds["fastest_on_grid_edge"].values)) if "fastest_on_grid_edge" in ds else math.nan
    edge = grid_limited(f"{n_edge:g} fastest waveforms of the S9 µ grid sit on an edge of its (λ0, c0) grid", n_edge)
    return [
        in_band(
            "6.4",
            "fastest waveforms of the S9 µ grid on a shape-grid edge",
            n_edge,
            0,
            0,
            thesis="check: Fig 6.4 reads λ_max, A_max off the shape grid of §3.5.2 (c0 ∈ [0.4, 2.0])",
            ruled_out="the count is over the product's on_grid_edge flags (analysis.optima.grid_edge)",
        ),
        in_band(
            "6.4",
            "mean relative width of the λ_opt band",
            scalar(ds, "lam_band_rel_width"),
            0.0,
            0.2,
            thesis="λ_opt band narrow",
            note=what,
        ),
        in_band(
            "6.4",
            "A_opt / λ_opt relative band width",
            scalar(ds, "A_band_rel_width") / scalar(ds, "lam_band_rel_width"),
            2.0,
            math.inf,
            thesis="A_opt band much wider than λ_opt",
            note=what,
        ),
        in_band(
            "6.4",
            "RMS distance of the λ fit from the λ_opt band [L0]",
            scalar(ds, "lam_fit_rms_to_band"),
            0.0,
            0.1,
            thesis="λ_opt band follows the sigmoid fit",
            note=what,
        ),
        in_band(
            "6.4",
            "λ_max − λ_fit at µ0 [L0]",
            scalar(ds, "lam_max_minus_fit_mu0"),
            -1.0,
            -0.1,
            thesis="λ_max below the data at low µ",
            note=what,
            cause=edge,
        ),
        in_band(
            "6.4",
            "λ_max(µ_max)/λ_max(µ0)",
            scalar(ds, "lam_max_ratio"),
            0.8,
            1.0,
            thesis="λ_max falls only slightly",
            note=what,
            cause=edge,
        ),
    ]


def _rows_data_levels_6_4(ds: xr.Dataset) -> list[Row]:
    """Fig 6.4: the speed levels at which the measured A and ψ_max sit on the optimal band."""
    return [
        compare(
            "6.4",
            "lowest U/Umax of the measured A",
            0.3,
            scalar(ds, "level_A_low"),
            abs_tol=0.05,
            note="data at U/Umax ∈ [0.3, 0.6]",
        ),
        compare(
            "6.4",
            "highest U/Umax of the measured A",
            0.6,
            scalar(ds, "level_A_high"),
            abs_tol=0.05,
            note="data at U/Umax ∈ [0.3, 0.6]",
        ),
        compare(
            "6.4",
            "lowest U/Umax of the measured ψ_max",
            0.3,
            scalar(ds, "level_psi_low"),
            abs_tol=0.05,
            note=f"data inside the band at U/Umax ∈ [0.3, 0.65]; "
            f"{ds.attrs.get('n_psi_data_outside_band', 0)} points outside the band",
        ),
        compare("6.4", "highest U/Umax of the measured ψ_max", 0.65, scalar(ds, "level_psi_high"), abs_tol=0.05),
    ]


def _rows_angles_6_4(ds: xr.Dataset) -> list[Row]:
    """Fig 6.4: the angles of attack of the fastest and optimal waveforms and the COT gap of slowing down."""
    return [
        in_band(
            "6.4",
            "min over µ of ψ_max of the fastest waveform [deg]",
            scalar(ds, "fastest_psi_max_min"),
            90.0,
            180.0,
            thesis="> 90° for all µ",
        ),
        compare(
            "6.4",
            "mean over µ of ψ̄ of the fastest waveform [deg]",
            50.0,
            scalar(ds, "fastest_psi_mean_mean"),
            abs_tol=5.0,
            thesis="≈ 50°",
        ),
        compare(
            "6.4",
            "lowest ψ̄_opt, U/Umax ∈ [0.3, 0.65] [deg]",
            20.0,
            scalar(ds, "opt_psi_mean_low"),
            abs_tol=5.0,
            thesis="20°–35°",
        ),
        compare(
            "6.4",
            "highest ψ̄_opt, U/Umax ∈ [0.3, 0.65] [deg]",
            35.0,
            scalar(ds, "opt_psi_mean_high"),
            abs_tol=5.0,
            thesis="20°–35°",
        ),
        in_band(
            "6.4",
            "COT gap (0.3→0.4) / gap (0.8→0.9)",
            scalar(ds, "cot_gap_ratio"),
            0.0,
            0.5,
            thesis="efficiency gain negligible below U/Umax = 0.3",
            note="band: gaps at least halve",
        ),
    ]


def rows_gait_transition(ds: xr.Dataset) -> list[Row]:
    """Rows of Fig 6.4 from the ``gait_transition`` product (S9)."""
    return _rows_bands_6_4(ds) + _rows_data_levels_6_4(ds) + _rows_angles_6_4(ds)


#: (input, its row builder) of the products whose rows name their grid, in the order of the table after the fits
_GRIDDED = (
    ("water", rows_c_elegans_water),
    ("inference", rows_material_inference),
    ("gait", rows_gait_transition),
)


def headline(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Analysis ``headline_ch6``: Chapter 6's rows.  Inputs ``fits``, ``water``, ``inference``, ``gait``."""
    rows = rows_fang_yen_fits(inputs["fits"]) + rows_with_grids(inputs, _GRIDDED)
    return rows_dataset(grid_note(rows, options, "headline_ch6"), chapter="6")
