"""Figs 6.1 and 6.4: the gait of C. elegans against viscosity, the Eq. 6.1 fits of the Fang-Yen data and the fastest and optimal waveforms against them."""

from __future__ import annotations

from typing import Mapping

import matplotlib
import matplotlib.ticker
import numpy as np
import xarray as xr
from matplotlib.patches import Patch

from .. import FigureResult, maps, style
from .common import BAND_COLOUR, GAIT_COLOURS, GAIT_LABELS, GAIT_MARKERS, json_value, log_mu_axis, mu_ip_line

__all__ = ["fig6_1", "fig6_4"]


# ============================================================================ Fig 6.1


def fig6_1(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fang-Yen data with the Eq. 6.1 fits (A), fitted A and λ against fitted f (B), measured ψ_max (C)."""
    ds = inputs["fits"]
    fig, axes = style.figure(1, 3, width="double", height=2.5)
    mu, curve = ds["mu"].values, ds["mu_curve"].values
    mu_ip = json_value(ds, "mu_ip_mean")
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
    mu_ip_line(ax, mu_ip)
    log_mu_axis(ax)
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
    f_at_mu_ip = json_value(ds, "f_at_mu_ip_mean")
    ax.axvline(f_at_mu_ip, color="black", ls="--", lw=1.0)
    ax.set_xlabel(r"fitted $f$ / Hz")
    gait_panel = ax

    ax = axes[2]
    ax.plot(mu, ds["attack_max_data"].values, ls="", marker="s", color="0.25", mec="black", mew=0.4)
    log_mu_axis(ax)
    ax.set_ylabel(r"$\psi_\mathrm{max}$ / deg")
    # the dashed line named beside itself, in the final layout (the frequency at the mean µ_ip of panel A)
    style.note_beside_vline(gait_panel, f_at_mu_ip, rf"$f(\bar\mu_\mathrm{{ip}})$ = {f_at_mu_ip:.2f} Hz")
    info = {
        "fit_parameters": {
            str(q): dict(zip("abcd", map(float, ds["estimate"].sel(quantity=q).values))) for q in ds["quantity"].values
        },
        "fit_stderr": {
            str(q): dict(zip("abcd", map(float, ds["stderr"].sel(quantity=q).values))) for q in ds["quantity"].values
        },
        "log10_mu_ip_mean": json_value(ds, "log10_mu_ip_mean"),
        "mu_ip_mean_Pa_s": mu_ip,
        "f_c_Hz": json_value(ds, "frequency_water"),
        "lambda_c": json_value(ds, "wavelength_water"),
        "A_c": json_value(ds, "amplitude_water"),
        "c_c": json_value(ds, "shape_factor_water"),
        "f_at_mu_ip_Hz": json_value(ds, "f_at_mu_ip_mean"),
        "f_at_lambda_A_crossing_Hz": json_value(ds, "f_at_cross"),
    }
    return FigureResult(fig, info)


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
        log_mu_axis(ax)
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
    experiment = _measured_label(ds["mu_data"].values, axes[2].get_xlim())
    # one legend for all panels, above the level colour bar in the sixth slot
    measured = axes[2].get_legend_handles_labels()[0][-1]
    measured.set_label(experiment)
    handles = [
        *axes[0].get_legend_handles_labels()[0],
        measured,
        Patch(facecolor=BAND_COLOUR, alpha=0.10, label="optimal band"),
    ]
    axes[5].legend(handles=handles, loc="upper center", fontsize=7, frameon=False)
    _level_bar(fig, axes[5], levels, colours)
    n_missing = int(ds.attrs.get("n_levels_missing", 0))
    if n_missing:
        style.annotate_dropped(axes[0], n_missing, "missing optimum", where="lower right")
    info = {
        key: json_value(ds, key)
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


def _measured_label(mu_data, limits) -> str:
    """The legend label of Fig 6.4C's measurements: a measurement beyond the simulated µ range is not drawn on
    the shared µ axis, and the label says which (a note inside panel C covered its measurements)."""
    lo, hi = limits
    beyond = mu_data[(mu_data < lo) | (mu_data > hi)]
    if not beyond.size:
        return "experiment"
    at = ", ".join(f"{v:.3g}" for v in beyond)
    return f"experiment\n(C: {beyond.size} of {mu_data.size} not drawn, at µ = {at} Pa s,\nbeyond the simulated range)"
