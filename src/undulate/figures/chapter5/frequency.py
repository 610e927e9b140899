"""Fig 5.1: frequency modulation at a fixed waveform (maps over (a, b), the line f/f_c, the BMR scan)."""

from __future__ import annotations

import math
from typing import Mapping

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from ...analysis.expectations.chapter5 import (
    THESIS_FREQUENCY_5_1,
)
from ...pipeline.io import finite_or_none
from .. import FigureResult, maps, style
from .common import F_LABEL, F_RANGE, GREEN, RED, YELLOW, log_x, n_failed_of, six_panels

__all__ = ["fig5_1"]


REGIME_MARKERS = {1: "#f2c14e", 2: "#4f9fb3", 3: "#5b5f97"}
REGIME_NAMES = {1: "I", 2: "II", 3: "III"}
#: the section of docs/CHOICES.md on where f_c is (B's ratios are relative to it)
F_C_SECTION = '"E24 — where $f_c$ is"'


def _in_range(values, bounds) -> np.ndarray:
    values = np.asarray(values, float)
    return (values >= bounds[0] * (1 - 1e-9)) & (values <= bounds[1] * (1 + 1e-9))


def _inset_colourbar(ax, handle: maps.MapHandle, label: str) -> None:
    cax = ax.inset_axes([1.04, 0.0, 0.05, 1.0])
    bar = ax.figure.colorbar(handle.contours, cax=cax)
    bar.set_label(label)


# Fig 5.1


#: how the operating points of the frequency line are drawn (their face colour is the regime's)
LINE_MARKER = {"marker": "o", "colour": "0.15", "size": 3.5, "mew": 0.5}


def _line_markers(ax, fm: xr.Dataset, shown: np.ndarray) -> list[int]:
    """Operating points of the frequency line (``shown``), coloured by regime, and the characteristic point.
    Returns the regime codes drawn."""
    drawn = []
    for code, colour in REGIME_MARKERS.items():
        pick = shown & (fm["regime_line"].values == code)
        if pick.any():
            maps.mark_points(ax, fm["a_line"].values[pick], fm["b_line"].values[pick], mfc=colour, **LINE_MARKER)
            drawn.append(code)
    maps.mark_points(ax, fm.attrs["a_c"], fm.attrs["b_c"], marker="o", colour="black", size=8, mfc="white", mew=1.5)
    return drawn


def _regime_key(ax, codes: list[int], f_window, title=None) -> None:
    """The key of the small markers of A, C and D (the line's operating points, coloured by regime), above
    A's title: the map fills the panel and its boundary lines leave no room inside it for the key (at
    the lower left it touched the first markers and a boundary; between the boundaries it does not fit).
    ``title``: A's title (Text), which the key sits above."""
    from matplotlib.lines import Line2D
    from matplotlib.transforms import ScaledTranslation

    if not codes:
        return
    handles = [
        Line2D(
            [],
            [],
            ls="",
            marker=LINE_MARKER["marker"],
            ms=LINE_MARKER["size"] + 1,
            mfc=REGIME_MARKERS[code],
            mec=LINE_MARKER["colour"],
            mew=LINE_MARKER["mew"],
            label=f"regime {REGIME_NAMES.get(code, code)}",
        )
        for code in codes
    ]
    style.lay_out(ax.figure)
    lift = max(title.get_window_extent().y1 - ax.bbox.y1, 0.0) if title is not None else 0.0
    ax.legend(
        handles=handles,
        loc="lower left",
        bbox_to_anchor=(0.0, 1.0),
        bbox_transform=ax.transAxes + ScaledTranslation(0.0, lift / ax.figure.dpi, ax.figure.dpi_scale_trans),
        ncols=len(handles),
        title=rf"small markers (A, C, D): the line $f/f_c$ ∈ [{f_window[0]:g}, {f_window[1]:g}]",
        title_fontsize=6.5,
        alignment="left",
        fontsize=6.5,
        handletextpad=0.2,
        columnspacing=1.0,
        borderpad=0.1,
        borderaxespad=0.2,
    )


def _fc_note(fm: xr.Dataset) -> str:
    """How Fig 5.1's characteristic point was chosen (the analysis' ``x_c_note``; §5.2.1 puts it on the I/II
    boundary without numbers)."""
    return str(fm.attrs.get("x_c_note", "")) or rf"$x_c$ = {float(fm.attrs['x_c']):.3g} on the line"


def fig5_1(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 5.1: frequency modulation at a fixed waveform (maps over (a, b), line f/f_c, BMR scan).

    Option ``f_range``: the plotted f/f_c window ([0.1, 10], §5.2.1).
    """
    fm = inputs["frequency_modulation"]
    fig, panels = six_panels(stacked="E")
    ax_a, ax_b, ax_c, ax_d, ax_f = (panels[k] for k in "ABCDF")
    f_all = fm["f_rel"].values
    f_window = options.get("f_range", F_RANGE)
    shown = _in_range(f_all, f_window)
    f_rel = f_all[shown]
    n_failed, regimes, title_a = _speed_map_panel(ax_a, fm, shown)
    _regime_key(ax_a, regimes, f_window, title_a)  # before B's legend: it heightens the first row
    thesis_f_c = _thesis_f_c(fm)
    _speed_line_panel(ax_b, fm, f_rel, shown, f_window, thesis_f_c)
    _cot_map_panels(ax_c, ax_d, fm, shown)
    titles = _cot_line_panels(panels["E"], fm, f_rel, shown, f_window)
    ax_f, twin_f = _bmr_scan_panel(ax_f, fm)
    # E's titles inside their panels, placed in the final layout where they cover no curve nor the f_min
    # line (at the fixed upper centre, the f_min line ran through the text)
    for ax, title in titles:
        style.place_clear(ax, style.clear_text(ax, title, fontsize=7), make_room=True)
    f_lines = ax_f.get_lines() + twin_f.get_lines()  # F's legend clear of the three curves (was fixed at the left)
    style.place_clear(ax_f, lambda loc: ax_f.legend(handles=f_lines, loc=loc, fontsize=6.5), make_room=True)
    info = {
        "f_max": finite_or_none(fm["f_max"]),
        "U_max_over_U_c": finite_or_none(fm["U_max_rel"]),
        "x_c": finite_or_none(fm.attrs["x_c"]),
        "a_c": finite_or_none(fm.attrs["a_c"]),
        "b_c": finite_or_none(fm.attrs["b_c"]),
        "f_min_at_beta_panel": finite_or_none(fm["f_min"].sel(beta=float(fm.attrs["beta_panel"]))),
        "MET_at_f_min_smallest_beta": finite_or_none(fm["MET_at_f_min"].values[fm["beta"].values > 0][0]),
        "characteristic": str(fm.attrs.get("characteristic", "")),
        "thesis_f_max": THESIS_FREQUENCY_5_1["f_max"],
        "thesis_U_max_over_U_c": THESIS_FREQUENCY_5_1["U_max"],
        "regimes_on_line": [REGIME_NAMES.get(code, str(code)) for code in regimes],
        "f_c_giving_thesis_U_max": thesis_f_c,
    }
    return FigureResult(fig, info, n_failed=n_failed + n_failed_of(fm, "n_failed_line"))


def _speed_map_panel(ax_a, fm: xr.Dataset, shown) -> tuple:
    """Fig 5.1A: U*/U*max over (a, b) with the speed boundaries and the frequency line.  Returns the
    number of failed grid points, the regimes of the line's points drawn and the panel's title."""
    handle = maps.filled_map(
        ax_a, fm["map_U_rel"], levels=np.linspace(0, 1, 11), cbar_label=r"$U^*/U^*_\mathrm{max}$", failed=fm["failed"]
    )
    maps.draw_lines(ax_a, fm, ["U_upper", "U_lower"])
    regimes = _line_markers(ax_a, fm, shown)
    # which characteristic point f_c is (the thesis gives no numbers: "at the boundary between the
    # pass-through and the low-pass regime", §5.2.1), left: the right slot holds a failed-point note
    title = ax_a.set_title(
        rf"large marker: $f_c$ at $(a_c, b_c)$ = ({fm.attrs['a_c']:.3g}, {fm.attrs['b_c']:.3g})" + "\n" + _fc_note(fm),
        fontsize=6.5,
        loc="left",
        x=0.03,
    )

    return handle.n_failed, regimes, title


def _thesis_f_c(fm: xr.Dataset) -> dict | None:
    """Where on the line f_c would have to sit for the thesis's U_max/U_c: the f/f_c at which U/U_c is
    U_max/U_c divided by the thesis's ratio (log-interpolated on the rising side of the peak), with the
    U*/U*max there and f_max relative to it.  None if the line does not reach that speed below f_max."""
    U_max, f_max = float(fm["U_max_rel"]), float(fm["f_max"])
    thesis = float(THESIS_FREQUENCY_5_1["U_max"])
    f, u = fm["f_rel"].values.astype(float), fm["U_phys_rel"].values.astype(float)
    rising = np.isfinite(u) & (u > 0) & (f <= f_max)
    if not (math.isfinite(U_max) and math.isfinite(f_max)) or rising.sum() < 2:
        return None
    f, u, speed = f[rising], u[rising], fm["U_line"].values.astype(float)[rising]
    target = U_max / thesis
    if not (u.min() <= target <= u.max()) or np.any(np.diff(u[np.argsort(f)]) <= 0):
        return None
    order = np.argsort(u)
    at = float(np.exp(np.interp(math.log(target), np.log(u[order]), np.log(f[order]))))
    return {
        "f_rel": at,
        "U_rel_max_there": float(np.interp(math.log(at), np.log(f[np.argsort(f)]), speed[np.argsort(f)])),
        "f_max_over_it": f_max / at,
        "U_max_over_U_there": thesis,
    }


def _f_c_title(fm: xr.Dataset, thesis_f_c: dict | None) -> str:
    """B's title: its ratios are relative to f_c, where f_c is (docs/CHOICES.md E24), and where f_c would
    sit for the thesis's U_max/U_c."""
    lines = [rf"ratios to the $f_c$ of A (docs/CHOICES.md, {F_C_SECTION})"]
    if thesis_f_c is not None:
        lines[0] += ":"
        lines += [
            rf"$f_c$ at $U^*/U^*_\mathrm{{max}}$ = {thesis_f_c['U_rel_max_there']:.2f} ({thesis_f_c['f_rel']:.2f}× ours) "
            "would give the thesis's",
            rf"$U_\mathrm{{max}}$ = {thesis_f_c['U_max_over_U_there']:g} $U_c$, and $f_\mathrm{{max}}$ = "
            rf"{thesis_f_c['f_max_over_it']:.2g} $f_c$ (thesis ≈ {THESIS_FREQUENCY_5_1['f_max']:g})",
        ]
    return "\n".join(lines)


def _speed_line_panel(ax_b, fm: xr.Dataset, f_rel, shown, f_window, thesis_f_c: dict | None = None) -> None:
    """Fig 5.1B: U*/U*max and U/U_c along the frequency line, f_max and (where it is one) the peak; the title
    says what the ratios are relative to (and where f_c would give the thesis's U_max/U_c)."""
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
    log_x(ax_b, F_LABEL, f_window)
    if not at_end:  # before the legend: the title's lines shorten the panel the legend is placed in
        ax_b.set_title(_f_c_title(fm, thesis_f_c), fontsize=6.5, loc="left", x=0.03)
    style.place_clear(ax_b, lambda loc: ax_b.legend(handles=entries, loc=loc, fontsize=6.5), make_room=True)


def _cot_map_panels(ax_c, ax_d, fm: xr.Dataset, shown) -> None:
    """Fig 5.1C, D: COT*/COT*min over (a, b) without and with BMR, with the boundaries and the line."""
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


def _cot_line_panels(panel_e, fm: xr.Dataset, f_rel, shown, f_window) -> tuple:
    """Fig 5.1E: COT/COT_c along the frequency line without BMR (top) and with it (bottom, with f_min).
    Returns the (axis, title) pairs, placed in the final layout."""
    top, bottom = panel_e
    beta = float(fm.attrs["beta_panel"])
    titles = ((top, "no BMR"), (bottom, rf"BMR = {beta:g} $W_c/T_c$" + "\n" + r"dashed: $f_\mathrm{min}$"))
    for ax, b in ((top, 0.0), (bottom, beta)):
        ax.plot(f_rel, fm["COT_rel"].sel(beta=b).values[shown], "-o", color="black", ms=3)
        ax.set_yscale("log" if b == 0 else "linear")  # ∝ f without BMR; a shallow minimum with it
        ax.set_ylabel(r"COT/COT$_c$")
    bottom.axvline(float(fm["f_min"].sel(beta=beta)), color=YELLOW, ls="--", lw=1.2)
    plt.setp(top.get_xticklabels(), visible=False)
    log_x(bottom, F_LABEL, f_window)

    return titles


def _bmr_scan_panel(ax_f, fm: xr.Dataset) -> tuple:
    """Fig 5.1F: f_min/f_max, U/U_max and the MET at f_min against BMR.  Returns (the axis, its twin)."""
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
    return ax_f, twin_f
