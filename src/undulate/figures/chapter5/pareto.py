"""ext5_pareto (beyond the thesis): frequency against waveform modulation as single strategies, against modulating both."""

from __future__ import annotations

import math
import textwrap
from typing import Mapping, Sequence

import numpy as np
import xarray as xr

from ...pipeline.io import finite_or_none
from .. import FigureResult, style
from .common import BLUE, RED, YELLOW, decade_number

__all__ = ["ext5_pareto"]


# beyond the thesis: Pareto fronts


STRATEGY_STYLES = {"frequency": {"color": BLUE, "marker": "o"}, "waveform": {"color": RED, "marker": "s"}}
#: the cost case is told apart by the line style (solid with BMR, dashed without)
CASE_STYLES = {"BMR": {"ls": "-", "lw": 1.5}, "no BMR": {"ls": (0, (4, 2)), "lw": 1.2}}
STRATEGY_LABELS = {"frequency": "frequency only", "waveform": "waveform only", "joint": "frequency + waveform"}
STRATEGIES_DRAWN = ("frequency", "waveform", "joint")
#: the refined joint optima: without BMR a large open grey star, with BMR a small filled one drawn on top,
#: so that both show where they coincide (at ratio ≈ 1 the filled star hid the other one)
STAR_STYLES = {
    "no BMR": {"marker": "*", "ms": 11, "mfc": "none", "mec": "0.3", "mew": 0.9, "zorder": 6},
    "BMR": {"marker": "*", "ms": 6.5, "color": YELLOW, "mec": "black", "mew": 0.4, "zorder": 7},
}
STAR_LABELS = {
    "BMR": "refined joint optimum, with BMR",
    "no BMR": "refined joint optimum, without BMR",
}
#: the joint grid front, ratio 1: thin and under the curves, so that a curve equal to the joint optimum
#: shows in its colour on it (drawn on top and as wide, the line hid those curves)
RATIO_ONE_LINE = {"color": "0.2", "lw": 0.6, "zorder": 1.5}
#: the note's line on curves at ratio 1 (they lie on the ratio-1 line, drawn under them)
ON_ONE_NOTE = "A curve on the ratio-1 line is the joint optimum there: that strategy alone is as cheap as both."
#: the single strategies' markers at the target speeds: hollow, above the stars and wider than the filled
#: one, so that a marker at ratio 1 shows as an outline around a star there (under the stars it was hidden)
TARGET_MARKER = {"ls": "", "ms": 6.0, "mfc": "none", "mew": 1.1, "zorder": 8}
#: the mark at the end of a front that ends inside a panel (no faster gait of that strategy): a cross,
#: seen whichever way the line runs there
END_MARK = {"marker": "x", "ms": 7, "mew": 1.8, "zorder": 5, "clip_on": False}
#: the figure's question, the first line of its title
QUESTION = (
    r"Question: at each site, what does frequency only or waveform only cost relative to the joint optimum "
    r"(ratio 1), against $U/U_\mathrm{top}$?"
)
#: two ratios within this of each other count as equal in the takeaway (neither strategy is cheaper)
TIE_TOLERANCE = 0.01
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
#: characters per line of the title's plain answer (7.5 pt over the figure's width; longer, the title
#: widened the figure)
TITLE_WIDTH = 136
#: ext5_pareto's y axis: every ratio drawn (lines, markers and stars) is over the joint optimum's grid front
RATIO_LABEL = r"COT / COT$_\mathrm{joint\,grid}$, same $U$"
#: what each of ext5_pareto's ratio and saving numbers is computed from (the sidecar's ``bases``)
SAVING_BASES = {
    "ratio_to_joint_at_targets": "COT over the joint optimum's grid front at the same U, at the target speeds; "
    "refined_joint/<case>: the joint optimum refined by simulation (the stars) over that grid front",
    "takeaway": "which single strategy is cheaper, per target speed and site, and COT_strategy/COT_joint - 1 of "
    "the grids' fronts at the targets (the lines); its last line: the product's gain_* over the cheaper single "
    "strategy (the stars)",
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
    The title asks the question and answers it per target speed (which single strategy is the cheaper one
    at which site, and by how much each lies above the joint grid front: the lines); its last line gives
    the product's ``gain_*`` of the refined optima (the stars) over the cheaper single strategy.  The
    sidecar's ``bases`` says which number is of which.  A front that ends inside a panel (no faster gait)
    is marked with a cross and a note naming the target speeds it cannot reach."""
    pa = inputs["pareto"]
    fm = inputs.get("frequency_modulation")
    sites = [str(s) for s in pa["site"].values]
    cases = [c for c in ("BMR", "no BMR") if c in [str(v) for v in pa["case"].values]]
    panels = [s for s in sites if np.isfinite(pa["front_COT"].sel(site=s, strategy="joint")).any()]
    ncols = 2 if len(panels) > 1 else 1
    nrows = max(1, math.ceil(len(panels) / ncols))
    fig, axes = style.figure(nrows, ncols, height=2.4 * nrows + 1.6)  # 0.9 before the title's plain answer
    targets = pa["target"].values
    ratios: dict[str, dict] = {}
    y_top, off_scale = 1.0, []  # off_scale: (ratio, speed, strategy, case) of what the y range leaves out
    fit_from = float(np.nanmin(targets)) - PARETO_Y_FIT_BELOW_TARGETS
    x_low = float(np.nanmin(targets)) - 0.45
    ends: dict[str, list] = {}
    for ax, site in zip(axes, panels):
        ratios[site], site_top, site_off_scale, ends[site] = _pareto_site_panel(ax, pa, site, cases, fit_from, x_low)
        y_top = max(y_top, site_top)
        off_scale += site_off_scale
        ax.set_title(_pareto_title(pa, site, fm), fontsize=7, loc="left")
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    y_lim = _pareto_log_ratio_axes(axes[: len(panels)], ratios, y_top)
    scale_text = _pareto_scale_text(off_scale, y_lim, fit_from)
    flat = _pareto_flat_note(pa, panels, cases)
    note = "\n".join(t for t in (flat["text"], scale_text, ON_ONE_NOTE) if t)
    _pareto_legend(fig, cases, note, any(ends.values()))
    letters = {site: chr(ord("A") + i) for i, site in enumerate(panels)}
    takeaway = _pareto_takeaway(ratios, [float(t) for t in targets], letters, _pareto_gains(pa, panels, cases))
    fixed = FIXED_WAVEFORM_TEXT.get(
        str(pa.attrs.get("fixed_waveform", "observed")), str(pa.attrs.get("fixed_waveform"))
    )
    fig.suptitle(
        QUESTION
        + "\n"
        + takeaway["text"]
        + "\n"
        + rf"frequency only: {fixed};  BMR = {float(pa.attrs.get('bmr_fraction', 0.1)):g} "
        r"$W_\mathrm{top}$;  $U_\mathrm{top}$, $W_\mathrm{top}$: the fastest waveform at the site's frequency",
        fontsize=7.5,
    )
    # the notes on fronts that end inside a panel, once the layout (legend, title) is final
    for ax, site in zip(axes, panels):
        for end in ends[site]:
            _end_note(ax, end)
    info = {
        "sites": sites,
        "cases": cases,
        "ratio_to_joint_at_targets": ratios,
        "takeaway": takeaway,
        "bases": SAVING_BASES,
        "fixed_waveform": str(pa.attrs.get("fixed_waveform", "observed")),
        "bmr_fraction": finite_or_none(pa.attrs.get("bmr_fraction", 0.1)),
        **_pareto_gains(pa, panels, cases),
        "targets": [finite_or_none(v) for v in targets],
        "y_scale": "log",
        "y_limits": [float(v) for v in y_lim],
        "y_fitted_from_speed": fit_from,
        "flat_note": flat,
        "note": note,
        "question": QUESTION,
        "front_ends": ends,
    }
    return FigureResult(fig, info)


def _pareto_site_panel(ax, pa: xr.Dataset, site: str, cases, fit_from: float, x_low: float) -> tuple:
    """One site's panel: each single strategy's front over the joint grid front (a line per cost case,
    markers at the targets) and the refined joint optima as stars.  Returns (the ratios at the targets by
    "<strategy>/<case>", the largest ratio at the fitted speeds, what the y range may leave out)."""
    sub = pa.sel(site=site)
    speed, targets = pa["speed"].values, pa["target"].values
    ratios: dict[str, list] = {}
    y_top, off_scale, ends = 1.0, [], []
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
            end = float(speed[shown][-1])
            if end < 1.0 - 1e-9:  # the front ends inside the panel: no gait of this strategy is faster
                ax.plot([end], [ratio[shown][-1]], ls="", color=STRATEGY_STYLES[strategy]["color"], **END_MARK)
                ends.append((strategy, case, end))
            at = [float(np.interp(t, speed[shown], ratio[shown], left=np.nan, right=np.nan)) for t in targets]
            ax.plot(targets, at, **TARGET_MARKER, **STRATEGY_STYLES[strategy])
            ratios[f"{strategy}/{case}"] = [finite_or_none(v) for v in at]
        with np.errstate(invalid="ignore", divide="ignore"):
            refined = sub["refined_COT"].sel(case=case).values / np.interp(targets, speed, joint)
        if np.isfinite(refined).any():
            ax.plot(targets, refined, ls="", **STAR_STYLES[case])
            ratios[f"refined_joint/{case}"] = [finite_or_none(v) for v in refined]
    ax.axhline(1.0, **RATIO_ONE_LINE)
    ax.set_xlim(x_low, 1.0)
    ax.set_xlabel(r"$U\,/\,U_\mathrm{top}$")
    ax.set_ylabel(RATIO_LABEL)
    return ratios, y_top, off_scale, _front_ends(ends, [float(t) for t in targets])


def _front_ends(ends: list, targets: Sequence[float]) -> list[dict]:
    """Per strategy whose front ends inside the panel (its fastest gait is slower than U_top): where it
    ends (the fastest of its cost cases) and the target speeds it cannot reach."""
    out = []
    for strategy in dict.fromkeys(e[0] for e in ends):
        end = max(e[2] for e in ends if e[0] == strategy)
        out.append(
            {
                "strategy": strategy,
                "ends_at": end,
                "unreachable_targets": [t for t in targets if t > end + 1e-9],
            }
        )
    return out


def _end_note(ax, end: Mapping) -> None:
    """The note on a front that ends inside the panel (the end bar marks it): where, and which target
    speeds no gait of the strategy reaches; in the panel's clearest corner."""
    text = (
        f"{STRATEGY_LABELS[end['strategy']]}: no gait\n" + rf"faster than {end['ends_at']:.2f} $U_\mathrm{{top}}$ (×)"
    )
    if end["unreachable_targets"]:
        text += "\n" + ", ".join(f"{t:g}" for t in end["unreachable_targets"]) + r" $U_\mathrm{top}$: unreachable"
    style.place_clear(ax, style.clear_text(ax, text, fontsize=6, color=STRATEGY_STYLES[end["strategy"]]["color"]))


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


def _pareto_legend(fig, cases, note: str, ends: bool = False) -> None:
    """The legend under the panels: the strategies, the cost cases, the joint grid front, the refined
    stars of each cost case and (``ends``) the mark of a front's end, with ``note`` as its title."""
    from matplotlib.lines import Line2D

    handles = [
        Line2D(
            [],
            [],
            color=STRATEGY_STYLES[s]["color"],
            marker=STRATEGY_STYLES[s]["marker"],
            mfc="none",
            ls="-",
            label=STRATEGY_LABELS[s],
        )
        for s in ("frequency", "waveform")
    ]
    handles += [
        Line2D([], [], color="0.3", label=f"cost {'with' if c == 'BMR' else 'without'} BMR", **CASE_STYLES[c])
        for c in cases
    ]
    handles += [Line2D([], [], label="joint optimum: grid front (ratio 1)", **RATIO_ONE_LINE)]
    handles += [Line2D([], [], ls="", label=STAR_LABELS[c], **STAR_STYLES[c]) for c in ("BMR", "no BMR") if c in cases]
    if ends:
        handles.append(Line2D([], [], ls="", color="0.3", label="end of a front: no faster gait (×)", **END_MARK))
    fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=6.5, title=note, title_fontsize=6.5)


def _pareto_gains(pa: xr.Dataset, panels, cases) -> dict:
    """The sidecar's gains of the product (the refined joint optima over each strategy's grid front)."""
    return {
        "gain_vs_frequency": {
            f"{s}/{c}": [finite_or_none(v) for v in pa["gain_frequency"].sel(site=s, case=c).values]
            for s in panels
            for c in cases
        },
        "gain_vs_waveform": {
            f"{s}/{c}": [finite_or_none(v) for v in pa["gain_waveform"].sel(site=s, case=c).values]
            for s in panels
            for c in cases
        },
    }


def _percent_range(values) -> str:
    """'+3 %' or '+0–15 %' of ratios over 1 (values: ratios; NaN and unreachable, inf, left out)."""
    v = [100 * (x - 1) for x in values if math.isfinite(x)]
    if not v:
        return "unreachable"
    lo, hi = round(max(min(v), 0.0)), round(max(max(v), 0.0))
    return f"+{lo} %" if lo == hi else f"+{lo}–{hi} %"


def _site_verdict(r_f: Sequence[float], r_w: Sequence[float]) -> str:
    """'frequency' or 'waveform' if that strategy's ratio is the lower in every cost case (by more than
    :data:`TIE_TOLERANCE`; an unreachable target counts as infinitely dear), else 'tie'."""
    d = np.array(r_f, float) - np.array(r_w, float)
    d = np.where(np.isnan(d), 0.0, d)  # both unreachable: no verdict from that case
    if (d < -TIE_TOLERANCE).all():
        return "frequency"
    if (d > TIE_TOLERANCE).all():
        return "waveform"
    return "tie"


def _speeds(ts: Sequence[float]) -> str:
    return rf"$U/U_\mathrm{{top}}$ = {', '.join(f'{t:g}' for t in ts)}"


def _mixed_target_text(target: float, verdict: Mapping[str, str], letters: Mapping[str, str], values) -> str:
    """The takeaway at a target speed where the cheaper single strategy differs between sites: each
    strategy with the sites (panel letters) where it is the cheaper one, its excess over the joint optimum
    and the other's there; sites where the two are within :data:`TIE_TOLERANCE`; unreachable targets.
    ``values(site, strategy)``: the drawn ratios of both cost cases (inf: unreachable)."""
    pieces = []
    for k in ("frequency", "waveform"):
        where = [s for s in letters if verdict.get(s) == k]
        if not where:
            continue
        other = "waveform" if k == "frequency" else "frequency"
        theirs = [v for s in where for v in values(s, other)]
        gone = [letters[s] for s in where if any(math.isinf(v) for v in values(s, other))]
        versus = _percent_range(theirs) + (
            f", unreachable in {', '.join(gone)}" if gone and any(map(math.isfinite, theirs)) else ""
        )
        pieces.append(
            f"{STRATEGY_LABELS[k]} {'in' if pieces else 'is cheaper in'} {', '.join(letters[s] for s in where)} "
            f"({_percent_range([v for s in where for v in values(s, k)])} vs {versus})"
        )
    tied = [letters[s] for s in letters if verdict.get(s) == "tie"]
    if tied:
        pieces.append(f"the two are within {100 * TIE_TOLERANCE:g} % in {', '.join(tied)}")
    return f"at {_speeds([target])} " + ", ".join(pieces)


def _pareto_takeaway(
    ratios: Mapping[str, Mapping[str, list]],
    targets: Sequence[float],
    letters: Mapping[str, str],
    gains: Mapping[str, Mapping[str, list]] | None = None,
) -> dict:
    """The answer under the question, true per target speed: which single strategy is cheaper at which
    site (panel letter) and by how much each one lies above the joint optimum, COT_strategy/COT_joint − 1
    of the grids' fronts (the drawn ratios, over both cost cases).  Target speeds where the same strategy
    is the cheaper (or equal) one at every site are said together; at the others each site is named.
    The last line gives the product's ``gain_*`` of the refined joint optima (the stars) over the cheaper
    single strategy at each site.  ``letters``: the panel letter of each site in ``ratios``."""

    def values(site, strategy, i):
        return [
            math.inf if v[i] is None else float(v[i])
            for key, v in ratios[site].items()
            if key.startswith(strategy + "/")
        ]

    sites = [s for s in letters if s in ratios]
    if not sites or not all(values(s, st, 0) for s in sites for st in ("frequency", "waveform")):
        return {"text": "joint against single strategies: not enough finite fronts", "basis": "grid fronts"}
    verdicts = {
        f"{t:g}": {s: _site_verdict(values(s, "frequency", i), values(s, "waveform", i)) for s in sites}
        for i, t in enumerate(targets)
    }
    # consecutive targets with one cheaper strategy (or ties) at every site form a group
    groups: list[tuple[str | None, list[int]]] = []
    for i, t in enumerate(targets):
        winners = set(verdicts[f"{t:g}"].values()) - {"tie"}
        single = next(iter(winners)) if len(winners) == 1 else None
        if len(winners) <= 1 and groups and groups[-1][0] == single and single is not None:
            groups[-1][1].append(i)
        else:
            groups.append((single if len(winners) <= 1 else "mixed", [i]))
    parts = []
    for kind, idx in groups:
        ts = [targets[i] for i in idx]
        if kind in ("frequency", "waveform"):
            other = "waveform" if kind == "frequency" else "frequency"
            mine = [v for s in sites for i in idx for v in values(s, kind, i)]
            theirs = [v for s in sites for i in idx for v in values(s, other, i)]
            unreachable = [
                f"{letters[s]}: {targets[i]:g}"
                for s in sites
                for i in idx
                if any(math.isinf(v) for v in values(s, other, i))
            ]
            text = (
                f"at {_speeds(ts)} {STRATEGY_LABELS[kind]} is cheaper, or within "
                f"{100 * TIE_TOLERANCE:g} %, at every site ({_percent_range(mine)}), "
                f"{STRATEGY_LABELS[other]} {_percent_range(theirs)}"
            )
            if unreachable:
                text += f" ({', '.join(unreachable)} unreachable)"
            parts.append(text)
        else:
            parts += [
                _mixed_target_text(targets[i], verdicts[f"{targets[i]:g}"], letters, lambda s, k, i=i: values(s, k, i))
                for i in idx
            ]
    plain = _plain_answer(groups, [float(t) for t in targets], sites, values)
    text = (
        _wrap(f"Answer on the grids' fronts (lines): {plain}", TITLE_WIDTH)
        + "\nIn detail, in % above the joint optimum:\n"
        + ";\n".join(parts)
        + "."
    )
    out = {"text": text, "plain": plain, "basis": "grid fronts", "cheaper_single": verdicts}
    refined = _refined_gain_text(gains, ratios, sites, targets, groups) if gains else None
    if refined:
        out["text"] += "\n" + refined["text"]
        out["refined_gain_over_cheaper_percent"] = refined["ranges"]
    return out


def _plain_answer(groups, targets: Sequence[float], sites, values) -> str:
    """The answer in one plain sentence, from the drawn ratios: per group of target speeds the single
    strategy that is the cheaper at every site, how far above modulating both it lies at most and how far
    the other (or that it cannot reach the speed); or that the cheaper one depends on the site.
    ``values(site, strategy, i)``: the ratios of both cost cases at target ``i`` (inf: unreachable)."""
    clauses = []
    for kind, idx in groups:
        speeds = ", ".join(f"{targets[i]:g}" for i in idx)
        at = rf"at $U/U_\mathrm{{top}}$ = {speeds}" if not clauses else f"at {speeds}"
        if kind not in ("frequency", "waveform"):
            clauses.append(f"{at} the cheaper single strategy depends on the site")
            continue
        other = "waveform" if kind == "frequency" else "frequency"
        mine = [v for s in sites for i in idx for v in values(s, kind, i) if math.isfinite(v)]
        theirs = [v for s in sites for i in idx for v in values(s, other, i)]
        worst = max(mine, default=1.0)
        near = (
            "as cheap as the joint optimum"
            if round(100 * (worst - 1)) <= 0
            else f"at most {100 * (worst - 1):.0f} % above the joint optimum"
        )
        finite = [v for v in theirs if math.isfinite(v)]
        far = f"up to {100 * (max(finite) - 1):.0f} %" if finite else "unreachable"
        if finite and len(finite) < len(theirs):
            far += ", or unreachable"
        clauses.append(
            f"{at} {STRATEGY_LABELS[kind]} is cheaper (or within {100 * TIE_TOLERANCE:g} %) at every site, {near} "
            f"({STRATEGY_LABELS[other]}: {far})"
        )
    return "; ".join(clauses) + "."


def _wrap(text: str, width: int) -> str:
    """``text`` in as few lines of at most ``width`` characters as it needs, of about equal length (a
    plain fill left a last word alone on a line)."""
    n = max(1, math.ceil(len(text) / width))
    for w in range(min(width, math.ceil(len(text) / n) + 4), width + 1):
        lines = textwrap.wrap(text, w, break_on_hyphens=False, break_long_words=False)
        if len(lines) <= n:
            return "\n".join(lines)
    return textwrap.fill(text, width, break_on_hyphens=False, break_long_words=False)


def _refined_gain_text(gains, ratios, sites, targets, groups) -> dict | None:
    """The takeaway's last line: what the refined joint optima (the stars) save over the cheaper single
    strategy at each site and case (the smaller of the product's two gains), per group of target speeds;
    only where a star is drawn (elsewhere the product's gain is the grid optimum's)."""
    ranges, pieces = {}, []
    for _kind, idx in groups:
        v = []
        for s in sites:
            for key in gains["gain_vs_frequency"]:
                if not key.startswith(s + "/"):
                    continue
                star = ratios[s].get("refined_joint/" + key[len(s) + 1 :])
                for i in idx:
                    if star is None or star[i] is None:
                        continue
                    g = [gains[name][key][i] for name in ("gain_vs_frequency", "gain_vs_waveform")]
                    g = [x for x in g if x is not None and math.isfinite(x)]
                    if g:
                        v.append(100 * min(g))
        if not v:
            continue
        lo, hi = round(max(min(v), 0.0)), round(max(max(v), 0.0))
        ts = [targets[i] for i in idx]
        ranges[", ".join(f"{t:g}" for t in ts)] = [min(v), max(v)]
        pieces.append((f"{lo} %" if lo == hi else f"{lo}–{hi} %") + f" at {', '.join(f'{t:g}' for t in ts)}")
    if len(pieces) > 1:
        pieces[-2:] = [pieces[-2] + " and " + pieces[-1]]
    if not pieces:
        return None
    return {
        "text": "Refined by simulation (stars), the joint optimum saves "
        + ", ".join(pieces)
        + " over the cheaper single strategy;\nthe single strategies' fronts it is compared with are the grids', not refined.",
        "ranges": ranges,
    }
