"""Figs 4.2–4.4: the wave kinematics over (a, b), phase lag, amplitude and wavelength, each with its example runs."""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np
import xarray as xr

from ...analysis.waves.conventions import BODY_WINDOW, S_CUT_TEXT
from ...analysis.waves.statistics import body_stats
from .. import FigureResult, maps, style
from .common import (
    canvas,
    colour_limits,
    cut_label,
    draw_map,
    failed_count,
    finite_range,
    maps_s_cut,
    no_wavelength_note,
    phase_spread_map,
)

__all__ = ["fig4_2", "fig4_3", "fig4_4"]


T_LABEL = r"$t\,/\,T$"
S_LABEL = r"$s\,/\,L_0$"
LAG_LABEL = r"$\Delta t_\mathrm{lag}\,/\,T$"
F_LABEL = r"$f\,/\,f_0$"
#: thesis colours: preferred curvature red dashed, body curvature blue, examples green
KAPPA0_STYLE = {"color": "#d62728", "ls": "--", "lw": 1.2}
KAPPA_STYLE = {"color": "#1f4e9c", "ls": "-", "lw": 1.3}
EXAMPLE_COLOUR = "#2ca02c"
DEFAULT_CROSS = (1.0, 0.01)
DEFAULT_STAR = (300.0, 0.01)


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


# Figs 4.2–4.4: wave kinematics


def fig4_2(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.2: phase lag — example run (A–D) and φ̄, σφ over (a, b) (E, F)."""
    ex, reg = inputs["example_profiles"], inputs["regimes"]
    cross = _point_option(options, "cross", DEFAULT_STAR)
    i = _example_index(ex, *cross)
    t0, t1 = (float(v) for v in options.get("t_range", (1.0, 4.0)))
    fig, ax = canvas([["A", "B"], ["C", "D"], ["E", "F"]], style.DOUBLE_COLUMN, 7.6)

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

    draw_map(ax["E"], reg, "phase_lag_mean")
    phase_spread_map(ax["F"], reg)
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
        "phase_lag_mean_range": finite_range(reg["phase_lag_mean"]),
        "phase_lag_std_range": finite_range(reg["phase_lag_std"]),
        "f_range": finite_range(reg["f"]),
    }
    return FigureResult(fig, info, n_failed=failed_count(reg))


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
    fig, ax = canvas([["A", "B"], ["C", "D"], ["E", "F"]], style.DOUBLE_COLUMN, 7.6)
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
    draw_map(ax["E"], reg, "A_rel")
    draw_map(ax["F"], reg, "A_spread", label=spread_label)
    for key in ("E", "F"):
        _example_marks(ax[key], [(cross, "x"), (star, "*")])
    for key in ("B", "D"):  # in the final layout, where the legend covers no line (else room above them)
        style.place_clear(
            ax[key],
            lambda loc, a=ax[key]: a.legend(loc=loc, ncols=2, fontsize=6.5, handlelength=1.4, columnspacing=0.8),
            make_room=True,
        )
    info.update(
        A_rel_range=finite_range(reg["A_rel"]),
        A_spread_range=finite_range(reg["A_spread"]),
        spread_normalisation=reg.attrs.get("spread_normalisation", "mean"),
    )
    return FigureResult(fig, info, n_failed=failed_count(reg))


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
    # the dots named where the colours are (they are panel C/D's isoline points before alignment)
    ax.figure.colorbar(mesh, ax=ax, pad=0.02, aspect=22).set_label(r"$\kappa\,L_0$ (black dots: $\kappa = 0$)")
    ax.plot(ex["zero_t"].values[i], ex["zero_s"].values[i], "k.", ms=1.6)
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel(S_LABEL)
    ax.set_title(rf"$a = {ex['a'].values[i]:g},\ b = {ex['b'].values[i]:g}$", fontsize=7.5, loc="right")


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
    body = (s >= BODY_WINDOW[0] - 1e-9) & (s <= BODY_WINDOW[1] + 1e-9)
    lam = np.where(covered & body, ex["lam_profile"].values[i], np.nan)
    lam0 = float(ex.attrs["lam0"])
    anterior = (s >= 0.1 - 1e-9) & (s <= s_cut + 1e-9)
    if np.isfinite(ex["lam_mean"].values[i]) and np.all(np.isfinite(lam[anterior])):
        mean, std = body_stats(lam, s, (BODY_WINDOW[0], s_cut))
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
    fig, ax = canvas(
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
        key: draw_map(ax[key], reg, name, label=cut_label(name, s_cut), robust=True)
        for key, name in (("E", "lam_rel"), ("F", "lam_spread"))
    }
    for key in ("E", "F"):
        _example_marks(ax[key], [(cross, "x"), (star, "*")])
    white_notes = {}
    for key, name in (("E", "lam_rel"), ("F", "lam_spread")):
        white_notes[key] = no_wavelength_note(reg, name, s_cut)
        ax[key].set_title(white_notes[key], fontsize=6.5, loc="right")
    for top, bottom in (("C", "C2"), ("D", "D2")):
        _isoline_labels(ax[top], ax[bottom], s_cut)
    info.update(
        lam_rel_range=finite_range(reg["lam_rel"]),
        lam_spread_range=finite_range(reg["lam_spread"]),
        n_without_wavelength=int(np.isnan(reg["lam_rel"].values).sum()),
        n_backward_wave=int(reg.attrs.get("n_backward_wave", 0)),
        s_cut=s_cut,
        s_cut_thesis=S_CUT_TEXT,
        white_notes=white_notes,
        colour_limits=colour_limits(handles),
    )
    return FigureResult(fig, info, n_failed=failed_count(reg))
