"""Figures beyond the thesis for Chapter 6: ``ext6_uncertainty`` (the error bars of the C. elegans conclusions).

Draws the product of :func:`undulate.analysis.uncertainty.uncertainty` (input ``uncertainty``) and
computes nothing itself.  Panels: (A) the Fang-Yen data with the Eq. 6.1 fits and their pointwise
bands, (B) the distribution of log10 µ̄_ip, (C) the E–ξ plane with the zero-error manifold, the band of
the constant-η line (first order and resimulated) and the thesis's two points, (D) the (a_c, b_c)
samples on the S6 regime map.  Colours as Fig 6.1 (f green, λ blue, A red); every series also differs
in marker or line style, so the figure reads in grey.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import xarray as xr

from . import FigureResult, maps, style
from .chapter6.common import BAND_COLOUR, GAIT_COLOURS, GAIT_LABELS, GAIT_MARKERS, MU_LABEL

__all__ = ["ext6_uncertainty"]

#: regime cases of the product: (marker, label) of their nominal point on panel D
_CASE_STYLE = {
    "inferred": ("o", r"$\xi$ = 0.01 s, $E$ inferred"),
    "thesis_body": ("s", "thesis body"),
    "xi_alternative": ("^", r"$\xi$ = 0.005 s, $E$ inferred"),
    "slenderness": ("D", r"$\varepsilon = 2R/L_0$ reading"),
}
#: at most this many samples are drawn as dots on panel D (all are counted in P)
_MAX_DOTS = 600
#: the thesis's two points of Fig 6.3 (§6.2): (log10 E [Pa], log10 ξ [s])
_THESIS_POINTS = ((5.42, -2.0), (5.0, -1.7))


def _v(ds: xr.Dataset, name: str) -> float:
    return float(ds[name].values)


def _clip(value: float, lo: float, hi: float) -> float:
    """A censored (±inf) interval end drawn at the edge of the grid."""
    return min(max(value, lo), hi) if not math.isnan(value) else value


def _bounds(ds: xr.Dataset, name: str) -> tuple[float, float]:
    lo, hi = ds[name].values
    return float(lo), float(hi)


def _panel_fits(ax, ds: xr.Dataset, pct: str):
    """Panel A: the Fang-Yen data, the Eq. 6.1 fits and their pointwise bootstrap bands, µ̄_ip marked."""
    mu, curve = ds["mu"].values, ds["mu_curve"].values
    for q in ("frequency", "wavelength", "amplitude"):
        sel = ds.sel(quantity=q)
        ax.fill_between(curve, sel["band_low"].values, sel["band_high"].values, color=GAIT_COLOURS[q], alpha=0.22, lw=0)
        ax.plot(curve, sel["fit_curve"].values, color=GAIT_COLOURS[q], lw=1.2)
        ax.plot(
            mu,
            sel["data"].values,
            ls="",
            marker=GAIT_MARKERS[q],
            color=GAIT_COLOURS[q],
            mec="black",
            mew=0.4,
            label=GAIT_LABELS[q],
        )
    ax.axvline(10 ** _v(ds, "log10_mu_ip_mean"), color="black", ls="--", lw=1.0, label=r"$\bar\mu_\mathrm{ip}$")
    ax.set_xscale("log")
    ax.set_xlabel(MU_LABEL)
    ax.set_ylabel("gait parameter")
    # where it covers no curve nor marker, else above the panel (placed in the final layout: the returned
    # function)
    title = f"bands: {pct} (bootstrap)"
    return lambda: style.place_clear(
        ax,
        lambda loc: ax.legend(loc=loc, fontsize=7, title=title, title_fontsize=7),
        outside=lambda: ax.legend(
            loc="lower left", bbox_to_anchor=(0.0, 1.0), ncols=2, fontsize=7, title=title, title_fontsize=7
        ),
    )


def _panel_mu_ip(ax, ds: xr.Dataset) -> None:
    """Panel B: the distribution of log10 µ̄_ip (§6.2) with its bootstrap and covariance × t intervals."""
    ip = _v(ds, "log10_mu_ip_mean")
    samples = ds["log10_mu_ip_samples"].values
    finite = samples[np.isfinite(samples)]
    lo_view, hi_view = _bounds(ds, "log10_mu_ip_view")
    shown = finite[(finite >= lo_view) & (finite <= hi_view)]
    ax.hist(shown, bins=50, color="0.65", edgecolor="0.3", lw=0.4, density=True)
    ax.axvline(ip, color="black", lw=1.4, label=f"fit {ip:.3f}")
    for (lo, hi), ls, name in (
        (_bounds(ds, "log10_mu_ip_interval"), "--", "bootstrap"),
        (_wald(ds), ":", "covariance × t"),
    ):
        ax.axvline(
            _clip(lo, lo_view, hi_view),
            color=BAND_COLOUR,
            ls=ls,
            lw=1.1,
            label=f"{name} [{lo:.2f}, {hi:.2f}]" if math.isfinite(hi) else f"{name} [{lo:.2f}, ∞)",
        )
        ax.axvline(_clip(hi, lo_view, hi_view), color=BAND_COLOUR, ls=ls, lw=1.1)
    beyond = _v(ds, "log10_mu_ip_beyond_view")
    ax.set_xlim(lo_view, hi_view)
    # the samples off the axis said under it (inside the panel the note lay on the interval lines)
    ax.set_xlabel(
        r"$\log_{10}\,\bar\mu_\mathrm{ip}$ / Pa s" + "\n" + f"({beyond:.1%} of samples beyond the axis, right)"
    )
    ax.set_ylabel("probability density")
    # above the panel: the interval lines cross its whole height, a legend inside lay on one of them
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), fontsize=6.5, borderaxespad=0.2)


def _wald(ds: xr.Dataset) -> tuple[float, float]:
    """The covariance × t interval of log10 µ̄_ip."""
    return _v(ds, "log10_mu_ip_wald_low"), _v(ds, "log10_mu_ip_wald_high")


def _solved_points(ax, ds: xr.Dataset, E_range, xi_range) -> None:
    """Panel C's E at ξ_slice and ξ at E_slice with their first-order intervals (censored ends at the grid edge)."""
    (e_lo, e_hi), (x_lo, x_hi) = E_range, xi_range
    xi_s, E_s = math.log10(float(ds.attrs.get("xi_slice", 1e-2))), math.log10(float(ds.attrs.get("E_slice", 1e5)))
    E_at = _v(ds, "nominal_log10_E_at_xi")
    E_int = [_clip(v, e_lo, e_hi) for v in _bounds(ds, "first_log10_E_at_xi_interval")]
    xi_at = _v(ds, "nominal_log10_xi_at_E")
    xi_int = [_clip(v, x_lo, x_hi) for v in _bounds(ds, "first_log10_xi_at_E_interval")]
    ax.errorbar(
        [E_at],
        [xi_s],
        xerr=[[E_at - E_int[0]], [E_int[1] - E_at]],
        fmt="o",
        color="white",
        mec="black",
        ecolor="black",
        capsize=3,
        ms=5,
        label=rf"$E$ at $\xi$ = $10^{{{xi_s:.0f}}}$ s",
    )
    ax.errorbar(
        [E_s],
        [xi_at],
        yerr=[[xi_at - xi_int[0]], [xi_int[1] - xi_at]],
        fmt="s",
        color="white",
        mec="black",
        ecolor="black",
        capsize=3,
        ms=5,
        label=rf"$\xi$ at $E$ = $10^{{{E_s:.0f}}}$ Pa",
    )


def _panel_material_plane(ax, ds: xr.Dataset, pct: str):
    """Panel C: the E–ξ plane (Fig 6.3's) with the zero-error points, the constant-η band (first order and
    resimulated), E at ξ and ξ at E with their intervals, and the thesis's two points."""
    log_E, log_xi = np.log10(ds["E"].values), np.log10(ds["xi"].values)
    e_lo, e_hi, x_lo, x_hi = log_E.min(), log_E.max(), log_xi.min(), log_xi.max()
    grid_E = np.linspace(e_lo, e_hi, 50)
    eta = _v(ds, "nominal_log10_eta")
    band = _bounds(ds, "first_log10_eta_interval")
    ax.fill_between(
        grid_E,
        _clip(band[0], -50, 50) - grid_E,
        _clip(band[1], -50, 50) - grid_E,
        color=BAND_COLOUR,
        alpha=0.2,
        lw=0,
        label=rf"constant $\eta$, {pct} (first order)",
    )
    if ds.sizes["resample"] > 1:
        rband = _bounds(ds, "resim_log10_eta_interval")
        ax.fill_between(
            grid_E,
            _clip(rband[0], -50, 50) - grid_E,
            _clip(rband[1], -50, 50) - grid_E,
            facecolor="none",
            edgecolor="0.35",
            hatch="////",
            lw=0.0,
            label=rf"{pct}, resimulated ({ds.sizes['resample'] - 1} gaits)",
        )
    ax.plot(grid_E, eta - grid_E, color=BAND_COLOUR, ls="--", lw=1.3, label=rf"$\log_{{10}}\eta$ = {eta:.2f}")
    ax.plot(
        ds["line_log10_E"].values,
        ds["line_log10_xi"].values,
        ls="",
        marker="o",
        ms=3,
        color="black",
        label="zero-error points (S8)",
    )
    _solved_points(ax, ds, (e_lo, e_hi), (x_lo, x_hi))
    ax.plot(
        *zip(*_THESIS_POINTS),
        ls="",
        marker="*",
        ms=10,
        color=BAND_COLOUR,
        mec="black",
        mew=0.5,
        label="thesis (Fig 6.3)",
    )
    if _open_upper(ds):
        # an infinite end (a censored crossing: µ_ip of the sample lies beyond the simulated µ range) is drawn
        # to the axis edge; said so, or the band and the bars read as ending there
        ax.plot([], [], ls="", label="no upper bound: beyond\nthe simulated µ range")
    ax.set_xlim(e_lo, e_hi)
    ax.set_ylim(x_lo, x_hi)
    ax.set_xlabel(r"$\log_{10}\,E$ / Pa")
    ax.set_ylabel(r"$\log_{10}\,\xi$ / s")
    # a corner clear of the lines and markers, else below the panel as D's (placed in the final layout:
    # the returned function)
    return lambda: style.place_clear(
        ax,
        lambda loc: ax.legend(loc=loc, fontsize=5.8, frameon=True, framealpha=0.85),
        outside=lambda: ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.27), ncols=2, fontsize=5.8),
    )


#: the first-order intervals drawn on panel C
_PLANE_INTERVALS = ("first_log10_eta_interval", "first_log10_E_at_xi_interval", "first_log10_xi_at_E_interval")


def _open_upper(ds: xr.Dataset) -> bool:
    """Whether an interval of panel C has no upper end (+inf: censored beyond the simulated µ range)."""
    return any(math.isinf(_bounds(ds, name)[1]) and _bounds(ds, name)[1] > 0 for name in _PLANE_INTERVALS)


def _panel_regime(ax, ds: xr.Dataset) -> None:
    """Panel D: the (a_c, b_c) samples of the main case (Eq. 3.57) and every case's nominal point with its
    P(regime I) on the S6 regime map."""
    maps.filled_map(ax, ds["U_rel"], levels=np.linspace(0, 1, 11), cbar_label=r"$U^*/U^*_\mathrm{max}$")
    maps.draw_lines(ax, ds)
    cases = [str(c) for c in ds["regime_case"].values]
    main = cases.index("inferred") if "inferred" in cases else 0
    a_s, b_s = ds["a_c_samples"].values[main], ds["b_c_samples"].values[main]
    ok = np.isfinite(a_s) & np.isfinite(b_s) & (a_s > 0) & (b_s > 0)
    idx = np.flatnonzero(ok)[:_MAX_DOTS]
    ax.plot(
        np.log10(a_s[idx]),
        np.log10(b_s[idx]),
        ls="",
        marker=".",
        ms=2.0,
        color="white",
        mec="black",
        mew=0.2,
        alpha=0.6,
        label=rf"$(a_c, b_c)$ samples of the case below ({len(idx)} of {int(ok.sum())})",
    )
    # the main case first, so that the samples' legend entry sits right above the case they belong to
    for j in [main] + [k for k in range(len(cases)) if k != main]:
        case = cases[j]
        marker, label = _CASE_STYLE.get(case, ("o", case))
        p = float(ds["P_regime_I"].values[j])
        maps.mark_points(
            ax,
            float(ds["a_c"].values[j]),
            float(ds["b_c"].values[j]),
            marker=marker,
            colour="black",
            size=6,
            mfc="white",
            mew=0.9,
            label=f"{label}: P(I) = {p:.2f}",
        )
    # below the panel: the map fills it, a legend inside lay on the regime lines
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.27), fontsize=5.8)


def _sidecar(ds: xr.Dataset, level: float) -> dict:
    """The figure's sidecar numbers, read from the product as drawn."""
    cases = [str(c) for c in ds["regime_case"].values]
    return {
        "level": level,
        "samples": int(ds.sizes["sample"]),
        "resimulated": int(ds.sizes["resample"] - 1),
        "log10_mu_ip_mean": _v(ds, "log10_mu_ip_mean"),
        "log10_mu_ip_interval": list(_bounds(ds, "log10_mu_ip_interval")),
        "log10_mu_ip_interval_covariance": list(_wald(ds)),
        "log10_E_at_xi": _v(ds, "nominal_log10_E_at_xi"),
        "log10_E_at_xi_interval": _bounds(ds, "first_log10_E_at_xi_interval"),
        "log10_xi_at_E": _v(ds, "nominal_log10_xi_at_E"),
        "log10_xi_at_E_interval": _bounds(ds, "first_log10_xi_at_E_interval"),
        "log10_eta_resimulated_interval": _bounds(ds, "resim_log10_eta_interval"),
        "log10_eta": _v(ds, "nominal_log10_eta"),
        "log10_eta_interval": list(_bounds(ds, "first_log10_eta_interval")),
        "P_regime_I": {c: float(ds["P_regime_I"].values[j]) for j, c in enumerate(cases)},
        "resim_cpu_s": float(ds.attrs.get("resim_cpu_s", math.nan)),
        "resim_runs": int(ds.attrs.get("resim_runs", 0)),
    }


def ext6_uncertainty(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fits with bands (A), log10 µ̄_ip (B), the E–ξ plane (C), (a_c, b_c) on the regime map (D)."""
    ds = inputs["uncertainty"]
    level = float(ds.attrs.get("level", 0.95))
    pct = f"{level:.0%}"
    fig, axes = style.figure(2, 2, width="double", height=5.6)
    place_a = _panel_fits(axes[0], ds, pct)
    _panel_mu_ip(axes[1], ds)
    place_c = _panel_material_plane(axes[2], ds, pct)
    _panel_regime(axes[3], ds)
    style.label_panels(axes)
    # A's and C's legends in the final layout (B's and D's, outside their panels, move it); A's first, it
    # may go above its panel
    place_a()
    place_c()
    return FigureResult(fig, _sidecar(ds, level), n_failed=int(ds.attrs.get("resim_failed", 0)))
