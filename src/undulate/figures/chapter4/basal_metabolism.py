"""Fig 4.9 and Video 4.1: the COT with a constant basal metabolic rate BMR* (Eq. 4.11), its optimum along the b-line and the MET."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ...analysis.regimes import REGIMES
from .. import FigureResult, frame_indices, maps, style
from .common import (
    COT_LABEL,
    OPTIMUM_COLOUR,
    canvas,
    decade_text,
    failed_count,
    finite_range,
    refined_regimes,
    regime_lines,
    stacked_canvas,
)
from .energetics import EDGE_MINIMUM_MARKER
from .regimes import label_regime_lines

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


#: Video 4.1's height (inches): its maps as before (3.0 in) and its key under them
VIDEO_HEIGHT = 3.6
#: Video 4.1's labels and key: its frames are drawn at 160 dpi (figures.VIDEO_DPI), where 8 pt gives
#: capitals of about 13 px and legible subscripts (the stills' 6.5 pt labels gave ~7 px subscripts)
VIDEO_LABEL_PT = 8.0
#: the regimes' names inside Video 4.1's maps, bold and larger than the labels of the lines
VIDEO_REGIME_PT = 10.0
#: the thesis's names of the speed regimes (§4.2), in Video 4.1's key
REGIME_WORDS = {"I": "pass-through", "II": "low-pass", "III": "struggle"}
#: the global COT minimum of a Video 4.1 frame inside the grid (on the grid's edge: Fig 4.8F's open circle)
INTERIOR_MINIMUM_MARKER = {"marker": "D", "mfc": "none", "ms": 8, "mew": 2.0}
#: a regime's name keeps this many pixels from the region's edge and from lines, markers and texts, and at
#: most this many places are tried
REGIME_NAME_MARGIN_PX = 3.0
REGIME_NAME_TRIALS = 4000
#: a regime's name on a white box, readable on the darkest map colour (a white halo round the glyphs
#: made the bars of a bold "III" read as a bar code in the GIF)
REGIME_NAME_BOX = {"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.85}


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


def _b_line_end_label(ax, scan: xr.Dataset, a_opt: float, fontsize: float | None = None):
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
        **{**_B_LABEL_STYLE, **({"fontsize": fontsize} if fontsize else {})},
    )


def _b_line_label_clear(ax, line, scan: xr.Dataset, a_opt: float, fontsize: float | None = None, draw: bool = True):
    """The b-line's value beside the line where it covers neither a regime line nor a marker (at a fixed
    end it sat on the regime lines of Fig 4.9A/B and of Video 4.1's late frames); else at the end away
    from the cross.  ``fontsize``: other than the stills'; ``draw=False``: the layout is final."""
    kw = {**_B_LABEL_STYLE, **({"fontsize": fontsize} if fontsize else {})}
    return style.place_beside(
        ax,
        line,
        rf"$b = {decade_text(float(scan.attrs['b_line']))}$",
        fallback=lambda: _b_line_end_label(ax, scan, a_opt, fontsize),
        draw=draw,
        **kw,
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
    regime boundaries labelled and the regimes named, the b-line and the optimum on it, and the frame's
    global COT* minimum (A)."""
    from matplotlib.animation import FuncAnimation
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import BoundaryNorm

    reg, scan = inputs["regimes"], inputs["bmr_scan"]
    fig, ax = canvas([["A", "B"]], style.DOUBLE_COLUMN, VIDEO_HEIGHT)
    # COT/COT_min: one scale for every frame (its minimum is 0 in every frame, so frames compare);
    # MET: its range moves by decades with BMR*, so a fixed scale leaves the late frames one colour:
    # each frame gets its own levels and colour bar
    cot_levels = maps.nice_levels(np.log10(scan["COT_rel_map"].values))
    regions = _regime_regions(reg)  # once: where the regimes' names may go
    # one frame per BMR* of the scan unless the options ask for fewer (then every few, the last always)
    frames, _ = frame_indices(scan.sizes["bmr"], int(options.get("frames", scan.sizes["bmr"])))
    minima = [_global_minimum(scan, k) for k in range(scan.sizes["bmr"])]
    shown = [minima[k] for k in frames]  # what the frames mark: the key and the sidecar say only those
    _video_legend(fig, {on_edge for _, _, on_edge in shown})
    bars: dict = {}
    drawn: dict = {"layout": False}

    def colourbar(key, levels, label):
        sm = ScalarMappable(norm=BoundaryNorm(levels, 256), cmap=style.SEQUENTIAL_CMAP)
        if key in bars:
            bars[key].update_normal(sm)
        else:
            bars[key] = fig.colorbar(sm, ax=ax[key], pad=0.02, aspect=22)
        bars[key].set_label(label)
        bars[key].ax.locator_params(nbins=6)

    def draw(k: int):
        a_opt = float(scan["a_opt"].values[k])
        met_levels = maps.nice_levels(np.log10(scan["MET_map"].isel(bmr=k).values))
        lines, b_lines = {}, {}
        for key, var, levels, label in (
            ("A", "COT_rel_map", cot_levels, COT_LABEL),
            ("B", "MET_map", met_levels, r"$\log_{10}\,\mathrm{MET}$ (this frame)"),
        ):
            ax[key].clear()
            ax[key].set_title("")
            extend = "max" if key == "A" else "neither"
            maps.filled_map(
                ax[key], scan[var].isel(bmr=k), log_values=True, levels=levels, colorbar=False, extend=extend
            )
            colourbar(key, levels, label)
            lines[key] = regime_lines(ax[key], reg)
            b_lines[key] = _b_line_and_optimum(ax[key], scan, a_opt, label=False)
        _mark_global_minimum(ax["A"], minima[k])
        style.label_panels([ax["A"], ax["B"]])
        ax["A"].set_title(rf"BMR$^* = {decade_text(float(scan['bmr'].values[k]))}$", fontsize=9, loc="right")
        ax["B"].set_title(
            rf"$a_\mathrm{{opt}} = {decade_text(a_opt)}$, MET = {float(scan['MET_opt'].values[k]):.3g}",
            fontsize=9,
            loc="right",
        )
        if not drawn["layout"]:  # the first frame: the labels need the final layout (frozen for the frames)
            style.lay_out(fig)
            drawn["layout"] = True
        for key in "AB":  # the lines' labels first: the names then avoid them too
            _b_line_label_clear(ax[key], b_lines[key], scan, a_opt, fontsize=VIDEO_LABEL_PT, draw=False)
            drawn["labels"] = label_regime_lines(ax[key], reg, lines[key], fontsize=VIDEO_LABEL_PT)
            drawn[key] = _name_regimes(ax[key], regions)
        return []

    draw(frames[0])
    animation = FuncAnimation(fig, draw, frames=frames, blit=False)
    info = {
        "n_frames": len(frames),
        "bmr_range": finite_range(scan["bmr"]),
        "b_line": float(scan.attrs["b_line"]),
        "bmr_normalisation": scan.attrs["bmr_normalisation"],
        "boundary_labels": drawn["labels"],
        "regime_names_first_frame": {key: drawn[key] for key in "AB"},
        # the frames' global COT* minima (marked in A), for a caption's claim about where it lies
        "COT_min_at": [[a, b] for a, b, _ in shown],
        "COT_min_on_grid_edge": [on_edge for _, _, on_edge in shown],
        "fraction_min_on_bottom_edge": float(scan.attrs["fraction_min_on_bottom_edge"]),
    }
    return FigureResult(fig, info, animation=animation, fps=int(options.get("fps", 4)), n_failed=failed_count(scan))


def _global_minimum(scan: xr.Dataset, k: int) -> tuple[float, float, bool]:
    """Frame ``k``'s global COT*/COT*min minimum over the grid: (a, b, whether it lies on the grid's edge,
    where it is a minimum of the grid, perhaps not of the map); NaNs for a frame without values."""
    x, y = str(scan.attrs.get("x", "a")), str(scan.attrs.get("y", "b"))
    values = np.asarray(scan["COT_rel_map"].isel(bmr=k).transpose(x, y).values, dtype=float)
    if not np.isfinite(values).any():
        return math.nan, math.nan, False
    i, j = np.unravel_index(int(np.nanargmin(values)), values.shape)
    on_edge = i in (0, values.shape[0] - 1) or j in (0, values.shape[1] - 1)
    return float(scan[x].values[i]), float(scan[y].values[j]), bool(on_edge)


def _minimum_marker(on_edge: bool) -> dict:
    return EDGE_MINIMUM_MARKER if on_edge else INTERIOR_MINIMUM_MARKER


def _mark_global_minimum(ax, at: tuple[float, float, bool]) -> None:
    """The frame's global COT* minimum (:func:`_global_minimum`), unclipped: on the grid's edge it shows whole."""
    a, b, on_edge = at
    if not (math.isfinite(a) and math.isfinite(b)):
        return
    ax.plot(
        math.log10(a),
        math.log10(b),
        ls="",
        color=OPTIMUM_COLOUR,
        zorder=8,
        path_effects=maps.halo(4.5),
        clip_on=False,
        label="_global COT minimum",
        **_minimum_marker(on_edge),
    )


def _video_legend(fig, kinds: set) -> None:
    """Video 4.1's key under the panels: the optimum's cross, the global minimum's mark (each kind the
    frames use) and the names of the regimes (§4.2)."""
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], ls="", marker="x", ms=9, mew=2.2, color=OPTIMUM_COLOUR, label="COT optimum on the b-line")
    ]
    for on_edge in sorted(kinds, reverse=True):
        where = ", on the grid's edge" if on_edge else ""
        handles.append(
            Line2D(
                [], [], ls="", color=OPTIMUM_COLOUR, label=f"global COT minimum (A){where}", **_minimum_marker(on_edge)
            )
        )
    names = ", ".join(f"{name} {REGIME_WORDS[name]}" for code, name in sorted(REGIMES.items()) if code)
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=len(handles) + 1,
        fontsize=VIDEO_LABEL_PT,
        frameon=False,
        title=f"regimes: {names}",
        title_fontsize=VIDEO_LABEL_PT,
    )


def _regime_regions(reg: xr.Dataset) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The speed-regime codes on the refined grid (cells that end at the boundary lines), (x, y) order,
    with the grid's plot coordinates: (codes, xs, ys)."""
    x, y = reg.attrs.get("x", "a"), reg.attrs.get("y", "b")
    codes = refined_regimes(reg, "regime").transpose(x, y)
    xs = maps.plot_coordinate(codes[x].values, reg.attrs.get("x_transform") == "log10")
    ys = maps.plot_coordinate(codes[y].values, reg.attrs.get("y_transform") == "log10")
    return np.asarray(codes.values), xs, ys


def _name_regimes(ax, regions: tuple[np.ndarray, np.ndarray, np.ndarray]) -> dict[str, list[float]]:
    """Each speed regime's name inside its region of ``regions`` (:func:`_regime_regions`): at the point
    deepest inside the region where the name, wholly inside it, covers no line, marker nor text; a region
    too narrow for its name stays unnamed.  The layout must be final.  {name: its centre in plot
    coordinates}."""
    from scipy.ndimage import distance_transform_edt

    codes, xs, ys = regions
    corner = ax.transData.transform([(xs[0], ys[0]), (xs[1], ys[1])])
    spacing = np.abs(corner[1] - corner[0])  # pixels between neighbouring cells along x and y
    points = style.data_points(ax)
    kw = {"fontsize": VIDEO_REGIME_PT, "fontweight": "bold", "ha": "center", "va": "center", "zorder": 10}
    kw["bbox"] = REGIME_NAME_BOX
    placed = {}
    for code, name in sorted(REGIMES.items()):
        inside = codes == code
        if not code or not inside.any():
            continue
        # distance (pixels) to the nearest cell of another regime or to the panel's edge
        depth = distance_transform_edt(np.pad(inside, 1), sampling=spacing)[1:-1, 1:-1]
        probe = ax.text(xs[0], ys[0], name, **kw)
        size = style.extent(probe)
        probe.remove()
        spot = _clear_spot(depth, size, points, corner[0], spacing)
        if spot is not None:
            i, j = spot
            ax.text(xs[i], ys[j], name, **kw)
            placed[name] = [float(xs[i]), float(ys[j])]
    return placed


def _clear_spot(depth: np.ndarray, size, points: np.ndarray, origin, spacing) -> tuple[int, int] | None:
    """The cell (i, j), deepest first, whose box of ``size`` centred on it lies ``depth``-wise inside the
    region and covers none of ``points`` (else the one covering fewest); None if the box fits nowhere."""
    need = math.hypot(size.width, size.height) / 2 + REGIME_NAME_MARGIN_PX
    fits = np.flatnonzero(depth.ravel() >= need)
    if not fits.size:
        return None
    best = None
    for flat in fits[np.argsort(depth.ravel()[fits])[::-1]][:REGIME_NAME_TRIALS]:
        i, j = np.unravel_index(flat, depth.shape)
        centre = np.asarray(origin) + (i * spacing[0], j * spacing[1])
        box = size.translated(centre[0] - (size.x0 + size.x1) / 2, centre[1] - (size.y0 + size.y1) / 2)
        hits = style.n_covered(box, points, pad=REGIME_NAME_MARGIN_PX)
        if hits == 0:
            return int(i), int(j)
        if best is None or hits < best[0]:
            best = (hits, int(i), int(j))
    return best[1], best[2]
