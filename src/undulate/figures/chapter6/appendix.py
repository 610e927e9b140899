"""Figs A.1–A.3: the geometric model, the shape space in water and the drag-ratio fit against the Sznitman / Gagnon data."""

from __future__ import annotations

from typing import Mapping

import matplotlib
import matplotlib.ticker
import numpy as np
import xarray as xr

from ...analysis.expectations.appendix import THESIS_CHEAPEST, cot_excess
from ...model.results import usable
from .. import FigureResult, maps, style
from .common import BAND_COLOUR, colourbar, json_value, log_mu_axis

__all__ = ["figA_1", "figA_2", "figA_3"]


#: top of the COT colour scale of Fig A.2B, in units of COT_max (figure option ``cot_ceiling``)
COT_CEILING = 2.0
#: why the caption's most efficient waveform and ours differ along the flat COT valley
CHEAPEST_SECTION = '"E33, E34 — Fig A.2"'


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
        key: json_value(ds, key)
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
    _mark_waveforms(axes, ds)
    axes[1].set_title(rf"BMR/$W_c$ = {json_value(ds, 'beta'):g}", fontsize=8)
    # one legend below both maps: the maps fill their panels, a legend inside covers them
    handles = [h for h in axes[0].get_lines() + axes[1].get_lines() if not h.get_label().startswith("_")]
    fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=6.5)
    failed = ~usable(ds["status"])
    n_failed = int(failed.sum())
    if n_failed:
        style.annotate_dropped(axes[0], n_failed, "failed point (bridged in the spline)", where="lower right")
    info = {
        key: json_value(ds, key)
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
    info["caption_cheapest_cot_excess"] = cot_excess(ds, *THESIS_CHEAPEST)
    return FigureResult(fig, info, n_failed=n_failed)


def _mark_waveforms(axes, ds: xr.Dataset) -> None:
    """Fig A.2's marks: the fastest waveform (black cross) on both maps; the most efficient one (red cross)
    and C. elegans's own (square) on the COT map."""
    fastest = (
        rf"fastest ($\lambda_0$ = {json_value(ds, 'fastest_lam0'):.2f}, $A_0$ = {json_value(ds, 'fastest_A0'):.2f})"
    )
    for ax, label in ((axes[0], fastest), (axes[1], None)):  # the caption's black cross on both panels
        ax.plot(
            json_value(ds, "fastest_lam0"),
            json_value(ds, "fastest_c0"),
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
        json_value(ds, "min_lam0"),
        json_value(ds, "min_c0"),
        ls="",
        marker="x",
        color=BAND_COLOUR,
        ms=9,
        mew=2,
        label=rf"most efficient ($\lambda_0$ = {json_value(ds, 'min_lam0'):.2f}, $A_0$ = {json_value(ds, 'min_A0'):.2f})",
    )
    axes[1].plot(
        json_value(ds, "lam_c"),
        json_value(ds, "c_c"),
        ls="",
        marker="s",
        mfc="white",
        mec="black",
        ms=8,
        mew=1.2,
        label=rf"C. elegans ($\lambda$ = {json_value(ds, 'lam_c'):.2f}, $A$ = {json_value(ds, 'A_c'):.2f})",
    )
    # the caption's most efficient waveform beside ours: along the flat valley their COTs differ by less
    # than the accuracy the thesis states for its runs (docs/CHOICES.md, E33)
    lam0, A0 = THESIS_CHEAPEST
    excess = cot_excess(ds, lam0, A0)
    axes[1].plot(
        lam0,
        A0 * lam0 / (2 * np.pi),
        ls="",
        marker="D",
        mfc="none",
        mec=BAND_COLOUR,
        ms=6,
        mew=1.2,
        label=rf"caption's most efficient ($\lambda_0$ = {lam0:g}, $A_0$ = {A0:g}): "
        + (f"COT {100 * excess:+.2g} % over ours" if np.isfinite(excess) else "outside the map")
        + f"\n(docs/CHOICES.md, {CHEAPEST_SECTION})",
    )


# ============================================================================ Fig A.3


def figA_3(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """U = U* f L0 against µ per Kc with the Sznitman (dots) and Gagnon (rectangles) speeds (A, the thesis
    panel); the least-squares profile S(Kc) with its confidence range (B) and the residuals (C)."""
    ds = inputs["drag_fit"]
    fig, axes = style.figure(1, 3, width="double", height=2.8, gridspec_kw={"width_ratios": [2.0, 1.0, 1.0]})
    best = json_value(ds, "Kc_best")
    study = ds["data_study"].values.astype(str)
    xi = _speeds_panel(fig, axes[0], ds, best, study)
    _profile_panel(axes[1], ds, best)
    _residuals_panel(axes[2], ds, study)
    info = {
        "Kc_best": best,
        "Kc_range": [json_value(ds, "Kc_low"), json_value(ds, "Kc_high")],
        "rms_mm_s": json_value(ds, "rms"),
        "n_data": int(ds.attrs.get("n_data", 0)),
        "Kc_rft": json_value(ds, "Kc_rft"),
        "range_clipped": bool(ds.attrs.get("range_clipped", 0)),
        "xi_s": float(xi) if xi is not None else None,
    }
    return FigureResult(fig, info, n_failed=int(ds.attrs.get("n_failed", 0)))


def _speeds_panel(fig, ax, ds: xr.Dataset, best: float, study):
    """Fig A.3A (the thesis panel): U against µ per Kc, the best Kc dashed, the Sznitman and Gagnon speeds;
    the ξ used named under the figure.  Returns that ξ (the product's attribute; None: not recorded)."""
    mu, kc = ds["mu"].values, ds["Kc"].values
    colours = style.discrete_colours(len(kc))
    for i, colour in enumerate(colours):
        ax.plot(mu, ds["U_mm_s"].isel(Kc=i).values, color=colour, lw=0.9)
    ax.plot(mu, ds["U_best_mm_s"].values, "k--", lw=1.4, label=rf"best $K_c$ = {best:.2f}")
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
    log_mu_axis(ax)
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
    colourbar(fig, ax, kc, r"$K_c$")
    xi = ds.attrs.get("xi")
    xi_text = rf"$\xi$ = {float(xi):g} s" if xi is not None else r"$\xi$ of sweep S10"
    fig.supxlabel(
        xi_text + " (the thesis code's value, docs/CHOICES.md E32), not the caption's \"optimal\" "
        r"$\eta = 10^{3.35}$ Pa s",
        fontsize=7,
    )
    return xi


def _profile_panel(ax, ds: xr.Dataset, best: float) -> None:
    """Fig A.3B: the least-squares profile S(Kc) with its confidence range and the best Kc."""
    ax.plot(ds["Kc_fine"].values, ds["ssr"].values, "k-")
    ax.axvspan(
        json_value(ds, "Kc_low"),
        json_value(ds, "Kc_high"),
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


def _residuals_panel(ax, ds: xr.Dataset, study) -> None:
    """Fig A.3C: model minus data at each measured µ (the points outside the µ range counted)."""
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
    log_mu_axis(ax)
    ax.set_ylabel(r"model $-$ data / mm s$^{-1}$")
    n_unused = int(np.sum(~np.isfinite(ds["residual"].values)))
    if n_unused:
        style.annotate_dropped(ax, n_unused, "data point outside the µ range", where="upper right")
