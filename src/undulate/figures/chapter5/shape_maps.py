"""Figs 5.2 and 5.5: maps over the shape space (λ0, A0) of speed, angle of attack and COT, with the fastest, optimal and most cost-effective waveforms."""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
import xarray as xr

from ...analysis.expectations.chapter5 import (
    FASTEST_5_5_TOL,
    THESIS_FASTEST_5_5,
    THESIS_FASTEST_SPEED_1E4,
)
from ...pipeline.io import finite_or_none
from .. import FigureResult, maps, style
from .common import LEVEL_LABEL, RED, decade_number

__all__ = ["fig5_2", "fig5_5"]


FASTEST = {"marker": "x", "color": "black", "ms": 8, "mew": 2.0, "ls": ""}
CHEAPEST = {"marker": "x", "color": RED, "ms": 8, "mew": 2.0, "ls": ""}
OPTIMAL = {"marker": "o", "color": RED, "ms": 4.5, "ls": ""}
OPTIMAL_BMR = {"marker": "s", "mfc": "none", "mec": RED, "ms": 6, "mew": 1.2, "ls": ""}
LEVEL_LINE = {"colors": RED, "linestyles": "--", "linewidths": 0.9}
DEFAULT_COT_MAX = 2.0
LAM_LABEL = r"$\lambda_0$ / $L_0$"
#: the thesis code's characteristic point (a_c, b_c) = (1, 10^-2.5), where sweep S3 runs (docs/CHOICES.md E24)
THESIS_CODE_POINT = (1.0, 10**-2.5)
#: a point counts as another when a or b differs by more than this fraction (the products store 15 digits)
SAME_POINT_RTOL = 1e-3
CHOICES_F_C = '(docs/CHOICES.md, "E24 — where $f_c$ is, and the frequency axes of Figs 5.1 and 5.3")'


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


def _speed_contours(ax, ds: xr.Dataset, x: str, y: str, levels, name: str = "U_rel"):
    """The constant-speed lines U/Umax = ℓ of the refined spline (red dashed, Figs 5.2D/E, 5.5C–F)."""
    field = _fine(ds, name, x, y).transpose(y, x)
    return ax.contour(
        field[x].values, field[y].values, np.ma.masked_invalid(field.values), levels=sorted(levels), **LEVEL_LINE
    )


def _mark(ax, ds: xr.Dataset, prefix: str, x: str, y: str, style_kw: Mapping, label: str | None = None):
    """Optimum markers; not clipped, since optima on the grid edge are common (e.g. c0,max at high µ).
    An optimum on the grid edge (the optimiser is bounded by the grid, so the true one may lie beyond)
    gets an open ring around its marker (:func:`on_grid_edge`)."""
    xs, ys = np.atleast_1d(ds[f"{prefix}_{x}"].values), np.atleast_1d(ds[f"{prefix}_{y}"].values)
    kw = dict(style_kw)
    if kw.get("marker") == "x":  # crosses above the map and the filled markers, on a white halo
        kw.setdefault("path_effects", maps.halo(kw.get("mew", 2.0) + 2.0))
        kw["zorder"] = 9
    elif kw.get("mfc") == "none":  # open markers above the crosses: a cross shows through, the outline stays
        kw["zorder"] = 10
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


def _clabel_clear(
    ax, contours, fmt: Mapping[float, str], avoid: Sequence[tuple[float, float]], fontsize=7, *, strict=False, **kw
) -> dict[float, tuple[float, float]]:
    """Label each level of ``contours`` once, inline, at the point of its line nearest the line's middle
    that is at least :data:`LABEL_CLEARANCE_IN` from every ``avoid`` point (data coordinates) and from the
    labels placed before it, and inside the panel; matplotlib's own placement ignores markers and can put a
    label under one.  Without a clear point a level is labelled where it is clearest, or, if ``strict``,
    not at all.  ``kw`` go to ``clabel`` (e.g. ``colors``).  Returns {level: where its label is}."""
    fig = ax.figure
    width, height = (ax.get_position().width * fig.get_figwidth(), ax.get_position().height * fig.get_figheight())
    to_axes = ax.transData + ax.transAxes.inverted()
    avoid_in = list(np.array([to_axes.transform(p) for p in avoid]).reshape(-1, 2) * (width, height))
    placed = {}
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
        if strict and not clear.any():
            continue
        pick = np.flatnonzero(clear)[np.argmin(middle[clear])] if clear.any() else np.argmax(np.where(inside, gap, -1))
        ax.clabel(
            contours, levels=[level], fmt=dict(fmt), fontsize=fontsize, inline=True, manual=[tuple(points[pick])], **kw
        )
        placed[float(level)] = tuple(points[pick])
        avoid_in.append(where[pick])
    return placed


def _label_speeds(ax, contours, avoid: Sequence[tuple[float, float]]) -> None:
    """Each constant-speed line's U/Umax in red on a white halo, clear of the optima, the crosses and the
    labels already there; levels whose line has no clear room are named under the panel's x label (its
    titles hold the BMR and the failed points)."""
    texts_before = len(ax.texts)
    fmt = {level: f"{level:g}" for level in contours.levels}
    placed = _clabel_clear(ax, contours, fmt, avoid, fontsize=6.5, strict=True, colors=RED)
    for text in ax.texts[texts_before:]:
        text.set_path_effects(maps.halo(2.0))
    missing = [fmt[level] for level in contours.levels if float(level) not in placed]
    if missing:
        note = rf"dashed, no room for its label: $U/U_\mathrm{{max}}$ = {', '.join(missing)}"
        ax.set_xlabel(f"{ax.get_xlabel()}\n{note}")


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
        cot_label = _clabel_clear(ax, line, {1.0: r"COT$_\mathrm{max}$"}, avoid, fontsize=6.5)
        speeds = _speed_contours(ax, ds, x, y, levels, name=f"{prefix}U_rel")
        _label_speeds(ax, speeds, avoid + list(cot_label.values()))
        _mark(ax, ds, "opt", x, y, marker)
        _mark(ax, ds, "fastest", x, y, FASTEST)
    _mark(ax_bmr, ds, "min", x, y, CHEAPEST)
    return n_failed


def fig5_2(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 5.2: shape space at sweep S3's (a, b): speed, angle of attack, u_T,max, COT without/with BMR,
    trade-off; the header says where that point lies against Fig 5.1's (a_c, b_c) (with the optional input
    ``frequency_modulation``, Fig 5.1's product, its f/f_c)."""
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
    ax_f.plot([1.0], [1.0], **FASTEST, label=r"fastest (COT$_\mathrm{max}$)")
    u_min = float(wm["min_U_rel"])
    ax_f.axvline(u_min, color=RED, ls="--", lw=1.0, label=r"$U_\mathrm{min}$")
    ax_f.set_xlabel(LEVEL_LABEL)
    ax_f.set_ylabel(r"COT$_\mathrm{opt}$/COT$_\mathrm{max}$")
    header, where = _operating_point(wm, inputs.get("frequency_modulation"))
    fig.suptitle(header, fontsize=7)  # before F's legend: the header shrinks the panels
    # clear of the markers and the U_min line (at the upper centre the line crossed the entries), a font
    # size down: at the full size the four entries were wider than the room right of U_min
    style.place_clear(ax_f, lambda loc: ax_f.legend(loc=loc, fontsize=7, handlelength=1.5), make_room=True)
    info = {
        **where,
        "lam0_max": finite_or_none(wm["fastest_lam0"]),
        "c0_max": finite_or_none(wm["fastest_c0"]),
        "psi_at_fastest_deg": finite_or_none(wm["fastest_psi_mean"] * 180 / np.pi),
        "lam0_min": finite_or_none(wm["min_lam0"]),
        "c0_min": finite_or_none(wm["min_c0"]),
        "U_min_over_U_max": finite_or_none(u_min),
        "COT_opt_rel": {f"{lv:g}": finite_or_none(v) for lv, v in zip(levels, wm["opt_COT_rel"].values)},
        "fastest_grid_edge": str(wm["fastest_grid_edge"].values),
    }  # "" = interior (analysis.optima.grid_edge)
    return FigureResult(fig, info, n_failed=n_failed)


def _power_of_ten(value: float) -> str:
    """``value`` as mathtext: 1, 10^{-2.5} for a power of ten in half decades, else three digits."""
    exponent = math.log10(value)
    if abs(2 * exponent - round(2 * exponent)) < 1e-6:
        return "1" if round(2 * exponent) == 0 else rf"$10^{{{round(2 * exponent) / 2:g}}}$"
    return f"{value:.3g}"


def _operating_point(wm: xr.Dataset, fm: xr.Dataset | None) -> tuple[str, dict]:
    """Fig 5.2's header: the (a, b) where sweep S3 ran (the product's ``a``, ``b``) and how it stands to Fig
    5.1's characteristic point: with Fig 5.1's product ``fm``, its f/f_c on Fig 5.1's line (a = τ f, b = ξ f:
    f/f_c = a/a_c when b/a = b_c/a_c) or that it lies off that line; without it, that this is the thesis
    code's point, where Fig 5.1 does not put f_c by default.  Returns (header, the sidecar's numbers)."""
    a, b = float(wm.attrs.get("a", math.nan)), float(wm.attrs.get("b", math.nan))
    info: dict = {"a": finite_or_none(a), "b": finite_or_none(b)}
    if not (math.isfinite(a) and math.isfinite(b)):
        return "", info
    lines = [f"computed at (a, b) = ({_power_of_ten(a)}, {_power_of_ten(b)})"]
    code = np.allclose((a, b), THESIS_CODE_POINT, rtol=SAME_POINT_RTOL, atol=0.0)
    if code:
        lines[0] += ", the thesis code's $(a_c, b_c)$"
    if fm is None:
        if code:
            lines += ["by default Fig 5.1 puts its $f_c$ on the regime I/II boundary, not here", CHOICES_F_C]
        return "\n".join(lines), info
    a_c, b_c = float(fm.attrs["a_c"]), float(fm.attrs["b_c"])
    info.update(fig5_1_a_c=finite_or_none(a_c), fig5_1_b_c=finite_or_none(b_c))
    theirs = f"Fig 5.1's $(a_c, b_c)$ = ({a_c:.3g}, {b_c:.3g})"
    if np.allclose((a, b), (a_c, b_c), rtol=SAME_POINT_RTOL, atol=0.0):
        info["f_over_f_c"] = 1.0
        return "\n".join([lines[0] + f" = {theirs}", "$f = f_c$"]), info
    if math.isclose(b / a, b_c / a_c, rel_tol=SAME_POINT_RTOL):
        info["f_over_f_c"] = a / a_c
        lines.append(f"$f/f_c$ = {a / a_c:.2g} on Fig 5.1's frequency line, not {theirs}")
    else:
        lines.append(f"off Fig 5.1's frequency line, not {theirs}")
    return "\n".join([*lines, CHOICES_F_C]), info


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
        axes[column].set_title(rf"$\mu/\mu_0 = {decade_number(float(mu))}$", fontsize=8, loc="left", x=0.06)
        # the basal rate of E/F, as the analysis normalised it (Fig 5.2E states its own)
        axes[4 + column].set_title(_bmr_title(vw), fontsize=7, loc="left", x=0.06)
        info[f"mu_rel={mu:g}"] = {
            "lam0_max": finite_or_none(sub["fastest_lam0"]),
            "c0_max": finite_or_none(sub["fastest_c0"]),
            "c_max": finite_or_none(sub["fastest_c_mean"]),
            "lam0_min": finite_or_none(sub["min_lam0"]),
            "c0_min": finite_or_none(sub["min_c0"]),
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
        rf"$c_{{0,\mathrm{{max}}}}$ at $\mu/\mu_0 = {decade_number(mu)}$: {ours:.2f} vs thesis {thesis[1]:.2f}, {where}; "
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
            rf"$\mu/\mu_0 = {decade_number(float(mu))}$: {ours}"
            + (f" (thesis ({thesis[0]:.2f}, {thesis[1]:.2f}))" if thesis else "")
        )
    miss = _c0_miss_note(vw, y)
    return (
        f"{y} axis {float(values.min()):g}–{float(values.max()):g}, wider than the thesis's plot, so that every fastest "
        f"waveform is interior (docs/CHOICES.md, S5)\nfastest (λ0, {y}): "
        + "; ".join(parts)
        + (f"\n{miss}" if miss else "")
    )
