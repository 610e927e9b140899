"""Energetics, Cost of Transport and the basal metabolic rate (thesis §4.3, Figs 4.8, 4.9, Video 4.1).

All energies are dimensionless per undulation period (W* in units of µ c∥ L0³ f, Eq. 3.75):
actuation work W > 0, internal and fluid dissipation D_I, D_F ≤ 0 (so W + D_I + D_F ≈ 0
over a period of steady swimming, Eq. 3.37), D = D_I + D_F.

* :func:`cot` — COT* = W*/U* (Eq. 4.9) or, with a constant basal metabolic rate,
  COT* = (W* + BMR*)/U* (Eq. 4.11); BMR = µ c∥ L0³ f² BMR* (Eq. 4.12);
* :func:`met` — metabolic equivalent MET = 1 + W*/BMR* (Eq. 4.13);
* :func:`dissipation_share` — D_I/D ∈ [0, 1] (D5);
* :func:`energetics` — the maps of Fig 4.8 over a sweep;
* :func:`bmr_scan` — Fig 4.9 and Video 4.1: BMR* log-spaced through [W*min, W*max], the COT
  minimum along a line of constant b, a_opt, U/Umax and MET there, the BMR values where the
  optimum changes regime, and how often the global COT minimum sits on the bottom edge.

BMR normalisation (docs/CHOICES.md E34): the thesis normalises BMR differently in different
figures.  Every output here names the one it uses in the attribute ``bmr_normalisation``;
Chapter 4 uses the absolute dimensionless BMR* of Eq. 4.12, constant over the (a, b) plane.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import xarray as xr

from .labels import var_attrs
from .regimes import REGIME_LOWER, REGIME_UPPER, REGIMES, classify_speed, usable

__all__ = [
    "BMR_ABSOLUTE",
    "B_LINES",
    "cot",
    "met",
    "dissipation_share",
    "log_span",
    "bmr_range",
    "line_minimum",
    "select_line",
    "gradient_direction",
    "energetics",
    "bmr_scan",
]

#: the BMR normalisation of Chapter 4 (E34)
BMR_ABSOLUTE = "absolute: BMR* = BMR / (mu c_par L0^3 f^2) (Eq. 4.12), one constant over the whole (a, b) plane"

#: the b-line of Fig 4.9 (docs/CHOICES.md E23): caption 10^-2.5, text and Video 4.1 5e-3
B_LINES = {"caption": 10**-2.5, "text": 5e-3}

#: how far (in decades) a requested b-line may lie from the nearest grid row
B_LINE_TOLERANCE_DECADES = 0.05


def cot(W, U, bmr=0.0):
    """Dimensionless Cost of Transport (W* + BMR*)/U* (Eq. 4.9 for BMR* = 0, Eq. 4.11 otherwise).

    NaN where U ≤ 0 or an input is not finite (a swimmer that does not move has no COT).
    Works on numbers, numpy arrays and DataArrays (broadcasting ``bmr`` against ``W``).
    """
    W = W if isinstance(W, xr.DataArray) else np.asarray(W, dtype=float)
    U = U if isinstance(U, xr.DataArray) else np.asarray(U, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = (W + bmr) / U
    moving = (U > 0) & np.isfinite(value)
    return value.where(moving) if isinstance(value, xr.DataArray) else np.where(moving, value, np.nan)


def met(W, bmr):
    """Metabolic equivalent of task MET = 1 + W*/BMR* (Eq. 4.13); needs BMR* > 0."""
    if np.any(np.asarray(bmr) <= 0):
        raise ValueError("MET needs a positive BMR")
    return 1.0 + W / bmr


def dissipation_share(D_I, D_F):
    """Internal share of the dissipation D_I/D with D = D_I + D_F (D5); both are ≤ 0, the ratio is in [0, 1]."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return D_I / (D_I + D_F)


def log_span(values) -> float:
    """Decades spanned by |values| (finite, non-zero entries): log10(max|v| / min|v|)."""
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v) & (v > 0)]
    return float(np.log10(v.max() / v.min())) if v.size else float("nan")


def bmr_range(W, n: int) -> np.ndarray:
    """``n`` BMR* values log-spaced through [W*min, W*max] over the finite, positive W of the grid."""
    w = np.asarray(W, dtype=float)
    w = w[np.isfinite(w) & (w > 0)]
    if w.size == 0:
        raise ValueError("no finite positive work W on the grid")
    return np.logspace(np.log10(w.min()), np.log10(w.max()), int(n))


def line_minimum(coord, values, refine: bool = True) -> tuple[float, float, int]:
    """Minimum of ``values`` along a line of positive ``coord`` (e.g. COT along a): (x_opt, v_opt, index).

    The grid argmin over the finite values; with ``refine`` an interior minimum is refined by
    the parabola through it and its two neighbours in (log10 coord, log10 value) — COT varies
    by decades along a, so the parabola is fitted in log–log space.  (NaN, NaN, -1) if no value
    is finite.
    """
    x = np.log10(np.asarray(coord, dtype=float))
    v = np.asarray(values, dtype=float)
    ok = np.flatnonzero(np.isfinite(v) & (v > 0))
    if ok.size == 0:
        return float("nan"), float("nan"), -1
    i = int(ok[np.argmin(v[ok])])
    x_opt, v_opt = x[i], np.log10(v[i])
    if refine and 0 < i < len(v) - 1 and np.isfinite(v[i - 1]) and np.isfinite(v[i + 1]):
        xs, ys = x[i - 1 : i + 2], np.log10(v[i - 1 : i + 2])
        c2, c1, c0 = np.polyfit(xs, ys, 2)
        if c2 > 0:
            x_opt = float(np.clip(-c1 / (2 * c2), xs[0], xs[2]))
            v_opt = float(np.polyval([c2, c1, c0], x_opt))
    return float(10**x_opt), float(10**v_opt), i


def select_line(coords, value: float | str) -> tuple[int, float]:
    """Index and value of the grid row nearest to ``value`` (a number or a key of :data:`B_LINES`).

    Raises ``ValueError`` when the nearest row is more than ``B_LINE_TOLERANCE_DECADES`` away.
    """
    target = B_LINES[value] if isinstance(value, str) else float(value)
    logs = np.log10(np.asarray(coords, dtype=float))
    j = int(np.argmin(np.abs(logs - np.log10(target))))
    if abs(logs[j] - np.log10(target)) > B_LINE_TOLERANCE_DECADES:
        raise ValueError(
            f"no grid row within {B_LINE_TOLERANCE_DECADES} decades of {target:g} (nearest {10 ** logs[j]:g})"
        )
    return j, float(np.asarray(coords)[j])


def gradient_direction(
    field: xr.DataArray, x: str = "a", y: str = "b", *, weighted: bool = False
) -> tuple[float, float]:
    """Mean direction and circular spread (degrees) of ∇ log10 field in the (log10 x, log10 y) plane.

    The direction is measured from the +x axis, counter-clockwise; the spread is the circular
    standard deviation √(−2 ln R̄) of the local directions (0 when all gradients are parallel),
    over the grid points where the field is finite and positive.  Fig 4.8F's "straight and
    parallel" COT contours have a small spread.  ``weighted`` weights each direction by |∇ log10
    field|, i.e. by the density of equally spaced contour lines there (a flat region, where a plot
    draws no contour, then counts for little).
    """
    grid = field.transpose(x, y)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.log10(np.where(grid.values > 0, grid.values, np.nan))
    gx, gy = np.gradient(z, np.log10(grid[x].values), np.log10(grid[y].values))
    ok = np.isfinite(gx) & np.isfinite(gy) & (np.hypot(gx, gy) > 0)
    if not ok.any():
        return float("nan"), float("nan")
    angle = np.arctan2(gy[ok], gx[ok])
    weights = np.hypot(gx[ok], gy[ok]) if weighted else None
    C, S = np.average(np.cos(angle), weights=weights), np.average(np.sin(angle), weights=weights)
    R = min(float(np.hypot(C, S)), 1.0)
    return float(np.degrees(np.arctan2(S, C))), float(np.degrees(np.sqrt(-2 * np.log(max(R, 1e-300)))))


def energetics(sweep: xr.Dataset, *, x: str = "a", y: str = "b", work_normalisation: str = "min") -> xr.Dataset:
    """The energy maps of Fig 4.8 over a 2-D sweep (dims ``x``, ``y``).

    Variables: W, D_I, D_F, D, D_I_share = D_I/D, COT = W/U (Eq. 4.9), W_rel (W/Wmin with
    ``work_normalisation="min"``, the caption of Fig 4.8B, or W/Wmax with ``"max"``, the text;
    docs/CHOICES.md E22) and COT_rel = COT/COTmin.  Failed points are NaN.  Attributes: the
    decades spanned by W, |D_I|, |D_F| and COT, and where COT is smallest.
    """
    if work_normalisation not in ("min", "max"):
        raise ValueError(f"work_normalisation must be 'min' or 'max', got {work_normalisation!r}")
    U, W, D_I, D_F = (usable(sweep, v).transpose(x, y) for v in ("U", "W", "D_I", "D_F"))
    D = D_I + D_F
    cost = cot(W, U)
    W_ref = float(W.min() if work_normalisation == "min" else W.max())
    out = xr.Dataset(coords={x: U[x], y: U[y]})
    out["U"] = U.assign_attrs(var_attrs("swimming speed U*"))
    out["W"] = W.assign_attrs(var_attrs("actuation work W* per period"))
    out["D_I"] = D_I.assign_attrs(var_attrs("internal dissipation D*_I per period (<= 0)"))
    out["D_F"] = D_F.assign_attrs(var_attrs("fluid dissipation D*_F per period (<= 0)"))
    out["D"] = D.assign_attrs(var_attrs("total dissipation D* = D*_I + D*_F"))
    out["D_I_share"] = dissipation_share(D_I, D_F).assign_attrs(var_attrs("internal share of the dissipation D_I/D"))
    out["COT"] = cost.assign_attrs(var_attrs("Cost of Transport COT* = W*/U* (Eq. 4.9)"))
    out["W_rel"] = (W / W_ref).assign_attrs(var_attrs(f"W/W{work_normalisation} (E22)"))
    cot_min = float(cost.min())
    out["COT_rel"] = (cost / cot_min).assign_attrs(var_attrs("COT*/COT*min"))
    i, j = np.unravel_index(int(np.nanargmin(cost.values)), cost.shape)
    direction, spread = gradient_direction(cost, x, y)
    out.attrs.update(
        COT_gradient_direction_deg=direction,
        COT_gradient_spread_deg=spread,
        work_normalisation=work_normalisation,
        W_min=float(W.min()),
        W_max=float(W.max()),
        COT_min=cot_min,
        COT_min_at_x=float(U[x].values[i]),
        COT_min_at_y=float(U[y].values[j]),
        COT_min_index_x=int(i),
        COT_min_index_y=int(j),
        W_span_decades=log_span(W.values),
        D_I_span_decades=log_span(D_I.values),
        D_F_span_decades=log_span(D_F.values),
        COT_span_decades=log_span(cost.values),
        n_failed=int((~np.isfinite(U.values)).sum()),
        x=x,
        y=y,
        bmr_normalisation="none (BMR* = 0, Eq. 4.9)",
    )
    return out


def _interp_log(x_new: float, x, values) -> float:
    """Linear interpolation of ``values`` in log10 of the positive coordinate ``x``."""
    x = np.log10(np.asarray(x, dtype=float))
    v = np.asarray(values, dtype=float)
    ok = np.isfinite(v)
    if not np.isfinite(x_new) or ok.sum() == 0:
        return float("nan")
    return float(np.interp(np.log10(x_new), x[ok], v[ok]))


def _optimum_on_line(a, W_line, U_line, U_rel_line, bmr: float, refine: bool) -> dict:
    cost = cot(W_line, U_line, bmr)
    a_opt, cot_opt, i = line_minimum(a, cost, refine=refine)
    W_opt = 10 ** _interp_log(a_opt, a, np.log10(W_line))
    return {
        "a_opt": a_opt,
        "COT_opt": cot_opt,
        "index": i,
        "U_rel_opt": _interp_log(a_opt, a, U_rel_line),
        "MET_opt": float(met(W_opt, bmr)),
        "COT_line": cost,
    }


def _regime_changes(
    bmr: np.ndarray, u_rel_opt: np.ndarray, regime: np.ndarray, upper: float, lower: float
) -> list[tuple[float, int, int]]:
    """(BMR*, from, to) wherever the optimum's regime changes between consecutive scan values.

    The BMR* of a change is where U/Umax at the optimum crosses the threshold between the two
    regimes, interpolated linearly in log10 BMR*.
    """
    changes = []
    for k in range(len(bmr) - 1):
        r0, r1 = int(regime[k]), int(regime[k + 1])
        if r0 == r1 or 0 in (r0, r1):
            continue
        threshold = lower if {r0, r1} & {3} else upper
        u0, u1 = u_rel_opt[k], u_rel_opt[k + 1]
        lb0, lb1 = np.log10(bmr[k]), np.log10(bmr[k + 1])
        w = (threshold - u0) / (u1 - u0) if u1 != u0 else 0.5
        changes.append((float(10 ** (lb0 + np.clip(w, 0, 1) * (lb1 - lb0))), r0, r1))
    return changes


def _scan(a, W: xr.DataArray, U: xr.DataArray, j: int, values, refine: bool) -> tuple[list, list]:
    """For each BMR* of ``values``: the optimum on line ``j`` (:func:`_optimum_on_line`) and the COT* map."""
    W_line, U_line = W.values[:, j], U.values[:, j]
    U_rel_line = (U / float(U.max())).values[:, j]
    rows = [_optimum_on_line(a, W_line, U_line, U_rel_line, float(bmr), refine) for bmr in values]
    maps = [cot(W, U, float(bmr)) for bmr in values]
    return rows, maps


def _add_scan_maps(out: xr.Dataset, U_rel, W, maps, bmr, dims) -> None:
    """The (a, b) maps: U/Umax, W*, and per scan value COT*/COT*min (Eq. 4.11) and MET (Eq. 4.13)."""
    cot_maps = xr.concat([m / float(m.min()) for m in maps], dim="bmr").assign_coords(bmr=bmr)
    met_maps = xr.concat([met(W, float(v)) for v in bmr], dim="bmr").assign_coords(bmr=bmr)
    out["U_rel"] = U_rel.assign_attrs(var_attrs("normalised swimming speed U/Umax"))
    out["W"] = W.assign_attrs(var_attrs("actuation work W* per period"))
    out["COT_rel_map"] = cot_maps.transpose("bmr", *dims).assign_attrs(
        var_attrs("COT*/COT*min with BMR* (Eq. 4.11), per scan value")
    )
    out["MET_map"] = met_maps.transpose("bmr", *dims).assign_attrs(var_attrs("MET = 1 + W*/BMR* (Eq. 4.13)"))


def _add_scan_optima(out: xr.Dataset, rows, panel_rows, regime_opt, upper: float, lower: float, x: str) -> None:
    """The optimum on the line per BMR* of the scan and of the panels: a_opt, COT*, U/Umax, MET and regime."""
    for name, key, long_name in (
        ("a_opt", "a_opt", f"{x} minimising COT* on the line"),
        ("COT_opt", "COT_opt", "COT* at the optimum"),
        ("U_rel_opt", "U_rel_opt", "U/Umax at the optimum"),
        ("MET_opt", "MET_opt", "MET at the optimum"),
    ):
        out[name] = ("bmr", np.array([r[key] for r in rows]), var_attrs(long_name))
        out[f"{name}_panel"] = ("bmr_panel", np.array([r[key] for r in panel_rows]), var_attrs(long_name))
    flags = {
        "flag_values": np.array(sorted(REGIMES), dtype=np.int8),
        "flag_meanings": " ".join(REGIMES[c] for c in sorted(REGIMES)),
    }
    out["regime_opt"] = ("bmr", regime_opt, var_attrs("regime at the optimum", **flags))
    out["regime_opt_panel"] = (
        "bmr_panel",
        classify_speed(out["U_rel_opt_panel"].values, upper, lower),
        var_attrs("regime at the optimum (panels)"),
    )


def _add_panel_curves(
    out: xr.Dataset, panel_rows, panel_maps, panels, line_min, x: str, y: str, line_normalisation: str
) -> None:
    """Fig 4.9A–D: the COT* maps and the COT* along the line at the panels' BMR*."""
    dims = (x, y)
    out["COT_rel_panel"] = (
        xr.concat([m / float(m.min()) for m in panel_maps], dim="bmr_panel")
        .assign_coords(bmr_panel=panels)
        .transpose("bmr_panel", *dims)
        .assign_attrs(var_attrs("COT*/COT*min (Fig 4.9A, B)"))
    )
    out["COT_line_rel_panel"] = (
        ("bmr_panel", x),
        np.array([r["COT_line"] / m for r, m in zip(panel_rows, line_min)]),
        var_attrs(f"COT* along the line, normalised by its {line_normalisation} minimum"),
    )


def _add_regime_changes(out: xr.Dataset, changes) -> None:
    """Where along the scan the optimum changes regime, from which to which."""
    out["change"] = ("change", np.arange(len(changes)))
    out["bmr_change"] = (
        "change",
        np.array([c[0] for c in changes], dtype=float),
        var_attrs("BMR* where the optimum changes regime"),
    )
    out["regime_from"] = ("change", np.array([c[1] for c in changes], dtype=np.int8), var_attrs("regime below"))
    out["regime_to"] = ("change", np.array([c[2] for c in changes], dtype=np.int8), var_attrs("regime above"))


def bmr_scan(
    sweep: xr.Dataset,
    *,
    b_line: float | str = "caption",
    n_bmr: int = 41,
    panel_bmr: Sequence[float] = (0.1, 10.0),
    refine: bool = True,
    upper: float = REGIME_UPPER,
    lower: float = REGIME_LOWER,
    line_normalisation: str = "line",
    x: str = "a",
    y: str = "b",
) -> xr.Dataset:
    """Fig 4.9 and Video 4.1: the COT optimum on a line of constant ``y`` as a constant BMR* grows.

    ``b_line``: the row (docs/CHOICES.md E23): ``"caption"`` (10^-2.5, default), ``"text"`` (5e-3)
    or a number; the nearest grid row is used.  BMR* takes ``n_bmr`` values log-spaced through
    [W*min, W*max] (dim ``bmr``, Video 4.1 frames) plus the ``panel_bmr`` values of Fig 4.9A–D
    (dim ``bmr_panel``).  Along the line, COT* = (W* + BMR*)/U* (Eq. 4.11) is minimised over
    ``x`` (:func:`line_minimum`); a_opt, U/Umax and MET (Eq. 4.13) at the optimum and its
    regime (:func:`~undulate.analysis.regimes.classify_speed`) are recorded per BMR*.

    ``line_normalisation``: the COT curves of Fig 4.9C/D are divided by their minimum on the
    line (``"line"``, default) or by the minimum over the whole grid (``"grid"``).
    """
    if line_normalisation not in ("line", "grid"):
        raise ValueError(f"line_normalisation must be 'line' or 'grid', got {line_normalisation!r}")
    U, W = (usable(sweep, v).transpose(x, y) for v in ("U", "W"))
    U_rel = U / float(U.max())
    a = np.asarray(U[x].values, dtype=float)
    j, b_value = select_line(U[y].values, b_line)
    U_rel_line = U_rel.values[:, j]
    bottom = int(np.argmin(U[y].values))

    bmr = bmr_range(W.values, n_bmr)
    rows, maps = _scan(a, W, U, j, bmr, refine)
    on_bottom = np.array([np.unravel_index(int(np.nanargmin(m.values)), m.shape)[1] == bottom for m in maps])
    u_rel_opt = np.array([r["U_rel_opt"] for r in rows])
    regime_opt = classify_speed(u_rel_opt, upper, lower)
    changes = _regime_changes(bmr, u_rel_opt, regime_opt, upper, lower)

    panels = np.asarray(panel_bmr, dtype=float)
    panel_rows, panel_maps = _scan(a, W, U, j, panels, refine)
    line_min = [
        np.nanmin(r["COT_line"]) if line_normalisation == "line" else float(m.min())
        for r, m in zip(panel_rows, panel_maps)
    ]

    dims = (x, y)
    out = xr.Dataset(
        coords={
            x: U[x],
            y: U[y],
            "bmr": ("bmr", bmr, var_attrs("BMR* (Eq. 4.12), log-spaced through [W*min, W*max]")),
            "bmr_panel": ("bmr_panel", panels, var_attrs("BMR* of Fig 4.9A-D")),
        }
    )
    _add_scan_maps(out, U_rel, W, maps, bmr, dims)
    _add_scan_optima(out, rows, panel_rows, regime_opt, upper, lower, x)
    out["min_on_bottom_edge"] = ("bmr", on_bottom, var_attrs(f"global COT* minimum lies on the bottom edge {y} = min"))
    _add_panel_curves(out, panel_rows, panel_maps, panels, line_min, x, y, line_normalisation)
    out["U_rel_line"] = (x, U_rel_line, var_attrs("U/Umax along the line"))
    _add_regime_changes(out, changes)
    out.attrs.update(
        bmr_normalisation=BMR_ABSOLUTE,
        b_line=float(b_value),
        b_line_requested=str(b_line),
        b_line_index=j,
        x=x,
        y=y,
        refine=int(refine),
        line_normalisation=line_normalisation,
        upper=float(upper),
        lower=float(lower),
        fraction_min_on_bottom_edge=float(on_bottom.mean()),
        n_bmr=int(n_bmr),
        regime_changes=" ".join(f"{REGIMES[c[1]]}->{REGIMES[c[2]]}@{c[0]:.4g}" for c in changes),
    )
    return out
