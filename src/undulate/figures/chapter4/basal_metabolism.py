"""Fig 4.9 and Video 4.1: the COT with a constant basal metabolic rate BMR* (Eq. 4.11), its optimum along the b-line and the MET."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ...analysis.regimes import REGIMES
from .. import FigureResult, maps, style
from .common import (
    COT_LABEL,
    OPTIMUM_COLOUR,
    canvas,
    decade_text,
    failed_count,
    finite_range,
    regime_lines,
    stacked_canvas,
)

__all__ = ["fig4_9", "video4_1"]


#: Fig 4.9E: U/Umax red, a_opt yellow (dark goldenrod, visible in grey), MET green
SCAN_COLOURS = {"U": "#d62728", "a": "#b8860b", "MET": "#1a7f37"}
#: Figs 4.9A/B normalise by the map's minimum, 4.9C/D (bmr_scan line_normalisation) by the b-line's
COT_MAP_LABEL = r"$\log_{10}\,\mathrm{COT}/\mathrm{COT}_\mathrm{min,map}$"
COT_LINE_LABELS = {
    "line": r"COT / COT$_\mathrm{min,line}$",
    "map": r"COT / COT$_\mathrm{min,map}$",
    "global": r"COT / COT$_\mathrm{min,map}$",
}
#: the thesis's reading of Video 4.1 (§4.3): the MET at the optimum falls by three decades
THESIS_MET_DECADES = 3.0


#: the b-line of Figs 4.9A/B and Video 4.1 (thesis: dashed)
B_LINE_STYLE = {"color": OPTIMUM_COLOUR, "ls": (0, (5, 2.5)), "lw": 1.4}


def _b_line_and_optimum(ax, scan: xr.Dataset, a_opt: float, label: bool = True):
    """The b-line (dashed on a white underlay) and the optimum's cross on it; ``label``: its value at the
    end away from the cross.  Returns the dashed line."""
    b_value = float(scan.attrs["b_line"])
    b_line = math.log10(b_value)
    ax.axhline(b_line, color="white", lw=B_LINE_STYLE["lw"] + 1.8, alpha=0.85)  # solid underlay of the dashes
    dashed = ax.axhline(b_line, **B_LINE_STYLE)
    if label:
        _b_line_end_label(ax, scan, a_opt)
    if math.isfinite(a_opt):
        ax.plot(
            math.log10(a_opt), b_line, "x", color=OPTIMUM_COLOUR, ms=9, mew=2.2, zorder=7, path_effects=maps.halo(4.0)
        )
    return dashed


_B_LABEL_STYLE = {"fontsize": 7, "color": OPTIMUM_COLOUR, "path_effects": maps.halo(2.5), "zorder": 8}


def _b_line_end_label(ax, scan: xr.Dataset, a_opt: float):
    """The b-line's value at the end of the line away from the optimum's cross."""
    b_value = float(scan.attrs["b_line"])
    left = not (math.isfinite(a_opt) and math.log10(a_opt) < np.mean(ax.get_xlim()))
    return ax.text(
        0.02 if left else 0.98,
        math.log10(b_value),
        rf"$b = {decade_text(b_value)}$",
        transform=ax.get_yaxis_transform(),
        ha="left" if left else "right",
        va="bottom",
        **_B_LABEL_STYLE,
    )


def _b_line_label_clear(ax, line, scan: xr.Dataset, a_opt: float):
    """The b-line's value beside the line where it covers neither a regime line nor a marker (at a fixed
    end it sat on the regime lines of Fig 4.9A/B); else at the end away from the cross."""
    return style.place_beside(
        ax,
        line,
        rf"$b = {decade_text(float(scan.attrs['b_line']))}$",
        fallback=lambda: _b_line_end_label(ax, scan, a_opt),
        **_B_LABEL_STYLE,
    )


def _regime_name(code) -> str:
    return REGIMES.get(int(code), "undefined")


def fig4_9(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.9: COT with a constant BMR* (Eq. 4.11): maps at two BMR* (A, B), COT and U/Umax along the
    b-line (C, D) and the optimum against BMR* (E)."""
    reg, scan = inputs["regimes"], inputs["bmr_scan"]
    fig, ax = stacked_canvas([([["A", "B"]], {}), ([["C", "D"]], {}), ([["E"]], {})], style.DOUBLE_COLUMN, 7.8)
    log_a = np.log10(scan["a"].values)
    info: dict[str, Any] = {
        "b_line": float(scan.attrs["b_line"]),
        "bmr_normalisation": scan.attrs["bmr_normalisation"],
        "panels": {},
    }
    b_lines = []
    for k, (map_key, line_key) in enumerate((("A", "C"), ("B", "D"))):
        bmr = float(scan["bmr_panel"].values[k])
        a_opt = float(scan["a_opt_panel"].values[k])
        maps.filled_map(
            ax[map_key],
            scan["COT_rel_panel"].isel(bmr_panel=k),
            log_values=True,
            cbar_label=COT_MAP_LABEL,
            failed=scan.get("failed"),
        )
        regime_lines(ax[map_key], reg)
        b_lines.append((ax[map_key], _b_line_and_optimum(ax[map_key], scan, a_opt, label=False), a_opt))
        # at the left: at the right it replaced the failed-point note of filled_map
        ax[map_key].set_title(rf"$\mathrm{{BMR}}^* = {bmr:g}$", fontsize=7.5, loc="left", x=0.06)
        line = ax[line_key]
        line_label = COT_LINE_LABELS.get(str(scan.attrs.get("line_normalisation", "line")), COT_LINE_LABELS["line"])
        line.plot(log_a, scan["COT_line_rel_panel"].values[k], color="#1f4e9c", lw=1.5, label=line_label)
        line.set_yscale("log")
        line.set_xlabel(maps.axis_label("a", True))
        line.set_ylabel(line_label, color="#1f4e9c")
        speed = line.twinx()
        # dashed as well as red: the two curves stay apart in grey-scale
        speed.plot(log_a, scan["U_rel_line"].values, color=SCAN_COLOURS["U"], ls=(0, (4, 2)), lw=1.3)
        speed.set_ylabel(r"$U/U_\mathrm{max}$", color=SCAN_COLOURS["U"])
        speed.set_ylim(0, 1.05)
        if math.isfinite(a_opt):
            line.axvline(math.log10(a_opt), color="black", ls="--", lw=1.0)
        line.set_xlim(log_a.min(), log_a.max())
        line.set_title(rf"$b = {scan.attrs['b_line']:.3g}$, BMR$^* = {bmr:g}$", fontsize=7.5, loc="left")
        info["panels"][f"{bmr:g}"] = {
            "a_opt": a_opt,
            "U_rel_opt": float(scan["U_rel_opt_panel"].values[k]),
            "MET_opt": float(scan["MET_opt_panel"].values[k]),
            "regime_opt": _regime_name(scan["regime_opt_panel"].values[k]),
        }
    _scan_panel(ax["E"], scan)
    info["narrative"] = _narrative_note(ax["E"], scan)
    # in the final layout: the legend of E and the b-line labels where they cover no line nor marker
    _scan_legend(ax["E"])
    for map_ax, line, a_opt in b_lines:
        _b_line_label_clear(map_ax, line, scan, a_opt)
    info.update(
        fraction_min_on_bottom_edge=float(scan.attrs["fraction_min_on_bottom_edge"]),
        regime_changes=str(scan.attrs["regime_changes"]),
        MET_opt_range=finite_range(scan["MET_opt"]),
        a_opt_range=finite_range(scan["a_opt"]),
    )
    return FigureResult(fig, info, n_failed=failed_count(scan))


def _narrative_note(ax, scan: xr.Dataset) -> dict:
    """Say on Fig 4.9E where the reproduction departs from the thesis's reading of Video 4.1 (§4.3:
    the MET at the optimum falls by three decades, from the struggling regime to pass-through)."""
    met = np.asarray(scan["MET_opt"].values, float)
    finite = met[np.isfinite(met) & (met > 0)]
    if finite.size < 2:
        return {}
    decades = float(np.log10(finite.max() / finite.min()))
    first = _regime_name(scan["regime_opt"].values[0])
    text = f"E: MET at the optimum falls {decades:.1f} decades (thesis: {THESIS_MET_DECADES:g})"
    if abs(decades - THESIS_MET_DECADES) > 0.5:
        text += ": the COT* minimum without BMR is interior, not in the struggling corner"
    # a footnote below the panels: inside E it covered the curves
    ax.figure.supxlabel(text + f"; regime at the lowest BMR*: {first}", fontsize=7)
    return {"MET_opt_decades": decades, "thesis_MET_decades": THESIS_MET_DECADES, "regime_at_lowest_bmr": first}


def _scan_panel(ax, scan: xr.Dataset) -> None:
    """Fig 4.9E: U/Umax, log10 a_opt and log10 MET at the optimum against log10 BMR*, regime changes dotted."""
    x = np.log10(scan["bmr"].values)
    ax.plot(x, scan["U_rel_opt"].values, color=SCAN_COLOURS["U"], lw=1.5, label=r"$U/U_\mathrm{max}$ at optimum")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel(r"$U/U_\mathrm{max}$", color=SCAN_COLOURS["U"])
    ax.set_xlabel(r"$\log_{10}\,\mathrm{BMR}^*$ (BMR$^*$ through $[W^*_\mathrm{min}, W^*_\mathrm{max}]$)")
    a_axis = ax.twinx()
    a_axis.plot(x, np.log10(scan["a_opt"].values), color=SCAN_COLOURS["a"], lw=1.5, ls="--")
    a_axis.set_ylabel(r"$\log_{10}\,a_\mathrm{opt}$", color=SCAN_COLOURS["a"])
    met_axis = ax.twinx()
    met_axis.spines["right"].set_position(("axes", 1.12))
    met_axis.plot(x, np.log10(scan["MET_opt"].values), color=SCAN_COLOURS["MET"], lw=1.5, ls="-.")
    met_axis.set_ylabel(r"$\log_{10}\,\mathrm{MET}$ at optimum", color=SCAN_COLOURS["MET"])
    edges = [x[0]] + [math.log10(v) for v in scan["bmr_change"].values] + [x[-1]]
    names = [_regime_name(scan["regime_opt"].values[0])] + [_regime_name(v) for v in scan["regime_to"].values]
    for v in edges[1:-1]:
        ax.axvline(v, color="0.3", ls=":", lw=1.2)
    for lo, hi, name in zip(edges[:-1], edges[1:], names):
        ax.text(
            (lo + hi) / 2,
            1.01,
            name,
            ha="center",
            va="bottom",
            fontsize=8,
            fontweight="bold",
            transform=ax.get_xaxis_transform(),
        )
    ax.set_xlim(x[0], x[-1])


def _scan_legend(ax):
    """Fig 4.9E's legend where it covers none of the three curves (at the centre right the a_opt line
    crossed it), room made above them on all three axes if no place is free."""
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=SCAN_COLOURS["U"], lw=1.5, label=r"$U/U_\mathrm{max}$"),
        Line2D([], [], color=SCAN_COLOURS["a"], lw=1.5, ls="--", label=r"$a_\mathrm{opt}$"),
        Line2D([], [], color=SCAN_COLOURS["MET"], lw=1.5, ls="-.", label="MET"),
    ]
    return style.place_clear(ax, lambda loc: ax.legend(handles=handles, loc=loc, fontsize=7, ncols=3), make_room=True)


def video4_1(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Video 4.1: COT*/COT*min (A) and MET (B) maps as BMR* sweeps through [W*min, W*max], with the
    b-line and the optimum on it."""
    from matplotlib.animation import FuncAnimation
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import BoundaryNorm

    reg, scan = inputs["regimes"], inputs["bmr_scan"]
    fig, ax = canvas([["A", "B"]], style.DOUBLE_COLUMN, 3.0)
    # COT/COT_min: one scale for every frame (its minimum is 0 in every frame, so frames compare);
    # MET: its range moves by decades with BMR*, so a fixed scale leaves the late frames one colour:
    # each frame gets its own levels and colour bar
    cot_levels = maps.nice_levels(np.log10(scan["COT_rel_map"].values))
    bars: dict = {}

    def colourbar(key, levels, label):
        sm = ScalarMappable(norm=BoundaryNorm(levels, 256), cmap=style.SEQUENTIAL_CMAP)
        if key in bars:
            bars[key].update_normal(sm)
        else:
            bars[key] = fig.colorbar(sm, ax=ax[key], pad=0.02, aspect=22)
        bars[key].set_label(label)
        bars[key].ax.locator_params(nbins=6)

    def draw(k: int):
        for key in ("A", "B"):
            ax[key].clear()
            ax[key].set_title("")
        bmr = float(scan["bmr"].values[k])
        a_opt = float(scan["a_opt"].values[k])
        met_levels = maps.nice_levels(np.log10(scan["MET_map"].isel(bmr=k).values))
        for key, var, levels, label in (
            ("A", "COT_rel_map", cot_levels, COT_LABEL),
            ("B", "MET_map", met_levels, r"$\log_{10}\,\mathrm{MET}$ (this frame)"),
        ):
            maps.filled_map(
                ax[key],
                scan[var].isel(bmr=k),
                log_values=True,
                levels=levels,
                colorbar=False,
                extend="max" if key == "A" else "neither",
            )
            colourbar(key, levels, label)
            regime_lines(ax[key], reg)
            _b_line_and_optimum(ax[key], scan, a_opt)
        style.label_panels([ax["A"], ax["B"]])
        ax["A"].set_title(rf"BMR$^* = {decade_text(bmr)}$", fontsize=9, loc="right")
        ax["B"].set_title(
            rf"$a_\mathrm{{opt}} = {decade_text(a_opt)}$, MET = {float(scan['MET_opt'].values[k]):.3g}",
            fontsize=9,
            loc="right",
        )
        return []

    draw(0)
    animation = FuncAnimation(fig, draw, frames=scan.sizes["bmr"], blit=False)
    info = {
        "n_frames": int(scan.sizes["bmr"]),
        "bmr_range": finite_range(scan["bmr"]),
        "b_line": float(scan.attrs["b_line"]),
        "bmr_normalisation": scan.attrs["bmr_normalisation"],
    }
    return FigureResult(fig, info, animation=animation, fps=int(options.get("fps", 4)), n_failed=failed_count(scan))
