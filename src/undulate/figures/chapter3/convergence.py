"""Figs 3.8 and 3.10: ε_R, ε_U, ε_W against Δt and N, with and without nonlinear iteration."""

from __future__ import annotations

import inspect
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...analysis.convergence import REFERENCE_RESOLUTION_FACTOR, TIME_LIMITED_FACTOR, convergence_study
from ...analysis.expectations.chapter3 import (
    THESIS_RUNTIME_N,
    THESIS_SATURATION,
)
from .. import FigureResult, style
from .common import json_value, k_styles, notes_of, status_counts
from .error_axes import decade_ticks
from .iteration_comparison import against_iterated, against_iterated_text

__all__ = ["fig3_8", "fig3_10"]


SATURATION_COLOUR = "#b8860b"  # dark goldenrod: the thesis's yellow, visible on white and in grey
FIT_COLOUR = "#d62728"
FIT_FIELDS = ("slope", "prefactor", "n_points", "h_min", "h_max", "r2")
#: the title of the Δt panels' slope block (its rows: "k = 1: 1.28 (r² = 1.00)")
TIME_SLOPE_TITLE = "fitted slope"
#: the discretisation §3.5.2 settles on (N = 750, the N of its runtime pair): always a labelled tick of 3.8D–F
THESIS_N = THESIS_RUNTIME_N
#: labelled N ticks at least this many decades apart (500 and 750: 0.18)
N_TICK_DECADES = 0.15
#: the figure's height (inches): 4.9 with the Δt panels' slope blocks inside them, plus room for them above
FIG_HEIGHT = 5.4
#: how far (points) the note on a Δt-limited order stands off its line: a 3-line note is wider than the
#: line is straight, and 4 points off its middle it touched the line's higher end
LIMITED_NOTE_GAP = 8.0
#: below this r² the note on a Δt-limited order says that it lowers the pooled fit's r²
LOW_R2 = 0.95


def _fit(an, prefix, **where) -> dict | None:
    """The stored power-law fit ``<prefix>_<field>`` at ``where`` as a dict (None: no fit)."""
    slope = an["time_slope" if prefix == "time_fit" else "space_slope"].sel(**where)
    if not np.isfinite(slope):
        return None
    out = {"slope": float(slope)}
    for name in FIT_FIELDS[1:]:
        value = an[f"{prefix}_{name}"].sel(**where).values.item()
        out[name] = int(value) if name == "n_points" else float(value)
    return out


@dataclass
class _Panels:
    """What every panel of Figs 3.8/3.10 draws from (one iterate slice of the analysis), and what the
    panels collect for the labels placed once the layout is final."""

    an: Any
    dt: np.ndarray
    N: np.ndarray
    k: np.ndarray
    failed: np.ndarray
    lines: dict
    ks: list
    colours: dict
    markers: dict
    fit_orders: list
    bounds: dict
    ref_N: int
    N_max: float
    dt_min: float
    n_failed_line: dict
    space_min_k: int
    drawn: set = field(default_factory=set)
    #: (axis, fit line, text), written beside their lines once the scales are set
    slope_labels: list = field(default_factory=list)
    #: quantity -> the points its N fit pools (named in the heading)
    fit_ranges: dict = field(default_factory=dict)
    #: axis: [(k, text)], one stacked block per Δt panel naming each k
    time_labels: dict = field(default_factory=dict)
    #: quantity -> the letter of its Δt panel (a note on an N panel points to it)
    time_panel: dict = field(default_factory=dict)
    #: (axis, k) -> the line of that order's errors
    k_lines: dict = field(default_factory=dict)
    #: (axis, line, text): the notes on the orders an N fit pools that are held up by their Δt error
    limited_notes: list = field(default_factory=list)
    #: quantity -> {k: its Δt error at Δt_min} of those orders (for the sidecar)
    time_limited: dict = field(default_factory=dict)
    #: axis -> its title (the Δt panels' slope blocks sit above it)
    titles: dict = field(default_factory=dict)


def _panels_of(an, an_all, fit_orders: list, bounds: dict) -> _Panels:
    """The drawing state of one iterate value: its points, lines, orders and their styles, and the bounds."""
    ks = [int(kk) for kk, present in zip(an["k"].values, an["k_present"].values) if present]
    colours, markers = k_styles(ks)
    return _Panels(
        an=an,
        dt=an["dt"].values,
        N=an["N"].values.astype(float),
        k=an["k_point"].values,
        failed=an["failed"].values.astype(bool),
        lines={"time": an["on_time_line"].values.astype(bool), "space": an["on_space_line"].values.astype(bool)},
        ks=ks,
        colours=colours,
        markers=markers,
        fit_orders=fit_orders,
        bounds=bounds,
        ref_N=int(an["reference_N"]),
        N_max=float(an["N_max"]),
        dt_min=float(an["dt_min"]),
        n_failed_line={"time": int(an["n_failed_time_line"]), "space": int(an["n_failed_space_line"])},
        space_min_k=_space_fit_min_k(an_all),
    )


def _convergence(inputs, options: dict, iterate: bool) -> FigureResult:
    """ε_R, ε_U, ε_W of one iterate value: top row against Δt at N_max, bottom row against N at Δt_min."""
    an_all = inputs["convergence_analysis"]
    an = an_all.sel(iterate=int(bool(iterate)))
    fit_orders = [int(k) for k in options.get("fit_orders", (1, 2))]
    bounds = {str(m): float(b) for m, b in zip(an["quantity"].values, an["bound"].values)}
    metrics = [str(m) for m in an["quantity"].values]
    notes = notes_of(an_all.attrs, f"notes_iterate_{int(bool(iterate))}")

    # taller than the panels need: the Δt panels' slope blocks sit above them (inside, they stretched the axes)
    fig, axes = style.figure(2, 3, width="double", height=FIG_HEIGHT)
    info: dict[str, Any] = {
        "iterate": bool(iterate),
        "n_points": int(an["n_points"]),
        "n_failed": int(an["n_failed"]),
        "status_counts": status_counts(an["status_count"]),
        "bounds": bounds,
    }
    if int(an["reference_point"]) < 0:
        why = "no successful points" if info["n_failed"] == info["n_points"] else "reference run failed"
        for ax in axes:
            ax.text(0.5, 0.5, why, ha="center", va="center", transform=ax.transAxes)
        info["notes"] = notes
        return FigureResult(fig, info, n_failed=info["n_failed"])

    info["reference"] = _reference_info(an)
    panels = _panels_of(an, an_all, fit_orders, bounds)
    ks = panels.ks
    info["N_max"], info["dt_min"] = int(panels.N_max), panels.dt_min
    info["space_fit_min_k"] = panels.space_min_k
    panels.time_panel = {m: "ABC"[col] for col, m in enumerate(metrics[:3])}
    for row, kind in enumerate(("time", "space")):
        for col, m in enumerate(metrics):
            _draw_error_panel(axes[3 * row + col], panels, kind, m)
    for ax in axes[:6]:
        decade_ticks(ax)

    # the note on the missing plateau (if any) heads the legend below the panels
    note = _saturation_note(an, metrics, ks, panels.lines["time"], panels.failed, iterate)
    _legend_below(fig, panels, note)
    if note:
        info["saturation_note"] = note
    heading = _convergence_heading(info["reference"], iterate, panels.ref_N, panels.fit_ranges)
    if not iterate:  # Fig 3.10: how its errors compare with Fig 3.8's, against §3.5.2's smaller Δt
        against = against_iterated(an_all, inputs.get("convergence"))
        if against:
            info["errors_against_iterated"] = against
            heading += "\n" + against_iterated_text(against)
    info["space_fit_ranges"] = panels.fit_ranges
    if info["n_failed"]:
        heading += (
            f"\n{info['n_failed']} of {info['n_points']} points (iterate = {bool(iterate)}) failed and are not shown"
        )
    info["heading"] = heading
    fig.suptitle(heading, fontsize=7, color="#b2182b" if info["n_failed"] else "black")

    _place_time_slope_blocks(panels)  # above the Δt panels: part of the layout
    if panels.slope_labels or panels.limited_notes:
        style.lay_out(fig)  # the final layout, once for all the labels inside the panels
    _place_space_slope_labels(panels)
    _place_limited_notes(panels)
    info["time_limited_orders"] = panels.time_limited
    info.update(_fit_info(an, metrics, fit_orders))
    info["space_panels_exclude_N"] = panels.ref_N
    info.update(_saturation_and_bound_info(an, metrics))
    info["n_failed_time_line"] = panels.n_failed_line["time"]
    info["n_failed_space_line"] = panels.n_failed_line["space"]
    info["notes"] = notes
    return FigureResult(fig, info, n_failed=info["n_failed"])


def _reference_info(an) -> dict:
    """The reference run every error is measured against, for the sidecar."""
    ref_iter = int(an["reference_iterate"])
    return {
        "point": int(an["reference_point"]),
        "dt": float(an["reference_dt"]),
        "N": int(an["reference_N"]),
        "k": int(an["reference_k"]),
        "iterate": None if ref_iter < 0 else bool(ref_iter),
        "U": float(an["reference_U"]),
        "W": float(an["reference_W"]),
        "R_final": an["reference_R_final"].values.tolist(),
    }


def _draw_error_panel(ax, panels: _Panels, kind: str, m: str) -> None:
    """One panel: the error ``m`` of every order k on the Δt line (``kind`` "time") or the N line ("space"),
    the fits, saturation level and error bound, its scales, labels and title."""
    an, dt, N = panels.an, panels.dt, panels.N
    line = panels.lines[kind]
    _draw_error_lines(ax, panels, kind, m)
    level = float(an["saturation"].sel(quantity=m))
    if kind == "time" and math.isfinite(level):
        ax.axhline(level, color=SATURATION_COLOUR, ls=":", lw=1.4, zorder=4)
        panels.drawn.add("saturation")
    fit = _fit(an, "space_fit", quantity=m) if kind == "space" else None
    if fit is not None:
        nn = np.array([1.0 / fit["h_max"], 1.0 / fit["h_min"]])
        (fit_line,) = ax.plot(
            nn, fit["prefactor"] * (1.0 / nn) ** fit["slope"], "--", color=FIT_COLOUR, lw=1.2, zorder=5
        )
        # the label stays one line to fit beside its line; which points entered is in the heading
        panels.slope_labels.append((ax, fit_line, f"slope −{fit['slope']:.2f}" + _r2_text(fit)))
        pooled_k = _pooled_k_min(an, m, panels.space_min_k)
        panels.fit_ranges[m] = _space_fit_range(fit, pooled_k)
        panels.drawn.add("fit")
        limited = _time_limited(panels, m, fit)
        if limited:
            panels.time_limited[m] = {str(kk): err for kk, err in limited.items()}
            text = _time_limited_note(limited, fit, pooled_k, panels.time_panel.get(m, ""))
            panels.limited_notes.append((ax, panels.k_lines[ax, min(limited)], text))
    ax.axhline(panels.bounds[m], color="black", ls="--", lw=0.9)
    ax.set_xscale("log")
    if kind == "time":
        style.log_ticks(ax, "x", dt[line])
    else:  # the N drawn (not the reference's), the thesis's N = 750 always labelled
        shown_N = N[line & ~panels.failed & (N != panels.ref_N)]
        style.log_ticks(ax, "x", shown_N, integer=True, keep=(THESIS_N,), min_decades=N_TICK_DECADES)
    if any(np.any(np.asarray(ln.get_ydata()) > 0) for ln in ax.get_lines() if len(ln.get_xdata()) > 1):
        ax.set_yscale("log")
    else:
        ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
    ax.set_ylabel(rf"$\varepsilon_{m}$")
    ax.set_xlabel(r"$\Delta t\,/\,T$" if kind == "time" else r"$N$")
    title = rf"$N = {int(panels.N_max)}$" if kind == "time" else rf"$\Delta t = {panels.dt_min:g}\,T$"
    n_failed = panels.n_failed_line[kind]
    if n_failed:
        title += f" · {n_failed} failed, dropped"
    panels.titles[ax] = ax.set_title(title, fontsize=7.5, loc="left", x=0.06, color="#b2182b" if n_failed else "black")


def _draw_error_lines(ax, panels: _Panels, kind: str, m: str) -> None:
    """The errors of each order k along the line, and on the Δt line the fits of the orders drawn."""
    an, dt, N, k = panels.an, panels.dt, panels.N, panels.k
    line = panels.lines[kind]
    e = an["error"].sel(quantity=m).values
    for kk in panels.ks:
        # the reference's own N on the space line measures the reference against itself (its time
        # error only, 5-6 decades down) and is left out of the fit: leave it out of the panel too
        sel = np.flatnonzero(line & (k == kk) & ~panels.failed & ((N != panels.ref_N) if kind == "space" else True))
        if len(sel) == 0:
            continue
        xs = dt[sel] if kind == "time" else N[sel]
        es = e[sel]
        positive = es > 0
        order = np.argsort(xs)
        (panels.k_lines[ax, kk],) = ax.plot(
            xs[order][positive[order]],
            es[order][positive[order]],
            "-",
            color=panels.colours[kk],
            lw=0.6,
            alpha=0.6,
            marker=panels.markers[kk],
            ms=4.5,
            mfc=panels.colours[kk],
            mec="black",
            mew=0.4,
            label=rf"$k = {kk}$",
        )
        fit = _fit(an, "time_fit", k=kk, quantity=m) if kind == "time" else None
        if fit is not None and kk in panels.fit_orders:
            hh = np.array([fit["h_min"], fit["h_max"]])
            ax.plot(hh, fit["prefactor"] * hh ** fit["slope"], "--", color=FIT_COLOUR, lw=1.2, zorder=5)
            text = f"k = {kk}: {fit['slope']:.2f}" + _r2_text(fit)  # "slope" once, in the block's title
            panels.time_labels.setdefault(ax, []).append((kk, text))
            panels.drawn.add("fit")


def _legend_below(fig, panels: _Panels, note: str) -> None:
    """The legend under the panels: the orders k, the fits and levels drawn, the error bound; ``note``
    (the missing plateau) as its title."""
    from matplotlib.lines import Line2D

    colours, markers = panels.colours, panels.markers
    handles = [
        Line2D([], [], color=colours[kk], ls="", marker=markers[kk], mec="black", mew=0.4, label=rf"$k = {kk}$")
        for kk in panels.ks
    ]
    if "fit" in panels.drawn:
        handles.append(Line2D([], [], color=FIT_COLOUR, ls="--", label="power-law fit"))
    if "saturation" in panels.drawn:
        handles.append(Line2D([], [], color=SATURATION_COLOUR, ls=":", lw=1.4, label="saturation level"))
    handles.append(Line2D([], [], color="black", ls="--", lw=0.9, label="error bound"))
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=len(handles),
        fontsize=7,
        title=note or None,
        title_fontsize=6.5,
    )


def _place_time_slope_blocks(panels: _Panels) -> None:
    """The Δt panels' slopes: one block per panel above it, at the right (the panel's title is at the left).

    The Δt panels fit up to two orders k whose lines run close together (and meet at large Δt): a label
    beside each does not fit, two in a row read as one; one block per panel names each k, its marker in
    front.  Inside the panel the block needed room made above the data, which stretched the error axes to
    10^3-10^5 (relative errors far above 1 mean nothing): above the panel, the data alone set the y range.
    The rows are short ("slope" once, in the title): a block wider than its panel sticks out of it, and the
    layout at saving then narrows every panel to make room for it (the smoke grid's 147 px panels shrank to
    61 px under the 155 px rows "k = 1: slope 1.28 (r² = 1.00)")."""
    from matplotlib.lines import Line2D
    from matplotlib.transforms import ScaledTranslation

    colours, markers = panels.colours, panels.markers
    if panels.time_labels:
        style.lay_out(next(iter(panels.time_labels)).figure)  # the titles' height
    for ax, entries in panels.time_labels.items():
        # above the title row (the title is at the left, the block is wider than the rest of the row)
        fig = ax.figure
        title = panels.titles.get(ax)
        lift = (title.get_window_extent().y1 - ax.bbox.y1) / fig.dpi if title is not None else 0.0
        handles = [
            Line2D(
                [],
                [],
                color=FIT_COLOUR,
                ls="--",
                lw=1.2,
                marker=markers[kk],
                ms=4,
                mfc=colours[kk],
                mec="black",
                mew=0.4,
            )
            for kk, _ in entries
        ]
        block = ax.legend(
            handles,
            [text for _, text in entries],
            loc="lower right",
            bbox_to_anchor=(1.0, 1.0),
            bbox_transform=ax.transAxes + ScaledTranslation(0.0, max(lift, 0.0), fig.dpi_scale_trans),
            title=TIME_SLOPE_TITLE,
            title_fontsize=6.5,
            alignment="left",
            fontsize=6.5,
            labelcolor=FIT_COLOUR,
            handlelength=2.0,
            handletextpad=0.4,
            borderpad=0.2,
            borderaxespad=0.2,
            labelspacing=0.25,
            frameon=False,
        )
        block.get_title().set_color(FIT_COLOUR)


def _place_space_slope_labels(panels: _Panels) -> None:
    """The N panels' one pooled fit each: its slope beside its line where it covers no data (the fixed
    offsets of old crossed the error bound); failing that, in a box in a clear corner."""
    for ax, fit_line, text in panels.slope_labels:
        box = style.clear_text(ax, text, fontsize=6.5, color=FIT_COLOUR)
        style.place_beside(
            ax,
            fit_line,
            text,
            draw=False,
            fontsize=6.5,
            color=FIT_COLOUR,
            zorder=11,
            fallback=lambda ax=ax, box=box: style.place_clear(ax, box, make_room=True),
        )


def _place_limited_notes(panels: _Panels) -> None:
    """The notes on the Δt-limited orders of the N fits, beside the first such order's line (above it, the
    panel is clear up to the error bound) where they cover no data; failing that, under the panel's axis
    label (inside, a corner needed room made above the data, which stretched the error axis)."""
    kw = {"fontsize": 6, "linespacing": 1.0, "color": FIT_COLOUR}
    for ax, line, text in panels.limited_notes:

        def below(ax=ax, text=text):
            return ax.annotate(
                text,
                xy=(0.5, 0.0),
                xycoords=ax.xaxis.label,
                xytext=(0.0, -2.0),
                textcoords="offset points",
                ha="center",
                va="top",
                **kw,
            )

        style.place_beside(ax, line, text, gap=LIMITED_NOTE_GAP, draw=False, zorder=11, fallback=below, **kw)


def _time_limited(panels: _Panels, m: str, fit: dict) -> dict:
    """{k: its Δt error at Δt_min} of the orders ≥ ``space_fit_min_k`` whose N-line error at the fit's
    finest N is within :data:`~undulate.analysis.convergence.TIME_LIMITED_FACTOR` of that Δt error: their
    points stop falling with N there, and the analysis leaves those points out of the fit.

    The Δt error of an order at Δt_min is its point on the Δt line at (Δt_min, N_max): it differs from the
    reference only in k."""
    an, dt, N, k = panels.an, panels.dt, panels.N, panels.k
    e = an["error"].sel(quantity=m).values
    ok = ~panels.failed
    at_dt_min = panels.lines["time"] & ok & np.isclose(dt, panels.dt_min) & (N == panels.N_max)
    finest = panels.lines["space"] & ok & np.isclose(N, round(1.0 / fit["h_min"]))
    out = {}
    for kk in panels.ks:
        t, s = np.flatnonzero(at_dt_min & (k == kk)), np.flatnonzero(finest & (k == kk))
        if kk < panels.space_min_k or not len(t) or not len(s) or not e[t[0]] > 0:
            continue
        if e[s[0]] < TIME_LIMITED_FACTOR * e[t[0]]:
            out[int(kk)] = float(e[t[0]])
    return out


def _time_limited_note(limited: dict, fit: dict, min_k: int, letter: str) -> str:
    """Which points an N fit pools and which of its orders stop at their Δt error at Δt_min (its point on
    the Δt panel ``letter``): the fit leaves out their points there (and, if still low, its r²)."""
    n_lo, n_hi = round(1.0 / fit["h_max"]), round(1.0 / fit["h_min"])
    one = len(limited) == 1
    ks = ", ".join(str(kk) for kk in limited)
    errors = ", ".join(_sci(v) for v in limited.values())
    r2 = fit.get("r2", math.nan)
    why = rf": $r^2$ = {r2:.2f}" if math.isfinite(r2) and r2 < LOW_R2 else ""
    return "\n".join(
        [
            f"fit: k ≥ {min_k}, N = {n_lo}–{n_hi};",
            f"k = {ks} stop{'s' if one else ''} at {'its' if one else 'their'} Δt error",
            f"({errors}{', ' + letter if letter else ''}): left out there{why}",
        ]
    )


def _fit_info(an, metrics: list, fit_orders: list) -> dict:
    """The sidecar's fits: every Δt and N slope with its fit, the means and the r² of each."""
    k_all = [int(kk) for kk in an["k"].values]
    info: dict[str, Any] = {}
    info["time_slopes"] = {
        m: {kk: fit for kk in k_all if (fit := _fit(an, "time_fit", k=kk, quantity=m))} for m in metrics
    }
    info["mean_time_slope"] = {
        str(kk): (json_value(an["mean_time_slope"].sel(k=kk)) if kk in k_all else None) for kk in fit_orders
    }
    info["space_slopes"] = {m: fit for m in metrics if (fit := _fit(an, "space_fit", quantity=m))}
    info["mean_space_slope"] = json_value(an["mean_space_slope"])
    info["fit_r2"] = {
        "time": {m: {str(kk): fit["r2"] for kk, fit in fits.items()} for m, fits in info["time_slopes"].items()},
        "space": {m: fit["r2"] for m, fit in info["space_slopes"].items()},
    }
    return info


def _saturation_and_bound_info(an, metrics: list) -> dict:
    """The sidecar's saturation levels and where each error bound is met on the two lines."""
    k_all = [int(kk) for kk in an["k"].values]
    info: dict[str, Any] = {}
    info["saturation"] = {
        m: {
            "level": float(an["saturation"].sel(quantity=m)),
            "n_points": int(an["saturation_n_points"].sel(quantity=m)),
        }
        for m in metrics
        if int(an["saturation_n_points"].sel(quantity=m))
    }
    met_time = an["bound_met_time_line"]  # NaN: no point of that k on the time line
    info["bounds_met_on_time_line"] = {
        str(kk): {
            m: bool(met_time.sel(k=kk, quantity=m)) for m in metrics if np.isfinite(met_time.sel(k=kk, quantity=m))
        }
        for kk in k_all
        if np.isfinite(met_time.sel(k=kk)).any()
    }
    info["bounds_met_on_space_line_k>=2"] = {
        str(int(nn)): bool(v)
        for nn, v in zip(an["N_grid"].values, an["bound_met_space_line"].values)
        if math.isfinite(v)
    }
    return info


def _sci(x: float) -> str:
    """``x`` as a mathtext 1.2 × 10^n."""
    mantissa, power = f"{x:.1e}".split("e")
    return rf"${mantissa} \times 10^{{{int(power)}}}$"


def _saturation_note(an, metrics, ks, time_line, failed, iterate: bool = True) -> str:
    """Why the Δt panels show no plateau at the saturation levels of the thesis's Fig 3.8 (its caption), from the
    data: the smallest error each Δt panel draws against the thesis's level, and our own plateau (the
    analysis' saturation level) where one was detected.  Empty if the thesis gives no level or no error
    was drawn."""
    k, e_all = an["k_point"].values, an["error"]
    lowest, thesis = [], []
    for m in metrics:
        e = e_all.sel(quantity=m).values
        drawn = e[time_line & ~failed & np.isin(k, ks) & (e > 0)]
        if m not in THESIS_SATURATION or len(drawn) == 0:
            return ""
        lowest.append(float(drawn.min()))
        thesis.append(THESIS_SATURATION[m])
    names = ", ".join(rf"$\varepsilon_{m}$" for m in metrics)
    decades = ", ".join(f"{math.log10(t / lo):.1f}" for t, lo in zip(thesis, lowest))
    lines = [
        f"Δt panels: no plateau at the saturation levels of the thesis's Fig 3.8"
        f"{'' if iterate else ' (its Fig 3.10 states none)'}, {names} "
        f"({', '.join(_sci(t) for t in thesis)}),",
        f"which §3.5.2 ascribes to its linear-solver and Picard tolerances.  Ours fall to "
        f"{', '.join(_sci(lo) for lo in lowest)} ({decades} decades lower)",
        "with the exact Jacobian and a direct banded solve",
    ]
    ours = [
        (m, float(an["saturation"].sel(quantity=m))) for m in metrics if np.isfinite(an["saturation"].sel(quantity=m))
    ]
    if ours:
        found = ", ".join(rf"$\varepsilon_{m}$ at {_sci(level)}" for m, level in ours)
        lines[-1] += f"; the only plateau detected ({found}, dotted) is the precision floor of our solve."
    else:
        lines[-1] += "."
    return "\n".join(lines)


def _space_fit_min_k(an) -> int:
    """The smallest BDF order pooled into the N fits: the analysis' option, else its default."""
    options = an.attrs.get("options", "{}")
    options = json.loads(options) if isinstance(options, str) else dict(options)
    default = inspect.signature(convergence_study).parameters["space_fit_min_k"].default
    return int(options.get("space_fit_min_k", default))


def _pooled_k_min(an, m: str, default: int) -> int:
    """The smallest order k whose points the analysis pooled into the N fit of ``m`` (an order whose points
    all sit at its Δt error drops out), else ``default`` (a product without the record)."""
    if "space_fit_k_min" not in an:
        return default
    value = float(an["space_fit_k_min"].sel(quantity=m))
    return int(value) if math.isfinite(value) else default


def _space_fit_range(fit: dict, min_k: int) -> str:
    """Which points enter a pooled N fit: its N range (from the fit's 1/N range) and the orders k."""
    n_lo, n_hi = round(1.0 / fit["h_max"]), round(1.0 / fit["h_min"])
    return f"N = {n_lo}–{n_hi}, k ≥ {min_k} ({fit['n_points']} points)"


def _convergence_heading(reference: dict, iterate: bool, ref_N: int, fit_ranges: dict) -> str:
    """The figure's title lines: with or without nonlinear iteration, the reference run, which points the
    N fits pool (one range for all three when they agree) and why they stop short of the finest N drawn."""
    how = "with Newton iteration (thesis: Picard)" if iterate else "without iteration (one linearised solve per step)"
    n_fit_max = round(ref_N / REFERENCE_RESOLUTION_FACTOR)
    ranges = sorted(set(fit_ranges.values()))
    pooled = ranges[0] if len(ranges) == 1 else "; ".join(f"{m}: {r}" for m, r in fit_ranges.items())
    return (
        f"{how} · errors against the reference run Δt = {reference['dt']:g} T, N = {reference['N']}, "
        f"k = {reference['k']}\nN fits (D–F){': ' + pooled if ranges else ''}; N ≤ "
        f"N_ref/{REFERENCE_RESOLUTION_FACTOR:g} = {n_fit_max}: finer N measure the reference itself"
    )


def _r2_text(fit: dict) -> str:
    """The fit's quality beside its slope (r² of the log-log least squares)."""
    r2 = fit.get("r2", math.nan)
    return rf" ($r^2$ = {r2:.2f})" if math.isfinite(r2) else ""


def fig3_8(inputs, options: dict) -> FigureResult:
    """Fig 3.8: ε_R, ε_U, ε_W vs Δt (at N_max) and vs N (at Δt_min), with nonlinear iteration
    (slice ``iterate = 1`` of ``convergence_analysis``)."""
    return _convergence(inputs, options, iterate=bool(options.get("iterate", True)))


def fig3_10(inputs, options: dict) -> FigureResult:
    """Fig 3.10: as Fig 3.8 without nonlinear iteration (one linearised solve per step; slice
    ``iterate = 0``)."""
    return _convergence(inputs, options, iterate=bool(options.get("iterate", False)))
