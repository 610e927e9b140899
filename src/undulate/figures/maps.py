"""Drawing helpers for 2-D parameter maps: (a, b) planes and shape grids (Chapters 4, 5 and 6).

Every map is drawn in *plotting coordinates*: log10 of a coordinate on a log axis (the
thesis labels its (a, b) maps "log10 a", "log10 b"), the coordinate itself on a linear axis
(e.g. λ0, c0 of a shape grid).  Lines computed by the analysis layer
(:func:`undulate.analysis.regimes.contour_lines`) are stored in the same coordinates, so
:func:`draw_line` puts them on the map as they are — the figures never recompute them.

API (stable; Chapters 5 and 6 build on it)
------------------------------------------
:func:`grid_values`
    ``(xs, ys, Z)`` of a 2-D DataArray in plotting coordinates, ``Z[iy, ix]``.
:func:`filled_map`
    filled contour map of a field (NaN = white), optional colour bar, failed points marked
    and counted; returns a :class:`MapHandle`.
:func:`nice_levels`
    round contour levels over a value range (for colour scales shared by several panels).
:func:`categorical_map`
    map of integer class codes (regimes), one cell per grid point, classes named on a colour bar.
:func:`draw_line` / :func:`draw_lines`
    stored contour lines (regime boundaries) with the project's line styles.
:func:`mark_points`
    markers at parameter points (example runs, optima), given in data coordinates.
:func:`set_map_axes`
    axis labels ("log10 a" …), limits at the grid's extent, decade ticks.
:func:`axis_label`
    the label of a plotting coordinate.

Colours: sequential maps have monotone luminance (:data:`undulate.figures.style.SEQUENTIAL_CMAP`),
missing values stay white, regime lines follow the thesis (U/Umax boundaries blue dashed,
homogeneity boundary green dashed) and differ in dash pattern as well as colour so they
stay distinct in grey.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import matplotlib.ticker
import numpy as np
import xarray as xr

from ..analysis.regimes import contour_segments, plot_coordinate
from . import style

__all__ = [
    "LINE_STYLES",
    "REGIME_COLOURS",
    "FAILED_MARKER",
    "MapHandle",
    "axis_label",
    "grid_values",
    "filled_map",
    "categorical_map",
    "nice_levels",
    "robust_range",
    "ROBUST_PERCENTILES",
    "draw_line",
    "halo",
    "draw_lines",
    "mark_points",
    "set_map_axes",
]

#: line styles of the stored boundaries, by line name (thesis: blue dashed regime lines,
#: green dashed homogeneity line); unknown names get a black dotted line
LINE_STYLES: dict[str, dict[str, Any]] = {
    "U_upper": {"color": "#1f4e9c", "ls": (0, (5, 2)), "lw": 1.3},
    "U_lower": {"color": "#1f4e9c", "ls": (0, (5, 2)), "lw": 1.3},
    "homogeneous": {"color": "#1a7f37", "ls": (0, (2.5, 1.5)), "lw": 1.5},
}
_DEFAULT_LINE = {"color": "black", "ls": ":", "lw": 1.0}

#: fill colours of the combined regime classes (light, distinct in grey: luminance falls I → III)
REGIME_COLOURS: dict[str, str] = {
    "I": "#f7f4b5",
    "Ia": "#f7f4b5",
    "Ib": "#e6d36a",
    "II": "#9fd3c7",
    "IIa": "#9fd3c7",
    "IIb": "#4f9fb3",
    "III": "#5b5f97",
}

#: marker for failed/diverged grid points (shown, never hidden)
FAILED_MARKER = {"marker": "x", "color": "#b2182b", "ms": 3.5, "mew": 0.9, "ls": ""}

_SYMBOLS = {
    "a": "a",
    "b": "b",
    "lam0": r"\lambda_0",
    "c0": "c_0",
    "A0": "A_0",
    "mu_rel": r"\mu/\mu_0",
    "x": "x",
    "f": "f",
    "mu": r"\mu",
    "E": "E",
    "xi": r"\xi",
}


#: colour limits of a ``robust`` map: these percentiles of its finite values
ROBUST_PERCENTILES = (2.0, 98.0)


@dataclass
class MapHandle:
    """What :func:`filled_map` drew: the contour set, its colour bar (or None) and the failed-point count."""

    contours: Any
    colorbar: Any
    n_failed: int
    levels: np.ndarray
    #: True when ``robust`` limits left values beyond the colour scale (drawn in the end colours)
    clipped: bool = False


def axis_label(name: str, log: bool, units: str | None = None) -> str:
    """``$\\log_{10} a$`` for a log axis, ``$\\lambda_0$ / L0`` style for a linear one."""
    symbol = _SYMBOLS.get(name, name)
    label = rf"$\log_{{10}}\,{symbol}$" if log else rf"${symbol}$"
    return f"{label} / {units}" if units else label


def grid_values(
    field: xr.DataArray, x: str = "a", y: str = "b", log_x: bool = True, log_y: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(xs, ys, Z)`` in plotting coordinates with ``Z[iy, ix]`` (matplotlib's orientation)."""
    grid = field.transpose(y, x)
    return (
        plot_coordinate(grid[x].values, log_x),
        plot_coordinate(grid[y].values, log_y),
        np.asarray(grid.values, dtype=float),
    )


def nice_levels(values, n_levels: int = 12) -> np.ndarray:
    """About ``n_levels`` round contour levels spanning the finite ``values`` (shared colour scales,
    e.g. the frames of an animation or panels that must compare)."""
    z = np.asarray(values, dtype=float)
    finite = z[np.isfinite(z)]
    if finite.size == 0:
        return np.linspace(0.0, 1.0, n_levels + 1)
    lo, hi = float(finite.min()), float(finite.max())
    if hi - lo <= 1e-12 * max(1.0, abs(hi)):
        lo, hi = lo - 0.5, hi + 0.5
    return matplotlib.ticker.MaxNLocator(n_levels).tick_values(lo, hi)


def robust_range(values, percentiles: tuple[float, float] = ROBUST_PERCENTILES) -> tuple[float, float]:
    """The ``percentiles`` of the finite ``values``: colour limits that a few isolated outliers do not set."""
    z = np.asarray(values, dtype=float)
    z = z[np.isfinite(z)]
    if z.size == 0:
        return (0.0, 1.0)
    lo, hi = np.percentile(z, percentiles)
    return float(lo), float(hi)


def filled_map(
    ax,
    field: xr.DataArray,
    *,
    x: str = "a",
    y: str = "b",
    log_x: bool = True,
    log_y: bool = True,
    log_values: bool = False,
    levels: Sequence[float] | None = None,
    n_levels: int = 12,
    cmap: str = style.SEQUENTIAL_CMAP,
    colorbar: bool = True,
    cbar_label: str = "",
    failed: xr.DataArray | None = None,
    lines: bool = False,
    extend: str = "neither",
    robust: bool = False,
) -> MapHandle:
    """Filled contour map of ``field`` over its two grid coordinates.

    ``log_values`` draws log10 of the field (non-positive values become missing).  NaN
    cells stay white.  ``failed`` is a boolean DataArray over the same grid: those points
    are marked with :data:`FAILED_MARKER` and counted in ``MapHandle.n_failed`` (and a
    note is put on the panel).  ``lines`` adds thin contour lines at the same levels.
    ``robust`` spans the levels over the :data:`ROBUST_PERCENTILES` of the values instead of their
    extremes; values beyond take the end colours (arrow ends of the colour bar) and the colour bar
    says so.  The axes get labels, limits and ticks from :func:`set_map_axes`.
    """
    xs, ys, z = grid_values(field, x, y, log_x, log_y)
    if log_values:
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.where(z > 0, np.log10(np.where(z > 0, z, 1.0)), np.nan)
    clipped = False
    if levels is None and robust:
        lo, hi = robust_range(z)
        finite = z[np.isfinite(z)]
        if finite.size and (finite.min() < lo or finite.max() > hi) and hi > lo:
            levels = nice_levels([lo, hi], n_levels)
            below, above = finite.min() < levels[0], finite.max() > levels[-1]
            extend = {(True, True): "both", (True, False): "min", (False, True): "max"}.get((below, above), extend)
            clipped = True
    lev = np.asarray(levels, dtype=float) if levels is not None else nice_levels(z, n_levels)
    masked = np.ma.masked_invalid(z)
    contours = ax.contourf(xs, ys, masked, levels=lev, cmap=cmap, extend=extend)
    if lines:
        ax.contour(xs, ys, masked, levels=lev, colors="k", linewidths=0.3, alpha=0.5)
    cbar = None
    if colorbar:
        cbar = ax.figure.colorbar(contours, ax=ax, pad=0.02, aspect=22)
        cbar.set_label(
            cbar_label
            + (f"\n(colours: {ROBUST_PERCENTILES[0]:g}–{ROBUST_PERCENTILES[1]:g}th percentile)" if clipped else "")
        )
        cbar.ax.locator_params(nbins=6)
    n_failed = 0
    if failed is not None:
        fx, fy, fz = grid_values(failed.astype(float), x, y, log_x, log_y)
        iy, ix = np.nonzero(fz > 0)
        n_failed = int(len(ix))
        if n_failed:
            ax.plot(fx[ix], fy[iy], **FAILED_MARKER)
            style.annotate_dropped(ax, n_failed, "failed point", where="title")
    set_map_axes(ax, field, x=x, y=y, log_x=log_x, log_y=log_y)
    return MapHandle(contours, cbar, n_failed, lev, clipped)


def categorical_map(
    ax,
    codes: xr.DataArray,
    *,
    x: str = "a",
    y: str = "b",
    log_x: bool = True,
    log_y: bool = True,
    labels: Mapping[int, str] | None = None,
    colours: Mapping[str, str] | None = None,
    colorbar: bool = True,
    legend: bool = False,
    legend_kw: Mapping[str, Any] | None = None,
    cells: xr.DataArray | None = None,
) -> dict[str, int]:
    """Integer class codes (e.g. regimes) as one coloured cell per grid point.

    ``cells``: the codes to draw instead, on a finer grid over the same area (e.g. classified from
    the interpolated fields, so the cells end at the boundary lines drawn over them); the counts are
    still those of ``codes``.

    ``labels`` maps code → label; the default reads the DataArray's CF ``flag_values`` /
    ``flag_meanings``.  Code 0 / label ``undefined`` (failed points) stays white.  The classes
    are named on a discrete colour bar (``colorbar``, default — the panel then has the same
    geometry as the filled maps beside it) and/or in a legend (``legend``).  Returns the number
    of grid points per drawn label.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    if labels is None:
        labels = dict(
            zip(np.atleast_1d(codes.attrs["flag_values"]).tolist(), str(codes.attrs["flag_meanings"]).split())
        )
    colours = {**REGIME_COLOURS, **(colours or {})}
    z_grid = grid_values(codes, x, y, log_x, log_y)[2]
    xs, ys, z = grid_values(codes if cells is None else cells, x, y, log_x, log_y)
    present = [c for c in sorted(labels) if labels[c] != "undefined" and np.any(z == c)]
    counts = {labels[c]: int(np.sum(z_grid == c)) for c in present if np.any(z_grid == c)}
    if present:
        palette = [colours.get(labels[c], "0.6") for c in present]
        index = np.full(z.shape, np.nan)
        for i, c in enumerate(present):
            index[z == c] = i
        norm = BoundaryNorm(np.arange(len(present) + 1) - 0.5, len(present))
        mesh = ax.pcolormesh(
            xs,
            ys,
            np.ma.masked_invalid(index),
            cmap=ListedColormap(palette),
            norm=norm,
            shading="nearest",
            rasterized=True,
        )
        if colorbar:
            cbar = ax.figure.colorbar(mesh, ax=ax, pad=0.02, aspect=22, ticks=np.arange(len(present)))
            cbar.ax.set_yticklabels([labels[c] for c in present])
            cbar.ax.tick_params(length=0)
        if legend:
            handles = [
                Patch(facecolor=colours.get(labels[c], "0.6"), edgecolor="0.3", lw=0.5, label=labels[c])
                for c in present
            ]
            ax.legend(
                handles=handles,
                **{"loc": "upper right", "fontsize": 7, "frameon": True, "framealpha": 0.85, **(legend_kw or {})},
            )
    set_map_axes(ax, codes, x=x, y=y, log_x=log_x, log_y=log_y)
    return counts


def halo(width: float = 1.3, colour: str = "white") -> list:
    """Path effect: a ``colour`` outline under a line or text, so it stays visible on dark and light
    colour-map bands and in grey-scale."""
    import matplotlib.patheffects as pe

    return [pe.Stroke(linewidth=width, foreground=colour), pe.Normal()]


def draw_line(ax, ds: xr.Dataset, name: str, label: str | None = None, **line_kw) -> list:
    """Draw the stored contour line ``name`` of ``ds`` (its pieces) with :data:`LINE_STYLES`, on a white
    halo (the maps' dark bands would swallow a plain blue or green line)."""
    kw = {**LINE_STYLES.get(name, _DEFAULT_LINE), **line_kw}
    under = {
        "color": "white",
        "lw": kw.get("lw", 1.0) + 1.8,
        "ls": "-",
        "alpha": 0.85,
        "solid_capstyle": "round",
        "zorder": kw.get("zorder", 2) - 0.01,
    }
    artists = []
    for i, piece in enumerate(contour_segments(ds, name)):
        # a solid white underlay (a path-effect halo would inherit the dashes)
        ax.plot(piece[:, 0], piece[:, 1], **under)
        artists += ax.plot(piece[:, 0], piece[:, 1], label=label if i == 0 else None, **kw)
    return artists


def draw_lines(ax, ds: xr.Dataset, names: Sequence[str] | None = None, labels: Mapping[str, str] | None = None) -> list:
    """Draw several stored lines (default: every line listed in ``ds.attrs['contour_lines']``)."""
    names = list(names) if names is not None else str(ds.attrs.get("contour_lines", "")).split()
    artists = []
    for name in names:
        artists += draw_line(ax, ds, name, label=(labels or {}).get(name))
    return artists


def mark_points(
    ax,
    x_values,
    y_values,
    *,
    log_x: bool = True,
    log_y: bool = True,
    marker: str = "x",
    colour: str = "#2ca02c",
    size: float = 7.0,
    label: str | None = None,
    **kw,
) -> list:
    """Markers at parameter points given in data coordinates (converted to plotting coordinates)."""
    px = plot_coordinate(np.atleast_1d(x_values), log_x)
    py = plot_coordinate(np.atleast_1d(y_values), log_y)
    kw = {"mew": 1.6, "mec": colour, "zorder": 6, "clip_on": False, **kw}
    return ax.plot(px, py, ls="", marker=marker, color=colour, ms=size, label=label, **kw)


def set_map_axes(
    ax,
    field: xr.DataArray,
    *,
    x: str = "a",
    y: str = "b",
    log_x: bool = True,
    log_y: bool = True,
    x_units: str | None = None,
    y_units: str | None = None,
) -> None:
    """Labels, limits at the outermost grid points and (for log axes) integer-decade ticks."""
    from matplotlib.ticker import MaxNLocator

    xs = plot_coordinate(field[x].values, log_x)
    ys = plot_coordinate(field[y].values, log_y)
    ax.set_xlim(float(np.min(xs)), float(np.max(xs)))
    ax.set_ylim(float(np.min(ys)), float(np.max(ys)))
    ax.set_xlabel(axis_label(x, log_x, x_units))
    ax.set_ylabel(axis_label(y, log_y, y_units))
    for axis, log in ((ax.xaxis, log_x), (ax.yaxis, log_y)):
        axis.set_major_locator(MaxNLocator(nbins=7, integer=log, steps=[1, 2, 5, 10]))
