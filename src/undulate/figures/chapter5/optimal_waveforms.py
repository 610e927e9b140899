"""Figs 5.3, 5.7 and 5.8: the fastest and optimal waveforms against f/f_c and µ/µ0, and the internal share of their dissipation."""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import xarray as xr
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ...analysis.expectations.chapter5 import (
    A_MAX_CHANGE_THESIS,
    A_MAX_CHANGE_TOL,
)
from .. import FigureResult, style
from .common import (
    BLUE,
    F_LABEL,
    F_RANGE,
    GREEN,
    MU_LABEL,
    RED,
    json_number,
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
    level_colourbar(fig, ax_f, capped["level"].values)
    for ax in (ax_a, ax_b, ax_c):  # the thesis's panels stop at f/f_c = 10 (§5.2.3)
        log_x(ax, F_LABEL, (f_rel.min(), min(f_rel.max(), F_RANGE[1])))
    for ax in (ax_d, ax_e, ax_f):
        log_x(ax, F_LABEL)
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
        "f_max": json_number(capped["f_max"]),
        "a_c": json_number(a_c),
        "b_c": json_number(b_c),
        "power_limited_from": json_number(edge),
        "x_c": json_number(fw.attrs.get("x_c", 1.0)),
        "psi_fastest_deg_mean_unlimited": json_number(np.nanmean(capped["fastest_psi_deg"].values[~limited]))
        if (~limited).any()
        else None,
        "free_fastest_grid_edge": [str(v) for v in fw["fastest_grid_edge"].sel(limit="free").values],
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
        "lam0_max": [json_number(v) for v in vw["fastest_lam0"].values],
        "A_max_spread": json_number(a_spread),
        "opt_COT_rel_change_across_mu": [json_number(v) for v in cot_change],
        "U_max_rel_end": json_number(vw["U_max_rel"].values[-1]),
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
            {"mu_rel": json_number(vw["mu_rel"].values[i]), "level": json_number(vw["level"].values[j])}
            for i, j in zip(*np.nonzero(f.values))
        ]

    return {
        "optimum_branch_switches": where(vw["opt_switch"]),
        "optimum_not_unique": where(~vw["opt_unique"].astype(bool)),
        "rival_tol": json_number(vw.attrs.get("rival_tol", math.nan)),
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
            f"{lv:g}": json_number(v) for lv, v in zip(vw["level"].values, share.isel(mu_rel=0).values)
        },
        "D_I_share_high_mu": {
            f"{lv:g}": json_number(v) for lv, v in zip(vw["level"].values, share.isel(mu_rel=-1).values)
        },
        **_switch_info(vw),
    }
    return FigureResult(fig, info, n_failed=n_failed_of(vw))
