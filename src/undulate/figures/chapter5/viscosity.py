"""Figs 5.4 and 5.6: fixed against adapted frequency across viscosity, and the centrelines of the fastest and most efficient waveforms at µ0 and 10⁴ µ0."""

from __future__ import annotations

import json
from typing import Mapping

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from ...model.results import usable
from ...pipeline.io import finite_or_none
from .. import FigureResult, maps, style
from .common import BLUE, MU_LABEL, log_x, n_failed_of, six_panels

__all__ = ["fig5_4", "fig5_6"]


DEFAULT_SNAPSHOTS = 6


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
    fig, panels = six_panels(stacked="E")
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
        log_x(ax, MU_LABEL)
    top.set_xscale("log")
    for ax in (ax_b, ax_d):  # above the map, which fills its panel: inside, every corner covered the map
        ax.legend(
            loc="lower center", bbox_to_anchor=(0.5, 1.0), ncols=3, fontsize=6.5, handlelength=1.2, columnspacing=1.0
        )
    info = {
        "COT_rise_fixed": finite_or_none(fa["COT_path"].sel(adapted=False, beta=0.0).values[-1]),
        "COT_rise_adapted": finite_or_none(fa["COT_path"].sel(adapted=True, beta=0.0).values[-1]),
        "COT_ratio_end": finite_or_none(fa["COT_ratio"].sel(beta=0.0).values[-1]),
    }
    return FigureResult(fig, info, n_failed=n_failed + n_failed_of(fa, "n_failed_path"))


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
                "lam0": finite_or_none(points["lam0"].values[i]),
                "c0": finite_or_none(points["c0"].values[i]),
                "a": finite_or_none(points["a"].values[i]),
                "b": finite_or_none(points["b"].values[i]),
                "grid_edge": edges[i],
            }
            for i in order
        ]
    }
    return FigureResult(fig, info, n_failed=n_failed)
