"""Chapter 6 and Appendix A figures: C. elegans (Figs 6.1–6.4, A.1–A.3).

Each function draws one analysis product of :mod:`undulate.analysis.products.chapter6` (inputs named as in
``undulate.pipeline.catalogue.chapter6``) and computes nothing itself:

==========  ====================  =====================================================================
figure      input(s)              product
==========  ====================  =====================================================================
fig6_1      ``fits``              Eq. 6.1 fits of the Fang-Yen data
fig6_2      ``water``             S6 map, regime lines, frequency line, f_max, f_min(β), β_max
fig6_3      ``inference``         D_I/D(µ), µ_ip, the log-error map and the constant-η line
fig6_4      ``gait``              fastest / optimal waveform against µ with the experimental fits
figA_1      ``geometric``         the geometric model
figA_2      ``shape_water``       shape space in water
figA_3      ``drag_fit``          U(µ) per Kc with the Sznitman / Gagnon data and the Kc fit
==========  ====================  =====================================================================

Colours follow the thesis where it names them (f green, λ blue, A red in Fig 6.1; red optimal
band and black fastest line in Fig 6.4; red f_max and yellow f_min lines in Fig 6.2) and every
line also differs in style or marker, so the figures read in grey.
"""

from __future__ import annotations

from typing import Mapping

import matplotlib
import matplotlib.ticker
import numpy as np
import xarray as xr
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ..analysis.expectations.chapter6 import BETA_MAX_DERIVED, THESIS_F_MAX_HZ, XI_FOR_THESIS_F_MAX
from ..model.results import usable
from . import FigureResult, maps, style

__all__ = ["fig6_1", "fig6_2", "fig6_3", "fig6_4", "figA_1", "figA_2", "figA_3"]

#: Fig 6.1 colours (thesis caption): frequency green, wavelength blue, amplitude red
GAIT_COLOURS = {"frequency": "#1a9850", "wavelength": "#2166ac", "amplitude": "#b2182b"}
GAIT_MARKERS = {"frequency": "s", "wavelength": "D", "amplitude": "^"}
GAIT_LABELS = {"frequency": r"$f$ / Hz", "wavelength": r"$\lambda\,/\,L_0$", "amplitude": r"$A\,L_0$"}
F_MAX_COLOUR = "#d62728"  # red dashed f_max (Fig 6.2B)
F_MIN_COLOUR = "#b8860b"  # the thesis's yellow f_min line, dark enough for white paper and grey
BAND_COLOUR = "#d62728"  # red optimal band (Fig 6.4)
OBSERVED_COLOUR = "#9ecae1"  # blue observed-frequency band (Fig 6.2B)
MU_LABEL = r"$\mu$ / Pa s"
#: top of the COT colour scale of Fig A.2B, in units of COT_max (figure option ``cot_ceiling``)
COT_CEILING = 2.0


def _v(ds: xr.Dataset, name: str) -> float:
    return float(ds[name].values)


def _log_mu_axis(ax, label: str = MU_LABEL) -> None:
    ax.set_xscale("log")
    ax.set_xlabel(label)


def _mu_ip_line(ax, mu_ip: float, label: str | None = r"$\bar\mu_\mathrm{ip}$") -> None:
    ax.axvline(mu_ip, color="black", ls="--", lw=1.0, label=label)


# ============================================================================ Fig 6.1


def fig6_1(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fang-Yen data with the Eq. 6.1 fits (A), fitted A and λ against fitted f (B), measured ψ_max (C)."""
    ds = inputs["fits"]
    fig, axes = style.figure(1, 3, width="double", height=2.5)
    mu, curve = ds["mu"].values, ds["mu_curve"].values
    mu_ip = _v(ds, "mu_ip_mean")
    ax = axes[0]
    for q in ("frequency", "wavelength", "amplitude"):
        ax.plot(curve, ds[f"{q}_fit"].values, color=GAIT_COLOURS[q], lw=1.3)
        ax.plot(
            mu,
            ds[f"{q}_data"].values,
            ls="",
            marker=GAIT_MARKERS[q],
            color=GAIT_COLOURS[q],
            mec="black",
            mew=0.4,
            label=GAIT_LABELS[q],
        )
    _mu_ip_line(ax, mu_ip)
    _log_mu_axis(ax)
    ax.set_ylabel("gait parameter")
    ax.legend(loc="upper left")

    # B: fitted A (left axis) and λ (right axis) against the fitted f, each axis spanning its transition,
    # so that the curves meet where both are half-way (the analysis's log10_mu_cross)
    ax = axes[1]
    f_fit = ds["frequency_fit"].values
    twin = ax.twinx()
    for axis, q in ((ax, "amplitude"), (twin, "wavelength")):
        a, d = (float(ds["estimate"].sel(quantity=q, parameter=p)) for p in ("a", "d"))
        axis.plot(
            f_fit,
            ds[f"{q}_fit"].values,
            color=GAIT_COLOURS[q],
            ls="-" if q == "amplitude" else "-.",
            label=GAIT_LABELS[q],
        )
        lo, hi = sorted((d, d + a))
        pad = 0.05 * (hi - lo)
        axis.set_ylim(lo - pad, hi + pad)
        axis.set_ylabel(GAIT_LABELS[q], color=GAIT_COLOURS[q])
        axis.tick_params(axis="y", colors=GAIT_COLOURS[q])
    ax.axvline(_v(ds, "f_at_mu_ip_mean"), color="black", ls="--", lw=1.0)
    ax.set_xlabel(r"fitted $f$ / Hz")

    ax = axes[2]
    ax.plot(mu, ds["attack_max_data"].values, ls="", marker="s", color="0.25", mec="black", mew=0.4)
    _log_mu_axis(ax)
    ax.set_ylabel(r"$\psi_\mathrm{max}$ / deg")
    info = {
        "fit_parameters": {
            str(q): dict(zip("abcd", map(float, ds["estimate"].sel(quantity=q).values))) for q in ds["quantity"].values
        },
        "fit_stderr": {
            str(q): dict(zip("abcd", map(float, ds["stderr"].sel(quantity=q).values))) for q in ds["quantity"].values
        },
        "log10_mu_ip_mean": _v(ds, "log10_mu_ip_mean"),
        "mu_ip_mean_Pa_s": mu_ip,
        "f_c_Hz": _v(ds, "frequency_water"),
        "lambda_c": _v(ds, "wavelength_water"),
        "A_c": _v(ds, "amplitude_water"),
        "c_c": _v(ds, "shape_factor_water"),
        "f_at_mu_ip_Hz": _v(ds, "f_at_mu_ip_mean"),
        "f_at_lambda_A_crossing_Hz": _v(ds, "f_at_cross"),
    }
    return FigureResult(fig, info)


# ============================================================================ Fig 6.2


def fig6_2(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Frequency modulation in water: U*/U*max map (A), speed (B) and COT/COT_c (C) against f, f_min(β) (D)."""
    ds = inputs["water"]
    fig, axes = style.figure(2, 2, width="double", height=5.8)  # 5.2 + the header and the B, D notes
    f = ds["f_line"].values
    f_c, f_max, f_min = _v(ds, "f_c"), _v(ds, "f_max"), _v(ds, "f_min")

    ax = axes[0]
    failed = ds["regime"] == 0
    handle = maps.filled_map(
        ax, ds["U_rel"], levels=np.linspace(0, 1, 11), cbar_label=r"$U^*/U^*_\mathrm{max}$", failed=failed
    )
    maps.draw_lines(ax, ds)
    inside = (ds["a_line"] >= float(ds["a"].min())) & (ds["a_line"] <= float(ds["a"].max()))
    # white with a black edge: coloured by the background's own map the markers vanished into it
    px, py = np.log10(ds["a_line"].values[inside]), np.log10(ds["b_line"].values[inside])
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
        label=r"frequency line $f/f_c \in [0.1, 10]$",
    )
    maps.mark_points(
        ax,
        _v(ds, "a_c"),
        _v(ds, "b_c"),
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
        outside=lambda: ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncols=2, fontsize=6.5),
    )

    ax = axes[1]
    band = (_v(ds, "observed_f_low"), _v(ds, "observed_f_high"))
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
    at_end = _largest_at_end(ds["U_body_line"].values)
    if _is_extremum(f_max_note) and not at_end:
        ax.axvline(f_max, color=F_MAX_COLOUR, ls="--", lw=1.2)
        note = rf"$f_\mathrm{{max}}$ = {f_max:.3g} Hz" + "\n" + rf"(thesis {THESIS_F_MAX_HZ:g} Hz, E45)"
    elif _is_extremum(f_max_note):
        # refined inside the last interval (analysis.optima) while the samples still rise: no sampled maximum
        ax.axvline(f_max, color=F_MAX_COLOUR, ls="--", lw=1.2)
        note = rf"$f_\mathrm{{max}}$ ≈ {f_max:.3g} Hz" + "\nline end: not confirmed"
    else:  # the speed still rises at the end of the line: there is no maximum to label
        ax.axvline(f_max, color=F_MAX_COLOUR, ls=":", lw=1.2)
        note = rf"line end {f_max:.3g} Hz: no maximum"
    style.note_beside_vline(ax, f_max, note, color=F_MAX_COLOUR, path_effects=maps.halo(2.5))
    # why 11 Hz is missed, with the section of docs/CHOICES.md that holds the runs
    ax.set_title(
        rf"thesis {THESIS_F_MAX_HZ:g} Hz needs $\xi$ ≈ {XI_FOR_THESIS_F_MAX:g} s (docs/CHOICES.md," + "\n"
        r'"E45 — $f_\mathrm{max}$ = 11 Hz in water and $\xi$")',
        fontsize=6.5,
        loc="left",
        x=0.06,
    )
    lines = ax.get_legend_handles_labels()
    extra = right.get_legend_handles_labels()
    # a corner clear of the curves, the f_max line and its note; else one made above the curves
    style.place_clear(
        ax,
        lambda loc: ax.legend(lines[0] + extra[0], lines[1] + extra[1], loc=loc, fontsize=6.5, handlelength=1.8),
        make_room=True,
    )

    ax = axes[2]
    beta_panel = _v(ds, "beta_panel")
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

    ax = axes[3]
    beta = ds["beta"].values
    ax.plot(beta, ds["f_min_beta"].values, "k-")
    beta_max = _v(ds, "beta_max")
    ax.axhline(f_c, color="0.4", ls=":", lw=1.0, label=rf"$f_c$ = {f_c:.3g} Hz")
    met_min = _v(ds, "MET_min")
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
    fig.suptitle(rf"C. elegans in water: $\xi$ = {_v(ds, 'xi'):g} s, $f_c$ = {f_c:.3g} Hz", fontsize=8)
    n_failed = int(ds.attrs.get("n_failed_grid", 0)) + int(ds.attrs.get("n_failed_line", 0))
    info = {
        "f_max_sampled_at_line_end": bool(at_end),
        "a_c": _v(ds, "a_c"),
        "b_c": _v(ds, "b_c"),
        "f_c_Hz": f_c,
        "xi_s": _v(ds, "xi"),
        "f_max_Hz": f_max,
        "f_max_note": f_max_note,
        "f_max_is_extremum": _is_extremum(f_max_note),
        "thesis_beta_max": THESIS_BETA_MAX,
        "thesis_MET_min": THESIS_MET_MIN,
        "f_max_on_line_end": int(ds["f_max_on_line_end"].values),
        "f_min_Hz": f_min,
        "beta": beta_panel,
        "beta_max": beta_max,
        "MET_min": _v(ds, "MET_min"),
        "U_rel_at_characteristic_point": _v(ds, "U_rel_c"),
        "observed_band_Hz": list(band),
        "n_failed_map": handle.n_failed,
    }
    return FigureResult(fig, info, n_failed=n_failed)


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


# ============================================================================ Fig 6.3


def _power(value: float, digits: int = 2) -> str:
    """``10^{x}`` in mathtext (x with ``digits`` decimals, integers without)."""
    exponent = np.log10(value)
    text = f"{exponent:.0f}" if abs(exponent - round(exponent)) < 1e-9 else f"{exponent:.{digits}f}"
    return rf"10^{{{text}}}"


def fig6_3(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """E/ξ inference: D_I/D(µ) per E (A) and per ξ (B), E and ξ against µ_ip (C, D), log-error map (E),
    the example body (F)."""
    ds = inputs["inference"]
    fig, axes = style.figure(2, 3, width="double", height=4.8)
    mu = ds["mu"].values
    mu_ip_bar = 10 ** _v(ds, "log10_mu_ip_bar")
    for ax, share, log_ip, dim, symbol, units in (
        (axes[0], ds["share_at_xi"], ds["log10_mu_ip_at_xi"], "E", "E", "Pa"),
        (axes[1], ds["share_at_E"], ds["log10_mu_ip_at_E"], "xi", r"\xi", "s"),
    ):
        values = ds[dim].values
        for i, colour in enumerate(style.discrete_colours(len(values))):
            ax.plot(mu, share.isel({dim: i}).values, color=colour, lw=1.0)
        ip = 10**log_ip.values
        ax.plot(
            ip, np.full(ip.shape, 0.5), ls="", marker="o", color="black", ms=3.5, zorder=5, label=r"$\mu_\mathrm{ip}$"
        )
        _mu_ip_line(ax, mu_ip_bar)
        _log_mu_axis(ax)
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel(r"$D_I/D$")
        _colourbar(fig, ax, np.log10(values), rf"$\log_{{10}}\,{symbol}$ / {units}")
    # the slices as titles (a text box inside, with the legend, needed room above D_I/D = 1); legends and
    # labels inside the panels are placed last, in the final layout (panel E's legend above it moves the
    # panels), where they cover no curve
    axes[0].set_title(rf"$\xi = {_power(_v(ds, 'xi_slice'))}$ s", fontsize=8)
    axes[1].set_title(rf"$E = {_power(_v(ds, 'E_slice'))}$ Pa", fontsize=8)
    placements = [lambda: style.place_clear(axes[0], lambda loc: axes[0].legend(loc=loc, fontsize=7), make_room=True)]

    for ax, log_ip, dim, label, symbol, units, fitted in (
        (axes[2], ds["log10_mu_ip_at_xi"], "E", r"$E$ / Pa", "E", "Pa", 10 ** _v(ds, "log10_E_at_xi")),
        (axes[3], ds["log10_mu_ip_at_E"], "xi", r"$\xi$ / s", r"\xi", "s", 10 ** _v(ds, "log10_xi_at_E")),
    ):
        ax.plot(10**log_ip.values, ds[dim].values, "k-", marker="o", ms=3)
        _mu_ip_line(ax, mu_ip_bar, label=None)
        fit_line = ax.axhline(
            fitted, color=BAND_COLOUR, ls=":", lw=1.2, label=rf"${symbol} = {_power(fitted)}$ {units}"
        )
        ax.set_yscale("log")
        _log_mu_axis(ax, r"$\mu_\mathrm{ip}$ / Pa s")
        ax.set_ylabel(label)
        # the value on its line where it covers neither the data nor the µ̄_ip line (a legend wide enough
        # for it crossed the µ̄_ip line in every corner)
        placements.append(
            lambda ax=ax, fit_line=fit_line: style.place_beside(
                ax,
                fit_line,
                fit_line.get_label(),
                fallback=lambda: style.place_clear(
                    ax, lambda loc: ax.legend(loc=loc, fontsize=7, handlelength=1.2), make_room=True
                ),
                fontsize=7,
                color=BAND_COLOUR,
            )
        )

    ax = axes[4]
    error = ds["log_error"]
    finite = error.values[np.isfinite(error.values)]
    limit = np.ceil(2 * np.max(np.abs(finite))) / 2 if finite.size else 1.0
    handle = maps.filled_map(
        ax,
        error,
        x="E",
        y="xi",
        levels=np.arange(-limit, limit + 1e-9, 0.25),
        cmap=style.SIGNED_CMAP,
        cbar_label=r"$\log\mu_\mathrm{ip} - \log\bar\mu_\mathrm{ip}$",
    )
    log_E = np.log10(ds["E"].values)
    ax.plot(
        log_E,
        _v(ds, "log10_eta") - log_E,
        color=BAND_COLOUR,
        ls="--",
        lw=1.4,
        label=rf"$\eta = {_power(_v(ds, 'eta'))}$ Pa s",
    )
    ax.plot(
        log_E,
        _v(ds, "intercept") + _v(ds, "slope") * log_E,
        color="white",
        ls=":",
        lw=1.2,
        label=f"free fit, slope {_v(ds, 'slope'):.2f}",
    )
    ax.plot(ds["line_log10_E"].values, ds["line_log10_xi"].values, ls="", marker=".", color="white", ms=4)
    ax.plot(
        np.log10(_v(ds, "example_E")),
        np.log10(_v(ds, "example_xi")),
        ls="",
        marker="*",
        color=BAND_COLOUR,
        ms=10,
        mec="black",
        mew=0.5,
        label="example of F",
    )
    ax.set_xlim(log_E.min(), log_E.max())
    ax.set_ylim(np.log10(ds["xi"].values).min(), np.log10(ds["xi"].values).max())
    n_open = int(ds.attrs.get("n_no_crossing", 0))
    ax.set_xlabel(r"$\log_{10}\,E$ / Pa")
    ax.set_ylabel(r"$\log_{10}\,\xi$ / s")
    # above the map: the map fills the panel, a legend inside covers it; off the map the white dotted fit
    # line needs a grey edge to be seen
    handles, labels = ax.get_legend_handles_labels()
    handles = [
        Line2D([], [], color="white", ls=":", lw=1.2, path_effects=maps.halo(2.6, "0.35"))
        if h.get_color() == "white"
        else h
        for h in handles
    ]
    if n_open:  # bodies whose D_I/D never reaches 1/2 in the simulated µ range: white, and said so (in the
        # legend: a note inside the panel lay over the lines)
        handles.append(Patch(facecolor="white", edgecolor="0.4", lw=0.6))
        labels.append(rf"no $\mu_\mathrm{{ip}}$ in the $\mu$ range ({n_open} bodies)")
    # from the panel's left edge: centred, the longer lines reached over the panel letter
    ax.legend(
        handles, labels, loc="lower left", bbox_to_anchor=(0.0, 1.0), fontsize=6, borderaxespad=0.2, handlelength=1.8
    )

    ax = axes[5]
    ax.plot(mu, ds["example_share"].values, "k-", marker="o", ms=3)
    ax.plot([10 ** _v(ds, "example_log10_mu_ip")], [0.5], ls="", marker="o", color="black", ms=5)
    _mu_ip_line(ax, mu_ip_bar, label=None)
    _log_mu_axis(ax)
    ax.set_ylabel(r"$D_I/D$")
    ax.text(
        0.03,
        0.05,
        rf"$E = {_power(_v(ds, 'example_E'))}$ Pa" + "\n" + rf"$\xi = {_power(_v(ds, 'example_xi'))}$ s",
        transform=ax.transAxes,
        fontsize=7.5,
        va="bottom",
    )
    for place in placements:
        place()
    info = {
        key: _v(ds, key)
        for key in (
            "log10_E_at_xi",
            "B_at_xi",
            "log10_xi_at_E",
            "slope",
            "slope_stderr",
            "log10_eta",
            "log10_eta_stderr",
            "eta",
            "B_tilde",
            "log10_xi_at_reference_E",
            "example_log10_mu_ip",
            "log10_mu_ip_bar",
        )
    }
    info["mu_ip_method"] = ds.attrs.get("mu_ip_method", "")
    info["n_bodies_without_crossing"] = int(ds.attrs.get("n_no_crossing", 0))
    return FigureResult(fig, info, n_failed=int(ds.attrs.get("n_failed", 0)) + handle.n_failed)


def _colourbar(fig, ax, values, label: str, cmap: str = style.SEQUENTIAL_CMAP) -> None:
    """A colour bar of the discrete line colours (:func:`style.discrete_colours`), one cell per value."""
    values = np.asarray(values, dtype=float)
    colours = style.discrete_colours(len(values), cmap)
    mids = (values[1:] + values[:-1]) / 2
    first = values[0] - (mids[0] - values[0]) if len(values) > 1 else values[0] - 0.5
    last = values[-1] + (values[-1] - mids[-1]) if len(values) > 1 else values[0] + 0.5
    norm = matplotlib.colors.BoundaryNorm(np.concatenate([[first], mids, [last]]), len(values))
    mappable = matplotlib.cm.ScalarMappable(norm=norm, cmap=matplotlib.colors.ListedColormap(colours))
    step = max(1, int(np.ceil(len(values) / 6)))
    bar = fig.colorbar(mappable, ax=ax, pad=0.02, aspect=22, ticks=values[::step])
    bar.ax.set_yticklabels([f"{v:g}" for v in values[::step]])
    bar.set_label(label)


# ============================================================================ Fig 6.4


def fig6_4(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fastest (black) and optimal (red band, one line per U/Umax) waveforms against µ with the
    experimental fits (dashed) and data (squares): λ (A), A (B), ψ_max (C), ψ̄ (D), COT_opt/COT_max (E)."""
    ds = inputs["gait"]
    fig, axes = style.figure(2, 3, width="double", height=4.6, panel_labels=list("ABCDE") + [""])
    mu = ds["mu"].values
    levels = ds["level"].values
    colours = style.discrete_colours(len(levels), "plasma")
    # the optimal band and the fastest line are preferred waveforms (λ0, A0); the dashed fits are the
    # experiment's emergent λ, A (Fig 6.1), drawn on the same axes
    panels = (
        ("lam", r"$\lambda_0$, $\lambda_\mathrm{exp}$ / $L_0$", "lam_fit"),
        ("A", r"$A_0 L_0$, $A_\mathrm{exp} L_0$", "A_fit"),
        ("psi_max", r"$\psi_\mathrm{max}$ / deg", None),
        ("psi_mean", r"$\bar\psi$ / deg", None),
        ("COT_rel", r"COT$_\mathrm{opt}$/COT$_\mathrm{max}$", None),
    )
    for ax, (key, label, fit) in zip(axes, panels):
        band = ds[f"opt_{key}"].values
        ax.fill_between(mu, np.nanmin(band, axis=1), np.nanmax(band, axis=1), color=BAND_COLOUR, alpha=0.10, lw=0)
        for j, colour in enumerate(colours):
            ax.plot(mu, band[:, j], color=colour, lw=0.9)
        # black lines on a white halo: they cross the band and its coloured level lines
        if f"fastest_{key}" in ds:
            ax.plot(mu, ds[f"fastest_{key}"].values, "k-", lw=1.6, label="fastest", path_effects=maps.halo(3.4))
        if fit is not None:
            ax.plot(mu, ds[fit].values, "-", color="white", lw=3.0, alpha=0.85)  # solid underlay of the dashes
            ax.plot(mu, ds[fit].values, "k--", lw=1.3, label="experiment (fit)")
        _log_mu_axis(ax)
        ax.set_ylabel(label)
    axes[2].plot(
        ds["mu_data"].values,
        ds["psi_max_data"].values,
        ls="",
        marker="s",
        color="white",
        mec="black",
        label="experiment",
    )
    axes[2].set_xlim(axes[0].get_xlim())
    # one legend for all panels, above the level colour bar in the sixth slot
    handles = [
        *axes[0].get_legend_handles_labels()[0],
        *axes[2].get_legend_handles_labels()[0][-1:],
        Patch(facecolor=BAND_COLOUR, alpha=0.10, label="optimal band"),
    ]
    axes[5].legend(handles=handles, loc="upper center", fontsize=7, frameon=False)
    _level_bar(fig, axes[5], levels, colours)
    n_missing = int(ds.attrs.get("n_levels_missing", 0))
    if n_missing:
        style.annotate_dropped(axes[0], n_missing, "missing optimum", where="lower right")
    info = {
        key: _v(ds, key)
        for key in (
            "lam_band_rel_width",
            "A_band_rel_width",
            "lam_fit_rms_to_band",
            "lam_max_minus_fit_mu0",
            "lam_max_ratio",
            "fastest_psi_max_min",
            "fastest_psi_mean_mean",
            "opt_psi_mean_low",
            "opt_psi_mean_high",
            "level_A_low",
            "level_A_high",
            "level_psi_low",
            "level_psi_high",
            "cot_gap_ratio",
        )
    }
    info["waveform"] = ds.attrs.get("waveform", "")
    info["n_levels_missing"] = n_missing
    info["fastest_grid_edge"] = [str(v) for v in ds["fastest_grid_edge"].values]  # "" = interior
    return FigureResult(fig, info, n_failed=int(ds.attrs.get("n_failed", 0)))


def _level_bar(fig, ax, levels: np.ndarray, colours: list) -> None:
    """The speed-level colour bar in the empty sixth slot (the thesis's bottom-right colour bar)."""
    ax.axis("off")
    step = np.diff(levels).mean() if len(levels) > 1 else 0.1
    edges = np.concatenate([levels - step / 2, [levels[-1] + step / 2]])
    norm = matplotlib.colors.BoundaryNorm(edges, len(levels))
    mappable = matplotlib.cm.ScalarMappable(norm=norm, cmap=matplotlib.colors.ListedColormap(colours))
    bar = fig.colorbar(mappable, ax=ax, orientation="horizontal", fraction=0.5, aspect=12, ticks=levels)
    bar.ax.set_xticklabels([f"{v:g}" for v in levels])
    bar.set_label(r"$U/U_\mathrm{max}$ of the optimal waveform")


# ============================================================================ Fig A.1


def figA_1(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Geometric model: centrelines (A) and ψ(s) (B) for several c at λ = 1, ψ̄(λ, c) (C), u2,max(λ, c) (D)."""
    ds = inputs["geometric"]
    fig, axes = style.figure(2, 2, width="double", height=5.0)
    s = ds["s"].values
    colours = style.discrete_colours(ds.sizes["example"])
    for i, colour in enumerate(colours):
        c = float(ds["example_c"].values[i])
        axes[0].plot(ds["example_r1"].values[i], ds["example_r2"].values[i], color=colour, label=f"c = {c:g}")
        axes[1].plot(s, ds["example_psi"].values[i], color=colour)
        axes[1].axhline(float(ds["example_psi_body_mean"].values[i]), color=colour, ls="--", lw=0.9)
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].set_xlabel(r"$r_1\,/\,L_0$")
    axes[0].set_ylabel(r"$r_2\,/\,L_0$")
    axes[0].legend(loc="best", fontsize=7)
    axes[0].set_title(rf"$\lambda$ = {ds.attrs.get('example_lam', 1.0):g}, $t$ = 0", fontsize=8)
    axes[1].set_xlabel(r"$s\,/\,L_0$")
    axes[1].set_ylabel(r"$\psi$ / deg")
    axes[1].text(
        0.5, 0.02, r"dashed: body mean of $|\psi|$", transform=axes[1].transAxes, ha="center", va="bottom", fontsize=7
    )
    for ax, name, label, levels in (
        (axes[2], "psi_mean", r"$\bar\psi$ / deg", None),
        (axes[3], "u2_max_norm", r"$u_{2,\mathrm{max}}/\max u_{2,\mathrm{max}}$", np.linspace(0.0, 1.0, 11)),
    ):
        maps.filled_map(
            ax,
            ds[name],
            x="lam",
            y="c",
            log_x=False,
            log_y=False,
            cbar_label=label,
            n_levels=12,
            levels=levels,
            lines=True,
        )
        ax.set_xlabel(r"$\lambda\,/\,L_0$")
        ax.set_ylabel(r"$c$")
    time = ds.attrs.get("time", "0.0")
    axes[2].set_title(
        r"$\bar\psi$ at $t$ = " + str(time) if time != "period" else r"$\bar\psi$ over a period", fontsize=8
    )
    info = {
        key: _v(ds, key)
        for key in (
            "psi_whole_wavelength_deviation",
            "psi_mean_lam1_c14",
            "u2_corr_c_lam",
            "u2_corner",
            "psi_ripple_max",
            "u2_small_c_ratio",
        )
    }
    info.update(time=str(time), integration_constant=bool(ds.attrs.get("integration_constant", 0)))
    return FigureResult(fig, info)


# ============================================================================ Fig A.2


def figA_2(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Shape space in water: U/Umax with the fastest waveform (A), COT/COT_max with BMR = β W_c (B)."""
    ds = inputs["shape_water"]
    fig, axes = style.figure(1, 2, width="double", height=2.9)
    x, y = "lam0_fine", "c0_fine"
    # COT diverges where U → 0 (top-left corner): the colour scale stops at ``cot_ceiling`` × COT_max
    ceiling = float(options.get("cot_ceiling", COT_CEILING))
    floor = np.floor(10 * float(ds["COT_bmr_rel"].min())) / 10
    panels = (
        (axes[0], "U_rel", r"$U/U_\mathrm{max}$", np.linspace(0.0, 1.0, 11), "neither"),
        (axes[1], "COT_bmr_rel", r"COT/COT$_\mathrm{max}$", np.arange(floor, ceiling + 1e-9, 0.1), "max"),
    )
    for ax, name, label, levels, extend in panels:
        handle = maps.filled_map(
            ax, ds[name], x=x, y=y, log_x=False, log_y=False, cbar_label=label, levels=levels, extend=extend, lines=True
        )
        ax.set_xlabel(r"$\lambda_0\,/\,L_0$")
        ax.set_ylabel(r"$c_0$")
        # ticks on the round levels only (every other one when there are many)
        handle.colorbar.set_ticks(levels[:: max(1, len(levels) // 6)])
        handle.colorbar.ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%.1f"))
    fastest = rf"fastest ($\lambda_0$ = {_v(ds, 'fastest_lam0'):.2f}, $A_0$ = {_v(ds, 'fastest_A0'):.2f})"
    for ax, label in ((axes[0], fastest), (axes[1], None)):  # the caption's black cross on both panels
        ax.plot(
            _v(ds, "fastest_lam0"),
            _v(ds, "fastest_c0"),
            ls="",
            marker="x",
            color="black",
            ms=9,
            mew=2,
            label=label,
            zorder=7,
            path_effects=maps.halo(4.0),
        )
    axes[1].plot(
        _v(ds, "min_lam0"),
        _v(ds, "min_c0"),
        ls="",
        marker="x",
        color=BAND_COLOUR,
        ms=9,
        mew=2,
        label=rf"most efficient ($\lambda_0$ = {_v(ds, 'min_lam0'):.2f}, $A_0$ = {_v(ds, 'min_A0'):.2f})",
    )
    axes[1].plot(
        _v(ds, "lam_c"),
        _v(ds, "c_c"),
        ls="",
        marker="s",
        mfc="white",
        mec="black",
        ms=8,
        mew=1.2,
        label=rf"C. elegans ($\lambda$ = {_v(ds, 'lam_c'):.2f}, $A$ = {_v(ds, 'A_c'):.2f})",
    )
    axes[1].set_title(rf"BMR/$W_c$ = {_v(ds, 'beta'):g}", fontsize=8)
    # one legend below both maps: the maps fill their panels, a legend inside covers them
    handles = [h for h in axes[0].get_lines() + axes[1].get_lines() if not h.get_label().startswith("_")]
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=6.5)
    failed = ~usable(ds["status"])
    n_failed = int(failed.sum())
    if n_failed:
        style.annotate_dropped(axes[0], n_failed, "failed point (bridged in the spline)", where="lower right")
    info = {
        key: _v(ds, key)
        for key in (
            "fastest_lam0",
            "fastest_c0",
            "fastest_A0",
            "min_lam0",
            "min_c0",
            "min_A0",
            "lam_c",
            "A_c",
            "W_c",
            "beta",
            "a",
            "b",
            "fastest_on_grid_edge",
            "min_on_grid_edge",
        )
    }
    return FigureResult(fig, info, n_failed=n_failed)


# ============================================================================ Fig A.3


def figA_3(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """U = U* f L0 against µ per Kc with the Sznitman (dots) and Gagnon (rectangles) speeds (A, the thesis
    panel); the least-squares profile S(Kc) with its confidence range (B) and the residuals (C)."""
    ds = inputs["drag_fit"]
    fig, axes = style.figure(1, 3, width="double", height=2.8, gridspec_kw={"width_ratios": [2.0, 1.0, 1.0]})
    mu, kc = ds["mu"].values, ds["Kc"].values
    colours = style.discrete_colours(len(kc))
    ax = axes[0]
    for i, colour in enumerate(colours):
        ax.plot(mu, ds["U_mm_s"].isel(Kc=i).values, color=colour, lw=0.9)
    best = _v(ds, "Kc_best")
    ax.plot(mu, ds["U_best_mm_s"].values, "k--", lw=1.4, label=rf"best $K_c$ = {best:.2f}")
    study = ds["data_study"].values.astype(str)
    for name, marker in (("Sznitman", "o"), ("Gagnon", "s")):
        sel = study == name
        ax.plot(
            ds["data_mu"].values[sel],
            ds["data_speed"].values[sel],
            ls="",
            marker=marker,
            color="white",
            mec="black",
            mew=0.9,
            label=name,
        )
    _log_mu_axis(ax)
    ax.set_ylabel(r"$U$ / mm s$^{-1}$")
    # above the panel: the Kc curves fill it from top to bottom
    legend = ax.legend(
        loc="lower left",
        bbox_to_anchor=(0.0, 1.0),
        ncols=3,
        fontsize=6.5,
        borderaxespad=0.2,
        handlelength=1.5,
        columnspacing=0.8,
    )
    legend.set_in_layout(False)  # it fits the panel's width; keep the colour bar beside the panel
    _colourbar(fig, ax, kc, r"$K_c$")
    xi = ds.attrs.get("xi")
    xi_text = rf"$\xi$ = {float(xi):g} s" if xi is not None else r"$\xi$ of sweep S10"
    fig.supxlabel(
        xi_text + " (the thesis code's value, docs/CHOICES.md E32), not the caption's \"optimal\" "
        r"$\eta = 10^{3.35}$ Pa s",
        fontsize=7,
    )

    ax = axes[1]
    ax.plot(ds["Kc_fine"].values, ds["ssr"].values, "k-")
    ax.axvspan(
        _v(ds, "Kc_low"),
        _v(ds, "Kc_high"),
        color=BAND_COLOUR,
        alpha=0.2,
        lw=0,
        label=f"{float(ds.attrs.get('level', 0.95)):.0%} range",
    )
    ax.axvline(best, color=BAND_COLOUR, ls="--", lw=1.0)
    ax.set_yscale("log")
    ax.set_xlabel(r"$K_c$")
    ax.set_ylabel(r"$S(K_c)$ / mm$^2$ s$^{-2}$")
    # clear of the profile and the best-K_c line (at the upper centre the line crossed the text; a short
    # handle, so that the box fits beside the line in this narrow panel)
    style.place_clear(
        ax,
        lambda loc: ax.legend(loc=loc, fontsize=6.5, handlelength=1.0, handletextpad=0.4, borderaxespad=0.3),
        locations=("upper left", "upper right", "upper center"),  # below, the profile's minimum is the news
        make_room=True,
    )

    ax = axes[2]
    for name, marker in (("Sznitman", "o"), ("Gagnon", "s")):
        sel = study == name
        ax.plot(
            ds["data_mu"].values[sel],
            ds["residual"].values[sel],
            ls="",
            marker=marker,
            color="white",
            mec="black",
            mew=0.9,
        )
    ax.axhline(0, color="0.5", lw=0.8)
    _log_mu_axis(ax)
    ax.set_ylabel(r"model $-$ data / mm s$^{-1}$")
    n_unused = int(np.sum(~np.isfinite(ds["residual"].values)))
    if n_unused:
        style.annotate_dropped(ax, n_unused, "data point outside the µ range", where="upper right")
    info = {
        "Kc_best": best,
        "Kc_range": [_v(ds, "Kc_low"), _v(ds, "Kc_high")],
        "rms_mm_s": _v(ds, "rms"),
        "n_data": int(ds.attrs.get("n_data", 0)),
        "Kc_rft": _v(ds, "Kc_rft"),
        "range_clipped": bool(ds.attrs.get("range_clipped", 0)),
        "xi_s": float(xi) if xi is not None else None,
    }
    return FigureResult(fig, info, n_failed=int(ds.attrs.get("n_failed", 0)))
