"""Fig 6.3: the material inference, D_I/D(µ), µ_ip, the log-error map and the constant-η line."""

from __future__ import annotations

from typing import Mapping

import numpy as np
import xarray as xr
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ...analysis.expectations.chapter6 import PAIRS_SLOPE
from .. import FigureResult, maps, style
from .common import BAND_COLOUR, colourbar, json_value, log_mu_axis, mu_ip_line

__all__ = ["fig6_3"]


# ============================================================================ Fig 6.3

#: the zero-error points of Fig 6.3E: white dots with a grey edge, so that the legend's copy shows on white
ZERO_ERROR_MARKER = {"ls": "", "marker": "o", "ms": 3.0, "mfc": "white", "mec": "0.35", "mew": 0.5, "color": "0.35"}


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
    mu_ip_bar = 10 ** json_value(ds, "log10_mu_ip_bar")
    placements = _share_panels(fig, axes, ds, mu, mu_ip_bar)
    placements += _mu_ip_panels(axes, ds, mu_ip_bar)
    handle = _log_error_map_panel(axes[4], ds)
    _example_panel(axes[5], ds, mu, mu_ip_bar)
    for place in placements:
        place()
    return FigureResult(fig, _inference_info(ds), n_failed=int(ds.attrs.get("n_failed", 0)) + handle.n_failed)


def _share_panels(fig, axes, ds, mu, mu_ip_bar) -> list:
    """Fig 6.3A, B: D_I/D against µ per E (at the ξ slice) and per ξ (at the E slice), with µ_ip and µ̄_ip.
    Returns the placements of their labels, made last in the final layout."""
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
        mu_ip_line(ax, mu_ip_bar)
        log_mu_axis(ax)
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel(r"$D_I/D$")
        colourbar(fig, ax, np.log10(values), rf"$\log_{{10}}\,{symbol}$ / {units}")
    # the slices as titles (a text box inside, with the legend, needed room above D_I/D = 1); legends and
    # labels inside the panels are placed last, in the final layout (panel E's legend above it moves the
    # panels), where they cover no curve
    axes[0].set_title(rf"$\xi = {_power(json_value(ds, 'xi_slice'))}$ s", fontsize=8)
    axes[1].set_title(rf"$E = {_power(json_value(ds, 'E_slice'))}$ Pa", fontsize=8)
    return [lambda: style.place_clear(axes[0], lambda loc: axes[0].legend(loc=loc, fontsize=7), make_room=True)]


def _mu_ip_panels(axes, ds, mu_ip_bar) -> list:
    """Fig 6.3C, D: E and ξ against µ_ip with the fitted value of each.  Returns the placements of the
    values' labels, made last in the final layout."""
    placements = []
    for ax, log_ip, dim, label, symbol, units, fitted in (
        (axes[2], ds["log10_mu_ip_at_xi"], "E", r"$E$ / Pa", "E", "Pa", 10 ** json_value(ds, "log10_E_at_xi")),
        (axes[3], ds["log10_mu_ip_at_E"], "xi", r"$\xi$ / s", r"\xi", "s", 10 ** json_value(ds, "log10_xi_at_E")),
    ):
        ax.plot(10**log_ip.values, ds[dim].values, "k-", marker="o", ms=3)
        mu_ip_line(ax, mu_ip_bar, label=None)
        fit_line = ax.axhline(
            fitted, color=BAND_COLOUR, ls=":", lw=1.2, label=rf"${symbol} = {_power(fitted)}$ {units}"
        )
        ax.set_yscale("log")
        log_mu_axis(ax, r"$\mu_\mathrm{ip}$ / Pa s")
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
    return placements


def _log_error_map_panel(ax, ds):
    """Fig 6.3E: the log-error map over (E, ξ) with the constant-η line, the free fit, the crossings and
    the example of F; its legend above the map."""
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
        json_value(ds, "log10_eta") - log_E,
        color=BAND_COLOUR,
        ls="--",
        lw=1.4,
        label=rf"$\eta = {_power(json_value(ds, 'eta'))}$ Pa s",
    )
    ax.plot(
        log_E,
        json_value(ds, "intercept") + json_value(ds, "slope") * log_E,
        color="white",
        ls=":",
        lw=1.2,
        # the thesis calls the manifold's slope −1 while its own two points give −0.71 (docs/CHOICES.md, E44,
        # sets the two readings side by side)
        label=f"free fit, slope {json_value(ds, 'slope'):.2f}\n(thesis −1; its points {PAIRS_SLOPE:.2f}: E44)",
    )
    # the per-E zero crossings the free fit is fitted to, white on the map with a grey edge (seen in the legend)
    ax.plot(ds["line_log10_E"].values, ds["line_log10_xi"].values, label=_zero_error_label(ds), **ZERO_ERROR_MARKER)
    ax.plot(
        np.log10(json_value(ds, "example_E")),
        np.log10(json_value(ds, "example_xi")),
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
        labels.append(rf"no $\mu_\mathrm{{ip}}$ in the simulated $\mu$ range ({n_open} bodies)")
    # below the figure, named for its panel: above the one-inch-wide panel, a legend wider than it widened its
    # column and pushed the colour bars of B and E off their panels
    ax.figure.legend(
        handles,
        labels,
        loc="outside lower center",
        ncols=2,
        fontsize=6,
        handlelength=1.8,
        title="panel E",
        title_fontsize=6,
        alignment="left",
    )
    return handle


def _zero_error_label(ds) -> str:
    """The legend entry of E's zero-error points, named as in ext6 with the sweep the product was computed
    from (its ``inputs`` attribute: "S8=S8.nc, fits=…"; no sweep named if it has none)."""
    names = [part.split("=")[0].strip() for part in str(ds.attrs.get("inputs", "")).split(",")]
    sweeps = [name for name in names if name[:1] == "S" and name[1:].isdigit()]
    return "zero-error points" + (f" ({sweeps[0]})" if sweeps else "") + ", the free fit's data"


def _example_panel(ax, ds, mu, mu_ip_bar) -> None:
    """Fig 6.3F: D_I/D against µ of the example body, its µ_ip and µ̄_ip."""
    ax.plot(mu, ds["example_share"].values, "k-", marker="o", ms=3)
    ax.plot([10 ** json_value(ds, "example_log10_mu_ip")], [0.5], ls="", marker="o", color="black", ms=5)
    mu_ip_line(ax, mu_ip_bar, label=None)
    log_mu_axis(ax)
    ax.set_ylabel(r"$D_I/D$")
    ax.text(
        0.03,
        0.05,
        rf"$E = {_power(json_value(ds, 'example_E'))}$ Pa"
        + "\n"
        + rf"$\xi = {_power(json_value(ds, 'example_xi'))}$ s",
        transform=ax.transAxes,
        fontsize=7.5,
        va="bottom",
    )


def _inference_info(ds) -> dict:
    """Fig 6.3's sidecar: the inferred E, ξ, η and their fits, µ̄_ip and how it was found."""
    info = {
        key: json_value(ds, key)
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
    return info
