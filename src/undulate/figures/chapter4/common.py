"""Chapter 4 figures: the map labels and colours, the panel canvases, the regime cells and lines and the map helpers that more than one figure group uses."""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from ...analysis.regimes import classify_homogeneity, classify_speed, combine_regimes
from ...analysis.waves.conventions import S_CUT_CODE, S_CUT_TEXT
from .. import maps, style

OPTIMUM_COLOUR = "#d62728"
#: the map labels of the (a, b) fields
MAP_LABELS = {
    "phase_lag_mean": r"$\bar\varphi$ / rad",
    "A_rel": r"$\bar A\,/\,A_0$",
    "lam_rel": r"$\bar\lambda\,/\,\lambda_0$",
    "lam_spread": r"$\sigma_\lambda\,/\,\bar\lambda$",
    "U_rel": r"$U\,/\,U_\mathrm{max}$",
    "sigma_A_rel": r"$\sigma_A\,/\,\bar A$",
}
COT_LABEL = r"$\log_{10}\,\mathrm{COT}/\mathrm{COT}_\mathrm{min}$"


def canvas(mosaic, width: float, height: float, labels: Sequence[str] | None = None, **kw):
    """A styled constrained-layout figure from a subplot mosaic, with bold panel letters."""
    return stacked_canvas([(mosaic, kw)], width, height, labels=labels)


def stacked_canvas(
    parts: Sequence[tuple[list, dict]],
    width: float,
    height: float,
    height_ratios: Sequence[float] | None = None,
    labels: Sequence[str] | None = None,
):
    """Mosaics stacked in sub-figures (each with its own column layout), with bold panel letters.

    ``parts`` is a list of ``(mosaic, subplot_mosaic keywords)``; panels named ``"."`` are empty.
    Sub-figures keep, e.g., a wide panel with several y axes from widening the maps above it.
    """
    style.apply()
    fig = plt.figure(figsize=(width, height), layout="constrained")
    rows = fig.subfigures(len(parts), 1, height_ratios=height_ratios) if len(parts) > 1 else [fig]
    axes: dict = {}
    for sub, (mosaic, kw) in zip(np.atleast_1d(rows), parts):
        axes.update(sub.subplot_mosaic(mosaic, **kw))
    names = labels if labels is not None else sorted(k for k in axes if len(k) == 1)
    style.label_panels([axes[k] for k in names], list(names))
    return fig, axes


def draw_map(ax, reg: xr.Dataset, name: str, *, label: str | None = None, **kw) -> maps.MapHandle:
    return maps.filled_map(
        ax, reg[name], cbar_label=label or MAP_LABELS.get(name, name), failed=reg.get("failed"), **kw
    )


#: regime cells are drawn on a grid this many times finer than the sweep's (see regime_cells)
REGIME_REFINE = 8


def refined_regimes(reg: xr.Dataset, name: str = "regime_combined", factor: int = REGIME_REFINE) -> xr.DataArray:
    """The regime codes ``name`` ("regime" or "regime_combined") on a grid ``factor`` times finer, classified
    with the analysis's thresholds from U/Umax (and σA/Ā) interpolated bilinearly in plotting coordinates.

    The boundary lines drawn over a regime map are contours of these fields with linear interpolation
    along the cell edges; cells of the sweep's own grid end half a grid step from the points instead, so
    their staircase poked past the lines (Fig 4.7A).  On the finer grid the cells end within 1/``factor``
    of a step from the lines.  At the sweep's points the codes are unchanged; next to a failed point
    (no interpolation) the nearest point's code is kept."""
    from scipy.interpolate import RegularGridInterpolator

    x, y = reg.attrs.get("x", "a"), reg.attrs.get("y", "b")
    log_x, log_y = reg.attrs.get("x_transform") == "log10", reg.attrs.get("y_transform") == "log10"
    codes = reg[name].transpose(x, y)
    xs, ys = maps.plot_coordinate(codes[x].values, log_x), maps.plot_coordinate(codes[y].values, log_y)
    fx = np.linspace(xs[0], xs[-1], factor * (len(xs) - 1) + 1)
    fy = np.linspace(ys[0], ys[-1], factor * (len(ys) - 1) + 1)
    mesh = np.stack(np.meshgrid(fx, fy, indexing="ij"), axis=-1)

    def fine(field):
        values = np.asarray(reg[field].transpose(x, y).values, dtype=float)
        return RegularGridInterpolator((xs, ys), values, method="linear")(mesh)

    speed = classify_speed(fine("U_rel"), float(reg.attrs["upper"]), float(reg.attrs["lower"]))
    out = speed
    if name == "regime_combined":
        homogeneity = classify_homogeneity(fine("sigma_A_rel"), float(reg.attrs["homogeneity_threshold"]))
        out = combine_regimes(speed, homogeneity)
    nearest = RegularGridInterpolator((xs, ys), codes.values.astype(float), method="nearest")(mesh)
    out = np.where(out == 0, nearest, out).astype(np.int8)
    to_data = (lambda v: 10.0**v) if log_x else (lambda v: v)
    to_data_y = (lambda v: 10.0**v) if log_y else (lambda v: v)
    return xr.DataArray(out, dims=(x, y), coords={x: to_data(fx), y: to_data_y(fy)}, attrs=codes.attrs)


def regime_cells(ax, reg: xr.Dataset, name: str) -> dict[str, int]:
    """The regime map ``name`` drawn on the refined grid (cells end at the boundary lines); returns the
    counts of the sweep's own points per regime."""
    return maps.categorical_map(ax, reg[name], cells=refined_regimes(reg, name))


def regime_lines(ax, reg: xr.Dataset, homogeneous: bool = False) -> dict[str, list]:
    """Draw the stored regime boundaries; {line name: its pieces}."""
    names = ["U_upper", "U_lower"] + (["homogeneous"] if homogeneous and "homogeneous_x" in reg else [])
    return {name: maps.draw_line(ax, reg, name) for name in names}


#: where a reader finds why the maps' cutoff is not the thesis's text's
S_CUT_SECTION = '"E15 — wavelength cutoff"'


def no_wavelength_note(reg: xr.Dataset, name: str, s_cut: float) -> str:
    """What the white cells of a wavelength map are, and its cutoff against the thesis's, with the section
    of docs/CHOICES.md that says why (E15)."""
    field = np.asarray(reg[name].values, dtype=float)
    failed = np.asarray(reg["failed"].values, dtype=bool) if "failed" in reg else np.zeros(field.shape, bool)
    n_white = int((np.isnan(field) & ~failed).sum())
    cut = f"s_cut = {s_cut:g} (thesis {S_CUT_TEXT:g}; docs/CHOICES.md,\n{S_CUT_SECTION})"
    if not n_white:
        return cut
    return f"white: λ̄ undefined ({n_white} points,\nwave reverses within s ≤ s_cut)\n{cut}"


def finite_range(da) -> list[float]:
    v = np.asarray(da, dtype=float)
    v = v[np.isfinite(v)]
    return [float(v.min()), float(v.max())] if v.size else [math.nan, math.nan]


def phase_spread_map(ax, reg: xr.Dataset) -> maps.MapHandle:
    """σφ on a log10 colour scale: it spans five decades, and its a-threshold and its decrease with b
    (§4.2) are invisible on a linear scale dominated by the largest values."""
    return draw_map(ax, reg, "phase_lag_std", log_values=True, label=r"$\log_{10}\,\sigma_\varphi$ / rad")


def decade_text(value: float) -> str:
    """A grid value for a label: 10^{x.x} when it is a tenth of a decade (the grids' spacing), else 3 digits."""
    exponent = math.log10(float(value))
    if abs(exponent * 10 - round(exponent * 10)) < 1e-6 and abs(exponent) >= 2:
        return rf"10^{{{round(exponent, 1):g}}}"
    text = f"{float(value):.3g}"
    if "e" in text:  # 2e+03 → 2 × 10^{3} (math text; never matplotlib's e-notation in a label)
        mantissa, power = text.split("e")
        return rf"{mantissa} \times 10^{{{int(power)}}}"
    return text


def failed_count(reg: xr.Dataset) -> int:
    return int(np.asarray(reg["failed"].values, dtype=bool).sum()) if "failed" in reg else 0


def maps_s_cut(reg: xr.Dataset) -> float:
    """The anterior cutoff of the λ̄ maps: the regimes product's ``s_cut`` when it records one, else the
    per-point kinematics' default (analysis.waves, docs/CHOICES.md E15)."""
    return float(reg.attrs.get("s_cut", reg["lam_rel"].attrs.get("s_cut", S_CUT_CODE)))


# Figs 4.5–4.7: regimes


def cut_label(name: str, s_cut: float) -> str:
    """A wavelength map's colour-bar label with its anterior cutoff."""
    return MAP_LABELS[name] + rf" ($s \leq {s_cut:g}$)"


def colour_limits(handles: Mapping[str, maps.MapHandle]) -> dict:
    """Sidecar entry: each map's colour range and whether robust limits clipped values."""
    return {
        key: {
            "levels": [float(h.levels[0]), float(h.levels[-1])],
            "clipped": bool(h.clipped),
            "rule": (
                f"{maps.ROBUST_PERCENTILES[0]:g}-{maps.ROBUST_PERCENTILES[1]:g}th percentile"
                if h.clipped
                else "full range"
            ),
        }
        for key, h in handles.items()
    }
