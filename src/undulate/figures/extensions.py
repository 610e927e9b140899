"""Figures beyond the thesis for Chapter 6: ``ext6_uncertainty`` (the error bars of the C. elegans conclusions).

Draws the product of :func:`undulate.analysis.uncertainty.uncertainty` (input ``uncertainty``) and
computes nothing itself.  Panels: (A) the Fang-Yen data with the Eq. 6.1 fits and their pointwise
bands, (B) the distribution of log10 µ̄_ip, (C) the E–ξ plane with the zero-error manifold, the band of
the constant-η line (first order over all samples; first order and resimulated on the resimulated
samples) and the thesis's two points, (D) the (a_c, b_c) samples on the S6 regime map, with a zoom on
them.  The title asks how sure the Chapter 6 inferences are and answers with the product's intervals of
µ̄_ip, E and η (both first order over all samples, then both methods on the resimulated ones) and its
P(regime I).  Colours as Fig 6.1 (f green, λ blue,
A red); every series also differs in marker or line style, so the figure reads in grey.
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
#: the thesis's two points of its §6.2 text: (log10 E [Pa], log10 ξ [s]); E at ξ = 10^-2 s and ξ at
#: E = 10^5 Pa, the two of panel C's solved points
_THESIS_POINTS = ((5.42, -2.0), (5.0, -1.7))
_THESIS_LABEL = (
    "thesis, §6.2 text:\n"
    + r"$E = 10^{5.42}$ Pa at $\xi = 10^{-2}$ s,"
    + "\n"
    + r"$\xi = 10^{-1.7}$ s at $E = 10^5$ Pa"
)
#: panel C: our solved points open and larger, the thesis's stars smaller and on top (they coincide
#: with or lie next to them: a filled marker hid the star)
_SOLVED_MARKER = {"ms": 8, "mfc": "none", "mec": "black", "mew": 1.0}
_THESIS_MARKER = {"marker": "*", "ms": 7.5, "mec": "black", "mew": 0.5, "zorder": 10}
#: panel D's markers: open (overlapping ones show through each other) and the samples small and faint
_CASE_MARKER = {"size": 5.0, "mfc": "none", "mew": 0.8}
_SAMPLE_MARKER = {"marker": ".", "ms": 2.0, "color": "white", "mec": "black", "mew": 0.2, "alpha": 0.5}
#: panel D's zoom on the samples (their cloud spans a few tenths of a decade: on the whole map it lay
#: under the case markers): its sizes in the panel (axes fraction; the smaller where the larger finds no
#: free place) and the places tried for its lower left corner, bottom row first, each from the left (the
#: first that covers the fewest lines and markers is used); the zoomed window holds this central share of
#: the drawn samples, padded by a tenth of its span on each side and by :data:`_ZOOM_HEADROOM` of it above
#: (room for the inset's name)
_ZOOM_SIZES = ((0.3, 0.27), (0.24, 0.22))
_ZOOM_CORNERS = tuple((x / 50, y / 50) for y in range(1, 40, 2) for x in range(1, 40, 2))
_ZOOM_SHARE = 0.99
#: points of margin round the inset that count as covered (a line passing at its corner touched it, and
#: the final layout moves the markers, of fixed size, against the panel fraction)
_ZOOM_MARGIN = 6.0
_ZOOM_HEADROOM = 0.35
_ZOOM_DOT = {"marker": ".", "ms": 2.5, "color": "0.35", "mew": 0.0, "alpha": 0.3, "zorder": 2}
#: the case markers in the zoom: open, with a white halo, so that they show on the dense middle of the cloud
_ZOOM_CASE = {"ms": 6.0, "mfc": "none", "mew": 1.0, "color": "black", "zorder": 4}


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
        ecolor="black",
        capsize=3,
        **_SOLVED_MARKER,
        label=rf"$E$ at $\xi$ = $10^{{{xi_s:.0f}}}$ s, first order",
    )
    ax.errorbar(
        [E_s],
        [xi_at],
        yerr=[[xi_at - xi_int[0]], [xi_int[1] - xi_at]],
        fmt="s",
        ecolor="black",
        capsize=3,
        **_SOLVED_MARKER,
        label=rf"$\xi$ at $E$ = $10^{{{E_s:.0f}}}$ Pa, first order",
    )


def _resimulated_bands(ax, ds: xr.Dataset, grid_E: np.ndarray, pct: str) -> None:
    """Panel C's constant-η bands of the resimulated samples: resimulated (hatched) and, on the same
    samples, first order (dotted edges), so that the two methods are compared on one subsample (over all
    samples the first-order band has no upper end, over the subsample neither band has)."""
    m = ds.sizes["resample"] - 1
    rband = _bounds(ds, "resim_log10_eta_interval")
    ax.fill_between(
        grid_E,
        _clip(rband[0], -50, 50) - grid_E,
        _clip(rband[1], -50, 50) - grid_E,
        facecolor="none",
        edgecolor="0.35",
        hatch="////",
        lw=0.0,
        label=rf"$\eta$ {pct}, resimulated, {m}",
    )
    lo, hi = (_clip(v, -50, 50) for v in _bounds(ds, "paired_first_log10_eta_interval"))
    kw = {"color": "black", "ls": ":", "lw": 1.0}
    ax.plot(grid_E, lo - grid_E, label=rf"$\eta$ {pct}, first order, same {m}", **kw)
    ax.plot(grid_E, hi - grid_E, **kw)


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
        label=rf"$\eta$ {pct}, first order, all {ds.sizes['sample']}",
    )
    if ds.sizes["resample"] > 1:
        _resimulated_bands(ax, ds, grid_E, pct)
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
    ax.plot(*zip(*_THESIS_POINTS), ls="", color=BAND_COLOUR, label=_THESIS_LABEL, **_THESIS_MARKER)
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


def _panel_regime(ax, ds: xr.Dataset) -> dict:
    """Panel D: the (a_c, b_c) samples of the main case (Eq. 3.57) and every case's nominal point with its
    P(regime I) on the S6 regime map.  Returns the samples' counts (:func:`_sample_counts`)."""
    maps.filled_map(ax, ds["U_rel"], levels=np.linspace(0, 1, 11), cbar_label=r"$U^*/U^*_\mathrm{max}$")
    maps.draw_lines(ax, ds)
    cases = [str(c) for c in ds["regime_case"].values]
    main = cases.index("inferred") if "inferred" in cases else 0
    a_s, b_s = ds["a_c_samples"].values[main], ds["b_c_samples"].values[main]
    samples = _sample_counts(ds, main)
    idx = samples.pop("drawn_index")
    ax.plot(np.log10(a_s[idx]), np.log10(b_s[idx]), ls="", label=_samples_label(samples, cases[main]), **_SAMPLE_MARKER)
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
            label=f"{label}: P(I) = {p:.2f}",
            **_CASE_MARKER,
        )
    _zoom_on_samples(ax, ds, cases, main, idx)
    off = _off_map_text(samples)
    if off:
        ax.plot([], [], ls="", label=off)
    # below the panel: the map fills it, a legend inside lay on the regime lines
    legend = ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.27), fontsize=5.8)
    legend.legend_handles[0].set_markersize(4.0)  # the samples' dot, legible in the key
    return samples


def _zoom_window(ds: xr.Dataset, main: int, idx: np.ndarray) -> tuple[float, float, float, float]:
    """Panel D's zoomed window (log10 a0, a1, b0, b1): the central :data:`_ZOOM_SHARE` of the drawn
    samples and the main case's point, padded, within the map."""
    a = np.log10(ds["a_c_samples"].values[main][idx])
    b = np.log10(ds["b_c_samples"].values[main][idx])
    q = [50 * (1 - _ZOOM_SHARE), 50 * (1 + _ZOOM_SHARE)]
    a_c, b_c = math.log10(float(ds["a_c"].values[main])), math.log10(float(ds["b_c"].values[main]))
    (a0, a1), (b0, b1) = np.percentile(a, q), np.percentile(b, q)
    a0, a1, b0, b1 = min(a0, a_c), max(a1, a_c), min(b0, b_c), max(b1, b_c)
    pa, pb = 0.1 * max(a1 - a0, 1e-3), 0.1 * max(b1 - b0, 1e-3)
    lo_a, hi_a = math.log10(float(ds["a"].min())), math.log10(float(ds["a"].max()))
    lo_b, hi_b = math.log10(float(ds["b"].min())), math.log10(float(ds["b"].max()))
    return max(a0 - pa, lo_a), min(a1 + pa, hi_a), max(b0 - pb, lo_b), min(b1 + pb + _ZOOM_HEADROOM * (b1 - b0), hi_b)


def _zoom_place(ax, draw) -> tuple[float, float, float, float]:
    """Panel D's inset place (axes fraction x0, y0, width, height): the first of :data:`_ZOOM_SIZES` ×
    :data:`_ZOOM_CORNERS` whose box with its tick labels (measured on a probe inset), grown by
    :data:`_ZOOM_MARGIN`, covers the fewest lines and markers of the panel and stays inside it."""
    from matplotlib.transforms import Bbox

    style.lay_out(ax.figure)
    points, frame = style.data_points(ax), ax.get_window_extent()
    probe = draw((0.0, 0.0, *_ZOOM_SIZES[0]))
    tight, own = probe.get_tightbbox(ax.figure.canvas.get_renderer()), probe.get_window_extent()
    probe.remove()
    left, bottom, right, top = own.x0 - tight.x0, own.y0 - tight.y0, tight.x1 - own.x1, tight.y1 - own.y1
    pad = _ZOOM_MARGIN * ax.figure.dpi / 72.0
    best = None
    for w, h in _ZOOM_SIZES:
        for x, y in _ZOOM_CORNERS:
            x0, y0 = frame.x0 + x * frame.width, frame.y0 + y * frame.height
            box = Bbox.from_extents(x0 - left, y0 - bottom, x0 + w * frame.width + right, y0 + h * frame.height + top)
            if box.x0 - pad < frame.x0 or box.y0 - pad < frame.y0 or box.x1 + pad > frame.x1 or box.y1 + pad > frame.y1:
                continue
            n = style.n_covered(box, points, pad=pad)
            if best is None or n < best[0]:
                best = (n, (x, y, w, h))
            if n == 0:
                return best[1]
    return best[1] if best else (0.5, 0.05, *_ZOOM_SIZES[-1])


def _zoom_on_samples(ax, ds: xr.Dataset, cases: list[str], main: int, idx: np.ndarray) -> None:
    """Panel D's inset: the drawn samples and the case markers in a window around the samples (a box on
    the map marks it), where it covers the fewest lines and markers of the panel (:func:`_zoom_place`)."""
    from matplotlib.patches import Rectangle
    from matplotlib.ticker import MaxNLocator

    if len(idx) < 2:
        return
    a0, a1, b0, b1 = _zoom_window(ds, main, idx)

    def draw(place):
        inset = ax.inset_axes(place)
        inset.set_in_layout(False)  # inside the panel: the layout leaves it out
        inset.set_xlim(a0, a1)
        inset.set_ylim(b0, b1)
        inset.tick_params(labelsize=5, length=2, pad=1)
        for axis in (inset.xaxis, inset.yaxis):  # few and short tick labels: the inset is small
            axis.set_major_locator(MaxNLocator(3, steps=[1, 2, 5, 10]))
        return inset

    inset = draw(_zoom_place(ax, draw))
    a_s, b_s = ds["a_c_samples"].values[main][idx], ds["b_c_samples"].values[main][idx]
    inset.plot(np.log10(a_s), np.log10(b_s), ls="", **_ZOOM_DOT)
    for j, case in enumerate(cases):
        a_c, b_c = math.log10(float(ds["a_c"].values[j])), math.log10(float(ds["b_c"].values[j]))
        marker = _CASE_STYLE.get(case, ("o", case))[0]
        inset.plot([a_c], [b_c], marker=marker, ls="", path_effects=maps.halo(), **_ZOOM_CASE)
    inset.set_facecolor("white")
    # named inside the inset (a title above it, a decoration outside the panel, collapsed the layout)
    inset.text(0.03, 0.95, "zoom on the box", transform=inset.transAxes, fontsize=5.5, va="top")
    ax.add_patch(Rectangle((a0, b0), a1 - a0, b1 - b0, fill=False, ec="black", lw=0.7, zorder=7))


def _legends_below_xlabels(fig, axes, gap: float = 3.0) -> None:
    """Hang the legends placed under panels (anchored below the frame) ``gap`` points under their x
    label, at a fixed distance in points from the frame (tick labels and x label do not scale with the
    panel): an anchor in axes fraction moved with the panel's height, and the taller title put the
    legends on the labels."""
    from matplotlib.transforms import ScaledTranslation

    hung = [ax for ax in axes if ax.get_legend() is not None and _anchor_y(ax.get_legend()) < 0]
    style.lay_out(fig)
    for ax in hung:
        label, frame = ax.xaxis.label.get_window_extent(), ax.get_window_extent()
        down = (frame.y0 - label.y0) * 72.0 / fig.dpi + gap
        below = ax.transAxes + ScaledTranslation(0.0, -down / 72.0, fig.dpi_scale_trans)
        ax.get_legend().set_bbox_to_anchor((0.0, 0.0), transform=below)


def _anchor_y(legend) -> float:
    """A legend's anchor height in its axes' fraction (1 when it is anchored by its ``loc`` alone)."""
    box = legend.get_bbox_to_anchor()
    ax = legend.axes
    return float(ax.transAxes.inverted().transform((box.x0, box.y0))[1])


def _sample_counts(ds: xr.Dataset, main: int) -> dict:
    """Panel D's samples of the main case: how many bootstrap refits, how many land on the S6 map (those
    P(I) counts), which of them are drawn (the first :data:`_MAX_DOTS`), and the off-map ones by the
    edge of the map's grid they lie beyond."""
    a_s, b_s = ds["a_c_samples"].values[main], ds["b_c_samples"].values[main]
    on = np.isfinite(ds["U_rel_samples"].values[main])
    a_lo, a_hi = float(ds["a"].min()), float(ds["a"].max())
    b_lo, b_hi = float(ds["b"].min()), float(ds["b"].max())
    off = ~on
    beyond = {
        "a_below": int((off & (a_s < a_lo)).sum()),
        "a_above": int((off & (a_s > a_hi)).sum()),
        "b_below": int((off & (a_s >= a_lo) & (a_s <= a_hi) & (b_s < b_lo)).sum()),
        "b_above": int((off & (a_s >= a_lo) & (a_s <= a_hi) & (b_s > b_hi)).sum()),
    }
    beyond["other"] = int(off.sum()) - sum(beyond.values())
    return {
        "samples": int(on.size),
        "on_map": int(on.sum()),
        "drawn": int(min(on.sum(), _MAX_DOTS)),
        "off_map": beyond,
        "grid": {"a": [a_lo, a_hi], "b": [b_lo, b_hi]},
        "drawn_index": np.flatnonzero(on)[:_MAX_DOTS],
    }


def _decade(value: float) -> str:
    return rf"$10^{{{math.log10(value):g}}}$"


def _off_map_text(samples: Mapping) -> str:
    """Panel D's legend line on the samples off the map, by the grid edge they lie beyond (the map's
    edges are the S6 grid's: the cloud ends there, it is not cut by the axis); empty if none."""
    (a_lo, a_hi), (b_lo, b_hi) = samples["grid"]["a"], samples["grid"]["b"]
    where = {
        "a_below": rf"$a_c$ < {_decade(a_lo)}",
        "a_above": rf"$a_c$ > {_decade(a_hi)}",
        "b_below": rf"$b_c$ < {_decade(b_lo)}",
        "b_above": rf"$b_c$ > {_decade(b_hi)}",
        "other": "no value",
    }
    off = [f"{n} with {where[k]}" for k, n in samples["off_map"].items() if n]
    if not off:
        return ""
    return "off the map (its edges are the S6 grid's; not in P):\n" + ", ".join(off)


def _samples_label(samples: Mapping, case: str) -> str:
    """Panel D's legend entry of the samples: whose they are and how many of those on the map are drawn."""
    name = _CASE_STYLE.get(case, ("o", case))[1].split(",")[0]
    text = (
        rf"$(a_c, b_c)$ of the {name} case, one per bootstrap" + "\n"
        f"refit: {samples['drawn']} of the {samples['on_map']} (of {samples['samples']}) on the map drawn"
    )
    return text


#: the figure's question, the first line of its title (``n``: the bootstrap samples)
QUESTION = "How sure are the Chapter 6 inferences, given the uncertainty of the Fang-Yen fits ({n} bootstrap refits)?"


def _interval(lo: float, hi: float) -> str:
    """'[5.31, 5.60]' or '[5.31, ∞)' (an open end: no bound within the simulated range)."""
    right = "∞)" if math.isinf(hi) and hi > 0 else f"{hi:.2f}]"
    left = "(−∞" if math.isinf(lo) and lo < 0 else f"[{lo:.2f}"
    return f"{left}, {right}"


def _answer(ds: xr.Dataset, pct: str) -> str:
    """The title's answer, from the product: µ̄_ip and the regime's P(I) over the cases; E at ξ_slice and η
    by one method, first order over all samples; then, where there are resimulations, both methods on the
    resimulated samples and why an end open over all samples is closed there (:func:`_check_lines`).
    (E and η quoted by different methods, η resimulated and E first order, read as if resimulation closed
    η's open end: the subsample closes it, at first order too.)"""
    xi_s = math.log10(float(ds.attrs.get("xi_slice", 1e-2)))
    p = ds["P_regime_I"].values
    if np.nanmin(p) >= 0.995:
        regime = f"regime I in all {len(p)} cases (P(I) = 1.00)"
    else:
        regime = f"P(regime I) = {np.nanmin(p):.2f}–{np.nanmax(p):.2f} over the {len(p)} cases"
    check = _check_lines(ds)
    material = (
        r"$E$ and $\eta$ first order through the S8 map: "
        + rf"$E$/Pa {_v(ds, 'nominal_log10_E_at_xi'):.2f} {_interval(*_bounds(ds, 'first_log10_E_at_xi_interval'))} "
        + rf"at $\xi = 10^{{{xi_s:g}}}$ s,  "
        + rf"$\eta$/(Pa s) {_v(ds, 'nominal_log10_eta'):.2f} {_interval(*_bounds(ds, 'first_log10_eta_interval'))}"
    )
    lines = [
        f"Answer, log10 with {pct} intervals over all {ds.sizes['sample']} samples: "
        + rf"$\bar\mu_\mathrm{{ip}}$/(Pa s) {_v(ds, 'log10_mu_ip_mean'):.2f} "
        + f"{_interval(*_bounds(ds, 'log10_mu_ip_interval'))};  {regime};",
        material,
    ]
    if _open(ds, "first"):
        lines.append(
            f"∞: {_beyond_share(ds, 'first', ds.sizes['sample'])} of the samples lie {_BEYOND}, more than the "
            f"{_tail(ds):.1%} tail of a {pct} interval."
        )
    return "\n".join(lines + check)


#: E and η, the two material numbers of the title
_MATERIAL = ("log10_E_at_xi", "log10_eta")
#: the title's name of the samples beyond the grid's high end (an interval's open end)
_BEYOND = "beyond the µ range of the S8 grid"


def _tail(ds: xr.Dataset) -> float:
    """The share of samples above an interval's upper end, (1 − level)/2."""
    return (1.0 - float(ds.attrs.get("level", 0.95))) / 2.0


def _open(ds: xr.Dataset, how: str) -> bool:
    """Whether E's or η's interval by ``how`` (first, paired_first, resim) has no upper end."""
    return any(math.isinf(_bounds(ds, f"{how}_{k}_interval")[1]) for k in _MATERIAL)


def _beyond_share(ds: xr.Dataset, how: str, n: int) -> str:
    """'2.9%–3.2%': the shares of E's and η's ``how`` samples beyond the grid's high end (+inf)."""
    shares = sorted(int(ds[f"{how}_{k}_beyond_high"]) / n for k in _MATERIAL)
    lo, hi = f"{shares[0]:.1%}", f"{shares[-1]:.1%}"
    return lo if lo == hi else f"{lo}–{hi}"


def _check_lines(ds: xr.Dataset) -> list[str]:
    """The title's check on the resimulated samples: E and η first order and resimulated on the same
    samples; where first order over all samples is open above and both are closed on the subsample, why
    (fewer of the subsample lie beyond the µ range than the interval's tail, (1 − level)/2)."""
    m = ds.sizes["resample"] - 1
    if m < 1:
        return []

    def both(how: str) -> str:
        E, eta = (_interval(*_bounds(ds, f"{how}_{k}_interval")) for k in _MATERIAL)
        return rf"$E$ {E}, $\eta$ {eta}"

    lines = [
        f"Check on the same {m} resimulated samples: first order {both('paired_first')};  resimulated {both('resim')}."
    ]
    if _open(ds, "first") and not _open(ds, "paired_first") and not _open(ds, "resim"):
        k = max(int(ds[f"{how}_{q}_beyond_high"]) for q in _MATERIAL for how in ("paired_first", "resim"))
        some = f"only {k} of the {m} ({k / m:.0%}) {'lies' if k == 1 else 'lie'}" if k else f"none of the {m} lies"
        lines.append(f"Closed there by both methods: {some} beyond that µ range, under the {_tail(ds):.1%} tail.")
    return lines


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
        "log10_E_at_xi_resimulated_interval": _bounds(ds, "resim_log10_E_at_xi_interval"),
        # first order on the resimulated samples only: the like-for-like partner of the resimulated ones
        "log10_eta_first_order_resimulated_samples_interval": _bounds(ds, "paired_first_log10_eta_interval"),
        "log10_E_at_xi_first_order_resimulated_samples_interval": _bounds(ds, "paired_first_log10_E_at_xi_interval"),
        "beyond_high": {
            f"{how}_{k}": int(ds[f"{how}_{k}_beyond_high"])
            for k in _MATERIAL
            for how in ("first", "paired_first", "resim")
        },
        "answer_method": "E and eta first order over all samples; checked by both methods on the resimulated samples",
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
    fig, axes = style.figure(2, 2, width="double", height=6.7)  # 5.6 with one answer line, 6.0 with two
    place_a = _panel_fits(axes[0], ds, pct)
    _panel_mu_ip(axes[1], ds)
    place_c = _panel_material_plane(axes[2], ds, pct)
    samples = _panel_regime(axes[3], ds)
    style.label_panels(axes)
    answer = _answer(ds, pct)
    fig.suptitle(QUESTION.format(n=int(ds.sizes["sample"])) + "\n" + answer, fontsize=7.5)
    # A's and C's legends in the final layout (B's and D's, outside their panels, move it); A's first, it
    # may go above its panel
    place_a()
    place_c()
    _legends_below_xlabels(fig, [axes[2], axes[3]])
    info = {**_sidecar(ds, level), "answer": answer, "regime_samples": samples}
    return FigureResult(fig, info, n_failed=int(ds.attrs.get("resim_failed", 0)))
