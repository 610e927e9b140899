"""Figs 5.3, 5.7 and 5.8: the fastest and optimal waveforms against f/f_c and µ/µ0, and the internal share of their dissipation."""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import xarray as xr
from matplotlib.colors import to_rgb
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ...analysis.expectations.chapter5 import (
    A_MAX_CHANGE_THESIS,
    A_MAX_CHANGE_TOL,
)
from ...pipeline.io import finite_or_none
from .. import FigureResult, style
from .common import (
    BLUE,
    F_LABEL,
    F_RANGE,
    GREEN,
    MU_LABEL,
    RED,
    level_colourbar,
    level_colours,
    log_x,
    n_failed_of,
)

__all__ = ["fig5_3", "fig5_7", "fig5_8"]


#: ψ̄ axis of Fig 5.7C (the fastest waveform keeps ψ̄ ≈ 50°, §5.3.2)
PSI_RANGE = (30.0, 70.0)


def _round_log_ticks(ax, lo: float, hi: float) -> None:
    """Labelled ticks at 1, 2, 5 × 10^n (and the upper limit) on a log x axis spanning less than two decades,
    where matplotlib would label one tick only."""
    from matplotlib.ticker import FixedLocator, FuncFormatter

    decades = np.arange(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
    ticks = sorted({float(m * 10.0**d) for d in decades for m in (1, 2, 5)} | {float(hi)})
    ticks = [t for t in ticks if lo * (1 - 1e-9) <= t <= hi * (1 + 1e-9)]
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _pos=None: f"{v:g}"))


# Figs 5.3 and 5.7: optima against frequency or viscosity

#: the (hidden) label of a speed level's line: this prefix and the level
LEVEL_LINE = "_level "
#: a level's λ_opt counts as rising again after its minimum over f when it rises by more than this (L0)
UPTURN_MIN = 0.002


def _label_levels(ax, levels) -> dict:
    """Each speed level's value written beside its line, in the level's colour, where it covers no line nor
    marker and is nearer its own line than any other: at the stretch of its line farthest from the other
    levels' lines first.  A level with no such place goes without: its markers name it (:func:`_mark_levels`;
    the lines of Fig 5.3E cross and bunch, so the colour bar alone does not tell them apart).  Returns
    {level: label text} of the labels placed."""
    lines = {lv: found[0] for lv, found in _level_lines(ax).items()}
    style.lay_out(ax.figure)
    pix = {lv: line.get_transform().transform(np.asarray(line.get_xydata(), float)) for lv, line in lines.items()}
    placed = {}
    for lv in map(float, levels):
        if lv in lines and _label_beside(ax, lines[lv], pix, [lv], f"{lv:g}", lines[lv].get_color()):
            placed[lv] = f"{lv:g}"
    return placed


#: a marker shape per speed level (Fig 5.3D–F and, on the colour bar, the key): E's lines cross and run within
#: 0.005 L0 of each other, so that colours alone (and in grey scale nothing) told 0.4 from 0.5
LEVEL_MARKERS = ("s", "^", "D", "v", "P", "X", "<", ">", "h", "*")
LEVEL_MARKER = {"ms": 4.5, "mew": 0.5, "mec": "black", "ls": "", "zorder": 6}
#: the (hidden) label of a level's shape markers (this prefix and the level); shape markers per line; their
#: least distance apart in marker sizes, so that none hides another
LEVEL_MARK, MARKS_PER_LINE, MARK_CLEARANCE = "_marker of level ", 3, 1.3


def level_marker(index: int) -> str:
    return LEVEL_MARKERS[index % len(LEVEL_MARKERS)]


def _level_lines(ax) -> dict:
    """{level: its line segments} of a panel (the lines :func:`_per_level` drew)."""
    lines: dict = {}
    for line in ax.get_lines():
        if line.get_label().startswith(LEVEL_LINE):
            lines.setdefault(float(line.get_label()[len(LEVEL_LINE) :]), []).append(line)
    return lines


def _mark_levels(axes, levels) -> None:
    """A few markers of its own shape on each level's line (:data:`LEVEL_MARKERS`), on samples of the line
    (not its ends) spread along f and at least :data:`MARK_CLEARANCE` marker sizes from every other marker,
    each level at least one.  Placed in the final layout (distances in pixels)."""
    style.lay_out(axes[0].figure)
    levels = [float(v) for v in levels]
    for ax in axes:
        data = {lv: np.concatenate([ln.get_xydata() for ln in found]) for lv, found in _level_lines(ax).items()}
        data = {lv: xy[np.all(np.isfinite(xy), axis=1)] for lv, xy in data.items()}
        clearance = MARK_CLEARANCE * LEVEL_MARKER["ms"] * ax.figure.dpi / 72.0
        chosen, placed = {lv: [] for lv in data}, np.empty((0, 2))
        for turn in range(MARKS_PER_LINE):
            for j, lv in enumerate(lv for lv in levels if lv in data):
                n, pix = len(data[lv]), ax.transData.transform(data[lv])
                free = [i for i in (range(1, n - 1) if n > 2 else range(n)) if i not in chosen[lv]]
                gap = np.array([np.min(np.hypot(*(placed - pix[i]).T), initial=np.inf) for i in free])
                want = (j + len(levels) * turn + 0.5) / (len(levels) * MARKS_PER_LINE) * (n - 1)
                clear = [i for i, g in zip(free, gap) if g >= clearance]
                if clear or (free and turn == 0):  # the clear sample nearest this turn's place along f, else
                    # (none clear, first turn) the least crowded one, so that every level has a marker
                    pick = min(clear, key=lambda i: abs(i - want)) if clear else free[int(np.argmax(gap))]
                    chosen[lv].append(pick)
                    placed = np.vstack([placed, pix[pick]])
        for j, lv in enumerate(levels):
            if chosen.get(lv):  # in the colour of the level's line
                xy, colour = data[lv][sorted(chosen[lv])], _level_lines(ax)[lv][0].get_color()
                ax.plot(*xy.T, marker=level_marker(j), color=colour, label=f"{LEVEL_MARK}{lv:g}", **LEVEL_MARKER)


def _key_markers(bar, levels) -> None:
    """Each level's marker on its cell of the colour bar, edged white on a dark cell and black on a light one."""
    for j, (lv, colour) in enumerate(zip(levels, level_colours(levels))):
        dark = np.dot(to_rgb(colour), (0.299, 0.587, 0.114)) < 0.45  # luma
        kw = {**LEVEL_MARKER, "ms": 4.0, "mec": "white" if dark else "black", "mew": 0.8, "zorder": 5}
        bar.ax.plot([0.5], [float(lv)], marker=level_marker(j), color=colour, clip_on=False, **kw)


#: a level's label: 2.5 points off its line (the lines of Fig 5.3E run 20-30 px apart), small and bold
LEVEL_TEXT = {"gap": 2.5, "fontsize": 6.5, "weight": "bold", "zorder": 7}


def _label_beside(ax, line, pix: dict, own_levels: list, text: str, colour) -> bool:
    """``text`` beside a three-point stretch of ``line`` (``pix``: every level's line in display
    coordinates), the stretches tried from the one farthest from the other levels' lines; a place counts
    only if the line nearest the label (above or below it) is one of ``own_levels``'.  True if placed."""
    own = line.get_transform().transform(np.asarray(line.get_xydata(), float))
    ok = np.all(np.isfinite(own), axis=1)
    gaps = np.full(len(own), np.inf)
    for v, other in pix.items():
        if v not in own_levels:
            gaps = np.fmin(gaps, np.abs(own[:, 1] - _height_at(other, own[:, 0])))
    xy = np.asarray(line.get_xydata(), float)
    for i in sorted(np.flatnonzero(ok), key=lambda i: -gaps[i]):
        stretch = [j for j in (i - 1, i, i + 1) if 0 <= j < len(own) and ok[j]]
        if len(stretch) < 2:
            continue
        piece = Line2D(xy[stretch, 0], xy[stretch, 1], transform=line.get_transform())
        label = style.place_beside(ax, piece, text, draw=False, fallback=lambda: None, color=colour, **LEVEL_TEXT)
        if label is None:
            continue
        if _nearest_is_own(style.extent(label), pix, own_levels):
            return True
        label.remove()
    return False


def _height_at(curve: np.ndarray, x) -> np.ndarray:
    """The display height of ``curve`` (display points) at display abscissae ``x`` (NaN outside it)."""
    curve = curve[np.all(np.isfinite(curve), axis=1)]
    if len(curve) < 2:
        return np.full(np.shape(x), np.nan)
    order = np.argsort(curve[:, 0])
    return np.interp(x, curve[order, 0], curve[order, 1], left=np.nan, right=np.nan)


def _nearest_is_own(box, pix: dict, own_levels: list, tie: float = 1.0) -> bool:
    """Whether one of ``own_levels``' lines passes (vertically) at least as near the display box ``box``,
    across its width, as any other level's line (within ``tie`` pixels: lines that touch there)."""
    xs = np.linspace(box.x0, box.x1, 7)
    near = {True: np.inf, False: np.inf}  # the nearest of own_levels' lines, of the others'
    for v, curve in pix.items():
        y = _height_at(curve, xs)
        if np.isfinite(y).any():
            d = float(np.nanmin(np.where(y > box.y1, y - box.y1, np.where(y < box.y0, box.y0 - y, 0.0))))
            near[v in own_levels] = min(near[v in own_levels], d)
    return near[True] <= near[False] + tie


def _runs(values: list, order: list) -> list[list]:
    """``values`` split into runs of neighbours in ``order`` (0.4, 0.5, 0.7 of 0.3…0.9: [0.4, 0.5], [0.7])."""
    runs: list[list] = []
    for v in values:
        if runs and order.index(v) == order.index(runs[-1][-1]) + 1:
            runs[-1].append(v)
        else:
            runs.append([v])
    return runs


def _run_names(runs: list[list]) -> str:
    """Runs of levels as text: [[0.3], [0.5, 0.6, 0.7]] -> "0.3, 0.5–0.7"."""
    return ", ".join(f"{r[0]:g}" if len(r) == 1 else f"{r[0]:g}–{r[-1]:g}" for r in runs)


def _trend_note(f_rel, ds: xr.Dataset, name: str, dim: str, below) -> tuple[str, dict]:
    """What λ_opt does with f over the plotted range, per level, from the data: its change from the lowest to
    the highest f (the headline row's measure, E28) and, for the levels whose minimum lies inside the range,
    where it lies and how much λ_opt rises after it (by more than :data:`UPTURN_MIN`).  States what the lines
    do, no cause.  Returns (the panel's note, the sidecar's numbers)."""
    x = np.asarray(f_rel, float)[below]
    change, turns = {}, {}
    for lv in ds["level"].values:
        values = ds[name].sel(level=lv).transpose(dim).values.astype(float)[below]
        ok = np.isfinite(values)
        if ok.sum() < 2:
            continue
        xv, v = x[ok], values[ok]
        change[float(lv)] = float(v[-1] - v[0])
        i = int(np.argmin(v))
        if 0 < i < len(v) - 1 and v[-1] - v[i] > UPTURN_MIN:  # a minimum inside the range, then a rise
            turns[float(lv)] = (float(xv[i]), float(v[-1] - v[i]))
    info = {
        "change_over_f": {f"{lv:g}": c for lv, c in change.items()},
        "minimum_then_rise": {f"{lv:g}": {"f_rel": fx, "rise": r} for lv, (fx, r) in turns.items()},
    }
    if not change:
        return "", info
    values = np.array(list(change.values()))
    if np.all(values < 0):
        trend = rf"falls over $f/f_c$ = {x[0]:.2g}–{x[-1]:.2g} at every level, by {-values.max():.2g}–{-values.min():.2g} $L_0$"
    elif np.all(values > 0):
        trend = rf"rises over $f/f_c$ = {x[0]:.2g}–{x[-1]:.2g} at every level"
    else:
        rising = _runs([lv for lv, c in change.items() if c > 0], [float(v) for v in ds["level"].values])
        trend = (
            rf"falls over $f/f_c$ = {x[0]:.2g}–{x[-1]:.2g} at {int(np.sum(values < 0))} of {len(values)} levels "
            f"(rises at {_run_names(rising)})"
        )
    lines = [rf"$\lambda_\mathrm{{opt}}$ {trend}", "(thesis §5.2.2: falls with f)"]
    if turns:
        which = _run_names(_runs(list(turns), [float(v) for v in ds["level"].values]))
        at = [fx for fx, _ in turns.values()]
        rise = [r for _, r in turns.values()]
        lines[1] += rf"; levels {which} pass a minimum at"
        lines.append(
            rf"$f/f_c$ = {min(at):.2g}–{max(at):.2g} and rise by {min(rise):.2g}–{max(rise):.2g} $L_0$ after it"
        )
    return "\n".join(lines), info


def _per_level(ax, coord, ds: xr.Dataset, name: str, dim: str, mask=None) -> int:
    """One line per speed level against ``coord``.  Where the analysis tracked the optimum's branch
    (``opt_switch``, ``opt_unique``), the line is broken where the optimum jumps to another local minimum
    of W and a point whose runner-up minimum is within ``rival_tol`` of its work is an open marker.
    Returns the number of broken segments (0 if the optimum never switched)."""
    levels = ds["level"].values
    coord = np.asarray(coord, float)
    n_breaks = 0
    for lv, colour in zip(levels, level_colours(levels)):
        values = ds[name].sel(level=lv).transpose(dim).values.astype(float)
        if mask is not None:
            values = np.where(mask, values, np.nan)
        switch = (
            ds["opt_switch"].sel(level=lv).transpose(dim).values.astype(bool)
            if "opt_switch" in ds
            else np.zeros(len(values), bool)
        )
        unique = (
            ds["opt_unique"].sel(level=lv).transpose(dim).values.astype(bool)
            if "opt_unique" in ds
            else np.ones(len(values), bool)
        )
        starts = np.flatnonzero(switch)
        n_breaks += int(np.sum(np.isfinite(values[starts]))) if len(starts) else 0
        for seg in np.split(np.arange(len(values)), starts):
            ax.plot(coord[seg], values[seg], "-", color=colour, lw=1.1, label=f"{LEVEL_LINE}{lv:g}")
        ax.plot(coord[unique], values[unique], "o", color=colour, ms=2.5, ls="")
        ax.plot(coord[~unique], values[~unique], "o", color=colour, mfc="white", mew=0.9, ms=3.5, ls="")
    return n_breaks


def _branch_note(ax, ds: xr.Dataset, n_breaks: int) -> None:
    """Say on the figure (a footnote below the panels, once) that a broken line is a jump between two local
    minima of W, not a trend, and what an open marker means."""
    if "opt_unique" not in ds:
        return
    tol = float(ds.attrs.get("rival_tol", 0.02))
    fig = ax.figure
    if (n_breaks or not ds["opt_unique"].all()) and not getattr(fig, "_branch_noted", False):
        fig.supxlabel(
            f"broken line: the optimum jumps to another local minimum of W on its speed contour\n"
            f"open marker: a second minimum within {tol:.0%} of the optimal W",
            fontsize=7,
        )
        fig._branch_noted = True


def edges_along(ds: xr.Dataset, name: str) -> list[str]:
    """Per point of the frequency/viscosity line: the grid edge the fastest waveform's ``name`` (a coordinate
    of the shape grid, e.g. ``A0``) sits on, as the product's ``fastest_grid_edge`` names it ("A0 = 15 (max)";
    "" = interior)."""
    if "fastest_grid_edge" not in ds:
        return [""] * np.size(ds["fastest_lam0"].values)
    found = []
    for entry in np.atleast_1d(ds["fastest_grid_edge"].values):
        parts = [p.strip() for p in str(entry).split(",") if p.strip().startswith(f"{name} =")]
        found.append(parts[0] if parts else "")
    return found


#: how a point pinned to a grid edge is drawn on a line of optima: an open ring, no line through it
EDGE_RING = {"marker": "o", "mfc": "none", "ms": 6, "mew": 1.1, "ls": ""}
_EDGE_SYMBOLS = {"A0": "A_0", "c0": "c_0", "lam0": r"\lambda_0"}


def _line_with_edge(ax, x, ds: xr.Dataset, name: str, ls: str, label: str, **kw) -> set[str]:
    """The fastest waveform's ``name`` along the line, with an open ring on every point pinned to an edge of
    the shape grid (there the optimiser returned the edge and the true optimum may lie beyond; a curve
    running along the edge is the grid's bound, not a trend).  Returns the edges met, as legend text
    ("$A_0 = 15$")."""
    values = np.asarray(ds[f"fastest_{name}"].values, float)
    edges = edges_along(ds, name)
    pinned = np.array([bool(e) for e in edges])
    ax.plot(x, values, ls, label=label, **kw)
    if pinned.any():
        ax.plot(np.asarray(x)[pinned], values[pinned], color=kw.get("color", "black"), zorder=6, **EDGE_RING)
    return {rf"${_EDGE_SYMBOLS.get(name, name)} = {e.split('=')[1].split('(')[0].strip()}$" for e in edges if e}


def _edge_handle(edges: set[str]) -> list:
    """The legend entry of the open rings, naming the edges (none if no optimum is pinned)."""
    if not edges:
        return []
    return [Line2D([], [], color="0.3", label="grid edge " + ", ".join(sorted(edges)), **EDGE_RING)]


def _fastest_waveform_panels(
    ax_a, ax_b, x, ds, *, amplitude_colour, shape_colour, preferred, legend_loc, unlimited=None
):
    """Panels A and B of Figs 5.3 and 5.7: preferred (dashed) and emergent (solid) A and c of the fastest
    waveform on twin axes, then λ0 and λ.  ``preferred`` is the subscript of the preferred quantities;
    ``unlimited`` (Fig 5.3) the fastest waveforms without the power limit, whose A0 is drawn dotted.  A
    preferred value on an edge of the shape grid (``fastest_grid_edge``) gets an open ring, named in the legend.
    Returns the function that places the two legends, to be called once the axes' limits are final."""
    # A and c differ in marker (circles, triangles) as well as colour, so they separate in grey-scale
    every = max(1, len(np.atleast_1d(x)) // 8)
    a_kw = {"color": amplitude_colour, "marker": "o", "ms": 3.5, "markevery": every, "mfc": "white"}
    c_kw = {"color": shape_colour, "marker": "^", "ms": 3.5, "markevery": every}
    edges = _line_with_edge(ax_a, x, ds, "A0", "--", rf"$A_{{{preferred}}}$", **a_kw)
    ax_a.plot(x, ds["fastest_A_mean"].values, "-", label=r"$A_\mathrm{max}$", **a_kw)
    if unlimited is not None:
        edges |= _line_with_edge(ax_a, x, unlimited, "A0", ":", rf"$A_{{{preferred}}}$ (no limit)", color="0.5", lw=1.0)
    ax_a.set_ylabel(r"$A$ / $L_0^{-1}$", color=amplitude_colour)
    twin = ax_a.twinx()
    edges |= _line_with_edge(twin, x, ds, "c0", "--", rf"$c_{{{preferred}}}$", **c_kw)
    twin.plot(x, ds["fastest_c_mean"].values, "-", label=r"$c_\mathrm{max}$", **c_kw)
    twin.set_ylabel(r"$c$", color=shape_colour)
    handles_a = [h for h in ax_a.get_lines() + twin.get_lines() if not h.get_label().startswith("_")]
    handles_a += _edge_handle(edges)
    lam_edges = _line_with_edge(ax_b, x, ds, "lam0", "--", rf"$\lambda_{{{preferred}}}$", color="black")
    ax_b.plot(x, ds["fastest_lam_mean"].values, "-", color="black", label=r"$\lambda_\mathrm{max}$")
    ax_b.set_ylabel(r"$\lambda$ / $L_0$")
    handles_b = [h for h in ax_b.get_lines() if not h.get_label().startswith("_")] + _edge_handle(lam_edges)

    def place() -> None:
        # where the legends cover no line nor marker of either y axis (the curves move between figures;
        # a fixed corner put 5.7A's legend on the c lines), room made above the curves if no corner is free
        ordered = [f"{legend_loc} left"] + [loc for loc in style.CLEAR_LOCATIONS if loc != f"{legend_loc} left"]
        # handles long enough to show two dashes: dashed (preferred) and solid (realised) told apart
        style.place_clear(
            ax_a,
            lambda loc: ax_a.legend(
                handles=handles_a, fontsize=6, loc=loc, ncol=2, handlelength=style.LINE_HANDLE_LENGTH
            ),
            ordered,
            make_room=True,
        )
        style.place_clear(
            ax_b,
            lambda loc: ax_b.legend(handles=handles_b, loc=loc, handlelength=style.LINE_HANDLE_LENGTH),
            make_room=True,
        )

    return place


def characteristic_point(fw: xr.Dataset) -> tuple[float, float]:
    """(a_c, b_c) of f_c on the frequency line of Fig 5.3: the line's own a and b interpolated in log at
    f/f_c = 1 (the x_c of Fig 5.1, docs/CHOICES.md E24)."""
    order = np.argsort(fw["f_rel"].values)
    log_f = np.log(fw["f_rel"].values[order])
    return tuple(float(np.exp(np.interp(0.0, log_f, np.log(fw[c].values[order])))) for c in ("a", "b"))


def _fastest_speed_panel(ax_c, f_rel, capped: xr.Dataset) -> None:
    """Fig 5.3C: the fastest speed against f/f_c (left axis), f_max, and the fastest gait's ψ̄ (right axis)."""
    ax_c.plot(f_rel, capped["U_max_rel"].values, "-", color=RED)
    ax_c.set_yscale("log")
    ax_c.set_ylabel(r"$U_\mathrm{max}/U_{\mathrm{max},c}$", color=RED)
    ax_c.axvline(float(capped["f_max"]), color=RED, ls="--", lw=1.0)
    twin_c = ax_c.twinx()
    twin_c.plot(f_rel, capped["fastest_psi_deg"].values, "-", color=BLUE)
    twin_c.set_ylabel(r"$\bar\psi_\mathrm{max}$ / deg", color=BLUE)
    twin_c.set_ylim(0, 90)


def fig5_3(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 5.3: fastest and optimal waveform against f/f_c, with the power limit A0 ≤ 12."""
    fw = inputs["frequency_waveform"]
    dim = fw.attrs.get("frequency_dim", "x")
    f_rel = fw["f_rel"].values
    capped, free = fw.sel(limit="capped"), fw.sel(limit="free")
    fig, axes = style.figure(3, 2, height=9.0)
    ax_a, ax_b, ax_c, ax_d, ax_e, ax_f = axes
    limited = capped["power_limited"].values.astype(bool)
    edge = float(fw.attrs.get("power_limited_from", math.nan))
    for ax in (ax_a, ax_b, ax_c):
        lo, hi = f_rel.min(), f_rel.max()
        ax.axvspan(lo, edge if math.isfinite(edge) else hi, color=GREEN, alpha=0.12, lw=0)
        if math.isfinite(edge):
            ax.axvspan(edge, hi, color=RED, alpha=0.12, lw=0)
    place_legends = _fastest_waveform_panels(
        ax_a,
        ax_b,
        f_rel,
        capped,
        amplitude_colour=BLUE,
        shape_colour=RED,
        preferred=r"0,\mathrm{max}",
        legend_loc="lower",
        unlimited=free,
    )
    _fastest_speed_panel(ax_c, f_rel, capped)
    limit = float(fw.attrs.get("optimal_f_limit", 4.0))
    below = f_rel < limit
    for ax, name, label in (
        (ax_d, "opt_A_mean", r"$A_\mathrm{opt}$ / $L_0^{-1}$"),
        (ax_e, "opt_lam_mean", r"$\lambda_\mathrm{opt}$ / $L_0$"),
        (ax_f, "opt_COT_rel", r"COT$_\mathrm{opt}$/COT$_\mathrm{max}$"),
    ):
        _per_level(ax, f_rel, capped, name, dim, mask=below)
        ax.set_ylabel(label)
        ax.set_xlim(f_rel.min(), limit)
    _key_markers(level_colourbar(fig, ax_f, capped["level"].values), capped["level"].values)
    trend, trend_info = _trend_note(f_rel, capped, "opt_lam_mean", dim, below)
    if trend:  # what E's lines do with f, beside the thesis's words (E28)
        ax_e.set_title(trend, fontsize=6.5, loc="left", x=0.03)
    for ax in (ax_a, ax_b, ax_c):  # the thesis's panels stop at f/f_c = 10 (§5.2.3)
        log_x(ax, F_LABEL, (f_rel.min(), min(f_rel.max(), F_RANGE[1])))
    for ax in (ax_d, ax_e, ax_f):
        log_x(ax, F_LABEL)
        ax.set_xlim(f_rel.min(), limit)
        _round_log_ticks(ax, f_rel.min(), limit)
    place_legends()
    _mark_levels([ax_d, ax_e, ax_f], capped["level"].values)
    level_labels = _label_levels(ax_e, capped["level"].values)
    # the bands of A–C and the f_max line named once, in C's clear corner (they had no legend)
    cap = float(fw.attrs.get("amplitude_cap", math.nan))
    band_handles = [
        Patch(color=GREEN, alpha=0.25, lw=0, label="not power-limited"),
        Patch(color=RED, alpha=0.25, lw=0, label=rf"power-limited ($A_0$ = {cap:g})"),
        Line2D([], [], color=RED, ls="--", lw=1.0, label=rf"$f_\mathrm{{max}}$ = {float(capped['f_max']):.3g} $f_c$"),
    ]
    style.place_clear(ax_c, lambda loc: ax_c.legend(handles=band_handles, loc=loc, fontsize=6.5), make_room=True)
    a_c, b_c = characteristic_point(fw)
    fig.suptitle(
        rf"$f_c$: $(a_c, b_c)$ = ({a_c:.3g}, {b_c:.3g}), the characteristic point of Fig 5.1 on this line",
        fontsize=7,
    )
    info = {
        "f_max": finite_or_none(capped["f_max"]),
        "a_c": finite_or_none(a_c),
        "b_c": finite_or_none(b_c),
        "power_limited_from": finite_or_none(edge),
        "x_c": finite_or_none(fw.attrs.get("x_c", 1.0)),
        "psi_fastest_deg_mean_unlimited": finite_or_none(np.nanmean(capped["fastest_psi_deg"].values[~limited]))
        if (~limited).any()
        else None,
        "free_fastest_grid_edge": [str(v) for v in fw["fastest_grid_edge"].sel(limit="free").values],
        "lam_opt": trend_info,
        "E_level_labels": {f"{lv:g}": text for lv, text in level_labels.items()},
        "level_markers": {f"{lv:g}": level_marker(j) for j, lv in enumerate(capped["level"].values)},
    }
    return FigureResult(fig, info, n_failed=n_failed_of(fw))


def fig5_7(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 5.7: fastest and optimal waveform against µ/µ0 (adapted frequency)."""
    vw = inputs["viscosity_waveform"]
    mu = vw["mu_rel"].values
    fig, axes = style.figure(3, 2, height=9.0)
    ax_a, ax_b, ax_c, ax_d, ax_e, ax_f = axes
    place_legends = _fastest_waveform_panels(
        ax_a, ax_b, mu, vw, amplitude_colour=RED, shape_colour=BLUE, preferred=r"\mathrm{max},0", legend_loc="upper"
    )
    ax_c.plot(mu, vw["U_max_rel"].values, "-o", color=RED, ms=3)
    ax_c.set_ylabel(r"$U_\mathrm{max}/U_{0,\mathrm{max}}$", color=RED)
    twin_c = ax_c.twinx()
    twin_c.plot(mu, vw["fastest_psi_deg"].values, "-", color=BLUE)
    twin_c.set_ylabel(r"$\bar\psi$ / deg", color=BLUE)
    twin_c.set_ylim(*PSI_RANGE)
    for ax, name, label in (
        (ax_d, "opt_A_mean", r"$A_\mathrm{opt}$ / $L_0^{-1}$"),
        (ax_e, "opt_lam_mean", r"$\lambda_\mathrm{opt}$ / $L_0$"),
        (ax_f, "opt_COT_rel", r"COT$_\mathrm{opt}$/COT$_\mathrm{max}$"),
    ):
        _branch_note(ax, vw, _per_level(ax, mu, vw, name, "mu_rel"))
        ax.set_ylabel(label)
    level_colourbar(fig, ax_f, vw["level"].values, location="bottom")
    for ax in axes:
        log_x(ax, MU_LABEL)
    a_spread = (np.nanmax(vw["fastest_A_mean"]) - np.nanmin(vw["fastest_A_mean"])) / np.nanmean(vw["fastest_A_mean"])
    cot = vw["opt_COT_rel"]
    cot_change = (cot.max("mu_rel") / cot.min("mu_rel") - 1.0).values  # per speed level, across µ
    # what the reader compares with the thesis's words (§5.3), with the headline rows' verdicts
    fig.suptitle(_fig5_7_header(a_spread, cot_change), fontsize=7)
    place_legends()
    info = {
        "lam0_max": [finite_or_none(v) for v in vw["fastest_lam0"].values],
        "A_max_spread": finite_or_none(a_spread),
        "opt_COT_rel_change_across_mu": [finite_or_none(v) for v in cot_change],
        "U_max_rel_end": finite_or_none(vw["U_max_rel"].values[-1]),
        "fastest_grid_edge": [str(v) for v in vw["fastest_grid_edge"].values],
        **_switch_info(vw),
    }
    return FigureResult(fig, info, n_failed=n_failed_of(vw))


#: the docs/CHOICES.md sections that explain the two statements of Fig 5.7's header
A_MAX_SECTION = (
    r'"E47 — $A_\mathrm{max}$ changes ~10 % while $\lambda_\mathrm{max}$ changes ~20 % and $c_\mathrm{max}$ ≈ 1.40"'
)
FLATNESS_SECTION = '"Fig 5.7F flatness: what the miss is and what it is not"'


def _fig5_7_header(a_spread: float, cot_change) -> str:
    """Fig 5.7's header: A_max's change with the verdict of its headline row (band thesis ± tolerance) and
    F's change across µ with the reason docs/CHOICES.md gives, both sections cited by their titles."""
    within = abs(a_spread - A_MAX_CHANGE_THESIS) <= A_MAX_CHANGE_TOL
    lo, hi = max(A_MAX_CHANGE_THESIS - A_MAX_CHANGE_TOL, 0.0), A_MAX_CHANGE_THESIS + A_MAX_CHANGE_TOL
    verdict = (
        f"within the row's band {lo:.0%}–{hi:.0%}: reproduced"
        if within
        else f"outside the row's band {lo:.0%}–{hi:.0%}"
    )
    return "\n".join(
        [
            rf"A: $A_\mathrm{{max}}$ varies by {a_spread:.0%} across µ (thesis ≈ {A_MAX_CHANGE_THESIS:.0%}; {verdict});",
            r"with $c_\mathrm{max}$ ≈ 1.4 at both ends and $\lambda_\mathrm{max}$ falling by ≈ 20 %, the thesis's own "
            "numbers imply ≈ 20–25 %",
            f"(docs/CHOICES.md, {A_MAX_SECTION})",
            rf"F: COT$_\mathrm{{opt}}$/COT$_\mathrm{{max}}$ varies by {np.nanmin(cot_change):.0%}–"
            rf"{np.nanmax(cot_change):.0%} across µ per level (thesis: approximately horizontal):",
            "a common hump at intermediate µ, where the internal share $D_I/D$ crosses over, and the two highest µ,",
            "where the fastest waveform, which normalises every line, moves along a flat speed ridge (Fig 5.5B)",
            f"(docs/CHOICES.md, {FLATNESS_SECTION})",
        ]
    )


def _switch_info(vw: xr.Dataset) -> dict:
    """Sidecar entries: where the optimal waveform jumps between local minima and where it is not unique."""
    if "opt_switch" not in vw:
        return {}

    def where(flag):
        f = flag.transpose("mu_rel", "level")
        return [
            {"mu_rel": finite_or_none(vw["mu_rel"].values[i]), "level": finite_or_none(vw["level"].values[j])}
            for i, j in zip(*np.nonzero(f.values))
        ]

    return {
        "optimum_branch_switches": where(vw["opt_switch"]),
        "optimum_not_unique": where(~vw["opt_unique"].astype(bool)),
        "rival_tol": finite_or_none(vw.attrs.get("rival_tol", math.nan)),
    }


def fig5_8(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 5.8: internal share D_I/D of the optimal waveform of each speed level against µ/µ0."""
    vw = inputs["viscosity_waveform"]
    mu = vw["mu_rel"].values
    fig, axes = style.figure(1, 1, width="single", height=2.8, panel_labels=False)
    ax = axes[0]
    _branch_note(ax, vw, _per_level(ax, mu, vw, "opt_D_I_share", "mu_rel"))
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel(r"$D_I/D$")
    log_x(ax, MU_LABEL)
    level_colourbar(fig, ax, vw["level"].values)
    share = vw["opt_D_I_share"]
    info = {
        "D_I_share_low_mu": {
            f"{lv:g}": finite_or_none(v) for lv, v in zip(vw["level"].values, share.isel(mu_rel=0).values)
        },
        "D_I_share_high_mu": {
            f"{lv:g}": finite_or_none(v) for lv, v in zip(vw["level"].values, share.isel(mu_rel=-1).values)
        },
        **_switch_info(vw),
    }
    return FigureResult(fig, info, n_failed=n_failed_of(vw))
