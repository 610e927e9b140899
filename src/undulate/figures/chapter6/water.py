"""Fig 6.2: C. elegans in water, the S6 map with its regime lines, the frequency line, f_max, f_min(β) and β_max."""

from __future__ import annotations

from typing import Mapping

import numpy as np
import xarray as xr

from ...analysis.expectations.chapter6 import BETA_MAX_DERIVED, THESIS_F_MAX_HZ, XI_FOR_THESIS_F_MAX
from .. import FigureResult, maps, style
from .common import json_value

__all__ = ["fig6_2"]


#: Fig 6.2A's legend: where the frequency line's U*/U*max is read (its markers are white, see _speed_map_panel)
SPEED_IN_B = r"white: their $U^*/U^*_\mathrm{max}$ is panel B's curve"
F_MAX_COLOUR = "#d62728"  # red dashed f_max (Fig 6.2B)
F_MIN_COLOUR = "#b8860b"  # the thesis's yellow f_min line, dark enough for white paper and grey
OBSERVED_COLOUR = "#9ecae1"  # blue observed-frequency band (Fig 6.2B)


# ============================================================================ Fig 6.2


def fig6_2(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Frequency modulation in water: U*/U*max map (A), speed (B) and COT/COT_c (C) against f, f_min(β) (D)."""
    ds = inputs["water"]
    fig, axes = style.figure(2, 2, width="double", height=5.8)  # 5.2 + the header and the B, D notes
    f = ds["f_line"].values
    f_c, f_max, f_min = json_value(ds, "f_c"), json_value(ds, "f_max"), json_value(ds, "f_min")

    handle = _speed_map_panel(axes[0], ds)
    band, f_max_note, f_max_kind, place_b = _speed_line_panel(axes[1], ds, f, f_max)
    beta_panel = _cot_line_panel(axes[2], ds, f, f_min, f_c)
    beta_max = _f_min_panel(axes[3], ds, f_min, f_c, beta_panel)
    fig.suptitle(rf"C. elegans in water: $\xi$ = {json_value(ds, 'xi'):g} s, $f_c$ = {f_c:.3g} Hz", fontsize=8)
    # B's f_max note and legend last, in the final layout: placed before D's title and the header were
    # set, the note was measured in a taller panel B and the U*/U*max curve crossed it once the panel shrank
    place_b()
    n_failed = int(ds.attrs.get("n_failed_grid", 0)) + int(ds.attrs.get("n_failed_line", 0))
    info = {
        "a_c": json_value(ds, "a_c"),
        "b_c": json_value(ds, "b_c"),
        "f_c_Hz": f_c,
        "xi_s": json_value(ds, "xi"),
        "f_max_Hz": f_max,
        "f_max_note": f_max_note,
        # what panel B says of f_max: bracketed by lower samples on both sides, a spline peak inside the last
        # interval (the samples still rise to the line's end), or the line end itself (no maximum)
        "f_max_kind": f_max_kind,
        "f_max_bracketed_by_samples": f_max_kind == F_MAX_BRACKETED,
        "thesis_beta_max": THESIS_BETA_MAX,
        "thesis_MET_min": THESIS_MET_MIN,
        "f_max_on_line_end": int(ds["f_max_on_line_end"].values),
        "f_min_Hz": f_min,
        "beta": beta_panel,
        "beta_max": beta_max,
        "MET_min": json_value(ds, "MET_min"),
        "U_rel_at_characteristic_point": json_value(ds, "U_rel_c"),
        "observed_band_Hz": list(band),
        "n_failed_map": handle.n_failed,
    }
    return FigureResult(fig, info, n_failed=n_failed)


def _speed_map_panel(ax, ds):
    """Fig 6.2A: U*/U*max over (a, b) with the regime lines, the frequency line and (a_c, b_c)."""
    failed = ds["regime"] == 0
    handle = maps.filled_map(
        ax, ds["U_rel"], levels=np.linspace(0, 1, 11), cbar_label=r"$U^*/U^*_\mathrm{max}$", failed=failed
    )
    maps.draw_lines(ax, ds)
    inside = (ds["a_line"] >= float(ds["a"].min())) & (ds["a_line"] <= float(ds["a"].max()))
    # white with a black edge, not coloured by U*/U*max as the caption has them: their speed is the map's own
    # value beneath them, so coloured they vanished into it; the legend says that panel B carries it
    px, py = np.log10(ds["a_line"].values[inside]), np.log10(ds["b_line"].values[inside])
    off_map = int((~inside).sum())
    where = f"\n({off_map} of {inside.size} beyond the map's a range)" if off_map else ""
    ax.plot(
        px,
        py,
        ls="",
        marker="o",
        ms=4,
        mfc="white",
        mec="black",
        mew=0.7,
        zorder=5,
        label=r"frequency line $f/f_c \in [0.1, 10]$" + where + "\n" + SPEED_IN_B,
    )
    maps.mark_points(
        ax,
        json_value(ds, "a_c"),
        json_value(ds, "b_c"),
        marker="*",
        colour="black",
        size=11,
        mec="white",
        mew=0.8,
        label=r"$(a_c, b_c)$",
    )
    # a corner where it covers no line nor marker; else below the panel (the map fills it)
    style.place_clear(
        ax,
        lambda loc: ax.legend(loc=loc, fontsize=7),
        outside=lambda: ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncols=1, fontsize=6.5),
    )
    return handle


def _speed_line_panel(ax, ds, f, f_max) -> tuple:
    """Fig 6.2B: the speed along the frequency line (relative, left; body lengths per second, right) with
    the observed band and f_max.  Returns (observed band, f_max's reason, what f_max is: one of
    :data:`F_MAX_KINDS`, the function that places f_max's note and the legend once the layout is final)."""
    band = (json_value(ds, "observed_f_low"), json_value(ds, "observed_f_high"))
    ax.axvspan(*band, color=OBSERVED_COLOUR, alpha=0.6, lw=0, label="observed $f$")
    ax.plot(f, ds["U_line_rel"].values, "k-", marker="o", ms=3, label=r"$U^*/U^*_\mathrm{max}$")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel(r"$U^*/U^*_\mathrm{max}$")
    right = ax.twinx()
    right.plot(f, ds["U_body_line"].values, "k--", marker="s", ms=3, mfc="white", label=r"$U^* f$")
    right.set_ylabel(r"$U/L_0$ / s$^{-1}$")
    f_max_note = str(ds["f_max_reason"].values)
    # f_max is written beside its line, not in the legend: in a legend wide enough for its text the
    # line crossed the box wherever it went
    _frequency_axis(ax)
    if not _is_extremum(f_max_note):  # the speed still rises at the end of the line: no maximum to label
        kind = F_MAX_LINE_END
        ax.axvline(f_max, color=F_MAX_COLOUR, ls=":", lw=1.2)
        note = rf"line end {f_max:.3g} Hz: no maximum"
    elif _largest_at_end(ds["U_body_line"].values):
        # an interior maximum of the spline (analysis.optima) inside the last interval: no sample lies
        # beyond it, so the samples alone do not show the fall; the note says so in the words the sidecar uses
        kind = F_MAX_LAST_INTERVAL
        ax.axvline(f_max, color=F_MAX_COLOUR, ls="--", lw=1.2)
        note = rf"$f_\mathrm{{max}}$ ≈ {f_max:.3g} Hz"  # one line beside the line; what it is, in the header
    else:
        kind = F_MAX_BRACKETED
        ax.axvline(f_max, color=F_MAX_COLOUR, ls="--", lw=1.2)
        note = rf"$f_\mathrm{{max}}$ = {f_max:.3g} Hz"  # the thesis's 11 Hz is in the header, with its section
    # what f_max is when no sample lies beyond it (a three-line note beside the line lay on the curve), and
    # why 11 Hz is missed, with the section of docs/CHOICES.md that holds the runs
    what = rf"$f_\mathrm{{max}}$: {F_MAX_LAST_INTERVAL}" + "\n" if kind == F_MAX_LAST_INTERVAL else ""
    ax.set_title(
        what + rf"thesis {THESIS_F_MAX_HZ:g} Hz needs $\xi$ ≈ {XI_FOR_THESIS_F_MAX:g} s (docs/CHOICES.md," + "\n"
        r'"E45 — $f_\mathrm{max}$ = 11 Hz in water and $\xi$")',
        fontsize=6.5,
        loc="left",
        x=0.06,
    )
    lines = ax.get_legend_handles_labels()
    extra = right.get_legend_handles_labels()

    def place() -> None:
        # the note beside the f_max line where no curve passes, then the legend in a corner clear of the
        # curves, the line and the note (else one made above the curves); both in the final layout
        _note_beside_line(ax, f_max, note, color=F_MAX_COLOUR, path_effects=maps.halo(2.5))
        style.place_clear(
            ax,
            lambda loc: ax.legend(lines[0] + extra[0], lines[1] + extra[1], loc=loc, fontsize=6.5, handlelength=1.8),
            make_room=True,
        )

    return band, f_max_note, kind, place


def _cot_line_panel(ax, ds, f, f_min, f_c) -> float:
    """Fig 6.2C: COT/COT_c along the frequency line at the panel's β, with f_min and f_c.  Returns that β."""
    beta_panel = json_value(ds, "beta_panel")
    cot = ds["COT_rel_line"].sel(beta=beta_panel).values
    ax.plot(f, cot, "k-", marker="o", ms=3)
    ax.axvline(f_min, color=F_MIN_COLOUR, ls="--", lw=1.2, label=rf"$f_\mathrm{{min}}$ = {f_min:.3g} Hz")
    ax.axvline(f_c, color="0.4", ls=":", lw=1.0, label=rf"$f_c$ = {f_c:.3g} Hz")
    ax.set_yscale("log")
    _plain_log(ax, "y")
    ax.set_ylabel(rf"COT/COT$_c$ ($\beta$ = {beta_panel:g})")
    _frequency_axis(ax)
    # clear of the curve and of the f_min and f_c lines (at the upper centre, f_min's line crossed its text)
    style.place_clear(ax, lambda loc: ax.legend(loc=loc, fontsize=7), make_room=True)
    return beta_panel


def _f_min_panel(ax, ds, f_min, f_c, beta_panel) -> float:
    """Fig 6.2D: f_min against β with f_c, β_max and MET_min.  Returns β_max."""
    beta = ds["beta"].values
    ax.plot(beta, ds["f_min_beta"].values, "k-")
    beta_max = json_value(ds, "beta_max")
    ax.axhline(f_c, color="0.4", ls=":", lw=1.0, label=rf"$f_c$ = {f_c:.3g} Hz")
    met_min = json_value(ds, "MET_min")
    ax.axvline(
        beta_max,
        color=F_MAX_COLOUR,
        ls="--",
        lw=1.2,
        label=rf"$\beta_\mathrm{{max}}$ = {beta_max:.3g} (thesis {THESIS_BETA_MAX:.2f})",
    )
    ax.plot(
        [],
        [],
        ls="",
        label=r"MET$_\mathrm{min}$ = 1 + 1/$\beta_\mathrm{max}$"
        + "\n"
        + rf"= {met_min:.3g} (thesis {THESIS_MET_MIN:.2f})",
    )
    ax.plot(
        [beta_panel], [f_min], ls="", marker="o", color=F_MIN_COLOUR, mec="black", label=rf"$\beta$ = {beta_panel:g}"
    )
    # why the thesis's pair is not ours: its own f_min(0.5) = 1.20 Hz fixes β_max
    ax.set_title(
        rf"thesis's f$_\mathrm{{min}}$(0.5) = 1.20 Hz gives $\beta_\mathrm{{max}}$ = {BETA_MAX_DERIVED:.2f}"
        + "\n"
        + r'(docs/CHOICES.md, "E43 — $\beta_\mathrm{max}$ = 1.44 and MET$_\mathrm{min}$ = 1.70")',
        fontsize=6.5,
        loc="left",
        x=0.06,
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    _plain_log(ax, "y")
    ax.set_xlabel(r"$\beta$ = BMR $T_c$ / $W_c$")
    ax.set_ylabel(r"$f_\mathrm{min}$ / Hz")
    # a corner clear of the lines (the f_c line crosses the whole panel), else one made above them
    style.place_clear(ax, lambda loc: ax.legend(loc=loc, fontsize=6.5, handlelength=1.5), make_room=True)
    return beta_max


#: heights (axes fraction) tried for the centre of the f_max note, every 2.5 % of the panel, and its font
#: sizes (points), the house size first: a smaller one where the curves leave too short a gap beside the line
NOTE_CENTRES = np.arange(0.05, 0.951, 0.025)
NOTE_SIZES = (6.5, 6.0, 5.5)


def _note_beside_line(ax, x: float, text: str, gap: float = 3.0, **kw):
    """A vertical note beside the vertical line at data ``x``, ``gap`` points off it (left of it, else right),
    inside the panel and clear of every line, marker and text of the panel and its twin: at the middle of the
    longest run of clear heights (a margin on both sides), in the largest of :data:`NOTE_SIZES` that finds one.
    Where none is clear, the place of :func:`style.note_beside_vline` (the fewest points covered)."""
    style.lay_out(ax.figure)
    points = style.data_points(ax)
    frame = ax.get_window_extent()

    def make(y, side, size):
        return style.vline_note(ax, x, y, side, text, gap=gap, fontsize=size, **kw)

    def clear(y, side, size) -> bool:
        note = make(y, side, size)
        box = style.extent(note)
        note.remove()
        return style.inside_frame(box, frame) and style.n_covered(box, points) == 0

    for size in NOTE_SIZES:
        for side in (-1, 1):
            ok = np.flatnonzero([clear(y, side, size) for y in NOTE_CENTRES])
            if len(ok):
                longest = max(np.split(ok, np.flatnonzero(np.diff(ok) > 1) + 1), key=len)
                return make(float(np.mean(NOTE_CENTRES[longest])), side, size)
    return style.note_beside_vline(ax, x, text, gap=gap, fontsize=NOTE_SIZES[0], **kw)


#: what panel B can say of f_max (the sidecar's ``f_max_kind``): a maximum with a lower sample on each side,
#: a spline maximum inside the last interval while the samples still rise, or the line's end (no maximum)
F_MAX_BRACKETED = "maximum between samples"
F_MAX_LAST_INTERVAL = "spline peak in the last interval, no sample beyond"
F_MAX_LINE_END = "line end, no maximum"
F_MAX_KINDS = (F_MAX_BRACKETED, F_MAX_LAST_INTERVAL, F_MAX_LINE_END)


#: §6.2 (thesis p. 9047): f_min = f_c = 1.71 Hz gives BMR/W_c = 1.44 and MET = 1.70
THESIS_BETA_MAX, THESIS_MET_MIN = 1.44, 1.70


def _is_extremum(reason: str) -> bool:
    """The analysis leaves f_max's reason empty when it is an interior maximum of the line; a line end
    is not an extremum and is not labelled as one."""
    return "end of the frequency line" not in reason


def _largest_at_end(values) -> bool:
    """True when the largest finite sample of U*f is the last of the line: a maximum refined there lies in
    the last interval and the samples show none inside the range."""
    values = np.asarray(values, float)
    finite = np.flatnonzero(np.isfinite(values))
    return bool(len(finite)) and int(finite[np.argmax(values[finite])]) == int(finite[-1])


def _frequency_axis(ax) -> None:
    ax.set_xscale("log")
    ax.set_xlabel(r"$f$ / Hz")
    _plain_log(ax, "x")


def _plain_log(ax, axis: str) -> None:
    """Ticks at 1, 2, 5 × 10^n labelled as plain numbers (the log range of these panels is short)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    target = ax.xaxis if axis == "x" else ax.yaxis
    target.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    target.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    target.set_minor_formatter(NullFormatter())
