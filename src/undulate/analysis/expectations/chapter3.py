"""Chapter 3 expectations (§3.5, Figs 3.5–3.10): the showcase run and the convergence study.

Row builders ``rows_<product>`` read one analysis product each (``showcase_energy``,
``convergence``); :func:`headline` is the registry's ``headline_ch3``.

What is compared (docs/CHOICES.md, "Headline bands" and "Errata of the headline table"):

* the thesis's saturation levels and its spatial exponent are properties of its solver (FEniCS
  tolerances, Picard tolerance, finite elements): they are shown as ``not-comparable`` rows, and the
  claims the thesis draws from them are compared instead — the errors stay below the bounds of
  §3.5.2 ("These orders fall well below our desired level of accuracy"), and the schemes are of the
  order they are built for (a Richardson order from three resolutions, which does not depend on
  which points a power law is fitted to nor on the reference);
* runtimes in seconds are machine-specific (``not-comparable``); the runtime ratio is compared.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np
import xarray as xr
from scipy.optimize import brentq

from ..headline import Row, compare, grid_note, in_band, reference, rows_dataset

__all__ = [
    "headline",
    "rows_showcase_energy",
    "rows_convergence",
    "richardson_order",
    "ORDER_BAND",
    "THESIS_SATURATION",
]

#: a scheme "of order k" read as a measured order that rounds to k (half an order either side)
ORDER_BAND = 0.5
#: the error bounds of §3.5.2 (ε_R, ε_U, ε_W), as printed
THESIS_BOUNDS = {"R": 1e-2, "U": 1e-3, "W": 1e-3}
#: §3.5.2's runtime comparison: no Picard at Δt = 1e-3 (218 s) against Picard at Δt = 1e-2 (250 s), N = 750,
#: k ≥ 2 (compared here at k = 2); read by these rows and by Fig 3.9's footer
THESIS_RUNTIME_N = 750
THESIS_RUNTIME_K = 2
THESIS_RUNTIME_DT = {"no_iterate": 1e-3, "iterate": 1e-2}
THESIS_RUNTIMES_S = {"no_iterate": 218.0, "iterate": 250.0}
#: the saturation levels of Fig 3.8A–C (caption: ε_R, ε_U, ε_W with Picard); read by these rows and by the
#: figure's note on why ours show no plateau at these levels
THESIS_SATURATION = {"R": 2.81e-4, "U": 1.71e-5, "W": 5.32e-8}
#: the mask width §3.4.1 prints ("sH = 0.05, sT = 0.95 and ∆s = 0.1"); the runs use the model default 0.01
#: (docs/CHOICES.md E4); read by Fig 3.4B's legend
THESIS_MASK_WIDTH = 0.1


def richardson_order(h: Sequence[float], q: Sequence[float]) -> float:
    """Observed order p from three resolutions h1 > h2 > h3 of a quantity q(h) = q* + C h^p.

    Solves (h1^p − h2^p)/(h2^p − h3^p) = (q1 − q2)/(q2 − q3) for p (for a constant ratio r = h1/h2 =
    h2/h3 this is p = log((q1 − q2)/(q2 − q3))/log r).  ``q`` may be signed values or errors against any
    common reference: the reference cancels in the differences.  NaN when the differences change sign
    (no monotone convergence) or p lies outside (0.05, 12).
    """
    h = np.asarray(h, float)
    q = np.asarray(q, float)
    if h.shape != (3,) or q.shape != (3,) or not (np.all(np.isfinite(h)) and np.all(np.isfinite(q))):
        return math.nan
    if not (h[0] > h[1] > h[2] > 0):
        raise ValueError(f"richardson_order needs h1 > h2 > h3 > 0, got {h.tolist()}")
    d1, d2 = q[0] - q[1], q[1] - q[2]
    if d1 == 0 or d2 == 0 or np.sign(d1) != np.sign(d2):
        return math.nan
    ratio = d1 / d2

    def g(p):
        return (h[0] ** p - h[1] ** p) / (h[1] ** p - h[2] ** p) - ratio

    lo, hi = 0.05, 12.0
    if g(lo) * g(hi) > 0:
        return math.nan
    return float(brentq(g, lo, hi, xtol=1e-10))


def rows_showcase_energy(showcase: xr.Dataset) -> list[Row]:
    value = {
        name: float(showcase[name].values)
        for name in (
            "U",
            "power_residual_max",
            "energy_residual_max",
            "V_change_relative",
            "D_monotone_decreasing",
            "UT_max_abs_over_U",
        )
    }
    return [
        compare(
            "3.5",
            "mean swimming speed U* of the showcase",
            0.1,
            value["U"],
            abs_tol=0.005,
            thesis="0.1",
            note="tolerance = rounding of the thesis's one significant digit",
            ruled_out="the showcase parameters are the caption's (E7); numerics as in §3.5.1",
        ),
        in_band(
            "3.5D",
            "log10 of max |e_T·∂tR| / U* over the last period",
            _log10(value["UT_max_abs_over_U"]),
            -1.5,
            -0.5,
            thesis="one order of magnitude below U",
            note="one order below read in decades: −1 ± 0.5 decade",
        ),
        in_band(
            "3.7B",
            "log10 max |power-balance residual| over the last period",
            _log10(value["power_residual_max"]),
            -math.inf,
            -1.5,
            thesis="O(1e-2)",
            note="O(1e-2) read as at most 10^-1.5; a residual has no lower bound worth testing (zero is "
            "the ideal), so the band is open below",
        ),
        in_band(
            "3.7D",
            "log10 max |energy-balance residual| (W + D − ΔV)/W(T)",
            _log10(value["energy_residual_max"]),
            -math.inf,
            -2.5,
            thesis="O(1e-3)",
            note="O(1e-3) read as at most 10^-2.5; open below as above",
        ),
        in_band(
            "3.7C",
            "log10 |ΔV| / W over the last period",
            _log10(abs(value["V_change_relative"])),
            -math.inf,
            -2.5,
            thesis="ΔV ≈ 0",
            note="≈ 0 read at the energy-balance scale, at most 10^-2.5; open below",
        ),
        in_band(
            "3.7C",
            "D(t) decreases monotonically (1 = yes)",
            value["D_monotone_decreasing"],
            1,
            1,
            thesis="D decreases monotonically",
        ),
    ]


def _log10(x: float) -> float:
    x = float(x)
    return math.log10(x) if x > 0 else (-math.inf if x == 0 else math.nan)


def _line_errors(conv: xr.Dataset, iterate: int, quantity: str, k: int, along: str) -> tuple[np.ndarray, np.ndarray]:
    """(h, ε) of BDF order k on the time line (along = "dt") or the space line (along = "N"), coarsest first,
    failed points and the reference run left out."""
    sub = conv.sel(iterate=iterate)
    line = sub["on_time_line" if along == "dt" else "on_space_line"].values.astype(bool)
    ok = line & (conv["k_point"].values == k) & (conv["failed"].values == 0)
    ref = int(sub["reference_point"].values)
    if ref >= 0:
        ok[ref] = False
    h = conv["dt"].values[ok] if along == "dt" else 1.0 / conv["N"].values[ok].astype(float)
    e = sub["error"].sel(quantity=quantity).values[ok]
    order = np.argsort(-h)
    return h[order], e[order]


def _order(conv: xr.Dataset, iterate: int, k: int, along: str) -> float:
    """Median over R, U, W of the Richardson order from the three coarsest resolutions of a line."""
    orders = []
    for q in ("R", "U", "W"):
        h, e = _line_errors(conv, iterate, q, k, along)
        finite = np.isfinite(e)
        h, e = h[finite], e[finite]
        if len(h) >= 3:
            orders.append(richardson_order(h[:3], e[:3]))
    orders = [o for o in orders if math.isfinite(o)]
    return float(np.median(orders)) if orders else math.nan


def _at_resolution(conv: xr.Dataset, iterate: int, dt: float, N: int, k_min: int) -> float:
    """Largest ε/bound over R, U, W and k ≥ k_min at one (Δt, N); NaN if the grid lacks the point."""
    sel = (
        np.isclose(conv["dt"].values, dt)
        & (conv["N"].values == N)
        & (conv["k_point"].values >= k_min)
        & (conv["point_iterate"].values == iterate)
        & (conv["failed"].values == 0)
    )
    if not sel.any():
        return math.nan
    sub = conv.sel(iterate=iterate)
    return float(max(np.nanmax(sub["error"].sel(quantity=q).values[sel]) / THESIS_BOUNDS[q] for q in THESIS_BOUNDS))


def _wall_time(conv: xr.Dataset, iterate: int, dt: float, N: int, k: int) -> float:
    sel = np.flatnonzero(
        np.isclose(conv["dt"].values, dt)
        & (conv["N"].values == N)
        & (conv["k_point"].values == k)
        & (conv["point_iterate"].values == iterate)
        & (conv["runtime_failed"].values == 0)
    )
    return float(conv["wall_time"].values[sel[0]]) if sel.size else math.nan


#: the saturation floors of Fig 3.8A-C exist for k > 1 only (§3.5.2); the "below the bounds" rows compare those
FLOOR_K_MIN = 2


def _runtime_ruled_out(conv: xr.Dataset) -> str:
    """What the runtime-ratio row has ruled out: the ratio per Δt, its spread, and the thesis's own comparison."""
    keys = zip(conv["dt"].values, conv["N"].values, conv["k_point"].values)
    pairs: dict[tuple, dict[int, float]] = {}
    for key, it, wall, bad in zip(
        keys, conv["point_iterate"].values, conv["wall_time"].values, conv["runtime_failed"].values
    ):
        if not bad and np.isfinite(wall):
            pairs.setdefault(tuple(float(v) for v in key), {})[int(it)] = float(wall)
    ratio = {key: v[1] / v[0] for key, v in pairs.items() if 0 in v and 1 in v and v[0] > 0}
    if not ratio:
        return ""
    per_dt = ", ".join(
        f"{np.median([r for key, r in ratio.items() if key[0] == dt]):.2f} at Δt = {dt:g}"
        for dt in sorted({key[0] for key in ratio})
    )
    values = np.array(list(ratio.values()))
    ours = _wall_time(conv, 0, THESIS_RUNTIME_DT["no_iterate"], THESIS_RUNTIME_N, THESIS_RUNTIME_K) / _wall_time(
        conv, 1, THESIS_RUNTIME_DT["iterate"], THESIS_RUNTIME_N, THESIS_RUNTIME_K
    )
    steps = {name: 1 / dt for name, dt in THESIS_RUNTIME_DT.items()}
    thesis_per_step = (THESIS_RUNTIMES_S["iterate"] / steps["iterate"]) / (
        THESIS_RUNTIMES_S["no_iterate"] / steps["no_iterate"]
    )
    return (
        f"the ratio per Δt ({per_dt}; {len(values)} pairs from {values.min():.2f} to {values.max():.2f}, CPU clock of "
        f"a shared machine): our Newton iteration costs a few per cent per step and converges at once at small "
        f"Δt, where the thesis's Picard step costs {thesis_per_step:.1f} times a linear step (§3.5.2: 250 s at "
        f"Δt = 1e-2 against 218 s at 1e-3 without); at the thesis's own comparison (no iteration at Δt = 1e-3, "
        f"iteration at 1e-2, N = {THESIS_RUNTIME_N}, k = {THESIS_RUNTIME_K}) skipping takes {ours:.2f} times as "
        "long here, so the 10 % gain is a property of the thesis's solver"
    )


def _rows_orders_3_8(conv: xr.Dataset) -> list[Row]:
    """Fig 3.8: the temporal and spatial convergence slopes and Richardson orders."""
    picard = conv.sel(iterate=1)
    rows: list[Row] = []
    fit_note = "mean over ε_R, ε_U, ε_W of the power-law fits (analysis product convergence; E37)"
    for k, thesis_value, text in ((1, 1.00, "1.00"), (2, 2.06, "2.06 (text) / 2.08 (caption)")):
        slope = float(picard["mean_time_slope"].sel(k=k).values) if k in picard["k"].values else math.nan
        rows.append(
            compare(
                "3.8",
                f"temporal convergence slope, k = {k}",
                thesis_value,
                slope,
                abs_tol=0.1,
                thesis=text,
                note=fit_note + "; the same BDF-k scheme as the thesis",
                ruled_out="the fit window is the power-law part found by the saturation detector",
            )
        )
        rows.append(
            in_band(
                "3.8",
                f"temporal Richardson order, k = {k} (three coarsest Δt, N = N_max)",
                _order(conv, 1, k, "dt"),
                k - ORDER_BAND,
                k + ORDER_BAND,
                thesis=f"O(Δt^{k}) (§3.5.2)",
                note="an order k read as a measured order that rounds to k",
                ruled_out="the three coarsest Δt lie before the plateau on the full grid",
            )
        )
    space_orders = [_order(conv, 1, int(k), "N") for k in conv["k"].values if int(k) >= 2]
    space_orders = [o for o in space_orders if math.isfinite(o)]
    rows.append(
        reference(
            "3.8",
            "spatial convergence exponent (power-law fit against the N = 1000 reference)",
            2.18,
            float(picard["mean_space_slope"].values),
            thesis="2.18 (caption: −2.18)",
            compared_instead="the spatial Richardson order (next row): the fitted exponent of two "
            "second-order schemes depends on the points fitted and the reference; "
            "ours are staggered finite differences, the thesis's finite elements",
            note=fit_note,
        )
    )
    rows.append(
        in_band(
            "3.8",
            "spatial Richardson order (three coarsest N, Δt = Δt_min; median over k ≥ 2)",
            float(np.median(space_orders)) if space_orders else math.nan,
            2 - ORDER_BAND,
            2 + ORDER_BAND,
            thesis="second order (β = 2.18 > 2, §3.5.2)",
            note="the thesis's fitted 2.18 read as a second-order scheme",
            ruled_out="k ≥ 2 only (k = 1's time error is a floor at Δt_min, Fig 3.8F)",
        )
    )
    return rows


def _rows_error_floors_3_8(conv: xr.Dataset) -> list[Row]:
    """Fig 3.8: the saturation levels of the errors and their floors against the bounds of §3.5.2."""
    picard = conv.sel(iterate=1)
    rows: list[Row] = []
    for quantity, level in THESIS_SATURATION.items():
        reproduced = float(picard["saturation"].sel(quantity=quantity).values)
        rows.append(
            reference(
                "3.8",
                f"saturation level of ε_{quantity} (Picard)",
                level,
                reproduced if reproduced > 0 else math.nan,
                thesis=f"{level:g}",
                compared_instead=f"ε_{quantity} at the smallest Δt below its bound (next rows): the "
                "thesis's floor is its linear-solver and Picard tolerance (§3.5.2, "
                "E20), ours Newton to 1e-7 against a same-scheme reference",
                note="" if reproduced > 0 else "no saturation plateau on this grid",
            )
        )
    for quantity, bound in THESIS_BOUNDS.items():
        worst, first = [], math.nan
        for k in conv["k"].values:
            h, e = _line_errors(conv, 1, quantity, int(k), "dt")
            if len(e) and np.isfinite(e[-1]):
                if int(k) >= FLOOR_K_MIN:
                    worst.append(e[-1])
                else:
                    first = float(e[-1])
        rows.append(
            in_band(
                "3.8",
                f"log10 max over k ≥ {FLOOR_K_MIN} of ε_{quantity} at the smallest Δt (Picard) − log10 bound",
                _log10(max(worst)) - math.log10(bound) if worst else math.nan,
                -math.inf,
                0.0,
                thesis=f"the floors fall well below the bound {bound:g} (§3.5.2)",
                note=f"an upper bound: open below; k > 1 only, the orders that saturate (§3.5.2 'For k = 1, all three "
                f"errors decrease linearly over the full range of ∆t … For k > 1 … they plateau'); k = 1 at the "
                f"smallest Δt: ε_{quantity} = {first:.2g}",
                ruled_out="the reference and the line come from the same sweep",
            )
        )
    return rows


def _rows_bounds_met(conv: xr.Dataset) -> list[Row]:
    """Figs 3.8, 3.10: where the errors stay within the bounds, and ε_W flat in N for k = 1 (Fig 3.8F)."""
    picard = conv.sel(iterate=1)
    rows: list[Row] = []
    k_high = [int(k) for k in conv["k"].values if int(k) >= 3]
    met = picard["bound_met_time_line"].sel(k=k_high).values if k_high else np.array([])
    rows.append(
        in_band(
            "3.8",
            "fraction of (k ≥ 3, quantity) time lines within the bounds (Picard)",
            float(np.nanmean(met)) if np.isfinite(met).any() else math.nan,
            1.0,
            1.0,
            thesis="with Picard, k ≥ 3 stays below the bounds for all Δt",
            ruled_out="every Δt of the line counts, as the thesis says 'for all Δt'",
        )
    )
    rows.append(
        in_band(
            "3.8",
            "max ε/bound at N = 750, Δt = Δt_min, k ≥ 2 (Picard)",
            _at_resolution(conv, 1, float(picard["dt_min"].values), 750, 2),
            0.0,
            1.0,
            thesis="N = 750 meets the bounds",
            note="a ratio to the bound: 1 is the bound itself",
            ruled_out="NaN means the grid has no N = 750 point on the space line",
        )
    )
    rows.append(
        in_band(
            "3.10",
            "max ε/bound at Δt = 1e-3, N = 750, k ≥ 2 (no Picard)",
            _at_resolution(conv, 0, 1e-3, 750, 2),
            0.0,
            1.0,
            thesis="Δt = 1e-3, N = 750, k ≥ 2 comfortably below the bounds",
            note="a ratio to the bound",
            ruled_out="NaN means the grid has no (1e-3, 750) point",
        )
    )
    # "for k = 1, ε_W remains constant while N increases" (Fig 3.8F)
    h, e = _line_errors(conv, 1, "W", 1, "N")
    ok = np.isfinite(e) & (e > 0)
    flat = float(np.polyfit(np.log10(h[ok]), np.log10(e[ok]), 1)[0]) if ok.sum() >= 2 else math.nan
    rows.append(
        in_band(
            "3.8F",
            "slope of log ε_W against log(1/N) for k = 1",
            flat,
            -0.5,
            0.5,
            thesis="ε_W constant in N for k = 1",
            note="constant read as |slope| below 0.5, the analysis's saturation threshold (min_slope)",
            ruled_out="the k = 1 time error at Δt_min dominates, as the thesis explains",
        )
    )
    return rows


def _rows_runtime(conv: xr.Dataset) -> list[Row]:
    """Figs 3.9, 3.10: the runtime gain of skipping Picard and the thesis's run times."""
    rows: list[Row] = []
    rows.append(
        in_band(
            "3.9",
            "runtime with / without Picard, median at matched (Δt, N, k)",
            float(conv["runtime_ratio_median"].values),
            1.1,
            math.inf,
            thesis="skipping Picard gives at least a 10 % gain in runtime",
            note="'at least' is one-sided: open above",
            ruled_out=_runtime_ruled_out(conv),
        )
    )
    # the two run times of §3.5.2's comparison: (key of THESIS_RUNTIMES_S, point_iterate, quantity)
    for key, iterate, quantity in (
        ("no_iterate", 0, "T_run at Δt = 1e-3, N = 750, k = 2, no Picard [s]"),
        ("iterate", 1, "T_run at Δt = 1e-2, N = 750, k = 2, Picard [s]"),
    ):
        rows.append(
            reference(
                "3.10",
                quantity,
                THESIS_RUNTIMES_S[key],
                _wall_time(conv, iterate, THESIS_RUNTIME_DT[key], THESIS_RUNTIME_N, THESIS_RUNTIME_K),
                thesis=f"{THESIS_RUNTIMES_S[key]:g} s",
                compared_instead="the runtime ratio with/without Picard (seconds are the machine's)",
            )
        )
    return rows


def rows_convergence(conv: xr.Dataset) -> list[Row]:
    """Rows of Figs 3.8–3.10 from the ``convergence`` product (the convergence sweep)."""
    return _rows_orders_3_8(conv) + _rows_error_floors_3_8(conv) + _rows_bounds_met(conv) + _rows_runtime(conv)


def headline(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Analysis ``headline_ch3``: Chapter 3's rows.  Inputs ``showcase_energy`` and ``convergence`` (each
    optional: a missing product drops its rows).  Option ``grid_note``: appended to every row that is not
    reproduced (e.g. that the smoke grid ran)."""
    rows: list[Row] = []
    if inputs.get("showcase_energy") is not None:
        rows += rows_showcase_energy(inputs["showcase_energy"])
    if inputs.get("convergence") is not None:
        rows += rows_convergence(inputs["convergence"])
    return rows_dataset(grid_note(rows, options, "headline_ch3"), chapter="3")
