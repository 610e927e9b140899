"""Fig 3.9: runtimes of the convergence sweep and the thesis's runtime comparison of §3.5.2."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...analysis.expectations.chapter3 import (
    THESIS_RUNTIME_DT,
    THESIS_RUNTIME_K,
    THESIS_RUNTIME_N,
    THESIS_RUNTIMES_S,
)
from .. import FigureResult, style
from .common import finite_or_none, json_value, k_styles, median_newton_per_step, status_counts

__all__ = ["fig3_9"]


def fig3_9(inputs, options: dict) -> FigureResult:
    """Fig 3.9: (A) wall-clock runtime vs Δt (colour N, marker k, solid iterate / dashed not);
    (B) runtime per step T_run Δt / T_sim (from ``convergence_analysis``)."""
    an = inputs["convergence_analysis"]
    failed = an["runtime_failed"].values.astype(bool)
    dt, N, k = an["dt"].values, an["N"].values.astype(int), an["k_point"].values.astype(int)
    it = an["point_iterate"].values.astype(bool)
    wall, per_step = an["wall_time"].values, an["time_per_step"].values
    fig, axes = style.figure(1, 2, width="double", height=3.0)
    Ns, ks = sorted(set(N.tolist())), sorted(set(k.tolist()))
    colours = dict(zip(Ns, style.discrete_colours(len(Ns))))
    markers = k_styles(ks)[1]
    for ax, y in zip(axes, (wall, per_step)):
        _draw_runtimes(ax, dt, N, k, it, failed, y, colours, markers)
    clock = str(an.attrs.get("runtime_clock", "wall"))
    clock_name = CLOCK_NAMES.get(clock, clock)
    axes[0].set_ylabel(rf"runtime $T_\mathrm{{run}}$ / {clock_name} s")
    axes[1].set_ylabel(rf"$T_\mathrm{{run}}\,\Delta t\,/\,T_\mathrm{{sim}}$ / {clock_name} s")
    ranking = _thesis_ranking(dt, N, k, it, wall, failed)
    newton = median_newton_per_step(inputs.get("convergence"), it, failed)
    ratio = float(an["runtime_ratio_median"]) if np.isfinite(an["runtime_ratio_median"]) else None
    reading = _runtime_reading(ranking, ratio, newton)
    outliers = _timing_outliers(dt, N, k, it, failed, wall, inputs.get("convergence"))
    for ax, y in zip(axes, (wall, per_step)):
        _ring_outliers(ax, dt, y, outliers)
    # below the panels (the data fill both): the thesis's comparison of §3.5.2 on our runs, what it means,
    # and the runs whose time is the clock's, not the solver's
    footnote = [_thesis_comparison_text(ranking, clock_name, reading)] if ranking else []
    footnote += [_outlier_text(o, clock_name) for o in outliers]
    if footnote:
        fig.supxlabel("\n".join(footnote), fontsize=7)
    _runtime_legends(axes, Ns, ks, it, colours, markers, bool(outliers))

    info: dict[str, Any] = {
        "n_points": int(an.sizes["point"]),
        "n_failed": int(an["runtime_n_failed"]),
        "status_counts": status_counts(an["status_count_all"]),
    }
    info.update(_runtime_scaling_info(an))
    info["runtime_clock"] = clock
    if ranking:
        info["thesis_ranking"] = ranking
    if newton:
        info["median_newton_per_step"] = newton
    if reading:
        info["reading"] = reading
    info["timing_outliers"] = outliers
    return FigureResult(fig, info, n_failed=info["n_failed"])


#: a run counts as a timing outlier when its time per Newton solve is more than this factor its twin's (the
#: same Δt, N and k with the other iterate flag: the same steps, so the factor is the clock's, not the
#: solver's); the full configuration's other pairs stay within 2.8
OUTLIER_FACTOR = 4.0
#: the ring that marks a timing outlier in both panels
OUTLIER_RING = {"marker": "o", "ms": 11, "mfc": "none", "mec": "#d62728", "mew": 1.3, "ls": "", "zorder": 8}


def _timing_outliers(dt, N, k, it, failed, runtime, sweep) -> list[dict]:
    """The runs whose time per Newton solve is more than :data:`OUTLIER_FACTOR` times (or less than its
    inverse) their twin's, the slower of the pair: what they and their twin cost (the runtime clock, the
    wall clock, the Newton solves per step and retries where the sweep records them)."""

    def recorded(name, default=math.nan):
        if sweep is None or name not in sweep:
            return np.full(len(dt), default, float)
        return np.asarray(sweep[name].values, float)

    newton = recorded("newton_per_step", 1.0)
    wall, retries = recorded("wall_time_s"), recorded("retries")
    ok = ~failed & np.isfinite(runtime) & (runtime > 0) & np.isfinite(newton) & (newton > 0)
    found = []
    for i in np.flatnonzero(it & ok):
        twin = np.flatnonzero(~it & ok & (N == N[i]) & (k == k[i]) & np.isclose(dt, dt[i]))
        if not len(twin):
            continue
        j = int(twin[0])
        per_solve = (runtime[i] / newton[i]) / (runtime[j] / newton[j])
        if 1.0 / OUTLIER_FACTOR <= per_solve <= OUTLIER_FACTOR:
            continue
        slow, fast = (int(i), j) if per_solve > 1.0 else (j, int(i))
        found.append(
            {
                "point": slow,
                "N": int(N[slow]),
                "k": int(k[slow]),
                "dt": float(dt[slow]),
                "iterate": bool(it[slow]),
                "runtime_s": float(runtime[slow]),
                "twin_runtime_s": float(runtime[fast]),
                "ratio": float(runtime[slow] / runtime[fast]),
                "newton_per_step": float(newton[slow]),
                "twin_newton_per_step": float(newton[fast]),
                "wall_time_s": finite_or_none(wall[slow]),
                "retries": finite_or_none(retries[slow] + retries[fast]),
            }
        )
    return found


def _ring_outliers(ax, dt, y, outliers: list) -> None:
    """A red ring around each timing outlier (named in the footnote)."""
    if outliers:
        at = [o["point"] for o in outliers]
        ax.plot(dt[at], y[at], label="_timing outlier", **OUTLIER_RING)


def _outlier_text(outlier: dict, clock_name: str) -> str:
    """The footnote line of a timing outlier: which run, what it and its twin cost, and why the time is the
    clock's (its Newton solves per step are its twin's, no retry)."""
    twin = "without" if outlier["iterate"] else "with"
    wall = (
        f" ({outlier['wall_time_s']:#.3g} s wall)"
        if outlier["wall_time_s"] is not None and clock_name != CLOCK_NAMES["wall"]
        else ""
    )
    same = f"with {outlier['newton_per_step']:.4f} Newton solves per step against {outlier['twin_newton_per_step']:.4f}"
    retry = ", no retry" if outlier["retries"] == 0 else ""
    return (
        f"Red ring: N = {outlier['N']}, k = {outlier['k']}, Δt = {outlier['dt']:g}, "
        f"{'iterated' if outlier['iterate'] else 'not iterated'}: {outlier['runtime_s']:#.3g} {clock_name} s{wall}, "
        f"{outlier['ratio']:.2f}× its twin {twin} iteration ({outlier['twin_runtime_s']:#.3g} s)\n"
        f"{same}{retry}: a timing outlier, not extra solver work"
    )


def _draw_runtimes(ax, dt, N, k, it, failed, y, colours, markers) -> None:
    """One panel: ``y`` against Δt per (N, k, iterate), colour N, marker k, solid iterated, dashed not."""
    for nn in colours:
        for kk in markers:
            for flag in (True, False):
                sel = np.flatnonzero((N == nn) & (k == kk) & (it == flag) & ~failed)
                if len(sel) == 0:
                    continue
                order = sel[np.argsort(dt[sel])]
                ax.plot(
                    dt[order],
                    y[order],
                    "-" if flag else "--",
                    color=colours[nn],
                    marker=markers[kk],
                    ms=4,
                    mec="black",
                    mew=0.3,
                    lw=0.9,
                )
    ax.set_xscale("log")
    ax.set_yscale("log")
    style.log_ticks(ax, "x", dt[~failed])
    ax.set_xlabel(r"$\Delta t\,/\,T$")
    style.annotate_dropped(ax, int(failed.sum()), where="title")


def _thesis_comparison_text(ranking: dict, clock_name: str, reading: str) -> str:
    """The caption under the panels: §3.5.2's runtime pair, the thesis's seconds against ours."""
    return (
        f"§3.5.2's comparison, no iteration at Δt = {ranking['dt_no_iterate']:g} against iteration at "
        f"Δt = {ranking['dt_iterate']:g}: thesis (N = {RANKING_N}, its solver) "
        f"{THESIS_RUNTIMES_S['no_iterate']:.0f} s vs {THESIS_RUNTIMES_S['iterate']:.0f} s;\nhere (N = {ranking['N']}, "
        f"k = {ranking['k']}, Newton) {ranking['no_iterate_s']:.3g} s vs {ranking['iterate_s']:.3g} s "
        f"({clock_name} seconds)" + (f".  {reading}" if reading else "")
    )


def _runtime_legends(axes, Ns, ks, it, colours, markers, ringed: bool = False) -> None:
    """The legends above the panels (the data fill the whole plotting area): N above A; k, the line
    styles and (``ringed``) the timing outliers' ring above B."""
    from matplotlib.lines import Line2D

    h_N = [Line2D([], [], color=colours[nn], lw=2, label=f"N = {nn}") for nn in Ns]
    h_k = [Line2D([], [], color="0.3", ls="", marker=markers[kk], label=f"k = {kk}") for kk in ks]
    h_it = [
        Line2D([], [], color="0.3", ls="-", label="Newton iteration (thesis: Picard)"),
        Line2D([], [], color="0.3", ls="--", label="no iteration"),
    ]
    axes[0].legend(
        handles=h_N,
        loc="lower left",
        bbox_to_anchor=(0.0, 1.02),
        fontsize=6.5,
        ncols=3,
        borderaxespad=0.0,
        handlelength=1.2,
        columnspacing=0.8,
    )
    # three rows, the k's in the first columns and the line styles together in the last one
    h_styles = [h for h in h_it if (it == (h.get_linestyle() == "-")).any()]
    if ringed:
        h_styles.append(Line2D([], [], **{**OUTLIER_RING, "ms": 7}, label="timing outlier (below)"))
    rows = 3
    blank = Line2D([], [], ls="", label=" ")
    h_k_cols = h_k + [blank] * (-len(h_k) % rows)
    axes[1].legend(
        handles=h_k_cols + h_styles,
        loc="lower left",
        bbox_to_anchor=(0.0, 1.02),
        fontsize=6.5,
        ncols=len(h_k_cols) // rows + 1,
        borderaxespad=0.0,
        handlelength=1.6,
        columnspacing=0.8,
    )


def _runtime_scaling_info(an) -> dict:
    """The sidecar's runtime scaling: the exponent γ and median time per step of each iterate value, the
    median ratio iterate / no iterate and the total wall time."""
    info: dict[str, Any] = {}
    exps = {}
    for flag, name in ((1, "iterate"), (0, "no_iterate")):
        gamma = an["runtime_exponent"].sel(iterate=flag)
        median = an["median_time_per_step"].sel(iterate=flag)
        if np.isfinite(median):  # a value only where at least two runtimes exist
            exps[name] = json_value(gamma)
            info[f"median_time_per_step_{name}_s"] = float(median)
    info["runtime_exponent_gamma"] = exps
    if np.isfinite(an["runtime_ratio_median"]):
        info["runtime_ratio_iterate_over_no_iterate_median"] = float(an["runtime_ratio_median"])
    info["total_wall_time_s"] = float(an["total_wall_time"])
    return info


def _runtime_reading(ranking: dict | None, ratio: float | None, newton: dict) -> str:
    """One sentence of interpretation from the data: whether §3.5.2's ordering holds here, what skipping the
    iteration gains at matched (Δt, N, k) (the median runtime ratio), and the Newton solves a step takes."""
    parts = []
    if ranking and ranking["iterate_s"] > 0:
        ours = ranking["no_iterate_s"] / ranking["iterate_s"]
        thesis = THESIS_RUNTIMES_S["no_iterate"] / THESIS_RUNTIMES_S["iterate"]
        same = (ours < 1) == (thesis < 1)
        parts.append(
            f"The ordering is {'the same' if same else 'reversed'}: no iteration takes {ours:.2f}× the iterated "
            f"run here, {thesis:.2f}× in the thesis"
        )
    if ratio is not None:
        gain = 1.0 - 1.0 / ratio
        text = (
            f"at matched (Δt, N, k) skipping the iteration saves only {100 * gain:.0f} % "
            f"(median ratio iterate / no iterate {ratio:.2f})"
        )
        if newton.get("iterate") is not None:
            text += f", since an iterated step takes a median {newton['iterate']:.2f} Newton solves"
            if newton.get("no_iterate") is not None:
                text += f" (without: {newton['no_iterate']:.2f})"
        parts.append(text)
    if not parts:
        return ""
    return ";\n".join(parts) + "."


#: how the axis names the clock of T_run (analysis attr ``runtime_clock``)
CLOCK_NAMES = {"cpu": "CPU", "wall": "wall-clock"}


# the thesis's runtime comparison (§3.5.2) is defined with the Chapter 3 expectations (one place)
RANKING_K = THESIS_RUNTIME_K
RANKING_N = THESIS_RUNTIME_N
RANKING_DT_NO_ITERATE = THESIS_RUNTIME_DT["no_iterate"]
RANKING_DT_ITERATE = THESIS_RUNTIME_DT["iterate"]


def _thesis_ranking(dt, N, k, it, runtime, failed) -> dict | None:
    """The thesis's comparison (§3.5.2) on our runs: no iteration at Δt = 1e-3 against iteration at
    Δt = 1e-2, at the N nearest 750 and the k nearest 3 where both runs exist; None if none has both."""
    ok = ~failed & np.isfinite(runtime)
    for nn in sorted(set(N[ok].tolist()), key=lambda v: (abs(v - RANKING_N), -v)):
        for kk in sorted(set(k[ok & (N == nn)].tolist()), key=lambda v: abs(v - RANKING_K)):
            on = ok & (N == nn) & (k == kk)
            a = np.flatnonzero(on & ~it & np.isclose(dt, RANKING_DT_NO_ITERATE))
            b = np.flatnonzero(on & it & np.isclose(dt, RANKING_DT_ITERATE))
            if len(a) and len(b):
                return {
                    "N": int(nn),
                    "k": int(kk),
                    "dt_no_iterate": RANKING_DT_NO_ITERATE,
                    "dt_iterate": RANKING_DT_ITERATE,
                    "no_iterate_s": float(runtime[a[0]]),
                    "iterate_s": float(runtime[b[0]]),
                }
    return None
