"""ext5_pareto (beyond the thesis): frequency against waveform modulation as single strategies, against modulating both."""

from __future__ import annotations

import math
import textwrap
from typing import Mapping, Sequence

import numpy as np
import xarray as xr

from .. import FigureResult, style
from .common import BLUE, RED, YELLOW, decade_number, json_number

__all__ = ["ext5_pareto"]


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
    return rf"$\mu/\mu_0 = {decade_number(float(sub['site_mu_rel']))}$, $(a, b) = ({a:.3g}, {b:.3g})$"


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
    targets = pa["target"].values
    ratios: dict[str, dict] = {}
    y_top, off_scale = 1.0, []  # off_scale: (ratio, speed, strategy, case) of what the y range leaves out
    fit_from = float(np.nanmin(targets)) - PARETO_Y_FIT_BELOW_TARGETS
    x_low = float(np.nanmin(targets)) - 0.45
    for ax, site in zip(axes, panels):
        ratios[site], site_top, site_off_scale = _pareto_site_panel(ax, pa, site, cases, fit_from, x_low)
        y_top = max(y_top, site_top)
        off_scale += site_off_scale
        ax.set_title(_pareto_title(pa, site, fm), fontsize=7, loc="left")
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    y_lim = _pareto_log_ratio_axes(axes[: len(panels)], ratios, y_top)
    scale_text = _pareto_scale_text(off_scale, y_lim, fit_from)
    flat = _pareto_flat_note(pa, panels, cases)
    note = "\n".join(t for t in (flat["text"], scale_text) if t)
    _pareto_legend(fig, cases, note)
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
        "bmr_fraction": json_number(pa.attrs.get("bmr_fraction", 0.1)),
        **_pareto_gains(pa, panels, cases),
        "targets": [json_number(v) for v in targets],
        "y_scale": "log",
        "y_limits": [float(v) for v in y_lim],
        "y_fitted_from_speed": fit_from,
        "flat_note": flat,
        "note": note,
    }
    return FigureResult(fig, info)


def _pareto_site_panel(ax, pa: xr.Dataset, site: str, cases, fit_from: float, x_low: float) -> tuple:
    """One site's panel: each single strategy's front over the joint grid front (a line per cost case,
    markers at the targets) and the refined joint optima as stars.  Returns (the ratios at the targets by
    "<strategy>/<case>", the largest ratio at the fitted speeds, what the y range may leave out)."""
    sub = pa.sel(site=site)
    speed, targets = pa["speed"].values, pa["target"].values
    ratios: dict[str, list] = {}
    y_top, off_scale = 1.0, []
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
            ratios[f"{strategy}/{case}"] = [json_number(v) for v in at]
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
            ratios[f"refined_joint/{case}"] = [json_number(v) for v in refined]
    ax.axhline(1.0, color="black", lw=1.0)
    ax.set_xlim(x_low, 1.0)
    ax.set_xlabel(r"$U\,/\,U_\mathrm{top}$")
    ax.set_ylabel(RATIO_LABEL)
    return ratios, y_top, off_scale


def _pareto_log_ratio_axes(axes, ratios: Mapping[str, Mapping[str, list]], y_top: float) -> tuple:
    """One logarithmic ratio axis for every panel, from below the lowest ratio drawn (refined joint optima
    can lie below the grid's joint front, ratio < 1: kept in view) up to ``y_top``.  Returns its limits.

    Fitted to the speeds of the question (U/U_top ≥ lowest target − 0.2): on a linear axis up to the slow
    end's ratios (~8) the 3–30 % between the fronts near the targets were a few pixels."""
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    plotted = [v for site in ratios.values() for values in site.values() for v in values if v is not None]
    y_low = min([1.0, *plotted])
    y_lim = (min(0.97, 0.97 * y_low), max(1.1, 1.05 * y_top))
    ticks = [t for t in PARETO_Y_TICKS if y_lim[0] <= t <= y_lim[1]]
    for ax in axes:
        ax.set_yscale("log")
        ax.set_ylim(*y_lim)
        ax.yaxis.set_major_locator(FixedLocator(ticks))
        ax.yaxis.set_major_formatter(lambda v, _pos: f"{v:g}")
        ax.yaxis.set_minor_locator(NullLocator())
        ax.yaxis.set_minor_formatter(NullFormatter())
    return y_lim


def _pareto_scale_text(off_scale: list, y_lim: tuple, fit_from: float) -> str:
    """The note's line on the y axis: where it is fitted, and the largest ratio it leaves out (if any)."""
    beyond = [o for o in off_scale if o[0] > y_lim[1]]
    scale_text = rf"y: log scale fitted to $U/U_\mathrm{{top}}$ ≥ {fit_from:g} (up to {y_lim[1]:.2f})"
    if beyond:
        worst = max(beyond)
        scale_text += (
            f"; slower, {STRATEGY_LABELS[worst[2]]} {'with' if worst[3] == 'BMR' else 'without'} BMR leaves it "
            rf"(up to {worst[0]:.1f} at $U/U_\mathrm{{top}}$ = {worst[1]:.2f})"
        )
    return scale_text


def _pareto_legend(fig, cases, note: str) -> None:
    """The legend under the panels: the strategies, the cost cases, the joint grid front and the refined
    stars, with ``note`` as its title."""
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
    fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=6.5, title=note, title_fontsize=6.5)


def _pareto_gains(pa: xr.Dataset, panels, cases) -> dict:
    """The sidecar's gains of the product (the refined joint optima over each strategy's grid front)."""
    return {
        "gain_vs_frequency": {
            f"{s}/{c}": [json_number(v) for v in pa["gain_frequency"].sel(site=s, case=c).values]
            for s in panels
            for c in cases
        },
        "gain_vs_waveform": {
            f"{s}/{c}": [json_number(v) for v in pa["gain_waveform"].sel(site=s, case=c).values]
            for s in panels
            for c in cases
        },
    }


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
