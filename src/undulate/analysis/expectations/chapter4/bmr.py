"""Chapter 4 rows of the BMR scan: the COT optimum as the basal metabolic rate grows (Fig 4.9, §4.3)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ...headline import Row, compare, in_band, inconsistent

__all__ = ["crossing", "MET_DROP", "rows_bmr_scan"]


def crossing(x: np.ndarray, y: np.ndarray, level: float) -> float:
    """First x (log-interpolated) where y crosses ``level``; NaN if it never does."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    for i in range(len(y) - 1):
        finite = np.isfinite(y[i]) and np.isfinite(y[i + 1])
        if finite and (y[i] - level) * (y[i + 1] - level) <= 0 and y[i] != y[i + 1]:
            w = (level - y[i]) / (y[i + 1] - y[i])
            return float(10 ** (np.log10(x[i]) + w * (np.log10(x[i + 1]) - np.log10(x[i]))))
    return math.nan


#: the MET claims of §4.3 (Vid 4.1, Fig 4.9E) contradict each other (docs/CHOICES.md E46)
MET_DROP = inconsistent(
    "E46: §4.3 says MET at the optimum drops 'by three orders of magnitude' from 'MET = O(10^2)' "
    "('at least a hundred times', struggle regime) until it 'converges to one' (pass-through); from O(10^2) "
    "(10^1.5–10^2.5) to 1 (Eq. 4.13: MET ≥ 1) the drop is 1.5–2.5 decades, not 3"
)


def _rows_optimum_4_9(scan: xr.Dataset) -> list[Row]:
    """Fig 4.9: where the COT optimum sits as the BMR grows, its regime and its MET (Eq. 4.13)."""
    regime = scan["regime_opt"].values
    a_opt = scan["a_opt"].values
    met_opt = scan["MET_opt"].values
    u_opt = scan["U_rel_opt"].values
    line = f"b-line {scan.attrs['b_line']:.3g} (E23)"
    return [
        in_band(
            "4.9",
            "fraction of BMR* with the global COT minimum on b = b_min",
            scan.attrs["fraction_min_on_bottom_edge"],
            1.0,
            1.0,
            thesis="minimum COT on b = 1e-3 for every BMR",
        ),
        compare(
            "4.9E",
            "regime of the optimum at BMR* = W*min (1 = I, 2 = II, 3 = III)",
            3,
            float(regime[0]),
            abs_tol=0,
            thesis="III",
            note=f"{line}; U/Umax = {u_opt[0]:.3g} at a_opt = {a_opt[0]:.3g}",
            ruled_out="the regime follows U/Umax at a_opt with the thresholds of §4.2 (E21)",
        ),
        compare(
            "4.9E", "regime of the optimum at BMR* = W*max", 1, float(regime[-1]), abs_tol=0, thesis="I", note=line
        ),
        in_band(
            "4.9E",
            "fraction of BMR* steps with a_opt non-increasing",
            float(np.mean(np.diff(a_opt) <= 0)),
            1.0,
            1.0,
            thesis="a_opt moves III → II → I as BMR grows",
        ),
        in_band(
            "4.9E",
            "decades MET at the optimum drops over the scan",
            float(np.log10(met_opt[0] / met_opt[-1])),
            2.5,
            3.5,
            thesis="~3 decades",
            note="rounding of the stated 3",
            cause=MET_DROP,
        ),
        in_band(
            "4.9E",
            "log10 MET at the optimum at BMR* = W*min",
            float(np.log10(met_opt[0])),
            1.5,
            2.5,
            thesis="O(10^2) in III",
            note="O(10^2) read as the nearest decade, 10^1.5–10^2.5",
            ruled_out="MET = 1 + W(a_opt)/BMR* (Eq. 4.13) with BMR* = W*min: it follows how far the optimum "
            "lies from the grid's W minimum",
        ),
        in_band(
            "4.9E",
            "MET at the optimum at BMR* = W*max",
            float(met_opt[-1]),
            1.0,
            1.1,
            thesis="→ 1 in I",
            note="→ 1 read as within 10 % (Eq. 4.13: MET ≥ 1)",
        ),
    ]


def _rows_laranjeiro_4_9E(scan: xr.Dataset) -> list[Row]:
    """Fig 4.9E: U/Umax of the optimum where MET equals Laranjeiro's measured values (water, agar)."""
    bmr, met_opt, u_opt = scan["bmr"].values, scan["MET_opt"].values, scan["U_rel_opt"].values
    rows: list[Row] = []
    for met_value, where in ((3.0, "water"), (1.7, "agar")):
        bmr_at = crossing(bmr, met_opt, met_value)
        u_at = float(np.interp(np.log10(bmr_at), np.log10(bmr), u_opt)) if np.isfinite(bmr_at) else math.nan
        rows.append(
            in_band(
                "4.9E",
                f"U/Umax at the optimum where MET = {met_value:g} (Laranjeiro, {where})",
                u_at,
                0.5,
                0.95,
                thesis="regime II near the I boundary",
                note="near the boundary read as U/Umax in [0.5, 0.95]",
            )
        )
    return rows


def _rows_panels_4_9CD(scan: xr.Dataset) -> list[Row]:
    """Figs 4.9C, D: the regime of the optimum at the two BMR* of the panels."""
    line = f"b-line {scan.attrs['b_line']:.3g} (E23)"
    rows: list[Row] = []
    for k, (bmr_value, code, label) in enumerate(((0.1, 2, "II"), (10.0, 1, "I"))):
        at = int(np.argmin(np.abs(np.log10(scan["bmr_panel"].values / bmr_value))))
        rows.append(
            compare(
                "4.9" + "CD"[k],
                f"regime of the optimum at BMR* = {bmr_value:g}",
                code,
                float(scan["regime_opt_panel"].values[at]),
                abs_tol=0,
                thesis=label,
                note=line,
            )
        )
    return rows


def rows_bmr_scan(scan: xr.Dataset) -> list[Row]:
    """Rows of Fig 4.9 from the ``bmr_scan`` product."""
    return _rows_optimum_4_9(scan) + _rows_laranjeiro_4_9E(scan) + _rows_panels_4_9CD(scan)
