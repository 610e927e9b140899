"""Chapter 4 figures: wave kinematics over (a, b) (4.2–4.4), regimes (4.5–4.7), energetics (4.8, 4.9, Video 4.1).

Every draw function takes the named inputs of its catalogue entry
(undulate.pipeline.catalogue.chapter4) — the analysis products of undulate.analysis.products.chapter4 —
and options, and returns a :class:`~undulate.figures.FigureResult`.  Maps are drawn with
:mod:`undulate.figures.maps` in log10 a / log10 b; regime boundaries are the lines the
``regimes`` product stores (never recomputed here).  Failed grid points are marked and counted.

Options (``config["figures"][<id>]``): ``cross`` / ``star`` — the (a, b) of the example runs
(defaults (300, 0.01) for Fig 4.2's cross, (1, 0.01) / (300, 0.01) for Figs 4.3 and 4.4); ``t_range``
of Fig 4.2A ([1, 4]); ``f_max`` of the spectra (4); ``lam_max`` of Fig 4.4's λ axis (3); ``fps`` of
Video 4.1 (4).
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from ..analysis import waves
from ..analysis.costs import gradient_direction
from ..analysis.regimes import REGIMES, classify_homogeneity, classify_speed, combine_regimes, contour_segments
from . import FigureResult, maps, style

__all__ = ["fig4_2", "fig4_3", "fig4_4", "fig4_5", "fig4_6", "fig4_7", "fig4_8", "fig4_9", "video4_1"]

T_LABEL = r"$t\,/\,T$"
S_LABEL = r"$s\,/\,L_0$"
LAG_LABEL = r"$\Delta t_\mathrm{lag}\,/\,T$"
F_LABEL = r"$f\,/\,f_0$"
#: thesis colours: preferred curvature red dashed, body curvature blue, examples green
KAPPA0_STYLE = {"color": "#d62728", "ls": "--", "lw": 1.2}
KAPPA_STYLE = {"color": "#1f4e9c", "ls": "-", "lw": 1.3}
EXAMPLE_COLOUR = "#2ca02c"
OPTIMUM_COLOUR = "#d62728"
#: Fig 4.9E: U/Umax red, a_opt yellow (dark goldenrod, visible in grey), MET green
SCAN_COLOURS = {"U": "#d62728", "a": "#b8860b", "MET": "#1a7f37"}
DEFAULT_CROSS = (1.0, 0.01)
DEFAULT_STAR = (300.0, 0.01)
#: the map labels of the (a, b) fields
MAP_LABELS = {
    "phase_lag_mean": r"$\bar\varphi$ / rad",
    "A_rel": r"$\bar A\,/\,A_0$",
    "lam_rel": r"$\bar\lambda\,/\,\lambda_0$",
    "lam_spread": r"$\sigma_\lambda\,/\,\bar\lambda$",
    "U_rel": r"$U\,/\,U_\mathrm{max}$",
    "sigma_A_rel": r"$\sigma_A\,/\,\bar A$",
}
COT_LABEL = r"$\log_{10}\,\mathrm{COT}/\mathrm{COT}_\mathrm{min}$"
#: Figs 4.9A/B normalise by the map's minimum, 4.9C/D (bmr_scan line_normalisation) by the b-line's
COT_MAP_LABEL = r"$\log_{10}\,\mathrm{COT}/\mathrm{COT}_\mathrm{min,map}$"
COT_LINE_LABELS = {
    "line": r"COT / COT$_\mathrm{min,line}$",
    "map": r"COT / COT$_\mathrm{min,map}$",
    "global": r"COT / COT$_\mathrm{min,map}$",
}
#: the thesis's reading of Video 4.1 (§4.3): the MET at the optimum falls by three decades
THESIS_MET_DECADES = 3.0


# ------------------------------------------------------------------------------------------------
# helpers


def _canvas(mosaic, width: float, height: float, labels: Sequence[str] | None = None, **kw):
    """A styled constrained-layout figure from a subplot mosaic, with bold panel letters."""
    return _stacked_canvas([(mosaic, kw)], width, height, labels=labels)


def _stacked_canvas(
    parts: Sequence[tuple[list, dict]],
    width: float,
    height: float,
    height_ratios: Sequence[float] | None = None,
    labels: Sequence[str] | None = None,
):
    """Mosaics stacked in sub-figures (each with its own column layout), with bold panel letters.

    ``parts`` is a list of ``(mosaic, subplot_mosaic keywords)``; panels named ``"."`` are empty.
    Sub-figures keep, e.g., a wide panel with several y axes from widening the maps above it.
    """
    style.apply()
    fig = plt.figure(figsize=(width, height), layout="constrained")
    rows = fig.subfigures(len(parts), 1, height_ratios=height_ratios) if len(parts) > 1 else [fig]
    axes: dict = {}
    for sub, (mosaic, kw) in zip(np.atleast_1d(rows), parts):
        axes.update(sub.subplot_mosaic(mosaic, **kw))
    names = labels if labels is not None else sorted(k for k in axes if len(k) == 1)
    style.label_panels([axes[k] for k in names], list(names))
    return fig, axes


def _example_index(ex: xr.Dataset, a: float, b: float) -> int:
    """The example run at (a, b) (within 0.05 decades), else ValueError naming the runs there are."""
    d = np.hypot(np.log10(ex["a"].values / a), np.log10(ex["b"].values / b))
    i = int(np.argmin(d))
    if d[i] > 0.05:
        runs = ", ".join(f"({x:g}, {y:g})" for x, y in zip(ex["a"].values, ex["b"].values))
        raise ValueError(f"no example run at (a, b) = ({a:g}, {b:g}); the example sweep has {runs}")
    return i


def _point_option(options: Mapping, key: str, default: tuple[float, float]) -> tuple[float, float]:
    value = options.get(key, default)
    return float(value[0]), float(value[1])


def _map(ax, reg: xr.Dataset, name: str, *, label: str | None = None, **kw) -> maps.MapHandle:
    return maps.filled_map(
        ax, reg[name], cbar_label=label or MAP_LABELS.get(name, name), failed=reg.get("failed"), **kw
    )


#: regime cells are drawn on a grid this many times finer than the sweep's (see _regime_cells)
REGIME_REFINE = 8


def refined_regimes(reg: xr.Dataset, name: str = "regime_combined", factor: int = REGIME_REFINE) -> xr.DataArray:
    """The regime codes ``name`` ("regime" or "regime_combined") on a grid ``factor`` times finer, classified
    with the analysis's thresholds from U/Umax (and σA/Ā) interpolated bilinearly in plotting coordinates.

    The boundary lines drawn over a regime map are contours of these fields with linear interpolation
    along the cell edges; cells of the sweep's own grid end half a grid step from the points instead, so
    their staircase poked past the lines (Fig 4.7A).  On the finer grid the cells end within 1/``factor``
    of a step from the lines.  At the sweep's points the codes are unchanged; next to a failed point
    (no interpolation) the nearest point's code is kept."""
    from scipy.interpolate import RegularGridInterpolator

    x, y = reg.attrs.get("x", "a"), reg.attrs.get("y", "b")
    log_x, log_y = reg.attrs.get("x_transform") == "log10", reg.attrs.get("y_transform") == "log10"
    codes = reg[name].transpose(x, y)
    xs, ys = maps.plot_coordinate(codes[x].values, log_x), maps.plot_coordinate(codes[y].values, log_y)
    fx = np.linspace(xs[0], xs[-1], factor * (len(xs) - 1) + 1)
    fy = np.linspace(ys[0], ys[-1], factor * (len(ys) - 1) + 1)
    mesh = np.stack(np.meshgrid(fx, fy, indexing="ij"), axis=-1)

    def fine(field):
        values = np.asarray(reg[field].transpose(x, y).values, dtype=float)
        return RegularGridInterpolator((xs, ys), values, method="linear")(mesh)

    speed = classify_speed(fine("U_rel"), float(reg.attrs["upper"]), float(reg.attrs["lower"]))
    out = speed
    if name == "regime_combined":
        homogeneity = classify_homogeneity(fine("sigma_A_rel"), float(reg.attrs["homogeneity_threshold"]))
        out = combine_regimes(speed, homogeneity)
    nearest = RegularGridInterpolator((xs, ys), codes.values.astype(float), method="nearest")(mesh)
    out = np.where(out == 0, nearest, out).astype(np.int8)
    to_data = (lambda v: 10.0**v) if log_x else (lambda v: v)
    to_data_y = (lambda v: 10.0**v) if log_y else (lambda v: v)
    return xr.DataArray(out, dims=(x, y), coords={x: to_data(fx), y: to_data_y(fy)}, attrs=codes.attrs)


def _regime_cells(ax, reg: xr.Dataset, name: str) -> dict[str, int]:
    """The regime map ``name`` drawn on the refined grid (cells end at the boundary lines); returns the
    counts of the sweep's own points per regime."""
    return maps.categorical_map(ax, reg[name], cells=refined_regimes(reg, name))


def _regime_lines(ax, reg: xr.Dataset, homogeneous: bool = False) -> dict[str, list]:
    """Draw the stored regime boundaries; {line name: its pieces}."""
    names = ["U_upper", "U_lower"] + (["homogeneous"] if homogeneous and "homogeneous_x" in reg else [])
    return {name: maps.draw_line(ax, reg, name) for name in names}


#: which threshold attribute of the regimes product each U/Umax boundary is the contour of
BOUNDARY_THRESHOLDS = {"U_upper": "upper", "U_lower": "lower"}


def _label_regime_lines(ax, reg: xr.Dataset, lines: Mapping[str, list]) -> dict[str, str]:
    """Write each U/Umax boundary's value (the product's threshold attribute) beside its longest piece, where
    the label covers no other line; the layout must be final (one draw for all labels).  {name: text}."""
    texts = {}
    for name, key in BOUNDARY_THRESHOLDS.items():
        pieces = [ln for ln in lines.get(name, []) if len(ln.get_xdata()) > 1]
        if not pieces or key not in reg.attrs:
            continue
        longest = max(pieces, key=lambda ln: np.ptp(ln.get_xdata()) + np.ptp(ln.get_ydata()))
        text = rf"$U/U_\max = {float(reg.attrs[key]):g}$"
        style.place_beside(
            ax,
            longest,
            text,
            gap=2.0,
            draw=False,
            fontsize=6.5,
            color=maps.LINE_STYLES[name]["color"],
            bbox=dict(boxstyle="round,pad=0.12", fc="white", ec="none", alpha=0.85),
            zorder=11,
        )
        texts[name] = text
    return texts


def _no_wavelength_note(reg: xr.Dataset, name: str, s_cut: float) -> str:
    """What the white cells of a wavelength map are, and its cutoff against the thesis's (E15)."""
    field = np.asarray(reg[name].values, dtype=float)
    failed = np.asarray(reg["failed"].values, dtype=bool) if "failed" in reg else np.zeros(field.shape, bool)
    n_white = int((np.isnan(field) & ~failed).sum())
    cut = f"s_cut = {s_cut:g} (thesis {waves.S_CUT_TEXT:g})"
    if not n_white:
        return cut
    return f"white: λ̄ undefined ({n_white} points,\nwave reverses within s ≤ s_cut)\n{cut}"


def _range(da) -> list[float]:
    v = np.asarray(da, dtype=float)
    v = v[np.isfinite(v)]
    return [float(v.min()), float(v.max())] if v.size else [math.nan, math.nan]


def _spectrum(ax, ex: xr.Dataset, i: int, f_max: float):
    power = ex["power"].isel(point=i).sel(f=slice(0, f_max))
    mesh = ax.pcolormesh(
        power["f"].values, ex["s"].values, power.values, cmap=style.SEQUENTIAL_CMAP, shading="nearest", rasterized=True
    )
    cb = ax.figure.colorbar(mesh, ax=ax, pad=0.02, aspect=22)
    cb.set_label(r"power $|\hat\kappa|^2 L_0^2$")
    ax.set_xlabel(F_LABEL)
    ax.set_ylabel(S_LABEL)
    peak = float(power["f"].values[int(np.nanargmax(power.sel(s=0.5, method="nearest").values))])
    return peak


def _example_marks(ax, points: Sequence[tuple[tuple[float, float], str]]) -> None:
    for (a, b), marker in points:
        maps.mark_points(
            ax,
            a,
            b,
            marker=marker,
            colour=EXAMPLE_COLOUR,
            size=8 if marker == "x" else 10,
            mec="white" if marker == "*" else EXAMPLE_COLOUR,
            mew=0.8 if marker == "*" else 1.8,
        )


def _phase_spread_map(ax, reg: xr.Dataset) -> maps.MapHandle:
    """σφ on a log10 colour scale: it spans five decades, and its a-threshold and its decrease with b
    (§4.2) are invisible on a linear scale dominated by the largest values."""
    return _map(ax, reg, "phase_lag_std", log_values=True, label=r"$\log_{10}\,\sigma_\varphi$ / rad")


def _decade_text(value: float) -> str:
    """A grid value for a label: 10^{x.x} when it is a tenth of a decade (the grids' spacing), else 3 digits."""
    exponent = math.log10(float(value))
    if abs(exponent * 10 - round(exponent * 10)) < 1e-6 and abs(exponent) >= 2:
        return rf"10^{{{round(exponent, 1):g}}}"
    text = f"{float(value):.3g}"
    if "e" in text:  # 2e+03 → 2 × 10^{3} (math text; never matplotlib's e-notation in a label)
        mantissa, power = text.split("e")
        return rf"{mantissa} \times 10^{{{int(power)}}}"
    return text


def _failed_count(reg: xr.Dataset) -> int:
    return int(np.asarray(reg["failed"].values, dtype=bool).sum()) if "failed" in reg else 0


# ------------------------------------------------------------------------------------------------
# Figs 4.2–4.4: wave kinematics


def fig4_2(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.2: phase lag — example run (A–D) and φ̄, σφ over (a, b) (E, F)."""
    ex, reg = inputs["example_profiles"], inputs["regimes"]
    cross = _point_option(options, "cross", DEFAULT_STAR)
    i = _example_index(ex, *cross)
    t0, t1 = (float(v) for v in options.get("t_range", (1.0, 4.0)))
    fig, ax = _canvas([["A", "B"], ["C", "D"], ["E", "F"]], style.DOUBLE_COLUMN, 7.6)

    t = ex["t"].values
    window = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    ax["A"].plot(t[window], ex["kappa0_mid"].values[i, window], label=r"$\kappa_0(0.5, t)$", **KAPPA0_STYLE)
    ax["A"].plot(t[window], ex["kappa_mid"].values[i, window], label=r"$\kappa(0.5, t)$", **KAPPA_STYLE)
    ax["A"].set_xlabel(T_LABEL)
    ax["A"].set_ylabel(r"curvature $\kappa\,L_0$")
    ax["A"].set_xlim(t0, t1)
    ax["A"].legend(loc="lower right", ncols=2, bbox_to_anchor=(1.0, 1.0), borderaxespad=0.1)

    lag_max = float(ex["lag_max_mid"].values[i])
    ax["B"].plot(ex["lag"].values, ex["cc_mid"].values[i], color="black")
    ax["B"].axvline(lag_max, color="#d62728", ls="--", lw=1.1, label=rf"$\Delta t^\max_\mathrm{{lag}} = {lag_max:.3f}$")
    ax["B"].set_xlabel(LAG_LABEL)
    ax["B"].set_ylabel(r"CC at $s = 0.5$")
    ax["B"].set_ylim(-1.05, 1.05)
    # above the panel: the correlation's trough and peak fill its corners
    ax["B"].legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), borderaxespad=0.1)

    f_peak = _spectrum(ax["C"], ex, i, float(options.get("f_max", 4.0)))

    cc = ax["D"].pcolormesh(
        ex["lag"].values,
        ex["s"].values,
        ex["cc_map"].values[i],
        cmap=style.SIGNED_CMAP,
        vmin=-1,
        vmax=1,
        shading="nearest",
        rasterized=True,
    )
    fig.colorbar(cc, ax=ax["D"], pad=0.02, aspect=22).set_label(r"CC$(s, \Delta t_\mathrm{lag})$")
    ax["D"].set_xlabel(LAG_LABEL)
    ax["D"].set_ylabel(S_LABEL)
    # rows with no correlation at any lag: κ ≡ 0 there (the free ends), so CC is 0/0
    undefined = ex["s"].values[np.isnan(ex["cc_map"].values[i]).all(axis=1)]
    end_note = ""
    if undefined.size:
        kappa_end = float(np.nanmax(np.abs(ex["kappa_last"].values[i][:, np.isin(ex["s"].values, undefined)])))
        why = "κ ≡ 0 (free ends)" if kappa_end == 0 else "κ constant"
        where = ", ".join(f"{v:g}" for v in undefined)
        end_note = f"white rows s = {where}:\n{why}, CC undefined"
        ax["D"].set_title(end_note, fontsize=6.5, loc="right")
    run = rf"$a = {ex['a'].values[i]:g},\ b = {ex['b'].values[i]:g}$"
    heading = f"A–D: example run {run}, marked × in E and F"
    fig.suptitle(heading, fontsize=8)

    _map(ax["E"], reg, "phase_lag_mean")
    _phase_spread_map(ax["F"], reg)
    for key in ("E", "F"):
        _example_marks(ax[key], [(cross, "x")])
    info = {
        "example": {
            "a": float(ex["a"].values[i]),
            "b": float(ex["b"].values[i]),
            "phase_lag_mid_rad": float(ex["phase_lag_mid"].values[i]),
            "lag_max_mid": lag_max,
            "phase_lag_mean_rad": float(ex["phase_lag_mean"].values[i]),
            "phase_lag_std_rad": float(ex["phase_lag_std"].values[i]),
            "spectrum_peak_f_at_mid": f_peak,
        },
        "heading": heading,
        "cc_undefined_s": [float(v) for v in undefined],
        "cc_undefined_note": end_note,
        "phase_lag_mean_range": _range(reg["phase_lag_mean"]),
        "phase_lag_std_range": _range(reg["phase_lag_std"]),
        "f_range": _range(reg["f"]),
    }
    return FigureResult(fig, info, n_failed=_failed_count(reg))


def _amplitude_profile(ax, ex: xr.Dataset, i: int) -> dict:
    s = ex["s"].values
    A = ex["A_profile"].values[i]
    mean, std, A0 = float(ex["A_mean"].values[i]), float(ex["A_std"].values[i]), float(ex.attrs["A0"])
    body = (s >= 0.1 - 1e-9) & (s <= 0.9 + 1e-9)
    ax.fill_between(s[body], mean - std, mean + std, color="#d62728", alpha=0.25, lw=0, label=r"$\bar A \pm \sigma_A$")
    ax.plot(s, A, color="black", label=r"$A(s)$")
    ax.axhline(mean, color="black", ls="--", lw=1.0, label=r"$\bar A$")
    ax.axhline(A0, color="#1f4e9c", ls="--", lw=1.0, label=r"$A_0$")
    ax.set_xlabel(S_LABEL)
    ax.set_ylabel(r"amplitude $A\,L_0$")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.15 * max(A0, np.nanmax(A)))
    return {"A_mean": mean, "A_std": std, "A_mean_over_A0": mean / A0, "A_std_over_A_mean": std / mean}


def fig4_3(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.3: amplitude — spectra (A, C) and A(s) (B, D) of two example runs, Ā/A0 and σA maps (E, F)."""
    ex, reg = inputs["example_profiles"], inputs["regimes"]
    cross, star = _point_option(options, "cross", DEFAULT_CROSS), _point_option(options, "star", DEFAULT_STAR)
    runs = {"cross": _example_index(ex, *cross), "star": _example_index(ex, *star)}
    fig, ax = _canvas([["A", "B"], ["C", "D"], ["E", "F"]], style.DOUBLE_COLUMN, 7.6)
    f_max = float(options.get("f_max", 4.0))
    info: dict[str, Any] = {}
    for (spec_key, prof_key), (name, i) in zip((("A", "B"), ("C", "D")), runs.items()):
        peak = _spectrum(ax[spec_key], ex, i, f_max)
        info[name] = {
            "a": float(ex["a"].values[i]),
            "b": float(ex["b"].values[i]),
            "spectrum_peak_f_at_mid": peak,
            **_amplitude_profile(ax[prof_key], ex, i),
        }
        ax[spec_key].set_title(rf"$a = {ex['a'].values[i]:g},\ b = {ex['b'].values[i]:g}$", fontsize=7.5, loc="right")
    spread_label = (
        r"$\sigma_A\,/\,\bar A$" if reg.attrs.get("spread_normalisation", "mean") == "mean" else r"$\sigma_A\,/\,A_0$"
    )
    _map(ax["E"], reg, "A_rel")
    _map(ax["F"], reg, "A_spread", label=spread_label)
    for key in ("E", "F"):
        _example_marks(ax[key], [(cross, "x"), (star, "*")])
    for key in ("B", "D"):  # in the final layout, where the legend covers no line (else room above them)
        style.place_clear(
            ax[key],
            lambda loc, a=ax[key]: a.legend(loc=loc, ncols=2, fontsize=6.5, handlelength=1.4, columnspacing=0.8),
            make_room=True,
        )
    info.update(
        A_rel_range=_range(reg["A_rel"]),
        A_spread_range=_range(reg["A_spread"]),
        spread_normalisation=reg.attrs.get("spread_normalisation", "mean"),
    )
    return FigureResult(fig, info, n_failed=_failed_count(reg))


def _kymogram(ax, ex: xr.Dataset, i: int) -> None:
    kappa = ex["kappa_last"].values[i]
    vmax = float(np.nanmax(np.abs(kappa))) or 1.0
    mesh = ax.pcolormesh(
        ex["t_last"].values,
        ex["s"].values,
        kappa.T,
        cmap=style.SIGNED_CMAP,
        vmin=-vmax,
        vmax=vmax,
        shading="nearest",
        rasterized=True,
    )
    ax.figure.colorbar(mesh, ax=ax, pad=0.02, aspect=22).set_label(r"$\kappa\,L_0$")
    ax.plot(ex["zero_t"].values[i], ex["zero_s"].values[i], "k.", ms=1.6)
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel(S_LABEL)
    ax.set_title(rf"$a = {ex['a'].values[i]:g},\ b = {ex['b'].values[i]:g}$", fontsize=7.5, loc="right")


def maps_s_cut(reg: xr.Dataset) -> float:
    """The anterior cutoff of the λ̄ maps: the regimes product's ``s_cut`` when it records one, else the
    per-point kinematics' default (analysis.waves, docs/CHOICES.md E15)."""
    return float(reg.attrs.get("s_cut", reg["lam_rel"].attrs.get("s_cut", waves.S_CUT_CODE)))


def _isolines(ax_top, ax_bottom, ex: xr.Dataset, i: int, lam_max: float, s_cut: float) -> dict:
    """Aligned isolines with the spline t(s) (top) and λ(s) with λ̄ ± σλ over s ∈ [0.1, s_cut] (bottom).

    The spline is drawn only over the s-range of the isoline points (no extrapolation past the data) and
    λ(s) only over that range inside the body window; λ̄ and σλ are those of the maps' cutoff ``s_cut``, so
    the figure has one cutoff."""
    s = ex["s"].values
    on_line = ex["zero_isoline"].values[i] >= 0
    zs = ex["zero_s"].values[i][on_line]
    ax_top.plot(zs, ex["zero_t_aligned"].values[i][on_line], "k.", ms=2.0, label="aligned isolines")
    covered = (s >= np.nanmin(zs) - 1e-9) & (s <= np.nanmax(zs) + 1e-9) if zs.size else np.zeros(len(s), bool)
    ax_top.plot(
        s, np.where(covered, ex["t_fit"].values[i], np.nan), color="#d62728", ls="--", lw=1.2, label="B-spline fit"
    )
    ax_top.set_ylabel(r"$t_\mathrm{aligned}\,/\,T$")
    ax_top.tick_params(labelbottom=False)
    # λ(s) = 1/(dt/ds) only inside the body window, where the estimator is defined (docs/CHOICES.md E15):
    # towards the free ends κ → 0 and the spline's slope, not the wave, sets 1/(dt/ds)
    body = (s >= waves.BODY_WINDOW[0] - 1e-9) & (s <= waves.BODY_WINDOW[1] + 1e-9)
    lam = np.where(covered & body, ex["lam_profile"].values[i], np.nan)
    lam0 = float(ex.attrs["lam0"])
    anterior = (s >= 0.1 - 1e-9) & (s <= s_cut + 1e-9)
    if np.isfinite(ex["lam_mean"].values[i]) and np.all(np.isfinite(lam[anterior])):
        mean, std = waves.body_stats(lam, s, (waves.BODY_WINDOW[0], s_cut))
    else:
        mean, std = math.nan, math.nan
    ax_bottom.plot(s, np.where(np.abs(lam) <= lam_max, lam, np.nan), color="black", label=r"$\lambda(s)$")
    if math.isfinite(mean):
        ax_bottom.fill_between(
            s[anterior],
            mean - std,
            mean + std,
            color="#d62728",
            alpha=0.25,
            lw=0,
            label=r"$\bar\lambda \pm \sigma_\lambda$",
        )
        ax_bottom.plot(
            s[anterior], np.full(anterior.sum(), mean), color="black", ls="--", lw=1.0, label=r"$\bar\lambda$"
        )
    else:
        ax_bottom.text(
            0.5,
            0.5,
            str(ex["wavelength_note"].values[i]),
            transform=ax_bottom.transAxes,
            ha="center",
            va="center",
            fontsize=6.5,
            wrap=True,
        )
    ax_bottom.axhline(lam0, color="#1f4e9c", ls="--", lw=1.0, label=r"$\lambda_0$")
    ax_bottom.axvline(s_cut, color="#d62728", ls=":", lw=1.2)
    ax_bottom.set_xlabel(S_LABEL)
    ax_bottom.set_ylabel(r"$\lambda\,/\,L_0$")
    ax_bottom.set_ylim(0, lam_max)
    for a in (ax_top, ax_bottom):
        a.set_xlim(0, 1)
    return {
        "lam_mean": mean,
        "lam_std": std,
        "lam_mean_over_lam0": mean / lam0,
        "s_cut": s_cut,
        "spline_drawn_over_s": [float(s[covered].min()), float(s[covered].max())] if covered.any() else None,
        "lambda_drawn_over_s": [float(s[covered & body].min()), float(s[covered & body].max())]
        if (covered & body).any()
        else None,
        "n_isoline_points": int(on_line.sum()),
        "note": str(ex["wavelength_note"].values[i]),
    }


def _isoline_labels(ax_top, ax_bottom, s_cut: float) -> None:
    """The λ(s) panel's cutoff named beside its line and its legend in two columns where it covers no line
    (in three columns with the cutoff, it spanned the panel and the cutoff's line crossed it); called in the
    final layout."""
    style.place_clear(ax_top, lambda loc: ax_top.legend(loc=loc, fontsize=6.5), make_room=True)
    style.note_beside_vline(ax_bottom, s_cut, rf"$s_\mathrm{{cut}} = {s_cut:g}$", color="#d62728")
    style.place_clear(
        ax_bottom,
        lambda loc: ax_bottom.legend(loc=loc, ncols=2, fontsize=6, handlelength=1.3, columnspacing=0.7),
        make_room=True,
    )


def fig4_4(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.4: wavelength — kymograms with zero-curvature points (A, B), aligned isolines and λ(s)
    (C, D), λ̄/λ0 and σλ/λ̄ maps (E, F)."""
    ex, reg = inputs["example_profiles"], inputs["regimes"]
    cross, star = _point_option(options, "cross", DEFAULT_CROSS), _point_option(options, "star", DEFAULT_STAR)
    runs = {"cross": _example_index(ex, *cross), "star": _example_index(ex, *star)}
    lam_max = float(options.get("lam_max", 3.0))
    mosaic = [["A", "B"], ["C", "D"], ["C2", "D2"], ["E", "F"]]
    fig, ax = _canvas(
        mosaic, style.DOUBLE_COLUMN, 9.4, labels=["A", "B", "C", "D", "E", "F"], height_ratios=[1.0, 0.6, 0.75, 1.0]
    )
    info: dict[str, Any] = {}
    s_cut = maps_s_cut(reg)
    for (kymo, top, bottom), (name, i) in zip((("A", "C", "C2"), ("B", "D", "D2")), runs.items()):
        _kymogram(ax[kymo], ex, i)
        info[name] = {
            "a": float(ex["a"].values[i]),
            "b": float(ex["b"].values[i]),
            **_isolines(ax[top], ax[bottom], ex, i, lam_max, s_cut),
        }
    handles = {
        key: _map(ax[key], reg, name, label=_cut_label(name, s_cut), robust=True)
        for key, name in (("E", "lam_rel"), ("F", "lam_spread"))
    }
    for key in ("E", "F"):
        _example_marks(ax[key], [(cross, "x"), (star, "*")])
    white_notes = {}
    for key, name in (("E", "lam_rel"), ("F", "lam_spread")):
        white_notes[key] = _no_wavelength_note(reg, name, s_cut)
        ax[key].set_title(white_notes[key], fontsize=6.5, loc="right")
    for top, bottom in (("C", "C2"), ("D", "D2")):
        _isoline_labels(ax[top], ax[bottom], s_cut)
    info.update(
        lam_rel_range=_range(reg["lam_rel"]),
        lam_spread_range=_range(reg["lam_spread"]),
        n_without_wavelength=int(np.isnan(reg["lam_rel"].values).sum()),
        n_backward_wave=int(reg.attrs.get("n_backward_wave", 0)),
        s_cut=s_cut,
        s_cut_thesis=waves.S_CUT_TEXT,
        white_notes=white_notes,
        colour_limits=_colour_limits(handles),
    )
    return FigureResult(fig, info, n_failed=_failed_count(reg))


# ------------------------------------------------------------------------------------------------
# Figs 4.5–4.7: regimes


def _cut_label(name: str, s_cut: float) -> str:
    """A wavelength map's colour-bar label with its anterior cutoff."""
    return MAP_LABELS[name] + rf" ($s \leq {s_cut:g}$)"


def _colour_limits(handles: Mapping[str, maps.MapHandle]) -> dict:
    """Sidecar entry: each map's colour range and whether robust limits clipped values."""
    return {
        key: {
            "levels": [float(h.levels[0]), float(h.levels[-1])],
            "clipped": bool(h.clipped),
            "rule": (
                f"{maps.ROBUST_PERCENTILES[0]:g}-{maps.ROBUST_PERCENTILES[1]:g}th percentile"
                if h.clipped
                else "full range"
            ),
        }
        for key, h in handles.items()
    }


def fig4_5(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.5: φ̄ (A), Ā/A0 (B), U/Umax (C) and the regimes I/II/III (D), with the U/Umax boundaries."""
    reg = inputs["regimes"]
    fig, ax = _canvas([["A", "B"], ["C", "D"]], style.DOUBLE_COLUMN, 5.0)
    lines = {}
    for key, name in (("A", "phase_lag_mean"), ("B", "A_rel"), ("C", "U_rel")):
        _map(ax[key], reg, name)
        lines[key] = _regime_lines(ax[key], reg)
    counts = _regime_cells(ax["D"], reg, "regime")
    lines["D"] = _regime_lines(ax["D"], reg)
    style.lay_out(fig)  # the final layout, once for all the boundary labels
    labels = {key: _label_regime_lines(ax[key], reg, found) for key, found in lines.items()}
    info = {
        "regime_counts": counts,
        "U_max": float(reg.attrs["U_max"]),
        "U_max_at": [float(reg.attrs["U_max_at_x"]), float(reg.attrs["U_max_at_y"])],
        "thresholds": [float(reg.attrs["upper"]), float(reg.attrs["lower"])],
        "boundary_labels": labels,
    }
    return FigureResult(fig, info, n_failed=_failed_count(reg))


def fig4_6(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.6: σφ (A), σA/Ā (B), σλ/λ̄ (C; white where no λ exists), λ̄/λ0 with σA/Ā = 0.15 (D) and the
    combined regimes Ia, IIa, IIb, III (E)."""
    reg = inputs["regimes"]
    fig, ax = _stacked_canvas(
        [([["A", "B"], ["C", "D"]], {}), ([[".", "E", "."]], {"width_ratios": [1, 2, 1]})],
        style.DOUBLE_COLUMN,
        7.6,
        height_ratios=[2, 1],
    )
    _phase_spread_map(ax["A"], reg)
    _map(ax["B"], reg, "sigma_A_rel")
    s_cut = maps_s_cut(reg)
    handles = {
        key: _map(ax[key], reg, name, label=_cut_label(name, s_cut), robust=True)
        for key, name in (("C", "lam_spread"), ("D", "lam_rel"))
    }
    maps.draw_line(ax["B"], reg, "homogeneous")
    maps.draw_line(ax["D"], reg, "homogeneous", label=rf"$\sigma_A/\bar A$ = {reg.attrs['homogeneity_threshold']:g}")
    counts = _regime_cells(ax["E"], reg, "regime_combined")
    e_lines = _regime_lines(ax["E"], reg, homogeneous=True)
    white_note = _no_wavelength_note(reg, "lam_spread", s_cut)
    ax["C"].set_title(white_note, fontsize=6.5, loc="right")
    # in the final layout, a corner where the legend covers no line of the map
    style.place_clear(ax["D"], lambda loc: ax["D"].legend(loc=loc, fontsize=6.5))
    boundary_labels = _label_regime_lines(ax["E"], reg, e_lines)
    info = {
        "regime_counts": counts,
        "homogeneity_threshold": float(reg.attrs["homogeneity_threshold"]),
        "n_without_wavelength": int(np.isnan(reg["lam_spread"].values).sum()),
        "n_backward_wave": int(reg.attrs.get("n_backward_wave", 0)),
        "s_cut": s_cut,
        "s_cut_thesis": waves.S_CUT_TEXT,
        "white_note": white_note,
        "boundary_labels": boundary_labels,
        "colour_limits": _colour_limits(handles),
    }
    if counts.get("Ib"):
        info["note"] = f"{counts['Ib']} heterogeneous pass-through points (class Ib, not shown in the thesis)"
    return FigureResult(fig, info, n_failed=_failed_count(reg))


def fig4_7(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.7: combined regimes with the four representative points (A) and their centrelines at six
    times of the last period (B–E, same vertical range)."""
    reg, snap = inputs["regimes"], inputs["regime_snapshots"]
    fig, ax = _canvas([["A", "B", "C"], ["A", "D", "E"]], style.DOUBLE_COLUMN, 4.4, width_ratios=[1.7, 1, 1])
    _regime_cells(ax["A"], reg, "regime_combined")
    _regime_lines(ax["A"], reg, homogeneous=True)
    maps.mark_points(ax["A"], snap["a"].values, snap["b"].values, marker="o", colour="black", size=5)
    for a, b, label in zip(snap["a"].values, snap["b"].values, snap["label"].values):
        ax["A"].annotate(
            str(label),
            (math.log10(a), math.log10(b)),
            xytext=(4, 3),
            textcoords="offset points",
            fontsize=7.5,
            fontweight="bold",
        )
    by_label = {str(label): i for i, label in enumerate(snap["label"].values)}
    colours = style.discrete_colours(snap.sizes["snapshot"])
    r2 = snap["r2"].values
    span = np.nanmax(np.abs(r2 - np.nanmean(r2, axis=(1, 2), keepdims=True))) * 1.1
    info: dict[str, Any] = {"points": {}}
    for key, label in zip("BCDE", ("I", "IIa", "IIb", "III")):
        axis = ax[key]
        if label not in by_label:
            axis.text(0.5, 0.5, f"no {label} point on the grid", transform=axis.transAxes, ha="center", va="center")
            continue
        i = by_label[label]
        centre = float(np.nanmean(r2[i]))
        for k, colour in enumerate(colours):
            axis.plot(
                snap["r3"].values[i, k],
                r2[i, k],
                color=colour,
                lw=1.3,
                label=rf"$t = {snap['t_snapshot'].values[k]:.2f}$",
            )
        axis.set_ylim(centre - span, centre + span)
        axis.set_title(
            rf"{label}: $a = {_decade_text(snap['a'].values[i])},\ b = {_decade_text(snap['b'].values[i])}$",
            fontsize=7,
            loc="right",
        )
        axis.set_xlabel(r"$r_3\,/\,L_0$")
        axis.set_ylabel(r"$r_2\,/\,L_0$")
        info["points"][label] = {
            "a": float(snap["a"].values[i]),
            "b": float(snap["b"].values[i]),
            "half_width": float(snap["half_width"].values[i]),
            "end_ratio": float(snap["end_ratio"].values[i]),
        }
    # one legend for the four panels, below them (inside a panel it covered centrelines)
    handles, labels = ax["E"].get_legend_handles_labels() if by_label else ([], [])
    if handles:
        fig.legend(
            handles,
            labels,
            loc="outside lower right",
            fontsize=6.5,
            ncols=len(handles),
            handlelength=1.2,
            columnspacing=0.8,
        )
    n_failed = _failed_count(reg) + int(snap.attrs.get("n_failed", 0))
    return FigureResult(fig, info, n_failed=n_failed)


# ------------------------------------------------------------------------------------------------
# Figs 4.8, 4.9, Video 4.1: energetics


def _vertex_near(ds: xr.Dataset, name: str, axis: int, fraction: float, ax) -> np.ndarray | None:
    """The vertex of stored line ``name`` whose coordinate ``axis`` (0 = x, 1 = y) is nearest to
    ``fraction`` of the panel's range along that axis (where an arrow starts), or None."""
    pieces = contour_segments(ds, name)
    if not pieces:
        return None
    vertices = np.concatenate(pieces)
    lo, hi = (ax.get_xlim(), ax.get_ylim())[axis]
    return vertices[int(np.argmin(np.abs(vertices[:, axis] - (lo + fraction * (hi - lo)))))]


def _arrow(ax, start, delta, text, **text_kw):
    """An arrow from ``start`` by ``delta`` (data coordinates).  Returns the function that writes ``text``
    beside the arrow where it covers no line nor marker (at the arrow's tip the label sat on the regime
    lines), else at the tip with ``text_kw``; call it in the final layout."""
    tip = (start[0] + delta[0], start[1] + delta[1])
    ax.annotate(
        "", xy=tip, xytext=tuple(start), arrowprops=dict(arrowstyle="-|>", color="black", lw=1.4, mutation_scale=12)
    )
    # an invisible line along the arrow: what the label is placed beside (not data itself)
    (guide,) = ax.plot([start[0], tip[0]], [start[1], tip[1]], visible=False)
    kw = {"fontsize": 8, "path_effects": maps.halo(2.5), "zorder": 9}

    def label():
        return style.place_beside(
            ax, guide, text, gap=3.0, fallback=lambda: ax.annotate(text, tip, **kw, **text_kw), **kw
        )

    return label


def fig4_8(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.8: regime boundaries with the directions of decreasing B and increasing ξ (A), W (B),
    log|D_I| (C), log|D_F| (D), D_I/D (E) and COT*/COT*min with its gradient direction (F)."""
    reg, en = inputs["regimes"], inputs["energetics"]
    fig, ax = _canvas([["A", "B"], ["C", "D"], ["E", "F"]], style.DOUBLE_COLUMN, 7.6)
    _regime_cells(ax["A"], reg, "regime")
    _regime_lines(ax["A"], reg, homogeneous=True)
    arrows, labels = {}, []
    # a ∝ 1/B at fixed µ, f, ε (→) and b ∝ ξ (↑); both arrows start on the computed I | II boundary:
    # the horizontal one where it runs vertically (a quarter up the panel), the vertical one where it
    # runs horizontally (a quarter across)
    start_B = _vertex_near(reg, "U_upper", 1, 0.25, ax["A"])
    start_xi = _vertex_near(reg, "U_upper", 0, 0.25, ax["A"])
    if start_B is not None:
        labels.append(
            _arrow(
                ax["A"],
                start_B,
                (1.2, 0.0),
                r"$B\downarrow$",
                xytext=(3, 0),
                textcoords="offset points",
                ha="left",
                va="center",
            )
        )
        arrows["B_decreasing_from"] = start_B.tolist()
    if start_xi is not None:
        labels.append(
            _arrow(
                ax["A"],
                start_xi,
                (0.0, 0.8),
                r"$\xi\uparrow$",
                xytext=(0, 3),
                textcoords="offset points",
                ha="center",
                va="bottom",
            )
        )
        arrows["xi_increasing_from"] = start_xi.tolist()
    W_label = (
        r"$\log_{10}\,W/W_\mathrm{min}$"
        if en.attrs["work_normalisation"] == "min"
        else r"$\log_{10}\,W/W_\mathrm{max}$"
    )
    failed = en.get("failed")
    maps.filled_map(ax["B"], en["W_rel"], log_values=True, cbar_label=W_label, failed=failed)
    maps.filled_map(ax["C"], -en["D_I"], log_values=True, cbar_label=r"$\log_{10}\,|D_I|$", failed=failed)
    maps.filled_map(ax["D"], -en["D_F"], log_values=True, cbar_label=r"$\log_{10}\,|D_F|$", failed=failed)
    maps.filled_map(ax["E"], en["D_I_share"], levels=np.linspace(0, 1, 11), cbar_label=r"$D_I\,/\,D$", failed=failed)
    maps.filled_map(ax["F"], en["COT_rel"], log_values=True, cbar_label=COT_LABEL, failed=failed)
    direction = float(en.attrs["COT_gradient_direction_deg"])
    centre = (np.mean(ax["F"].get_xlim()), np.mean(ax["F"].get_ylim()))
    step = 0.9 * np.array([math.cos(math.radians(direction)), math.sin(math.radians(direction))])
    ax["F"].annotate(
        "",
        xy=(centre[0] + step[0], centre[1] + step[1]),
        xytext=centre,
        arrowprops=dict(arrowstyle="-|>", color="#1a7f37", lw=2.0, mutation_scale=14),
    )
    ax["F"].annotate(
        r"$\nabla\,\mathrm{COT}$",
        centre,
        xytext=(6, -12),
        textcoords="offset points",
        color="#1a7f37",
        fontsize=8,
        fontweight="bold",
        bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8),
    )
    # what the arrow means, and how the contours differ from the thesis's, above the panel (inside it
    # the longer text left the panel or met the minimum's note)
    bend = _contour_bend(en)
    arrow_text = "arrow ∇COT*: mean direction\nof steepest increase"
    ax["F"].set_title(arrow_text + (f"\n{bend['text']}" if bend["text"] else ""), fontsize=6.5, loc="right")
    cot_min_at = (float(en.attrs["COT_min_at_x"]), float(en.attrs["COT_min_at_y"]))
    edges = _grid_edges(en)
    cot_note = _cot_minimum_note(en, edges)
    _mark_minimum(ax["F"], cot_min_at, cot_note, on_edge=bool(edges))
    for label in labels:  # in the final layout
        label()
    info = {
        "W_span_decades": float(en.attrs["W_span_decades"]),
        "D_I_span_decades": float(en.attrs["D_I_span_decades"]),
        "D_F_span_decades": float(en.attrs["D_F_span_decades"]),
        "COT_min": float(en.attrs["COT_min"]),
        "COT_min_at": [float(en.attrs["COT_min_at_x"]), float(en.attrs["COT_min_at_y"])],
        "COT_min_on_grid_edges": edges,
        "COT_min_note": cot_note,
        "COT_gradient_direction_deg": direction,
        "COT_gradient_spread_deg": float(en.attrs["COT_gradient_spread_deg"]),
        "COT_contour_bend": bend,
        "D_I_share_range": _range(en["D_I_share"]),
        "arrows": arrows,
        "work_normalisation": en.attrs["work_normalisation"],
        "bmr_normalisation": en.attrs["bmr_normalisation"],
    }
    return FigureResult(fig, info, n_failed=int(np.asarray(failed.values, bool).sum()) if failed is not None else 0)


#: Fig 4.8F compares the COT* contours on either side of this a: beyond it the body wave stops travelling
#: (λ̄ undefined, §4.2), where the referee saw our contours bend
BEND_SPLIT_A = 1e3
#: the mean gradient directions on the two sides differ by more than this: the contours are not parallel
BEND_MIN_DEG = 5.0


def _contour_bend(en: xr.Dataset) -> dict:
    """The thesis reads Fig 4.8F's contours as straight and parallel: the mean direction of ∇ log COT* for
    a ≤ BEND_SPLIT_A and for a > BEND_SPLIT_A (from the map), and a title saying whether they bend."""
    x, y = str(en.attrs.get("x", "a")), str(en.attrs.get("y", "b"))
    field = en["COT_rel"].transpose(x, y)
    a = field[x].values
    low, high = field.isel({x: np.flatnonzero(a <= BEND_SPLIT_A)}), field.isel({x: np.flatnonzero(a > BEND_SPLIT_A)})
    if low.sizes[x] < 2 or high.sizes[x] < 2:
        return {"text": ""}
    d_low, d_high = gradient_direction(low, x, y)[0], gradient_direction(high, x, y)[0]
    if not (math.isfinite(d_low) and math.isfinite(d_high)):
        return {"text": ""}
    turn = (d_high - d_low + 180.0) % 360.0 - 180.0
    split = _decade_text(BEND_SPLIT_A)
    verdict = f"they bend for $a > {split}$" if abs(turn) > BEND_MIN_DEG else "straight here too"
    text = (
        f"thesis: straight, parallel contours;\nhere ∇ at {d_low:.0f}° ($a \\leq {split}$), "
        f"{d_high:.0f}° ($a > {split}$):\n{verdict}"
    )
    return {"direction_low_deg": d_low, "direction_high_deg": d_high, "turn_deg": turn, "text": text}


def _grid_edges(en: xr.Dataset) -> list[str]:
    """The edges of the (a, b) grid on which the COT* minimum lies ("bottom", "right", ...; empty: interior),
    from the map's ``COT_min_index_x/y``."""
    i, j = int(en.attrs["COT_min_index_x"]), int(en.attrs["COT_min_index_y"])
    n_x, n_y = en.sizes[str(en.attrs.get("x", "a"))], en.sizes[str(en.attrs.get("y", "b"))]
    return [
        name
        for name, on in (("bottom", j == 0), ("top", j == n_y - 1), ("left", i == 0), ("right", i == n_x - 1))
        if on
    ]


def _cot_minimum_note(en: xr.Dataset, edges: list[str]) -> str:
    """Fig 4.8F's note beside the minimum: its value and place, whether it sits on the grid's edge (then the
    minimum may lie beyond the grid), and what the thesis's bottom-right corner costs on this map."""
    at = (float(en.attrs["COT_min_at_x"]), float(en.attrs["COT_min_at_y"]))
    lines = [
        rf"COT$^*_\mathrm{{min}}$ = {float(en.attrs['COT_min']):.3g} at $a = {_decade_text(at[0])}$, "
        rf"$b = {_decade_text(at[1])}$"
    ]
    if edges:
        side = " and ".join(edges)
        lines += [
            f"open circle: on the grid's {side} edge{'s' if len(edges) > 1 else ''},",
            "the minimum may lie beyond it",
        ]
    rel = en["COT_rel"].transpose(str(en.attrs.get("x", "a")), str(en.attrs.get("y", "b"))).values
    corner = float(rel[-1, 0])
    if np.isfinite(corner) and corner > 1 + 1e-9:
        lines += [
            f"thesis: bottom-right corner (+{100 * (corner - 1):.1f} % here),",
            f"i.e. COT$^*$ there {100 * (corner - 1):.1f} % above the minimum",
        ]
    elif np.isfinite(corner):
        lines.append("at the thesis's minimum, the bottom-right corner")
    return "\n".join(lines)


def _mark_minimum(ax, at: tuple[float, float], text: str, on_edge: bool = False) -> None:
    """A map's minimum as a large red cross on a white halo, an open red circle if it lies on the grid's
    edge (a minimum of the grid, perhaps not of the map), with ``text`` beside it, so it shows inside the
    lowest colour band however wide that band is."""
    if not all(math.isfinite(v) and v > 0 for v in at):
        return
    x, y = math.log10(at[0]), math.log10(at[1])
    # not clipped: a minimum on the grid's edge (Fig 4.8F) shows whole
    marker = {"marker": "o", "mfc": "none", "ms": 9, "mew": 2.0} if on_edge else {"marker": "x", "ms": 10, "mew": 2.4}
    ax.plot(x, y, ls="", color=OPTIMUM_COLOUR, zorder=8, path_effects=maps.halo(4.5), clip_on=False, **marker)
    # the note in the panel's corner nearest the marker, on the marker's side of the panel and clear of it
    right = x > np.mean(ax.get_xlim())
    below = y > np.mean(ax.get_ylim())
    ax.annotate(
        text,
        (0.98 if right else 0.02, y),
        xycoords=("axes fraction", "data"),
        xytext=(0, -9 if below else 9),
        textcoords="offset points",
        ha="right" if right else "left",
        va="top" if below else "bottom",
        multialignment="left",
        fontsize=6.5,
        color=OPTIMUM_COLOUR,
        zorder=8,
        bbox=dict(boxstyle="round,pad=0.25", fc="white", ec="none", alpha=0.85),
    )


#: the b-line of Figs 4.9A/B and Video 4.1 (thesis: dashed)
B_LINE_STYLE = {"color": OPTIMUM_COLOUR, "ls": (0, (5, 2.5)), "lw": 1.4}


def _b_line_and_optimum(ax, scan: xr.Dataset, a_opt: float, label: bool = True):
    """The b-line (dashed on a white underlay) and the optimum's cross on it; ``label``: its value at the
    end away from the cross.  Returns the dashed line."""
    b_value = float(scan.attrs["b_line"])
    b_line = math.log10(b_value)
    ax.axhline(b_line, color="white", lw=B_LINE_STYLE["lw"] + 1.8, alpha=0.85)  # solid underlay of the dashes
    dashed = ax.axhline(b_line, **B_LINE_STYLE)
    if label:
        _b_line_end_label(ax, scan, a_opt)
    if math.isfinite(a_opt):
        ax.plot(
            math.log10(a_opt), b_line, "x", color=OPTIMUM_COLOUR, ms=9, mew=2.2, zorder=7, path_effects=maps.halo(4.0)
        )
    return dashed


_B_LABEL_STYLE = {"fontsize": 7, "color": OPTIMUM_COLOUR, "path_effects": maps.halo(2.5), "zorder": 8}


def _b_line_end_label(ax, scan: xr.Dataset, a_opt: float):
    """The b-line's value at the end of the line away from the optimum's cross."""
    b_value = float(scan.attrs["b_line"])
    left = not (math.isfinite(a_opt) and math.log10(a_opt) < np.mean(ax.get_xlim()))
    return ax.text(
        0.02 if left else 0.98,
        math.log10(b_value),
        rf"$b = {_decade_text(b_value)}$",
        transform=ax.get_yaxis_transform(),
        ha="left" if left else "right",
        va="bottom",
        **_B_LABEL_STYLE,
    )


def _b_line_label_clear(ax, line, scan: xr.Dataset, a_opt: float):
    """The b-line's value beside the line where it covers neither a regime line nor a marker (at a fixed
    end it sat on the regime lines of Fig 4.9A/B); else at the end away from the cross."""
    return style.place_beside(
        ax,
        line,
        rf"$b = {_decade_text(float(scan.attrs['b_line']))}$",
        fallback=lambda: _b_line_end_label(ax, scan, a_opt),
        **_B_LABEL_STYLE,
    )


def _regime_name(code) -> str:
    return REGIMES.get(int(code), "undefined")


def fig4_9(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.9: COT with a constant BMR* (Eq. 4.11): maps at two BMR* (A, B), COT and U/Umax along the
    b-line (C, D) and the optimum against BMR* (E)."""
    reg, scan = inputs["regimes"], inputs["bmr_scan"]
    fig, ax = _stacked_canvas([([["A", "B"]], {}), ([["C", "D"]], {}), ([["E"]], {})], style.DOUBLE_COLUMN, 7.8)
    log_a = np.log10(scan["a"].values)
    info: dict[str, Any] = {
        "b_line": float(scan.attrs["b_line"]),
        "bmr_normalisation": scan.attrs["bmr_normalisation"],
        "panels": {},
    }
    b_lines = []
    for k, (map_key, line_key) in enumerate((("A", "C"), ("B", "D"))):
        bmr = float(scan["bmr_panel"].values[k])
        a_opt = float(scan["a_opt_panel"].values[k])
        maps.filled_map(
            ax[map_key],
            scan["COT_rel_panel"].isel(bmr_panel=k),
            log_values=True,
            cbar_label=COT_MAP_LABEL,
            failed=scan.get("failed"),
        )
        _regime_lines(ax[map_key], reg)
        b_lines.append((ax[map_key], _b_line_and_optimum(ax[map_key], scan, a_opt, label=False), a_opt))
        # at the left: at the right it replaced the failed-point note of filled_map
        ax[map_key].set_title(rf"$\mathrm{{BMR}}^* = {bmr:g}$", fontsize=7.5, loc="left", x=0.06)
        line = ax[line_key]
        line_label = COT_LINE_LABELS.get(str(scan.attrs.get("line_normalisation", "line")), COT_LINE_LABELS["line"])
        line.plot(log_a, scan["COT_line_rel_panel"].values[k], color="#1f4e9c", lw=1.5, label=line_label)
        line.set_yscale("log")
        line.set_xlabel(maps.axis_label("a", True))
        line.set_ylabel(line_label, color="#1f4e9c")
        speed = line.twinx()
        # dashed as well as red: the two curves stay apart in grey-scale
        speed.plot(log_a, scan["U_rel_line"].values, color=SCAN_COLOURS["U"], ls=(0, (4, 2)), lw=1.3)
        speed.set_ylabel(r"$U/U_\mathrm{max}$", color=SCAN_COLOURS["U"])
        speed.set_ylim(0, 1.05)
        if math.isfinite(a_opt):
            line.axvline(math.log10(a_opt), color="black", ls="--", lw=1.0)
        line.set_xlim(log_a.min(), log_a.max())
        line.set_title(rf"$b = {scan.attrs['b_line']:.3g}$, BMR$^* = {bmr:g}$", fontsize=7.5, loc="left")
        info["panels"][f"{bmr:g}"] = {
            "a_opt": a_opt,
            "U_rel_opt": float(scan["U_rel_opt_panel"].values[k]),
            "MET_opt": float(scan["MET_opt_panel"].values[k]),
            "regime_opt": _regime_name(scan["regime_opt_panel"].values[k]),
        }
    _scan_panel(ax["E"], scan)
    info["narrative"] = _narrative_note(ax["E"], scan)
    # in the final layout: the legend of E and the b-line labels where they cover no line nor marker
    _scan_legend(ax["E"])
    for map_ax, line, a_opt in b_lines:
        _b_line_label_clear(map_ax, line, scan, a_opt)
    info.update(
        fraction_min_on_bottom_edge=float(scan.attrs["fraction_min_on_bottom_edge"]),
        regime_changes=str(scan.attrs["regime_changes"]),
        MET_opt_range=_range(scan["MET_opt"]),
        a_opt_range=_range(scan["a_opt"]),
    )
    return FigureResult(fig, info, n_failed=_failed_count(scan))


def _narrative_note(ax, scan: xr.Dataset) -> dict:
    """Say on Fig 4.9E where the reproduction departs from the thesis's reading of Video 4.1 (§4.3:
    the MET at the optimum falls by three decades, from the struggling regime to pass-through)."""
    met = np.asarray(scan["MET_opt"].values, float)
    finite = met[np.isfinite(met) & (met > 0)]
    if finite.size < 2:
        return {}
    decades = float(np.log10(finite.max() / finite.min()))
    first = _regime_name(scan["regime_opt"].values[0])
    text = f"E: MET at the optimum falls {decades:.1f} decades (thesis: {THESIS_MET_DECADES:g})"
    if abs(decades - THESIS_MET_DECADES) > 0.5:
        text += ": the COT* minimum without BMR is interior, not in the struggling corner"
    # a footnote below the panels: inside E it covered the curves
    ax.figure.supxlabel(text + f"; regime at the lowest BMR*: {first}", fontsize=7)
    return {"MET_opt_decades": decades, "thesis_MET_decades": THESIS_MET_DECADES, "regime_at_lowest_bmr": first}


def _scan_panel(ax, scan: xr.Dataset) -> None:
    """Fig 4.9E: U/Umax, log10 a_opt and log10 MET at the optimum against log10 BMR*, regime changes dotted."""
    x = np.log10(scan["bmr"].values)
    ax.plot(x, scan["U_rel_opt"].values, color=SCAN_COLOURS["U"], lw=1.5, label=r"$U/U_\mathrm{max}$ at optimum")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel(r"$U/U_\mathrm{max}$", color=SCAN_COLOURS["U"])
    ax.set_xlabel(r"$\log_{10}\,\mathrm{BMR}^*$ (BMR$^*$ through $[W^*_\mathrm{min}, W^*_\mathrm{max}]$)")
    a_axis = ax.twinx()
    a_axis.plot(x, np.log10(scan["a_opt"].values), color=SCAN_COLOURS["a"], lw=1.5, ls="--")
    a_axis.set_ylabel(r"$\log_{10}\,a_\mathrm{opt}$", color=SCAN_COLOURS["a"])
    met_axis = ax.twinx()
    met_axis.spines["right"].set_position(("axes", 1.12))
    met_axis.plot(x, np.log10(scan["MET_opt"].values), color=SCAN_COLOURS["MET"], lw=1.5, ls="-.")
    met_axis.set_ylabel(r"$\log_{10}\,\mathrm{MET}$ at optimum", color=SCAN_COLOURS["MET"])
    edges = [x[0]] + [math.log10(v) for v in scan["bmr_change"].values] + [x[-1]]
    names = [_regime_name(scan["regime_opt"].values[0])] + [_regime_name(v) for v in scan["regime_to"].values]
    for v in edges[1:-1]:
        ax.axvline(v, color="0.3", ls=":", lw=1.2)
    for lo, hi, name in zip(edges[:-1], edges[1:], names):
        ax.text(
            (lo + hi) / 2,
            1.01,
            name,
            ha="center",
            va="bottom",
            fontsize=8,
            fontweight="bold",
            transform=ax.get_xaxis_transform(),
        )
    ax.set_xlim(x[0], x[-1])


def _scan_legend(ax):
    """Fig 4.9E's legend where it covers none of the three curves (at the centre right the a_opt line
    crossed it), room made above them on all three axes if no place is free."""
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=SCAN_COLOURS["U"], lw=1.5, label=r"$U/U_\mathrm{max}$"),
        Line2D([], [], color=SCAN_COLOURS["a"], lw=1.5, ls="--", label=r"$a_\mathrm{opt}$"),
        Line2D([], [], color=SCAN_COLOURS["MET"], lw=1.5, ls="-.", label="MET"),
    ]
    return style.place_clear(ax, lambda loc: ax.legend(handles=handles, loc=loc, fontsize=7, ncols=3), make_room=True)


def video4_1(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Video 4.1: COT*/COT*min (A) and MET (B) maps as BMR* sweeps through [W*min, W*max], with the
    b-line and the optimum on it."""
    from matplotlib.animation import FuncAnimation
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import BoundaryNorm

    reg, scan = inputs["regimes"], inputs["bmr_scan"]
    fig, ax = _canvas([["A", "B"]], style.DOUBLE_COLUMN, 3.0)
    # COT/COT_min: one scale for every frame (its minimum is 0 in every frame, so frames compare);
    # MET: its range moves by decades with BMR*, so a fixed scale leaves the late frames one colour:
    # each frame gets its own levels and colour bar
    cot_levels = maps.nice_levels(np.log10(scan["COT_rel_map"].values))
    bars: dict = {}

    def colourbar(key, levels, label):
        sm = ScalarMappable(norm=BoundaryNorm(levels, 256), cmap=style.SEQUENTIAL_CMAP)
        if key in bars:
            bars[key].update_normal(sm)
        else:
            bars[key] = fig.colorbar(sm, ax=ax[key], pad=0.02, aspect=22)
        bars[key].set_label(label)
        bars[key].ax.locator_params(nbins=6)

    def draw(k: int):
        for key in ("A", "B"):
            ax[key].clear()
            ax[key].set_title("")
        bmr = float(scan["bmr"].values[k])
        a_opt = float(scan["a_opt"].values[k])
        met_levels = maps.nice_levels(np.log10(scan["MET_map"].isel(bmr=k).values))
        for key, var, levels, label in (
            ("A", "COT_rel_map", cot_levels, COT_LABEL),
            ("B", "MET_map", met_levels, r"$\log_{10}\,\mathrm{MET}$ (this frame)"),
        ):
            maps.filled_map(
                ax[key],
                scan[var].isel(bmr=k),
                log_values=True,
                levels=levels,
                colorbar=False,
                extend="max" if key == "A" else "neither",
            )
            colourbar(key, levels, label)
            _regime_lines(ax[key], reg)
            _b_line_and_optimum(ax[key], scan, a_opt)
        style.label_panels([ax["A"], ax["B"]])
        ax["A"].set_title(rf"BMR$^* = {_decade_text(bmr)}$", fontsize=9, loc="right")
        ax["B"].set_title(
            rf"$a_\mathrm{{opt}} = {_decade_text(a_opt)}$, MET = {float(scan['MET_opt'].values[k]):.3g}",
            fontsize=9,
            loc="right",
        )
        return []

    draw(0)
    animation = FuncAnimation(fig, draw, frames=scan.sizes["bmr"], blit=False)
    info = {
        "n_frames": int(scan.sizes["bmr"]),
        "bmr_range": _range(scan["bmr"]),
        "b_line": float(scan.attrs["b_line"]),
        "bmr_normalisation": scan.attrs["bmr_normalisation"],
    }
    return FigureResult(fig, info, animation=animation, fps=int(options.get("fps", 4)), n_failed=_failed_count(scan))
