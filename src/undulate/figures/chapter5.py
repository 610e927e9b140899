"""Chapter 5 figures: gait modulation over frequency, waveform and viscosity (Figs 5.1–5.8, ext5_pareto).

Every function is ``draw(inputs, options) -> FigureResult`` with the named inputs of its entry in
undulate.pipeline.catalogue.chapter5: the analysis products of undulate.analysis.products.chapter5 (and
undulate.analysis.pareto), plus the rerun sweep S5_optima for the centrelines of Fig 5.6.  The
functions only draw: optima, normalisations, contour levels of the refined spline maps and regime
lines all come from the analysis.  Failed grid points are marked on the maps and counted.

Conventions of the thesis figures: fastest waveform black cross, optimal waveforms on the speed
levels red dots (squares with BMR), most cost-effective waveform red cross, constant-speed
contours red dashed; speed levels U/Umax coloured with the sequential map and one colour bar.

Options (``config["figures"][<id>]``): ``cot_max`` — upper end of the COT/COT_max colour scale of
the shape maps (3); ``n_snapshots`` — centrelines per panel of Fig 5.6 (6).
"""

from __future__ import annotations

import json
import math
import textwrap
from typing import Any, Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.cm import ScalarMappable
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ..analysis.expectations.chapter5 import (
    A_MAX_CHANGE_THESIS,
    A_MAX_CHANGE_TOL,
    FASTEST_5_5_TOL,
    THESIS_FASTEST_5_5,
    THESIS_FASTEST_SPEED_1E4,
    THESIS_FREQUENCY_5_1,
)
from ..model.results import usable
from . import FigureResult, maps, style

__all__ = ["fig5_1", "fig5_2", "fig5_3", "fig5_4", "fig5_5", "fig5_6", "fig5_7", "fig5_8", "ext5_pareto"]

#: thesis colours (Figs 5.1B/E/F, 5.3, 5.7): speed red, f_min/BMR yellow (dark goldenrod, visible
#: in grey), MET green, amplitude/angle blue
RED, YELLOW, GREEN, BLUE = "#d62728", "#b8860b", "#1a7f37", "#1f4e9c"
FASTEST = {"marker": "x", "color": "black", "ms": 8, "mew": 2.0, "ls": ""}
CHEAPEST = {"marker": "x", "color": RED, "ms": 8, "mew": 2.0, "ls": ""}
OPTIMAL = {"marker": "o", "color": RED, "ms": 4.5, "ls": ""}
OPTIMAL_BMR = {"marker": "s", "mfc": "none", "mec": RED, "ms": 6, "mew": 1.2, "ls": ""}
LEVEL_LINE = {"colors": RED, "linestyles": "--", "linewidths": 0.9}
REGIME_MARKERS = {1: "#f2c14e", 2: "#4f9fb3", 3: "#5b5f97"}
DEFAULT_COT_MAX = 2.0
DEFAULT_SNAPSHOTS = 6
#: ψ̄ axis of Fig 5.7C (the fastest waveform keeps ψ̄ ≈ 50°, §5.3.2)
PSI_RANGE = (30.0, 70.0)
F_LABEL = r"$f\,/\,f_c$"
#: the plotted frequency window of Fig 5.1 (§5.2.1: f/f_c ∈ [0.1, 10])
F_RANGE = (0.1, 10.0)
MU_LABEL = r"$\mu\,/\,\mu_0$"
LAM_LABEL = r"$\lambda_0$ / $L_0$"
LEVEL_LABEL = r"$U\,/\,U_\mathrm{max}$"


# ------------------------------------------------------------------------------------------------
# helpers


def _num(value) -> float | None:
    """A scalar as a JSON number (None for NaN)."""
    v = float(np.asarray(value).item() if hasattr(value, "values") else value)
    return v if math.isfinite(v) else None


def _six_panels(stacked: str = "", height: float = 9.0):
    """The 3 × 2 layout of the Chapter 5 figures; the panel named ``stacked`` is two axes sharing x.

    Returns ``(fig, {letter: axis})``; a stacked panel is a list ``[top, bottom]``.
    """
    style.apply()
    fig = plt.figure(figsize=(style.DOUBLE_COLUMN, height), layout="constrained")
    grid = fig.add_gridspec(3, 2)
    panels: dict[str, Any] = {}
    for k, letter in enumerate("ABCDEF"):
        slot = grid[k // 2, k % 2]
        if letter == stacked:
            inner = slot.subgridspec(2, 1, hspace=0.0)
            top = fig.add_subplot(inner[0])
            panels[letter] = [top, fig.add_subplot(inner[1], sharex=top)]
        else:
            panels[letter] = fig.add_subplot(slot)
    style.label_panels([p[0] if isinstance(p, list) else p for p in panels.values()], list(panels))
    return fig, panels


def _in_range(values, bounds) -> np.ndarray:
    values = np.asarray(values, float)
    return (values >= bounds[0] * (1 - 1e-9)) & (values <= bounds[1] * (1 + 1e-9))


def _level_colours(levels) -> list:
    return style.discrete_colours(len(levels))


def _level_colourbar(fig, ax, levels, location: str = "right"):
    """One colour bar of the speed levels U/Umax (discrete, one colour per level)."""
    levels = np.asarray(levels, float)
    step = np.diff(levels).min() if len(levels) > 1 else 0.1
    bounds = np.concatenate([levels - step / 2, [levels[-1] + step / 2]])
    norm = BoundaryNorm(bounds, len(levels))
    sm = ScalarMappable(norm=norm, cmap=ListedColormap(_level_colours(levels)))
    bar = fig.colorbar(sm, ax=ax, location=location, ticks=levels, pad=0.02, aspect=22)
    bar.set_label(LEVEL_LABEL)
    return bar


def _fine(ds: xr.Dataset, name: str, x: str, y: str) -> xr.DataArray:
    """A refined spline map with its dims named like the shape axes (for the map helpers)."""
    return ds[name].rename({f"{x}_fine": x, f"{y}_fine": y})


def _shape_axes(ax, x: str, y: str) -> None:
    ax.set_xlabel(LAM_LABEL if x == "lam0" else x)
    ax.set_ylabel({"c0": r"$c_0$", "A0": r"$A_0$ / $L_0^{-1}$"}.get(y, y))


def _shape_map(
    ax,
    field: xr.DataArray,
    x: str,
    y: str,
    label: str,
    *,
    levels=None,
    extend="neither",
    failed: xr.DataArray | None = None,
) -> maps.MapHandle:
    handle = maps.filled_map(
        ax, field, x=x, y=y, log_x=False, log_y=False, levels=levels, extend=extend, cbar_label=label, failed=None
    )
    _shape_axes(ax, x, y)
    if failed is not None:
        mark = failed.transpose(y, x)
        iy, ix = np.nonzero(mark.values)
        if len(ix):
            ax.plot(mark[x].values[ix], mark[y].values[iy], **maps.FAILED_MARKER)
            style.annotate_dropped(ax, len(ix), "failed point", where="title")
        handle.n_failed = int(len(ix))
    return handle


def _speed_contours(ax, ds: xr.Dataset, x: str, y: str, levels, name: str = "U_rel") -> None:
    """The constant-speed lines U/Umax = ℓ of the refined spline (red dashed, Figs 5.2D/E, 5.5C–F)."""
    field = _fine(ds, name, x, y).transpose(y, x)
    ax.contour(
        field[x].values, field[y].values, np.ma.masked_invalid(field.values), levels=sorted(levels), **LEVEL_LINE
    )


def _mark(ax, ds: xr.Dataset, prefix: str, x: str, y: str, style_kw: Mapping, label: str | None = None):
    """Optimum markers; not clipped, since optima on the grid edge are common (e.g. c0,max at high µ).
    An optimum on the grid edge (the optimiser is bounded by the grid, so the true one may lie beyond)
    gets an open ring around its marker (:func:`on_grid_edge`)."""
    xs, ys = np.atleast_1d(ds[f"{prefix}_{x}"].values), np.atleast_1d(ds[f"{prefix}_{y}"].values)
    kw = dict(style_kw)
    if kw.get("marker") == "x":  # crosses on top of every other marker, on a white halo
        kw.setdefault("path_effects", maps.halo(kw.get("mew", 2.0) + 2.0))
        kw["zorder"] = 9
    artists = ax.plot(xs, ys, label=label, clip_on=False, **{"zorder": 7, **kw})
    if prefix in ("fastest", "min") and on_grid_edge(ds, prefix, x, y):
        ax.plot(xs, ys, "o", ms=14, mfc="none", mec=kw.get("color", "black"), mew=1.2, zorder=8, clip_on=False)
        ax.text(
            0.98,
            0.02,
            "○ optimum on the grid edge",
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize=6.5,
            path_effects=maps.halo(2.5),
            zorder=9,
        )
    return artists


#: an optimum within this fraction of an axis span from its end counts as on the grid edge
EDGE_FRACTION = 1e-6


def on_grid_edge(ds: xr.Dataset, prefix: str, x: str, y: str) -> bool:
    """Whether the ``prefix`` optimum sits on an edge of the shape grid: the analysis's
    ``<prefix>_on_grid_edge`` flag when the product has it, else from the optimum's coordinates and the
    grid extent (``x``/``y`` or their refined ``<x>_fine`` coordinates)."""
    flag = f"{prefix}_on_grid_edge"
    if flag in ds:
        return bool(np.asarray(ds[flag].values).astype(bool).any())
    for dim in (x, y):
        coord = ds[dim] if dim in ds.coords else ds.get(f"{dim}_fine")
        if coord is None:
            continue
        lo, hi = float(coord.min()), float(coord.max())
        value = np.atleast_1d(ds[f"{prefix}_{dim}"].values).astype(float)
        tol = EDGE_FRACTION * (hi - lo) if hi > lo else 0.0
        if np.any((value <= lo + tol) | (value >= hi - tol)):
            return True
    return False


#: a contour label's centre stays this far (inches) from a marker it must not hide
LABEL_CLEARANCE_IN = 0.3


def _clabel_clear(ax, contours, fmt: Mapping[float, str], avoid: Sequence[tuple[float, float]], fontsize=7) -> None:
    """Label each level of ``contours`` once, inline, at the point of its line nearest the line's middle
    that is at least :data:`LABEL_CLEARANCE_IN` from every ``avoid`` point (data coordinates) and inside
    the panel; matplotlib's own placement ignores markers and can put a label under one."""
    fig = ax.figure
    width, height = (ax.get_position().width * fig.get_figwidth(), ax.get_position().height * fig.get_figheight())
    to_axes = ax.transData + ax.transAxes.inverted()
    avoid_in = np.array([to_axes.transform(p) for p in avoid]).reshape(-1, 2) * (width, height)
    for level, segments in zip(contours.levels, contours.allsegs):
        segments = [seg for seg in segments if len(seg)]
        if not segments or level not in fmt:
            continue
        points = np.concatenate(segments)
        frac = to_axes.transform(points)
        inside = np.all((frac > 0.08) & (frac < 0.92), axis=1)
        if not inside.any():
            continue
        where = frac * (width, height)  # inches from the panel's lower-left corner
        gap = np.full(len(points), np.inf)
        for marker in avoid_in:
            gap = np.minimum(gap, np.hypot(*(where - marker).T))
        # the point of the line nearest its middle (by length inside the panel) among the clear ones
        along = np.r_[0.0, np.cumsum(np.hypot(*np.diff(where, axis=0).T))]
        middle = np.abs(along - np.median(along[inside]))
        clear = inside & (gap >= LABEL_CLEARANCE_IN)
        pick = np.flatnonzero(clear)[np.argmin(middle[clear])] if clear.any() else np.argmax(np.where(inside, gap, -1))
        ax.clabel(contours, levels=[level], fmt=dict(fmt), fontsize=fontsize, inline=True, manual=[tuple(points[pick])])


def _inset_colourbar(ax, handle: maps.MapHandle, label: str) -> None:
    cax = ax.inset_axes([1.04, 0.0, 0.05, 1.0])
    bar = ax.figure.colorbar(handle.contours, cax=cax)
    bar.set_label(label)


def _log_x(ax, label: str, limits=None) -> None:
    """A log frequency or viscosity axis with decade ticks (the data rarely start on a decade)."""
    from matplotlib.ticker import NullFormatter

    ax.set_xscale("log")
    ax.set_xlabel(label)
    ax.xaxis.set_minor_formatter(NullFormatter())  # labelled minor ticks collide on short ranges
    if limits is not None:
        ax.set_xlim(*limits)


def _round_log_ticks(ax, lo: float, hi: float) -> None:
    """Labelled ticks at 1, 2, 5 × 10^n (and the upper limit) on a log x axis spanning less than two decades,
    where matplotlib would label one tick only."""
    from matplotlib.ticker import FixedLocator, FuncFormatter

    decades = np.arange(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
    ticks = sorted({float(m * 10.0**d) for d in decades for m in (1, 2, 5)} | {float(hi)})
    ticks = [t for t in ticks if lo * (1 - 1e-9) <= t <= hi * (1 + 1e-9)]
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _pos=None: f"{v:g}"))


def _failed(ds: xr.Dataset, key: str = "n_failed") -> int:
    return int(ds.attrs.get(key, 0))


# ------------------------------------------------------------------------------------------------
# Fig 5.1


def _line_markers(ax, fm: xr.Dataset, shown: np.ndarray) -> None:
    """Operating points of the frequency line (``shown``), coloured by regime, and the characteristic point."""
    for code, colour in REGIME_MARKERS.items():
        pick = shown & (fm["regime_line"].values == code)
        if pick.any():
            maps.mark_points(
                ax,
                fm["a_line"].values[pick],
                fm["b_line"].values[pick],
                marker="o",
                colour="0.15",
                size=3.5,
                mfc=colour,
                mew=0.5,
            )
    maps.mark_points(ax, fm.attrs["a_c"], fm.attrs["b_c"], marker="o", colour="black", size=8, mfc="white", mew=1.5)


def _fc_note(fm: xr.Dataset) -> str:
    """How Fig 5.1's characteristic point was chosen (the analysis' ``x_c_note``; §5.2.1 puts it on the I/II
    boundary without numbers)."""
    return str(fm.attrs.get("x_c_note", "")) or rf"$x_c$ = {float(fm.attrs['x_c']):.3g} on the line"


def fig5_1(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 5.1: frequency modulation at a fixed waveform (maps over (a, b), line f/f_c, BMR scan).

    Option ``f_range``: the plotted f/f_c window ([0.1, 10], §5.2.1).
    """
    fm = inputs["frequency_modulation"]
    fig, panels = _six_panels(stacked="E")
    ax_a, ax_b, ax_c, ax_d, ax_f = (panels[k] for k in "ABCDF")
    f_all = fm["f_rel"].values
    shown = _in_range(f_all, options.get("f_range", F_RANGE))
    f_rel = f_all[shown]
    handle = maps.filled_map(
        ax_a, fm["map_U_rel"], levels=np.linspace(0, 1, 11), cbar_label=r"$U^*/U^*_\mathrm{max}$", failed=fm["failed"]
    )
    n_failed = handle.n_failed
    maps.draw_lines(ax_a, fm, ["U_upper", "U_lower"])
    _line_markers(ax_a, fm, shown)
    # which characteristic point f_c is (the thesis gives no numbers: "at the boundary between the
    # pass-through and the low-pass regime", §5.2.1), left: the right slot holds a failed-point note
    ax_a.set_title(
        rf"large marker: $f_c$ at $(a_c, b_c)$ = ({fm.attrs['a_c']:.3g}, {fm.attrs['b_c']:.3g})" + "\n" + _fc_note(fm),
        fontsize=6.5,
        loc="left",
        x=0.03,
    )

    f_max = float(fm["f_max"])
    ax_b.plot(f_rel, fm["U_line"].values[shown], "-o", color="black", ms=3, label=r"$U^*/U^*_\mathrm{max}$")
    ax_b.set_ylabel(r"$U^*/U^*_\mathrm{max}$")
    ax_b.set_ylim(0, 1.05)
    twin = ax_b.twinx()
    twin.plot(f_rel, fm["U_phys_rel"].values[shown], "--o", color=RED, ms=3, mfc="none", label=r"$U/U_c$")
    twin.set_ylabel(r"$U/U_c$", color=RED)
    twin.tick_params(axis="y", colors=RED)
    # the f_max line named in the legend; a maximum only where it is one (not at an end of the line)
    at_end = "end of the frequency line" in str(fm["f_max_reason"].values) if "f_max_reason" in fm else False
    thesis_f, thesis_u = THESIS_FREQUENCY_5_1["f_max"], THESIS_FREQUENCY_5_1["U_max"]
    f_max_label = (
        rf"line end {f_max:.3g} $f_c$: no maximum (thesis $f_\mathrm{{max}}$ ≈ {thesis_f:g} $f_c$)"
        if at_end
        else rf"$f_\mathrm{{max}}$ = {f_max:.3g} $f_c$ (thesis ≈ {thesis_f:g})"
    )
    vline = ax_b.axvline(f_max, color=RED, ls=":" if at_end else "--", lw=1.0, label=f_max_label)
    entries = ax_b.get_lines()[:1] + twin.get_lines()[:1] + [vline]
    U_max = float(fm["U_max_rel"])
    if not at_end and math.isfinite(U_max):  # the peak, with the thesis's ratio
        (peak,) = twin.plot(
            [f_max],
            [U_max],
            ls="",
            marker="D",
            ms=5,
            color=RED,
            mec="black",
            mew=0.5,
            zorder=6,
            label=rf"$U_\mathrm{{max}}$ = {U_max:.3g} $U_c$ (thesis ≈ {thesis_u:g})",
        )
        entries.append(peak)
    f_window = options.get("f_range", F_RANGE)
    _log_x(ax_b, F_LABEL, f_window)
    style.place_clear(ax_b, lambda loc: ax_b.legend(handles=entries, loc=loc, fontsize=6.5), make_room=True)

    for ax, name, label in (
        (ax_c, "map_COT_rel", r"$\log_{10}$ COT*/COT*$_\mathrm{min}$"),
        (ax_d, "map_COT_bmr_rel", r"$\log_{10}$ COT*/COT*$_\mathrm{min}$"),
    ):
        # the right column also holds twin axes, whose labels would push a managed colour bar away
        handle = maps.filled_map(
            ax, fm[name], log_values=True, cbar_label=label, failed=fm["failed"], colorbar=ax is ax_c
        )
        if ax is ax_d:
            _inset_colourbar(ax, handle, label)
        maps.draw_lines(ax, fm, ["U_upper", "U_lower"])
        _line_markers(ax, fm, shown)
    ax_c.set_title("no BMR", fontsize=8)
    # left-aligned: centred, it ran into the failed-point note at the right
    ax_d.set_title(rf"BMR* = {fm.attrs['beta_panel']:g} $W^*_c$", fontsize=8, loc="left", x=0.06)

    top, bottom = panels["E"]
    beta = float(fm.attrs["beta_panel"])
    titles = ((top, "no BMR"), (bottom, rf"BMR = {beta:g} $W_c/T_c$" + "\n" + r"dashed: $f_\mathrm{min}$"))
    for ax, b in ((top, 0.0), (bottom, beta)):
        ax.plot(f_rel, fm["COT_rel"].sel(beta=b).values[shown], "-o", color="black", ms=3)
        ax.set_yscale("log" if b == 0 else "linear")  # ∝ f without BMR; a shallow minimum with it
        ax.set_ylabel(r"COT/COT$_c$")
    bottom.axvline(float(fm["f_min"].sel(beta=beta)), color=YELLOW, ls="--", lw=1.2)
    plt.setp(top.get_xticklabels(), visible=False)
    _log_x(bottom, F_LABEL, f_window)

    scan = fm["beta"].values > 0
    betas = fm["beta"].values[scan]
    ax_f.plot(betas, fm["f_min_rel"].values[scan], color=YELLOW, label=r"$f_\mathrm{min}/f_\mathrm{max}$")
    ax_f.plot(betas, fm["U_at_f_min"].values[scan], color=RED, ls="--", label=r"$U/U_\mathrm{max}$ at $f_\mathrm{min}$")
    ax_f.set_ylim(0, 1.05)
    ax_f.set_ylabel(r"$f_\mathrm{min}/f_\mathrm{max}$, $U/U_\mathrm{max}$")
    twin_f = ax_f.twinx()
    twin_f.plot(betas, fm["MET_at_f_min"].values[scan], color=GREEN, ls="-.", label=r"MET at $f_\mathrm{min}$")
    twin_f.set_ylabel("MET", color=GREEN)
    twin_f.tick_params(axis="y", colors=GREEN)
    ax_f.set_xscale("log")
    ax_f.set_xlabel(r"BMR $T_c/W_c$")
    # E's titles inside their panels, placed in the final layout where they cover no curve nor the f_min
    # line (at the fixed upper centre, the f_min line ran through the text)
    for ax, title in titles:
        style.place_clear(ax, style.clear_text(ax, title, fontsize=7), make_room=True)
    f_lines = ax_f.get_lines() + twin_f.get_lines()  # F's legend clear of the three curves (was fixed at the left)
    style.place_clear(ax_f, lambda loc: ax_f.legend(handles=f_lines, loc=loc, fontsize=6.5), make_room=True)
    info = {
        "f_max": _num(fm["f_max"]),
        "U_max_over_U_c": _num(fm["U_max_rel"]),
        "x_c": _num(fm.attrs["x_c"]),
        "a_c": _num(fm.attrs["a_c"]),
        "b_c": _num(fm.attrs["b_c"]),
        "f_min_at_beta_panel": _num(fm["f_min"].sel(beta=beta)),
        "MET_at_f_min_smallest_beta": _num(fm["MET_at_f_min"].values[scan][0]),
        "characteristic": str(fm.attrs.get("characteristic", "")),
        "thesis_f_max": thesis_f,
        "thesis_U_max_over_U_c": thesis_u,
    }
    return FigureResult(fig, info, n_failed=n_failed + _failed(fm, "n_failed_line"))


# ------------------------------------------------------------------------------------------------
# Figs 5.2 and 5.5: shape space


def _cot_levels(options: Mapping) -> np.ndarray:
    return np.linspace(0.0, float(options.get("cot_max", DEFAULT_COT_MAX)), 21)


def _shape_panels(
    axes: Sequence, ds: xr.Dataset, x: str, y: str, options: Mapping, *, failed: xr.DataArray | None, prefix: str = ""
) -> int:
    """The U/Umax, COT/COT_max (no BMR) and COT/COT_max (BMR) maps with every optimum (Figs 5.2, 5.5)."""
    ax_u, ax_cot, ax_bmr = axes
    levels = ds["level"].values
    n_failed = _shape_map(
        ax_u,
        _fine(ds, f"{prefix}U_rel", x, y),
        x,
        y,
        r"$U/U_\mathrm{max}$",
        levels=np.linspace(0, 1, 11),
        failed=failed,
    ).n_failed
    field = _fine(ds, f"{prefix}U_rel", x, y).transpose(y, x)
    ax_u.contour(
        field[x].values,
        field[y].values,
        np.ma.masked_invalid(field.values),
        levels=sorted(levels),
        colors="black",
        linestyles="-",
        linewidths=0.5,
    )
    _mark(ax_u, ds, "fastest", x, y, FASTEST)
    for ax, name, marker, label in (
        (ax_cot, "COT_rel", OPTIMAL, "COT/COT$_\\mathrm{max}$"),
        (ax_bmr, "COT_bmr_rel", OPTIMAL_BMR, "COT/COT$_\\mathrm{max}$ (BMR)"),
    ):
        _shape_map(
            ax,
            _fine(ds, f"{prefix}{name}", x, y),
            x,
            y,
            label,
            levels=_cot_levels(options),
            extend="max",
            failed=failed,
        )
        # COT = COT_max: beyond it a waveform is slower and costlier than the fastest one (§5.2.2)
        cot = _fine(ds, f"{prefix}{name}", x, y).transpose(y, x)
        line = ax.contour(
            cot[x].values, cot[y].values, np.ma.masked_invalid(cot.values), levels=[1.0], colors="black", linewidths=0.8
        )
        # its label clear of the optima (matplotlib's placement put it on the red squares of 5.5F)
        avoid = [
            (float(px), float(py))
            for key in ("opt", "fastest", "min")
            for px, py in zip(np.atleast_1d(ds[f"{key}_{x}"].values), np.atleast_1d(ds[f"{key}_{y}"].values))
            if np.isfinite(px) and np.isfinite(py)
        ]
        _clabel_clear(ax, line, {1.0: r"COT$_\mathrm{max}$"}, avoid, fontsize=6.5)
        _speed_contours(ax, ds, x, y, levels, name=f"{prefix}U_rel")
        _mark(ax, ds, "opt", x, y, marker)
        _mark(ax, ds, "fastest", x, y, FASTEST)
    _mark(ax_bmr, ds, "min", x, y, CHEAPEST)
    return n_failed


def fig5_2(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 5.2: shape space at (a_c, b_c): speed, angle of attack, u_T,max, COT without/with BMR, trade-off."""
    wm = inputs["waveform_modulation"]
    x, y = wm.attrs.get("shape_x", "lam0"), wm.attrs.get("shape_y", "c0")
    fig, axes = style.figure(3, 2, height=9.0)
    ax_a, ax_b, ax_c, ax_d, ax_e, ax_f = axes
    n_failed = _shape_panels([ax_a, ax_d, ax_e], wm, x, y, options, failed=wm["failed"])
    for ax, name, label in (
        (ax_b, "psi_deg", r"$\bar\psi$ / deg"),
        (ax_c, "uT_max", r"$u_{T,\mathrm{max}}$ / $L_0 f$"),
    ):
        _shape_map(ax, wm[name], x, y, label, failed=wm["failed"])
        _mark(ax, wm, "fastest", x, y, FASTEST)
        if name == "psi_deg":  # the 40–50° band of §5.2.2 (white: 40° dotted, 50° solid)
            field = wm[name].transpose(y, x)
            band = ax.contour(
                field[x].values,
                field[y].values,
                np.ma.masked_invalid(field.values),
                levels=[40, 50],
                colors="white",
                linewidths=1.0,
                linestyles=[":", "-"],
            )
            # each label on its line away from the fastest waveform's cross (50° runs through it, §5.2.2)
            _clabel_clear(
                ax, band, {40: "40°", 50: "50°"}, avoid=[(float(wm["fastest_lam0"]), float(wm["fastest_c0"]))]
            )
    ax_e.set_title(rf"BMR = {wm.attrs.get('bmr_fraction', 0.1):g} $W_\mathrm{{max}}$", fontsize=8, loc="left", x=0.06)
    levels = wm["level"].values
    ax_f.plot(levels, wm["opt_COT_rel"].values, **OPTIMAL, label="no BMR")
    ax_f.plot(levels, wm["opt_COT_bmr_rel"].values, **OPTIMAL_BMR, label="with BMR")
    ax_f.plot([1.0], [1.0], **FASTEST)
    u_min = float(wm["min_U_rel"])
    ax_f.axvline(u_min, color=RED, ls="--", lw=1.0, label=r"$U_\mathrm{min}$")
    ax_f.set_xlabel(LEVEL_LABEL)
    ax_f.set_ylabel(r"COT$_\mathrm{opt}$/COT$_\mathrm{max}$")
    # clear of the markers and the U_min line (at the upper centre the line crossed the entries)
    style.place_clear(ax_f, lambda loc: ax_f.legend(loc=loc), make_room=True)
    info = {
        "lam0_max": _num(wm["fastest_lam0"]),
        "c0_max": _num(wm["fastest_c0"]),
        "psi_at_fastest_deg": _num(wm["fastest_psi_mean"] * 180 / np.pi),
        "lam0_min": _num(wm["min_lam0"]),
        "c0_min": _num(wm["min_c0"]),
        "U_min_over_U_max": _num(u_min),
        "COT_opt_rel": {f"{lv:g}": _num(v) for lv, v in zip(levels, wm["opt_COT_rel"].values)},
        "fastest_grid_edge": str(wm["fastest_grid_edge"].values),
    }  # "" = interior (analysis.optima.grid_edge)
    return FigureResult(fig, info, n_failed=n_failed)


def fig5_5(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 5.5: shape space at µ0 (left) and 10⁴ µ0 (right): speed, COT without and with BMR."""
    vw = inputs["viscosity_waveform"]
    x, y = vw.attrs.get("shape_x", "lam0"), vw.attrs.get("shape_y", "c0")
    fig, axes = style.figure(3, 2, height=9.0)
    n_failed, info = 0, {}
    for column, mu in enumerate(vw["mu_map"].values):
        sub = vw.sel(mu_rel=mu).sel(mu_map=mu)
        failed = vw["failed"].sel(mu_rel=mu)
        n_failed += _shape_panels(
            [axes[column], axes[2 + column], axes[4 + column]], sub, x, y, options, failed=failed, prefix="map_"
        )
        axes[column].set_title(rf"$\mu/\mu_0 = {_decade_number(float(mu))}$", fontsize=8, loc="left", x=0.06)
        # the basal rate of E/F, as the analysis normalised it (Fig 5.2E states its own)
        axes[4 + column].set_title(_bmr_title(vw), fontsize=7, loc="left", x=0.06)
        info[f"mu_rel={mu:g}"] = {
            "lam0_max": _num(sub["fastest_lam0"]),
            "c0_max": _num(sub["fastest_c0"]),
            "c_max": _num(sub["fastest_c_mean"]),
            "lam0_min": _num(sub["min_lam0"]),
            "c0_min": _num(sub["min_c0"]),
            "fastest_grid_edge": str(sub["fastest_grid_edge"].values),
        }
    fig.supxlabel(_fastest_note(vw, y), fontsize=7)
    return FigureResult(fig, info, n_failed=n_failed)


def _bmr_title(vw: xr.Dataset) -> str:
    """The BMR of Fig 5.5E/F: a fraction of W*max at each viscosity (the product's ``bmr_fraction``)."""
    fraction = float(vw.attrs.get("bmr_fraction", math.nan))
    return rf"BMR*/W*$_\mathrm{{max}}$ = {fraction:g} at this µ"


def _c0_miss_note(vw: xr.Dataset, y: str) -> str:
    """Why c0,max at 10⁴ µ0 differs from the thesis, as far as docs/CHOICES.md knows it: not the grid edge
    (read from the product), a flat speed ridge, no cause found.  Empty where the row is met or not known."""
    mu = float(np.max(vw["mu_map"].values))
    thesis = THESIS_FASTEST_5_5.get(mu)
    if y != "c0" or thesis is None:
        return ""
    sub = vw.sel(mu_map=mu).sel(mu_rel=mu)
    ours = float(sub["fastest_c0"])
    if not math.isfinite(ours) or abs(ours - thesis[1]) <= FASTEST_5_5_TOL:
        return ""
    edge = str(sub["fastest_grid_edge"].values) if "fastest_grid_edge" in sub else ""
    where = f"on the grid edge {edge}" if edge else "interior"
    return (
        rf"$c_{{0,\mathrm{{max}}}}$ at $\mu/\mu_0 = {_decade_number(mu)}$: {ours:.2f} vs thesis {thesis[1]:.2f}, {where}; "
        f"the speed ridge is flat:\nthe thesis's ({thesis[0]:.2f}, {thesis[1]:.2f}) swims at "
        rf"{THESIS_FASTEST_SPEED_1E4:.3f} $U_\mathrm{{max}}$ here; no cause found "
        '(docs/CHOICES.md, "E25 — shape ranges and the power limit")'
    )


def _fastest_note(vw: xr.Dataset, y: str) -> str:
    """Fig 5.5's footnote: the extent of the shape grid's ``y`` axis (wider than the thesis's plotted range, so
    that every fastest waveform is interior; docs/CHOICES.md, S5) and the fastest waveforms beside the thesis's."""
    values = vw[y].values
    parts = []
    for mu in vw["mu_map"].values:
        sub = vw.sel(mu_map=mu).sel(mu_rel=mu)
        ours = f"({float(sub['fastest_lam0']):.2f}, {float(sub['fastest_c0']):.2f})"
        thesis = THESIS_FASTEST_5_5.get(float(mu))
        parts.append(
            rf"$\mu/\mu_0 = {_decade_number(float(mu))}$: {ours}"
            + (f" (thesis ({thesis[0]:.2f}, {thesis[1]:.2f}))" if thesis else "")
        )
    miss = _c0_miss_note(vw, y)
    return (
        f"{y} axis {float(values.min()):g}–{float(values.max()):g}, wider than the thesis's plot, so that every fastest "
        f"waveform is interior (docs/CHOICES.md, S5)\nfastest (λ0, {y}): "
        + "; ".join(parts)
        + (f"\n{miss}" if miss else "")
    )


# ------------------------------------------------------------------------------------------------
# Figs 5.3 and 5.7: optima against frequency or viscosity


def _per_level(ax, coord, ds: xr.Dataset, name: str, dim: str, mask=None) -> int:
    """One line per speed level against ``coord``.  Where the analysis tracked the optimum's branch
    (``opt_switch``, ``opt_unique``), the line is broken where the optimum jumps to another local minimum
    of W and a point whose runner-up minimum is within ``rival_tol`` of its work is an open marker.
    Returns the number of broken segments (0 if the optimum never switched)."""
    levels = ds["level"].values
    coord = np.asarray(coord, float)
    n_breaks = 0
    for lv, colour in zip(levels, _level_colours(levels)):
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
            ax.plot(coord[seg], values[seg], "-", color=colour, lw=1.1)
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
        style.place_clear(
            ax_a, lambda loc: ax_a.legend(handles=handles_a, fontsize=6, loc=loc, ncol=2), ordered, make_room=True
        )
        style.place_clear(ax_b, lambda loc: ax_b.legend(handles=handles_b, loc=loc), make_room=True)

    return place


def characteristic_point(fw: xr.Dataset) -> tuple[float, float]:
    """(a_c, b_c) of f_c on the frequency line of Fig 5.3: the line's own a and b interpolated in log at
    f/f_c = 1 (the x_c of Fig 5.1, docs/CHOICES.md E24)."""
    order = np.argsort(fw["f_rel"].values)
    log_f = np.log(fw["f_rel"].values[order])
    return tuple(float(np.exp(np.interp(0.0, log_f, np.log(fw[c].values[order])))) for c in ("a", "b"))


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
    ax_c.plot(f_rel, capped["U_max_rel"].values, "-", color=RED)
    ax_c.set_yscale("log")
    ax_c.set_ylabel(r"$U_\mathrm{max}/U_{\mathrm{max},c}$", color=RED)
    ax_c.axvline(float(capped["f_max"]), color=RED, ls="--", lw=1.0)
    twin_c = ax_c.twinx()
    twin_c.plot(f_rel, capped["fastest_psi_deg"].values, "-", color=BLUE)
    twin_c.set_ylabel(r"$\bar\psi_\mathrm{max}$ / deg", color=BLUE)
    twin_c.set_ylim(0, 90)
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
    _level_colourbar(fig, ax_f, capped["level"].values)
    for ax in (ax_a, ax_b, ax_c):  # the thesis's panels stop at f/f_c = 10 (§5.2.3)
        _log_x(ax, F_LABEL, (f_rel.min(), min(f_rel.max(), F_RANGE[1])))
    for ax in (ax_d, ax_e, ax_f):
        _log_x(ax, F_LABEL)
        ax.set_xlim(f_rel.min(), limit)
        _round_log_ticks(ax, f_rel.min(), limit)
    place_legends()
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
        "f_max": _num(capped["f_max"]),
        "a_c": _num(a_c),
        "b_c": _num(b_c),
        "power_limited_from": _num(edge),
        "x_c": _num(fw.attrs.get("x_c", 1.0)),
        "psi_fastest_deg_mean_unlimited": _num(np.nanmean(capped["fastest_psi_deg"].values[~limited]))
        if (~limited).any()
        else None,
        "free_fastest_grid_edge": [str(v) for v in fw["fastest_grid_edge"].sel(limit="free").values],
    }
    return FigureResult(fig, info, n_failed=_failed(fw))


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
    _level_colourbar(fig, ax_f, vw["level"].values, location="bottom")
    for ax in axes:
        _log_x(ax, MU_LABEL)
    a_spread = (np.nanmax(vw["fastest_A_mean"]) - np.nanmin(vw["fastest_A_mean"])) / np.nanmean(vw["fastest_A_mean"])
    cot = vw["opt_COT_rel"]
    cot_change = (cot.max("mu_rel") / cot.min("mu_rel") - 1.0).values  # per speed level, across µ
    # what the reader compares with the thesis's words (§5.3), with the headline rows' verdicts
    fig.suptitle(_fig5_7_header(a_spread, cot_change), fontsize=7)
    place_legends()
    info = {
        "lam0_max": [_num(v) for v in vw["fastest_lam0"].values],
        "A_max_spread": _num(a_spread),
        "opt_COT_rel_change_across_mu": [_num(v) for v in cot_change],
        "U_max_rel_end": _num(vw["U_max_rel"].values[-1]),
        "fastest_grid_edge": [str(v) for v in vw["fastest_grid_edge"].values],
        **_switch_info(vw),
    }
    return FigureResult(fig, info, n_failed=_failed(vw))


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
            {"mu_rel": _num(vw["mu_rel"].values[i]), "level": _num(vw["level"].values[j])}
            for i, j in zip(*np.nonzero(f.values))
        ]

    return {
        "optimum_branch_switches": where(vw["opt_switch"]),
        "optimum_not_unique": where(~vw["opt_unique"].astype(bool)),
        "rival_tol": _num(vw.attrs.get("rival_tol", math.nan)),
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
    _log_x(ax, MU_LABEL)
    _level_colourbar(fig, ax, vw["level"].values)
    share = vw["opt_D_I_share"]
    info = {
        "D_I_share_low_mu": {f"{lv:g}": _num(v) for lv, v in zip(vw["level"].values, share.isel(mu_rel=0).values)},
        "D_I_share_high_mu": {f"{lv:g}": _num(v) for lv, v in zip(vw["level"].values, share.isel(mu_rel=-1).values)},
        **_switch_info(vw),
    }
    return FigureResult(fig, info, n_failed=_failed(vw))


# ------------------------------------------------------------------------------------------------
# Fig 5.4


def _path_markers(ax, fa: xr.Dataset) -> None:
    """The (a, b) paths of the fixed (dots) and adapted (open triangles) frequency across µ, the start at
    the lowest µ ringed; named in a legend (the map panels had none, the ring went unexplained)."""
    for adapted, marker in ((False, "o"), (True, "^")):
        sub = fa.sel(adapted=adapted)
        maps.mark_points(
            ax,
            sub["path_a"].values,
            sub["path_b"].values,
            marker=marker,
            colour="black",
            size=4,
            mfc="white" if adapted else "black",
            mew=0.8,
            label="adapted f" if adapted else "fixed f",
        )
    start = fa.sel(adapted=False).isel(mu_rel=0)
    mu0 = float(fa["mu_rel"].values[0])
    maps.mark_points(
        ax,
        float(start["path_a"]),
        float(start["path_b"]),
        marker="o",
        colour="black",
        size=9,
        mfc="none",
        mew=1.5,
        label=rf"start, $\mu/\mu_0$ = {mu0:g}",
    )


def fig5_4(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 5.4: fixed against adapted frequency across viscosity (paths over (a, b), speed, COT)."""
    fa = inputs["frequency_adaptation"]
    mu = fa["mu_rel"].values
    fig, panels = _six_panels(stacked="E")
    ax_a, ax_b, ax_c, ax_d, ax_f = (panels[k] for k in "ABCDF")
    styles = {
        False: {"marker": "o", "color": "black", "ls": "", "ms": 4, "label": "fixed f"},
        True: {"marker": "^", "color": BLUE, "ls": "", "ms": 4, "mfc": "white", "label": "adapted f"},
    }
    for adapted, kw in styles.items():
        sub = fa.sel(adapted=adapted)
        ax_a.plot(mu, sub["f_rel"].values, **kw)
        ax_c.plot(mu, sub["U_rel_path"].values, **kw)
    ax_a.set_ylabel(r"$f/f_0$")
    ax_a.set_ylim(0, 1.1)
    ax_a.legend()
    ax_c.set_ylabel(r"$U/U_0$")
    ax_c.set_yscale("log")
    n_failed = maps.filled_map(
        ax_b, fa["map_U_rel"], levels=np.linspace(0, 1, 11), cbar_label=r"$U/U_\mathrm{max}$", failed=fa["failed"]
    ).n_failed
    maps.filled_map(
        ax_d,
        fa["map_COT_rel"],
        log_values=True,
        cbar_label=r"$\log_{10}$ COT*/COT*$_\mathrm{min}$",
        failed=fa["failed"],
    )
    for ax in (ax_b, ax_d):
        maps.draw_lines(ax, fa, ["U_upper", "U_lower"])
        _path_markers(ax, fa)
    top, bottom = panels["E"]
    beta0 = float(fa.attrs["beta0"])
    for ax, beta, title in ((top, 0.0, "no BMR"), (bottom, beta0, rf"BMR = {beta0:g} $W_0/T_0$")):
        for adapted, kw in styles.items():
            ax.plot(mu, fa["COT_path"].sel(adapted=adapted, beta=beta).values, **kw)
        ax.set_yscale("log")
        ax.set_ylabel(r"COT/COT$_0$")
        ax.text(0.03, 0.9, title, transform=ax.transAxes, fontsize=7, va="top")
    plt.setp(top.get_xticklabels(), visible=False)
    for beta, ls in ((0.0, "-"), (beta0, "--")):
        ax_f.plot(
            mu,
            fa["COT_ratio"].sel(beta=beta).values,
            ls,
            color="black",
            marker="o",
            ms=3,
            label="no BMR" if beta == 0 else rf"BMR = {beta0:g} $W_0/T_0$",
        )
    ax_f.set_ylabel(r"COT$_\mathrm{adapt}$/COT$_\mathrm{fixed}$")
    ax_f.set_yscale("log")
    ax_f.legend()
    for ax in (ax_a, ax_c, bottom, ax_f):
        _log_x(ax, MU_LABEL)
    top.set_xscale("log")
    for ax in (ax_b, ax_d):  # in the final layout, a corner of the map where it covers no line nor marker
        style.place_clear(ax, lambda loc, ax=ax: ax.legend(loc=loc, fontsize=6.5, frameon=True, framealpha=0.85))
    info = {
        "COT_rise_fixed": _num(fa["COT_path"].sel(adapted=False, beta=0.0).values[-1]),
        "COT_rise_adapted": _num(fa["COT_path"].sel(adapted=True, beta=0.0).values[-1]),
        "COT_ratio_end": _num(fa["COT_ratio"].sel(beta=0.0).values[-1]),
    }
    return FigureResult(fig, info, n_failed=n_failed + _failed(fa, "n_failed_path"))


# ------------------------------------------------------------------------------------------------
# Fig 5.6


def _readable_label(label: str) -> str:
    """A rerun's label for a title: µ/µ0 in math and its value to 3 digits ("127.427" → "127")."""
    import re

    return re.sub(r"mu/mu0 = ([0-9.eE+-]+)", lambda m: rf"$\mu/\mu_0$ = {float(m.group(1)):.3g}", label)


def fig5_6(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 5.6: centrelines of the fastest and most efficient waveforms at µ0 and 10⁴ µ0 (4 reruns)."""
    runs, points = inputs["S5_optima"], inputs["s5_optima_points"]
    n_snap = int(options.get("n_snapshots", DEFAULT_SNAPSHOTS))
    labels = [str(v) for v in points["label"].values]
    edges = json.loads(points.attrs["grid_edge"]) if "grid_edge" in points.attrs else [""] * len(labels)
    order = [i for i, lab in enumerate(labels) if lab.startswith("fastest")] + [
        i for i, lab in enumerate(labels) if lab.startswith("most efficient")
    ]
    fig, axes = style.figure(2, 2, height=5.0)
    t = runs["t"].values
    T = float(np.nanmax(t))
    times = T - 1.0 + np.arange(n_snap) / n_snap
    colours = style.discrete_colours(n_snap)
    status = np.asarray(runs["status"].values) if "status" in runs else np.zeros(len(labels), int)
    n_failed, half_height, half_length = 0, 0.0, 0.0
    # the rerun sweep carries the labels as a coordinate; match by label rather than by position
    run_labels = [str(v) for v in runs["label"].values] if "label" in runs.coords else labels
    for ax, i in zip(axes, order):
        j = run_labels.index(labels[i])
        point = runs.isel(point=j)
        title = _readable_label(labels[i])
        if edges[i]:  # the optimum the rerun shows is bounded by the shape grid (Fig 5.5's open ring)
            title += f"\non the grid edge {edges[i]}"
        ax.set_title(title, fontsize=8)
        if not usable(int(status[j])):
            n_failed += 1
            style.annotate_dropped(ax, 1, "failed run", where="upper right")
            continue
        # one offset per run (its mean over the last period), so the progression in r3 stays visible
        last = t >= T - 1.0 - 1e-9
        centre2, centre3 = (float(np.nanmean(point[name].values[last])) for name in ("r2", "r3"))
        for tk, colour in zip(times, colours):
            k = int(np.argmin(np.abs(t - tk)))
            r2, r3 = point["r2"].values[k] - centre2, point["r3"].values[k] - centre3
            ax.plot(r3, r2, color=colour, label=f"t = {t[k] - (T - 1):.2f} T")
            half_height = max(half_height, float(np.nanmax(np.abs(r2))))
            half_length = max(half_length, float(np.nanmax(np.abs(r3))))
        ax.set_xlabel(r"$r_3$ / $L_0$")
        ax.set_ylabel(r"$r_2$ / $L_0$")
    for ax in axes:  # the same ranges in every panel, to compare the amplitudes (caption)
        ax.set_ylim(-1.1 * half_height, 1.1 * half_height)
        ax.set_xlim(-1.05 * half_length, 1.05 * half_length)
    handles, legend_labels = axes[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, legend_labels, loc="outside lower center", ncol=n_snap, fontsize=6.5)
    info = {
        "points": [
            {
                "label": labels[i],
                "lam0": _num(points["lam0"].values[i]),
                "c0": _num(points["c0"].values[i]),
                "a": _num(points["a"].values[i]),
                "b": _num(points["b"].values[i]),
                "grid_edge": edges[i],
            }
            for i in order
        ]
    }
    return FigureResult(fig, info, n_failed=n_failed)


# ------------------------------------------------------------------------------------------------
# beyond the thesis: Pareto fronts


STRATEGY_STYLES = {"frequency": {"color": BLUE, "marker": "o"}, "waveform": {"color": RED, "marker": "s"}}
#: the cost case is told apart by the line style (solid with BMR, dashed without)
CASE_STYLES = {"BMR": {"ls": "-", "lw": 1.5}, "no BMR": {"ls": (0, (4, 2)), "lw": 1.2}}
STRATEGY_LABELS = {"frequency": "frequency only", "waveform": "waveform only", "joint": "frequency + waveform"}
STRATEGIES_DRAWN = ("frequency", "waveform", "joint")
#: fixed waveform of the frequency-only strategy, by the pareto option ``fixed_waveform``
FIXED_WAVEFORM_TEXT = {
    "observed": r"the observed $\lambda_0 = 1$, $A_0 = 2\pi$",
    "fastest": "the fastest waveform at the site",
}


#: ext5_pareto's y range is fitted to the ratios at U/U_top from this far below the lowest target speed up to 1
#: (the speeds the question is asked at); slower, the waveform-only fronts without BMR leave it
PARETO_Y_FIT_BELOW_TARGETS = 0.2
#: characters per line of ext5_pareto's note under the panels (the width of its two-line header)
NOTE_WIDTH = 150
#: ext5_pareto's y axis: every ratio drawn (lines, markers and stars) is over the joint optimum's grid front
RATIO_LABEL = r"COT / COT$_\mathrm{joint\,grid}$, same $U$"
#: what each of ext5_pareto's ratio and saving numbers is computed from (the sidecar's ``bases``)
SAVING_BASES = {
    "ratio_to_joint_at_targets": "COT over the joint optimum's grid front at the same U, at the target speeds; "
    "refined_joint/<case>: the joint optimum refined by simulation (the stars) over that grid front",
    "takeaway": "1 - COT_joint/COT_strategy of the grids' fronts at the targets (the lines; the stars are left out)",
    "gain_vs_frequency": "the pareto product's gain_frequency: 1 - COT of the refined joint optimum (simulated; "
    "the grid's where not refined) over the frequency strategy's grid front",
    "gain_vs_waveform": "the pareto product's gain_waveform: as gain_vs_frequency, over the waveform strategy",
}
#: ticks of ext5_pareto's logarithmic ratio axis (those inside its range)
PARETO_Y_TICKS = (0.5, 0.8, 1.0, 1.2, 1.5, 2.0, 3.0, 5.0, 10.0)


def _flat_end(front: np.ndarray, speed: np.ndarray) -> float:
    """The speed up to which a front keeps its value at the slowest required speed (NaN: not flat there):
    min {COT : U ≥ s} is the same gait for every s below the speed of the strategy's cheapest gait."""
    finite = np.isfinite(front)
    if not finite.any():
        return math.nan
    first = int(np.argmax(finite))
    same = np.isclose(front[first:], front[first], rtol=1e-9, atol=0.0)
    n = int(np.argmin(same)) if not same.all() else len(same)
    return float(speed[first + n - 1]) if n > 1 else math.nan


def _range_text(values) -> str:
    """'0.08' or '0.08–0.10' of the finite values (empty if none)."""
    v = [x for x in values if math.isfinite(x)]
    if not v:
        return ""
    lo, hi = min(v), max(v)
    return f"{lo:.2f}" if math.isclose(lo, hi) else f"{lo:.2f}–{hi:.2f}"


def _pareto_flat_note(pa: xr.Dataset, panels: Sequence[str], cases: Sequence[str]) -> dict:
    """Why the ratios are flat at small U/U_top, from the fronts: a front is the cheapest gait at least as
    fast as the required speed, so below the speed of a strategy's cheapest gait it keeps that gait's
    COT.  Without BMR the cheapest is the slowest gait computed (the frequency line's low-f end: COT ∝ f),
    with a BMR a faster one (slow gaits pay the BMR for longer)."""
    speed = pa["speed"].values
    ends: dict[str, list[float]] = {"no BMR": [], "BMR": []}
    for site in panels:
        for case in cases:
            strategies = ("frequency",) if case == "no BMR" else STRATEGIES_DRAWN
            for strategy in strategies:
                ends[case].append(_flat_end(pa["front_COT"].sel(site=site, case=case, strategy=strategy).values, speed))
    out = {case: _range_text(v) for case, v in ends.items()}
    parts = []
    if out["no BMR"]:
        parts.append(
            "without BMR the cheapest is the slowest gait computed (frequency only: "
            rf"$U/U_\mathrm{{top}}$ = {out['no BMR']}, the low-$f$ end of its line)"
        )
    if out["BMR"]:
        parts.append(rf"with BMR a faster one ($U/U_\mathrm{{top}}$ = {out['BMR']}: the BMR per distance grows as 1/U)")
    text = ""
    if parts:
        text = (
            "Flat at small U: a front is the cheapest gait at least that fast, so below the speed of a strategy's "
            "cheapest gait it keeps that gait's COT (a ratio is flat where both of its fronts are); "
            + "; ".join(parts)
            + "."
        )
        text = textwrap.fill(text, NOTE_WIDTH, break_on_hyphens=False)
    return {"text": text, "flat_below_no_BMR": out["no BMR"], "flat_below_BMR": out["BMR"]}


def _pareto_title(pa: xr.Dataset, site: str, fm: xr.Dataset | None) -> str:
    """A site's panel title: viscosity, or the characteristic point with Fig 5.1's (a_c, b_c) beside the
    S4 grid point actually used (the nearest one on the diagonal)."""
    sub = pa.sel(site=site)
    a, b = float(sub["site_a"]), float(sub["site_b"])
    if site == "characteristic":
        text = rf"characteristic point: S4 grid $(a, b) = ({a:.3g}, {b:.3g})$"
        if fm is not None and "a_c" in fm.attrs:
            text += (
                "\n"
                + rf"(nearest to Fig 5.1's $(a_c, b_c) = ({float(fm.attrs['a_c']):.3g}, {float(fm.attrs['b_c']):.3g})$)"
            )
        return text
    return rf"$\mu/\mu_0 = {_decade_number(float(sub['site_mu_rel']))}$, $(a, b) = ({a:.3g}, {b:.3g})$"


def _decade_number(value: float) -> str:
    exponent = math.log10(value)
    return rf"10^{{{exponent:.0f}}}" if abs(exponent - round(exponent)) < 1e-6 and exponent >= 2 else f"{value:.3g}"


def ext5_pareto(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Beyond the thesis: is frequency or waveform modulation the better single strategy, and how much does
    modulating both add?  Per site, the COT of each single strategy over that of the joint optimum at the
    same speed (the grids' Pareto fronts), against U/U_top; the joint optimum refined by simulation as stars,
    over the same joint grid front (so a star below 1 is a refined optimum cheaper than the grid promised).
    Every ratio and the savings in the title are of the grid fronts; the product's ``gain_*`` (in the
    sidecar) are of the refined optima, and the sidecar's ``bases`` says which is which."""
    pa = inputs["pareto"]
    fm = inputs.get("frequency_modulation")
    sites = [str(s) for s in pa["site"].values]
    cases = [c for c in ("BMR", "no BMR") if c in [str(v) for v in pa["case"].values]]
    panels = [s for s in sites if np.isfinite(pa["front_COT"].sel(site=s, strategy="joint")).any()]
    ncols = 2 if len(panels) > 1 else 1
    nrows = max(1, math.ceil(len(panels) / ncols))
    fig, axes = style.figure(nrows, ncols, height=2.4 * nrows + 0.9)
    speed = pa["speed"].values
    targets = pa["target"].values
    ratios: dict[str, dict] = {}
    y_top, off_scale = 1.0, []  # off_scale: (ratio, speed, strategy, case) of what the y range leaves out
    fit_from = float(np.nanmin(targets)) - PARETO_Y_FIT_BELOW_TARGETS
    x_low = float(np.nanmin(targets)) - 0.45
    for ax, site in zip(axes, panels):
        sub = pa.sel(site=site)
        ratios[site] = {}
        for case in cases:
            joint = sub["front_COT"].sel(case=case, strategy="joint").values
            for strategy in ("frequency", "waveform"):
                with np.errstate(invalid="ignore", divide="ignore"):
                    ratio = sub["front_COT"].sel(case=case, strategy=strategy).values / joint
                shown = np.isfinite(ratio)
                if not shown.any():
                    continue
                fitted = shown & (speed <= 1.0 + 1e-9) & (speed >= fit_from - 1e-9)
                y_top = max(y_top, float(np.nanmax(ratio[fitted], initial=1.0)))
                visible = shown & (speed <= 1.0 + 1e-9) & (speed >= x_low)
                if visible.any():
                    k = int(np.nanargmax(np.where(visible, ratio, np.nan)))
                    off_scale.append((float(ratio[k]), float(speed[k]), strategy, case))
                ax.plot(speed[shown], ratio[shown], color=STRATEGY_STYLES[strategy]["color"], **CASE_STYLES[case])
                at = [float(np.interp(t, speed[shown], ratio[shown], left=np.nan, right=np.nan)) for t in targets]
                ax.plot(targets, at, ls="", ms=4, mfc="white", mew=1.0, **STRATEGY_STYLES[strategy])
                ratios[site][f"{strategy}/{case}"] = [_num(v) for v in at]
            with np.errstate(invalid="ignore", divide="ignore"):
                refined = sub["refined_COT"].sel(case=case).values / np.interp(targets, speed, joint)
            if np.isfinite(refined).any():
                ax.plot(
                    targets,
                    refined,
                    "*",
                    color=YELLOW if case == "BMR" else "0.35",
                    mec="black",
                    mew=0.4,
                    ms=8,
                    zorder=6,
                )
                ratios[site][f"refined_joint/{case}"] = [_num(v) for v in refined]
        ax.axhline(1.0, color="black", lw=1.0)
        ax.set_xlim(x_low, 1.0)
        ax.set_xlabel(r"$U\,/\,U_\mathrm{top}$")
        ax.set_ylabel(RATIO_LABEL)
        ax.set_title(_pareto_title(pa, site, fm), fontsize=7, loc="left")
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    # refined joint optima can lie below the grid's joint front (ratio < 1): keep them in view
    plotted = [v for site in ratios.values() for values in site.values() for v in values if v is not None]
    y_low = min([1.0, *plotted])
    # a log ratio axis fitted to the speeds of the question (U/U_top ≥ lowest target − 0.2): on a linear axis
    # up to the slow end's ratios (~8) the 3–30 % between the fronts near the targets were a few pixels
    y_lim = (min(0.97, 0.97 * y_low), max(1.1, 1.05 * y_top))
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    ticks = [t for t in PARETO_Y_TICKS if y_lim[0] <= t <= y_lim[1]]
    for ax in axes[: len(panels)]:
        ax.set_yscale("log")
        ax.set_ylim(*y_lim)
        ax.yaxis.set_major_locator(FixedLocator(ticks))
        ax.yaxis.set_major_formatter(lambda v, _pos: f"{v:g}")
        ax.yaxis.set_minor_locator(NullLocator())
        ax.yaxis.set_minor_formatter(NullFormatter())
    beyond = [o for o in off_scale if o[0] > y_lim[1]]
    scale_text = rf"y: log scale fitted to $U/U_\mathrm{{top}}$ ≥ {fit_from:g} (up to {y_lim[1]:.2f})"
    if beyond:
        worst = max(beyond)
        scale_text += (
            f"; slower, {STRATEGY_LABELS[worst[2]]} {'with' if worst[3] == 'BMR' else 'without'} BMR leaves it "
            rf"(up to {worst[0]:.1f} at $U/U_\mathrm{{top}}$ = {worst[1]:.2f})"
        )
    flat = _pareto_flat_note(pa, panels, cases)
    from matplotlib.lines import Line2D

    handles = [
        Line2D(
            [],
            [],
            color=STRATEGY_STYLES[s]["color"],
            marker=STRATEGY_STYLES[s]["marker"],
            mfc="white",
            ls="-",
            label=STRATEGY_LABELS[s],
        )
        for s in ("frequency", "waveform")
    ]
    handles += [
        Line2D([], [], color="0.3", label=f"cost {'with' if c == 'BMR' else 'without'} BMR", **CASE_STYLES[c])
        for c in cases
    ]
    handles += [
        Line2D([], [], color="black", lw=1.0, label="joint optimum: grid front (ratio 1)"),
        Line2D(
            [],
            [],
            ls="",
            marker="*",
            color=YELLOW,
            mec="black",
            mew=0.4,
            ms=8,
            label="joint optimum refined by simulation, over the grid front (grey: without BMR)",
        ),
    ]
    note = "\n".join(t for t in (flat["text"], scale_text) if t)
    fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=6.5, title=note, title_fontsize=6.5)
    takeaway = _pareto_takeaway(ratios, [float(t) for t in targets])
    fixed = FIXED_WAVEFORM_TEXT.get(
        str(pa.attrs.get("fixed_waveform", "observed")), str(pa.attrs.get("fixed_waveform"))
    )
    fig.suptitle(
        takeaway["text"] + "\n" + rf"frequency only: {fixed};  BMR = {float(pa.attrs.get('bmr_fraction', 0.1)):g} "
        r"$W_\mathrm{top}$;  $U_\mathrm{top}$, $W_\mathrm{top}$: the fastest waveform at the site's frequency",
        fontsize=7.5,
    )
    info = {
        "sites": sites,
        "cases": cases,
        "ratio_to_joint_at_targets": ratios,
        "takeaway": takeaway,
        "bases": SAVING_BASES,
        "fixed_waveform": str(pa.attrs.get("fixed_waveform", "observed")),
        "bmr_fraction": _num(pa.attrs.get("bmr_fraction", 0.1)),
        "gain_vs_frequency": {
            f"{s}/{c}": [_num(v) for v in pa["gain_frequency"].sel(site=s, case=c).values]
            for s in panels
            for c in cases
        },
        "gain_vs_waveform": {
            f"{s}/{c}": [_num(v) for v in pa["gain_waveform"].sel(site=s, case=c).values] for s in panels for c in cases
        },
        "targets": [_num(v) for v in targets],
        "y_scale": "log",
        "y_limits": [float(v) for v in y_lim],
        "y_fitted_from_speed": fit_from,
        "flat_note": flat,
        "note": note,
    }
    return FigureResult(fig, info)


def _pareto_takeaway(ratios: Mapping[str, Mapping[str, list]], targets: Sequence[float]) -> dict:
    """One line: which single strategy is closer to the joint optimum, and what modulating both saves over
    each, 1 − COT_joint/COT_strategy at the target speeds of the grids' fronts (the drawn ratios), over every
    site and cost case.  The simulated refinement is left out: it measures the grid's interpolation error,
    not the strategies; the text says so (two lines: one is wider than the figure)."""
    savings = {
        s: np.array(
            [
                1 - 1 / v
                for site in ratios.values()
                for key, values in site.items()
                if key.startswith(s + "/")
                for v in values
                if v is not None and v > 0
            ],
            float,
        )
        for s in ("frequency", "waveform")
    }
    if not all(len(g) for g in savings.values()):
        return {
            "text": "joint against single strategies: not enough finite fronts",
            "basis": "grid fronts",
            "better_single": None,
        }
    better = min(savings, key=lambda s: float(np.median(savings[s])))
    worse = "waveform" if better == "frequency" else "frequency"
    b, w = 100 * savings[better], 100 * savings[worse]
    text = (
        f"On the grids' fronts (lines), {STRATEGY_LABELS[better]} is the better single strategy: modulating both "
        f"saves a median {np.median(b):.0f} % ({b.min():.0f}–{b.max():.0f} %) over it\nand {np.median(w):.0f} % "
        f"({w.min():.0f}–{w.max():.0f} %) over {STRATEGY_LABELS[worse]} at "
        rf"$U/U_\mathrm{{top}}$ = {', '.join(f'{t:g}' for t in targets)} "
        "(the stars, refined by simulation, are not in these numbers)"
    )
    return {
        "text": text,
        "basis": "grid fronts",
        "better_single": better,
        "saving_over_better_percent": {"median": float(np.median(b)), "min": float(b.min()), "max": float(b.max())},
        "saving_over_worse_percent": {"median": float(np.median(w)), "min": float(w.min()), "max": float(w.max())},
    }
