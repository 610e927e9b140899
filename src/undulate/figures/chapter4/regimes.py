"""Figs 4.5–4.7: the regimes I/II/III over (a, b), their boundaries and thresholds, and the centrelines of the representative points."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ...analysis.waves.conventions import S_CUT_TEXT
from .. import FigureResult, maps, style
from .common import (
    canvas,
    colour_limits,
    cut_label,
    draw_map,
    failed_count,
    maps_s_cut,
    no_wavelength_note,
    phase_spread_map,
    regime_cells,
    regime_lines,
    stacked_canvas,
)

__all__ = ["fig4_5", "fig4_6", "fig4_7"]


#: which threshold attribute of the regimes product each boundary line is the contour of, and its label:
#: the U/Umax boundaries of the regimes, and the homogeneity line σA/Ā = 0.15 that splits regime II
BOUNDARY_THRESHOLDS = {
    "U_upper": ("upper", r"$U/U_\max = {:g}$"),
    "U_lower": ("lower", r"$U/U_\max = {:g}$"),
    "homogeneous": ("homogeneity_threshold", r"$\sigma_A/\bar A = {:g}$"),
}


#: the size (points) of a boundary's label on a still figure
LINE_LABEL_PT = 6.5


def label_regime_lines(
    ax, reg: xr.Dataset, lines: Mapping[str, list], fontsize: float = LINE_LABEL_PT
) -> dict[str, str]:
    """Write each boundary's value (the product's threshold attribute) beside its longest piece, where the
    label covers no other line; the layout must be final (one draw for all labels).  {name: text}."""
    texts = {}
    for name, (key, template) in BOUNDARY_THRESHOLDS.items():
        pieces = [ln for ln in lines.get(name, []) if len(ln.get_xdata()) > 1]
        if not pieces or key not in reg.attrs:
            continue
        longest = max(pieces, key=lambda ln: np.ptp(ln.get_xdata()) + np.ptp(ln.get_ydata()))
        text = template.format(float(reg.attrs[key]))
        style.place_beside(
            ax,
            longest,
            text,
            gap=2.0,
            draw=False,
            fontsize=fontsize,
            color=maps.LINE_STYLES[name]["color"],
            bbox=dict(boxstyle="round,pad=0.12", fc="white", ec="none", alpha=0.85),
            zorder=11,
        )
        texts[name] = text
    return texts


def fig4_5(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.5: φ̄ (A), Ā/A0 (B), U/Umax (C) and the regimes I/II/III (D), with the U/Umax boundaries."""
    reg = inputs["regimes"]
    fig, ax = canvas([["A", "B"], ["C", "D"]], style.DOUBLE_COLUMN, 5.0)
    lines = {}
    for key, name in (("A", "phase_lag_mean"), ("B", "A_rel"), ("C", "U_rel")):
        draw_map(ax[key], reg, name)
        lines[key] = regime_lines(ax[key], reg)
    counts = regime_cells(ax["D"], reg, "regime")
    lines["D"] = regime_lines(ax["D"], reg)
    style.lay_out(fig)  # the final layout, once for all the boundary labels
    labels = {key: label_regime_lines(ax[key], reg, found) for key, found in lines.items()}
    info = {
        "regime_counts": counts,
        "U_max": float(reg.attrs["U_max"]),
        "U_max_at": [float(reg.attrs["U_max_at_x"]), float(reg.attrs["U_max_at_y"])],
        "thresholds": [float(reg.attrs["upper"]), float(reg.attrs["lower"])],
        "boundary_labels": labels,
    }
    return FigureResult(fig, info, n_failed=failed_count(reg))


def fig4_6(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.6: σφ (A), σA/Ā (B), σλ/λ̄ (C; white where no λ exists), λ̄/λ0 with σA/Ā = 0.15 (D) and the
    combined regimes Ia, IIa, IIb, III (E)."""
    reg = inputs["regimes"]
    fig, ax = stacked_canvas(
        [([["A", "B"], ["C", "D"]], {}), ([[".", "E", "."]], {"width_ratios": [1, 2, 1]})],
        style.DOUBLE_COLUMN,
        7.6,
        height_ratios=[2, 1],
    )
    phase_spread_map(ax["A"], reg)
    draw_map(ax["B"], reg, "sigma_A_rel")
    s_cut = maps_s_cut(reg)
    handles = {
        key: draw_map(ax[key], reg, name, label=cut_label(name, s_cut), robust=True)
        for key, name in (("C", "lam_spread"), ("D", "lam_rel"))
    }
    homogeneous = {key: {"homogeneous": maps.draw_line(ax[key], reg, "homogeneous")} for key in "BD"}
    counts = regime_cells(ax["E"], reg, "regime_combined")
    e_lines = regime_lines(ax["E"], reg, homogeneous=True)
    white_note = no_wavelength_note(reg, "lam_spread", s_cut)
    ax["C"].set_title(white_note, fontsize=6.5, loc="right")
    # every line labelled beside itself, as the U/Umax boundaries are (the green line of B, D and E alike)
    style.lay_out(fig)
    for key, found in homogeneous.items():
        label_regime_lines(ax[key], reg, found)
    boundary_labels = label_regime_lines(ax["E"], reg, e_lines)
    info = {
        "regime_counts": counts,
        "homogeneity_threshold": float(reg.attrs["homogeneity_threshold"]),
        "n_without_wavelength": int(np.isnan(reg["lam_spread"].values).sum()),
        "n_backward_wave": int(reg.attrs.get("n_backward_wave", 0)),
        "s_cut": s_cut,
        "s_cut_thesis": S_CUT_TEXT,
        "white_note": white_note,
        "boundary_labels": boundary_labels,
        "colour_limits": colour_limits(handles),
    }
    if counts.get("Ib"):
        info["note"] = f"{counts['Ib']} heterogeneous pass-through points (class Ib, not shown in the thesis)"
    return FigureResult(fig, info, n_failed=failed_count(reg))


def fig4_7(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.7: combined regimes with the four representative points (A) and their centrelines at six
    times of the last period (B–E, same vertical range)."""
    reg, snap = inputs["regimes"], inputs["regime_snapshots"]
    fig, ax = canvas([["A", "B", "C"], ["A", "D", "E"]], style.DOUBLE_COLUMN, 4.4, width_ratios=[1.7, 1, 1])
    regime_cells(ax["A"], reg, "regime_combined")
    regime_lines(ax["A"], reg, homogeneous=True)
    maps.mark_points(ax["A"], snap["a"].values, snap["b"].values, marker="o", colour="black", size=5)
    for a, b, label in zip(snap["a"].values, snap["b"].values, snap["label"].values):
        ax["A"].annotate(
            str(label),
            (math.log10(a), math.log10(b)),
            xytext=(4, 3),
            textcoords="offset points",
            fontsize=7.5,
            fontweight="bold",
            path_effects=maps.halo(2.5),  # readable on the darkest regime's colour too
        )
    by_label = {str(label): i for i, label in enumerate(snap["label"].values)}
    colours = style.discrete_colours(snap.sizes["snapshot"])
    r2 = snap["r2"].values
    span = np.nanmax(np.abs(r2 - np.nanmean(r2, axis=(1, 2), keepdims=True))) * 1.1
    info: dict[str, Any] = {"points": {}}
    for key, label in zip("BCDE", ("I", "IIa", "IIb", "III")):
        axis = ax[key]
        if label not in by_label:
            axis.text(0.5, 0.5, f"no {label} point on the grid", transform=axis.transAxes, ha="center", va="center")
            continue
        i = by_label[label]
        centre = float(np.nanmean(r2[i]))
        for k, colour in enumerate(colours):
            axis.plot(
                snap["r3"].values[i, k],
                r2[i, k],
                color=colour,
                lw=1.3,
                label=rf"$t = {snap['t_snapshot'].values[k]:.2f}$",
            )
        axis.set_ylim(centre - span, centre + span)
        axis.set_title(
            # one format for the four points, the map's decades
            rf"{label}: $a = 10^{{{math.log10(snap['a'].values[i]):.1f}}},\ "
            rf"b = 10^{{{math.log10(snap['b'].values[i]):.1f}}}$",
            fontsize=7,
            loc="right",
        )
        axis.set_xlabel(r"$r_3\,/\,L_0$")
        axis.set_ylabel(r"$r_2\,/\,L_0$")
        info["points"][label] = {
            "a": float(snap["a"].values[i]),
            "b": float(snap["b"].values[i]),
            "half_width": float(snap["half_width"].values[i]),
            "end_ratio": float(snap["end_ratio"].values[i]),
        }
    # one legend for the four panels, below them (inside a panel it covered centrelines)
    handles, labels = ax["E"].get_legend_handles_labels() if by_label else ([], [])
    if handles:
        fig.legend(
            handles,
            labels,
            loc="outside lower right",
            fontsize=6.5,
            ncols=len(handles),
            handlelength=1.2,
            columnspacing=0.8,
        )
    n_failed = failed_count(reg) + int(snap.attrs.get("n_failed", 0))
    return FigureResult(fig, info, n_failed=n_failed)
