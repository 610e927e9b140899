"""Chapter 3 figures: actuation (3.3B, 3.4B), showcase run (3.5–3.7, Video 3.1), convergence (3.8–3.10).

Every function is ``draw(inputs, options) -> FigureResult``: ``inputs`` are the opened input
datasets by the names declared in ``undulate.pipeline.catalogue.chapter3``, ``options`` the
figure's options (``config["figures"][id]``).  The functions only draw: every number they show
or report comes from the analysis products of :mod:`undulate.analysis.products.chapter3`.

Inputs
======
* Showcase figures (3.5, 3.6, 3.7, Video 3.1): ``showcase_energy`` (analysis product: kinematics,
  field maxima, powers and energies of the cleaned run, see
  :func:`undulate.analysis.products.chapter3.showcase_energy`) and ``showcase`` (the single-run
  aggregate; its fields are drawn in the kymograms and the video, restricted to the samples the
  analysis kept, i.e. its ``t`` coordinate).
* Convergence and runtime figures (3.8, 3.9, 3.10): ``convergence_analysis`` (analysis product
  ``convergence``: errors, fits, saturation levels, runtimes, see
  :func:`undulate.analysis.products.chapter3.convergence`) and ``convergence`` (the sweep aggregate, for
  the sidecar's account of points, failures and provenance).

Options
=======
``fig3_3``: ``c0`` (0.4, 0.8, 1.2, 1.6), ``lam0`` (1.0).  ``fig3_4``: ``s_head`` (0.05),
``s_tail`` (0.95), ``widths`` (0.01, 0.1).  ``video3_1``: ``frames`` (125), ``stride``, ``fps``
(20), ``width``/``height`` (4 in).  ``fig3_8``/``fig3_10``: ``iterate`` (True / False: which
slice of the analysis is drawn), ``fit_orders`` ((1, 2): the BDF orders whose time fits are
drawn and averaged in the sidecar).

Failed points (and dropped samples) are left out, counted in ``n_failed`` and annotated.
"""

from __future__ import annotations

import inspect
import json
import math
from typing import Any

import numpy as np

from ..analysis.convergence import REFERENCE_RESOLUTION_FACTOR, convergence_study
from ..analysis.expectations.chapter3 import (
    THESIS_MASK_WIDTH,
    THESIS_RUNTIME_DT,
    THESIS_RUNTIME_K,
    THESIS_RUNTIME_N,
    THESIS_RUNTIMES_S,
    THESIS_SATURATION,
)
from ..model.actuation import body_wave, mask
from ..model.parameters import Parameters
from . import FigureResult, style

__all__ = ["fig3_3", "fig3_4", "fig3_5", "fig3_6", "fig3_7", "video3_1", "fig3_8", "fig3_9", "fig3_10"]

T_LABEL = r"$t\,/\,T$"
S_LABEL = r"$s\,/\,L_0$"
SATURATION_COLOUR = "#b8860b"  # dark goldenrod: the thesis's yellow, visible on white and in grey
FIT_COLOUR = "#d62728"
FIT_FIELDS = ("slope", "prefactor", "n_points", "h_min", "h_max", "r2")
#: the title of the Δt panels' slope block (its rows: "k = 1: 1.28 (r² = 1.00)")
TIME_SLOPE_TITLE = "fitted slope"
#: the discretisation §3.5.2 settles on (N = 750, the N of its runtime pair): always a labelled tick of 3.8D–F
THESIS_N = THESIS_RUNTIME_N
#: labelled N ticks at least this many decades apart (500 and 750: 0.18)
N_TICK_DECADES = 0.15


def _value(da) -> Any:
    """A scalar DataArray as a JSON value: float/int, None for NaN."""
    v = da.values.item() if hasattr(da, "values") else da
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _notes(attrs, key) -> list:
    notes = attrs.get(key, "[]")
    return list(json.loads(notes) if isinstance(notes, str) else notes)


# ----------------------------------------------------------------------------------------
# analytic figures


def fig3_3(inputs, options: dict) -> FigureResult:
    """Fig 3.3B: centrelines whose curvature is the (unmasked) preferred wave at t = 0, several c0."""
    c0s = [float(c) for c in options.get("c0", (0.4, 0.8, 1.2, 1.6))]
    lam0 = float(options.get("lam0", 1.0))
    fig, axes = style.figure(1, 1, width="single", height=3.0, panel_labels=["B"])
    ax = axes[0]
    colours = style.discrete_colours(len(c0s))
    offset = 0.0
    extents = {}
    for c0, col in zip(c0s, colours):
        x, y = body_wave(c0, lam0)
        # rotate so that the head-to-tail vector is horizontal (head on the left)
        phi = math.atan2(x[-1] - x[0], y[-1] - y[0])
        lon = math.cos(phi) * (y - y[0]) + math.sin(phi) * (x - x[0])
        tra = -math.sin(phi) * (y - y[0]) + math.cos(phi) * (x - x[0])
        h = np.ptp(tra)
        offset -= tra.max()
        ax.plot(lon, tra + offset, color=col, lw=1.8)
        ax.plot(lon[0], tra[0] + offset, "o", color=col, ms=3.5)  # head
        ax.text(lon.min() - 0.06, offset, f"$c_0 = {c0:g}$", ha="right", va="center", fontsize=8)
        extents[f"{c0:g}"] = {"transverse": float(h), "head_tail_distance": float(np.hypot(x[-1] - x[0], y[-1] - y[0]))}
        offset -= -tra.min() + 0.12
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.text(
        0.5,
        0.0,
        rf"$\lambda_0 = {lam0:g}\,L_0$; dot: head ($s = 0$)",
        transform=ax.transAxes,
        ha="center",
        va="top",
        fontsize=7,
    )
    return FigureResult(fig, {"c0": c0s, "lam0": lam0, "extents": extents})


def fig3_4(inputs, options: dict) -> FigureResult:
    """Fig 3.4B: mask σ_H σ_T (Eq. 3.82) with the code's Δs = 0.01 and the thesis text's 0.1."""
    s_head = float(options.get("s_head", 0.05))
    s_tail = float(options.get("s_tail", 0.95))
    widths = [float(w) for w in options.get("widths", (0.01, 0.1))]
    s = np.linspace(0, 1, 1001)
    fig, axes = style.figure(1, 1, width="single", height=2.4, panel_labels=["B"])
    ax = axes[0]
    styles = ["-", "--", ":", "-."]
    used = Parameters().mask_width  # the width every run uses (docs/CHOICES.md E4)
    at_ends = {}
    labels = {}
    for w, ls in zip(widths, styles):
        m = mask(s, s_head, s_tail, w)
        which = " (used)" if math.isclose(w, used) else " (thesis §3.4.1)" if math.isclose(w, THESIS_MASK_WIDTH) else ""
        labels[f"{w:g}"] = rf"$\Delta s = {w:g}${which}"
        ax.plot(s, m, ls, color="black" if ls == "-" else "0.45", label=labels[f"{w:g}"])
        at_ends[f"{w:g}"] = {"s=0": float(m[0]), "s=1": float(m[-1]), "max": float(m.max())}
    for x, name, side in ((s_head, "s_H", 1), (s_tail, "s_T", -1)):
        ax.axvline(x, color="0.7", lw=0.7, ls=":")
        # named low inside the panel, on the side of the line away from the end, where no curve passes
        ax.annotate(
            rf"${name} = {x:g}$",
            xy=(x, 0.1),
            xycoords=("data", "axes fraction"),
            xytext=(3 * side, 0),
            textcoords="offset points",
            ha="left" if side > 0 else "right",
            va="center",
            fontsize=7,
            color="0.35",
        )
    ax.set_xlabel(S_LABEL)
    ax.set_ylabel(r"$\sigma_H(s)\,\sigma_T(s)$")
    ax.set_xlim(0, 1)
    ax.set_ylim(-0.02, 1.05)
    style.place_clear(ax, lambda loc: ax.legend(loc=loc, fontsize=7), locations=("center", "lower center"))
    notes = ["thesis text Δs = 0.1 violates zero end torque (E4); code value 0.01 is the default"]
    return FigureResult(
        fig,
        {"s_head": s_head, "s_tail": s_tail, "mask": at_ends, "used_width": used, "labels": labels, "notes": notes},
    )


# ----------------------------------------------------------------------------------------
# showcase run


def _showcase_fields(inputs, names):
    """Fields (t, s) of the showcase run at the samples the analysis kept."""
    an = inputs["showcase_energy"]
    ds = inputs["showcase"].sel(t=an["t"].values)
    return {name: ds[name].transpose("t", "s").values for name in names}


def fig3_5(inputs, options: dict) -> FigureResult:
    """Fig 3.5: (A) centroid and midpoint trajectories, (B) U(t) and its mean, (C) e_T·u(s) at the
    start and middle of the last period, (D) e_T·∂tR over the last period (input ``showcase_energy``)."""
    an = inputs["showcase_energy"]
    t = an["t"].values
    R, mid = an["R"].values, an["midpoint"].values
    U_t, UT_t = an["U_t"].values, an["UT_t"].values
    U = float(an["U"])
    period = float(an["period"])
    t0, t1 = float(an["window_start"]), float(an["window_end"])
    n_drop = int(an["n_dropped_samples"])
    fig, axes = style.figure(2, 2, width="double", height=5.0)
    axA, axB, axC, axD = axes

    axA.plot(R[:, 0], R[:, 1], "-", color="C0", label=r"centroid $\mathbf{R}(t)$")
    axA.plot(mid[:, 0], mid[:, 1], "--", color="C1", lw=1.0, label=r"midpoint $\mathbf{r}(0.5, t)$")
    axA.plot(*R[0], "o", color="C0", ms=3)
    axA.set_aspect("equal", adjustable="datalim")
    axA.set_xlabel(r"$\mathbf{e}_2\,/\,L_0$")
    axA.set_ylabel(r"$\mathbf{e}_3\,/\,L_0$")
    # above the panel: inside, it covered the start of the midpoint trajectory
    axA.legend(loc="lower center", bbox_to_anchor=(0.55, 1.0), ncols=2, fontsize=7, borderaxespad=0.1)

    axB.plot(t, U_t, "-", color="C0", label=r"$U(t) = \mathbf{e}_S\cdot\partial_t\mathbf{R}$")
    axB.axhline(U, color="black", ls="--", lw=1.0, label=rf"$\bar U = {U:.3f}$")
    axB.set_xlabel(T_LABEL)
    axB.set_ylabel(r"$U\,/\,(L_0 f)$")
    axB.set_xlim(t[0], t[-1])
    style.sci_axis(axB)
    lo, hi = np.nanmin(U_t), np.nanmax(U_t)
    axB.set_ylim(min(0.0, lo - 0.05 * (hi - lo)), max(hi + 0.1 * (hi - lo), 1.1 * U))

    s = an["s"].values
    uT = an["uT_snapshot"]
    t_snap = an["t_snapshot"]
    for snap, ls, colour, what in (("onset", "-", "C0", "onset"), ("mid-period", "--", "C2", "mid-period")):
        axC.plot(
            s,
            uT.sel(snapshot=snap).values,
            ls,
            color=colour,
            label=rf"$t = {float(t_snap.sel(snapshot=snap)):.2f}$ ({what})",
        )
    axC.axhline(0, color="0.7", lw=0.6)
    axC.set_xlabel(S_LABEL)
    axC.set_ylabel(r"$\mathbf{e}_T\cdot\mathbf{u}\,/\,(L_0 f)$")
    axC.set_xlim(0, 1)
    axC.legend(loc="lower center", bbox_to_anchor=(0.55, 1.0), ncols=2, fontsize=7, borderaxespad=0.1)

    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    axD.plot(t[sel] - t0, UT_t[sel], "-", color="C0")
    axD.axhline(0, color="0.7", lw=0.6)
    axD.set_xlabel(rf"$(t - {t0:g}\,T)\,/\,T$")
    axD.set_ylabel(r"$\mathbf{e}_T\cdot\partial_t\mathbf{R}\,/\,(L_0 f)$")
    axD.set_xlim(0, period)
    style.sci_axis(axD)
    style.annotate_dropped(axA, n_drop, "non-finite sample")
    # in the final layout, where it covers no curve of U(t) (was fixed at the lower right)
    style.place_clear(axB, lambda loc: axB.legend(loc=loc), make_room=True)

    info = {
        "window": [t0, t1],
        "U": U,
        "U_pca": float(an["U_pca"]),
        "U_dataset": _value(an["U_dataset"]),
        "U_pca_dataset": _value(an["U_pca_dataset"]),
        "e_S": an["e_S"].values.tolist(),
        "e_S_pca": an["e_S_pca"].values.tolist(),
        "angle_eS_vs_pca_deg": float(an["angle_eS_vs_pca"]),
        "R_start": R[0].tolist(),
        "R_end": R[-1].tolist(),
        "transverse_centroid_velocity": {
            "max_abs": float(an["UT_max_abs"]),
            "mean": float(an["UT_mean"]),
            "max_abs_over_U": float(an["UT_max_abs_over_U"]),
        },
        "transverse_centreline_velocity_max_abs": float(an["uT_max_abs"]),
        "n_dropped_samples": n_drop,
        "notes": _notes(an.attrs, "sample_notes"),
    }
    return FigureResult(fig, info, n_failed=n_drop)


def _kymo(ax, t, s, field, cmap, label, vmax):
    mesh = ax.pcolormesh(t, s, field.T, cmap=cmap, vmin=-vmax, vmax=vmax, shading="nearest", rasterized=True)
    cb = ax.figure.colorbar(mesh, ax=ax, pad=0.02, aspect=25)
    cb.set_label(label)
    cb.formatter.set_powerlimits((-2, 3))
    cb.formatter.set_useMathText(True)
    cb.update_ticks()
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel(S_LABEL)


def fig3_6(inputs, options: dict) -> FigureResult:
    """Fig 3.6: kymograms of κ̄1, κ0, σ̄2, σ̄3 (t horizontal, s vertical; κ and κ0 share colour
    limits) from the ``showcase`` fields, with the maxima of ``showcase_energy``."""
    an = inputs["showcase_energy"]
    names = [str(f) for f in an["field"].values]
    fields = _showcase_fields(inputs, names)
    t, s = an["t"].values, an["s"].values
    max_abs = {name: float(an["field_max_abs"].sel(field=name)) for name in names}
    bad = {name: int(an["field_non_finite"].sel(field=name)) for name in names}
    n_drop = int(an["n_dropped_samples"])
    fig, axes = style.figure(2, 2, width="double", height=4.6)
    curvature_limit = max(max_abs["kappa"], max_abs["kappa0"])
    labels = {
        "kappa": r"body curvature $\bar\kappa\,L_0$",
        "kappa0": r"preferred curvature $\kappa_0\,L_0$",
        "sigma2": r"shear strain $\bar\sigma_2$",
        "sigma3": r"stretch strain $\bar\sigma_3$",
    }
    limits = {}
    for ax, name in zip(axes, names):
        f = np.where(np.isfinite(fields[name]), fields[name], np.nan)
        limits[name] = curvature_limit if name.startswith("kappa") else (max_abs[name] or 1.0)
        _kymo(ax, t, s, f, style.SIGNED_CMAP, labels[name], limits[name])
        style.annotate_dropped(ax, bad[name], "non-finite value")
    style.annotate_dropped(axes[0], n_drop, "non-finite sample")
    info = {
        # the maxima of each field, and apart from them the colour limits (κ and κ0 share one)
        "max_abs": max_abs,
        "colour_limits": limits,
        "max_sigma_over_max_kappa": float(an["max_strain_over_max_curvature"]),
        "n_dropped_samples": n_drop,
        "non_finite_values": bad,
        "notes": _notes(an.attrs, "sample_notes"),
    }
    return FigureResult(fig, info, n_failed=n_drop)


#: titles of Fig 3.7B/D: right-aligned, clear of the ×10^n factor in the top-left corner
RESIDUAL_TITLE = {"fontsize": 7, "loc": "right"}
#: §3.5.1: the thesis's relative residuals, O(10^-2) for the power balance (Fig 3.7B, Eq. 3.36) and
#: O(10^-3) for the energy balance (Fig 3.7D, Eq. 3.37)
THESIS_RESIDUAL = {"power": 1e-2, "energy": 1e-3}


def _residual_title(ax, what: str, equation: str, residual) -> None:
    """Title of Fig 3.7B/D: what the panel shows in words and how its largest residual compares with the
    thesis's, with the reason where it is smaller (the solver accounts the energy exactly at every step:
    the powers use the quadrature and BDF differences of the residual it zeroes)."""
    peak = float(np.nanmax(np.abs(residual)))
    mantissa, power = f"{peak:.1e}".split("e")
    peak_text = rf"${mantissa} \times 10^{{{int(power)}}}$"
    thesis = THESIS_RESIDUAL[what]
    order = rf"$O(10^{{{math.log10(thesis):.0f}}})$"
    decades = math.log10(thesis / peak) if peak > 0 else math.inf
    if decades >= 1:
        n = round(decades)
        comparison = f"max {peak_text}: {n} decade{'s' if n > 1 else ''} below the thesis's {order}\n"
        comparison += "(exact energy accounting at every step)"
    else:
        comparison = f"max {peak_text}, thesis {order}"
    ax.set_title(f"relative residual of the {what} balance ({equation})\n{comparison}", **RESIDUAL_TITLE)


def fig3_7(inputs, options: dict) -> FigureResult:
    """Fig 3.7: (A) Ẇ, Ḋ = Ḋ_I + Ḋ_F, V̇; (B) (Ẇ + Ḋ − V̇)/avg Ẇ; (C) W, D, ΔV from t = T − 1 (Eq. 3.98);
    (D) (W + D − ΔV)/W(T), all from ``showcase_energy``."""
    an = inputs["showcase_energy"]
    t = an["t_power"].values
    period = float(an["period"])
    t0 = float(an["energy_window_start"])
    n_dropped = int(an["n_dropped_samples"]) + int(an["n_non_finite_power_samples"])
    fig, axes = style.figure(2, 2, width="double", height=4.8)
    axA, axB, axC, axD = axes
    col = style.POWER_COLOURS
    axA.plot(t, an["W_dot"].values, "-", color=col["W"], label=r"$\dot W$")
    axA.plot(t, an["D_dot"].values, "--", color=col["D"], label=r"$\dot D = \dot D_I + \dot D_F$")
    axA.plot(t, an["V_dot"].values, ":", color=col["V"], label=r"$\dot V$")
    axA.axhline(0, color="0.75", lw=0.5)
    axA.set_xlabel(T_LABEL)
    axA.set_ylabel("power (dimensionless)")
    axA.set_xlim(t[0], t[-1])
    axA.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=3, borderaxespad=0.1)

    axB.plot(t, an["power_residual"].values, "-", color="black", lw=1.0)
    axB.set_xlabel(T_LABEL)
    axB.set_ylabel(r"$(\dot W + \dot D - \dot V)\,/\,\mathrm{avg}(\dot W)$" + "\n(0 = exact balance)")
    axB.set_xlim(t[0], t[-1])
    style.sci_axis(axB)
    # what B and D show, in words (their axes give the formulas), against the thesis's residual
    _residual_title(axB, "power", "Eq. 3.36", an["power_residual"].values)

    x = an["t_energy"].values - t0
    axC.plot(x, an["W_t"].values, "-", color=col["W"], label=r"$W(t)$")
    axC.plot(x, an["D_t"].values, "--", color=col["D"], label=r"$D(t)$")
    axC.plot(x, an["V_change_t"].values, ":", color=col["V"], label=r"$\Delta V(t)$")
    axC.axhline(0, color="0.75", lw=0.5)
    axC.set_xlabel(rf"$(t - {t0:g}\,T)\,/\,T$")
    axC.set_ylabel("energy (dimensionless)")
    axC.set_xlim(0, period)

    axD.plot(x, an["energy_residual"].values, "-", color="black", lw=1.0)
    axD.set_xlabel(rf"$(t - {t0:g}\,T)\,/\,T$")
    axD.set_ylabel(r"$(W + D - \Delta V)\,/\,W(T)$" + "\n(0 = exact balance)")
    axD.set_xlim(0, period)
    style.sci_axis(axD)
    _residual_title(axD, "energy", "Eq. 3.37", an["energy_residual"].values)
    style.annotate_dropped(axA, n_dropped, "non-finite sample")
    # in the final layout, where it covers no curve (at the upper left W(t) ran under its lower entries)
    style.place_clear(axC, lambda loc: axC.legend(loc=loc), make_room=True)

    info = {
        "window": [t0, float(t[-1])],
        "mean_W_dot_last_period": float(an["mean_W_dot_last_period"]),
        "power_residual_max_abs_last_period": float(an["power_residual_max"]),
        "power_residual_max_abs_after_first_period": float(an["power_residual_max_after_first_period"]),
        "energy_residual_max_abs": float(an["energy_residual_max"]),
        "energy_residual_final": float(an["energy_residual_final"]),
        "W": float(an["W"]),
        "D": float(an["D"]),
        "delta_V": float(an["V_change"]),
        "D_monotone_decreasing": bool(an["D_monotone_decreasing"]),
        "D_dot_max": float(an["D_dot_max"]),
        "delta_V_source": str(an.attrs["delta_V_source"]),
        "dataset_scalars": {
            k: _value(an[f"{k}_dataset"])
            for k in ("W", "D_I", "D_F", "V_change", "power_balance_error", "energy_balance_error")
        },
        "n_dropped_samples": n_dropped,
        "notes": _notes(an.attrs, "power_notes"),
    }
    return FigureResult(fig, info, n_failed=n_dropped)


def video3_1(inputs, options: dict) -> FigureResult:
    """Video 3.1: the ``showcase`` centreline over the run with a trail of the centroid (from
    ``showcase_energy``) (animated GIF)."""
    from matplotlib.animation import FuncAnimation

    an = inputs["showcase_energy"]
    fields = _showcase_fields(inputs, ("r2", "r3"))
    r2, r3 = fields["r2"], fields["r3"]
    t, R = an["t"].values, an["R"].values
    n_frames_max = int(options.get("frames", 125))
    stride = max(1, int(options.get("stride", math.ceil(len(t) / n_frames_max))))
    frames = list(range(0, len(t), stride))
    if frames[-1] != len(t) - 1:
        frames.append(len(t) - 1)
    fps = int(options.get("fps", 20))

    fig, axes = style.figure(
        1, 1, width=float(options.get("width", 4.0)), height=float(options.get("height", 4.0)), panel_labels=False
    )
    ax = axes[0]
    # square window holding every position of the run
    lo = np.array([np.nanmin(r2), np.nanmin(r3)])
    hi = np.array([np.nanmax(r2), np.nanmax(r3)])
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2 + 0.05
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$\mathbf{e}_2\,/\,L_0$")
    ax.set_ylabel(r"$\mathbf{e}_3\,/\,L_0$")
    (body,) = ax.plot([], [], "-", color="C0", lw=2.5, solid_capstyle="round")
    (head,) = ax.plot([], [], "o", color="C3", ms=4, label="head (s = 0)")
    (trail,) = ax.plot([], [], "-", color="0.4", lw=0.9, label=r"centroid $\mathbf{R}(t)$")
    (cent,) = ax.plot([], [], "x", color="black", ms=5)
    stamp = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=8)
    ax.legend(loc="upper right", fontsize=7)

    def draw(i):
        body.set_data(r2[i], r3[i])
        head.set_data([r2[i, 0]], [r3[i, 0]])
        trail.set_data(R[: i + 1, 0], R[: i + 1, 1])
        cent.set_data([R[i, 0]], [R[i, 1]])
        stamp.set_text(rf"$t = {t[i]:.2f}\,T$")
        return body, head, trail, cent, stamp

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    draw(frames[-1])
    n_drop = int(an["n_dropped_samples"])
    info = {
        "frames": len(frames),
        "fps": fps,
        "stride": stride,
        "U": float(an["U"]),
        "n_dropped_samples": n_drop,
        "notes": _notes(an.attrs, "sample_notes"),
    }
    return FigureResult(fig, info, animation=anim, fps=fps, n_failed=n_drop)


# ----------------------------------------------------------------------------------------
# convergence and runtime


def _k_styles(ks) -> tuple[dict, dict]:
    """Colour and marker per BDF order, fixed by k itself (same k looks the same in every figure)."""
    n = max(5, max(ks, default=1))
    palette = style.discrete_colours(n)
    return ({kk: palette[(kk - 1) % n] for kk in ks}, {kk: style.MARKERS[(kk - 1) % len(style.MARKERS)] for kk in ks})


def _status_counts(counts) -> dict:
    """{status label: count} of a status_count DataArray, statuses that occur only."""
    return {str(label): int(n) for label, n in zip(counts["status"].values, counts.values) if n}


def _fit(an, prefix, **where) -> dict | None:
    """The stored power-law fit ``<prefix>_<field>`` at ``where`` as a dict (None: no fit)."""
    slope = an["time_slope" if prefix == "time_fit" else "space_slope"].sel(**where)
    if not np.isfinite(slope):
        return None
    out = {"slope": float(slope)}
    for name in FIT_FIELDS[1:]:
        value = an[f"{prefix}_{name}"].sel(**where).values.item()
        out[name] = int(value) if name == "n_points" else float(value)
    return out


def _convergence(inputs, options: dict, iterate: bool) -> FigureResult:
    """ε_R, ε_U, ε_W of one iterate value: top row against Δt at N_max, bottom row against N at Δt_min."""
    from matplotlib.lines import Line2D

    an_all = inputs["convergence_analysis"]
    an = an_all.sel(iterate=int(bool(iterate)))
    fit_orders = [int(k) for k in options.get("fit_orders", (1, 2))]
    dt, N, k = an["dt"].values, an["N"].values.astype(float), an["k_point"].values
    failed = an["failed"].values.astype(bool)
    bounds = {str(m): float(b) for m, b in zip(an["quantity"].values, an["bound"].values)}
    metrics = [str(m) for m in an["quantity"].values]
    notes = _notes(an_all.attrs, f"notes_iterate_{int(bool(iterate))}")

    fig, axes = style.figure(2, 3, width="double", height=4.9)
    info: dict[str, Any] = {
        "iterate": bool(iterate),
        "n_points": int(an["n_points"]),
        "n_failed": int(an["n_failed"]),
        "status_counts": _status_counts(an["status_count"]),
        "bounds": bounds,
    }
    if int(an["reference_point"]) < 0:
        why = "no successful points" if info["n_failed"] == info["n_points"] else "reference run failed"
        for ax in axes:
            ax.text(0.5, 0.5, why, ha="center", va="center", transform=ax.transAxes)
        info["notes"] = notes
        return FigureResult(fig, info, n_failed=info["n_failed"])

    ref_iter = int(an["reference_iterate"])
    info["reference"] = {
        "point": int(an["reference_point"]),
        "dt": float(an["reference_dt"]),
        "N": int(an["reference_N"]),
        "k": int(an["reference_k"]),
        "iterate": None if ref_iter < 0 else bool(ref_iter),
        "U": float(an["reference_U"]),
        "W": float(an["reference_W"]),
        "R_final": an["reference_R_final"].values.tolist(),
    }
    N_max, dt_min = float(an["N_max"]), float(an["dt_min"])
    ref_N = int(an["reference_N"])
    info["N_max"], info["dt_min"] = int(N_max), dt_min
    lines = {"time": an["on_time_line"].values.astype(bool), "space": an["on_space_line"].values.astype(bool)}
    n_failed_line = {"time": int(an["n_failed_time_line"]), "space": int(an["n_failed_space_line"])}
    ks = [int(kk) for kk, present in zip(an["k"].values, an["k_present"].values) if present]
    colours, markers = _k_styles(ks)
    space_min_k = _space_fit_min_k(an_all)
    info["space_fit_min_k"] = space_min_k

    drawn: set = set()
    slope_labels: list = []  # (axis, fit line, text), written beside their lines once the scales are set
    fit_ranges: dict = {}  # quantity -> the points its N fit pools (named in the heading)
    time_labels: dict = {}  # axis: [(k, text)], one stacked block per Δt panel naming each k
    for row, kind in enumerate(("time", "space")):
        line = lines[kind]
        for col, m in enumerate(metrics):
            ax = axes[3 * row + col]
            e = an["error"].sel(quantity=m).values
            for kk in ks:
                # the reference's own N on the space line measures the reference against itself (its time
                # error only, 5-6 decades down) and is left out of the fit: leave it out of the panel too
                sel = np.flatnonzero(line & (k == kk) & ~failed & ((N != ref_N) if kind == "space" else True))
                if len(sel) == 0:
                    continue
                xs = dt[sel] if kind == "time" else N[sel]
                es = e[sel]
                positive = es > 0
                order = np.argsort(xs)
                ax.plot(
                    xs[order][positive[order]],
                    es[order][positive[order]],
                    "-",
                    color=colours[kk],
                    lw=0.6,
                    alpha=0.6,
                    marker=markers[kk],
                    ms=4.5,
                    mfc=colours[kk],
                    mec="black",
                    mew=0.4,
                    label=rf"$k = {kk}$",
                )
                fit = _fit(an, "time_fit", k=kk, quantity=m) if kind == "time" else None
                if fit is not None and kk in fit_orders:
                    hh = np.array([fit["h_min"], fit["h_max"]])
                    (fit_line,) = ax.plot(
                        hh, fit["prefactor"] * hh ** fit["slope"], "--", color=FIT_COLOUR, lw=1.2, zorder=5
                    )
                    text = f"k = {kk}: {fit['slope']:.2f}" + _r2_text(fit)  # "slope" once, in the block's title
                    time_labels.setdefault(ax, []).append((kk, text))
                    drawn.add("fit")
            level = float(an["saturation"].sel(quantity=m))
            if kind == "time" and math.isfinite(level):
                ax.axhline(level, color=SATURATION_COLOUR, ls=":", lw=1.4, zorder=4)
                drawn.add("saturation")
            fit = _fit(an, "space_fit", quantity=m) if kind == "space" else None
            if fit is not None:
                nn = np.array([1.0 / fit["h_max"], 1.0 / fit["h_min"]])
                (fit_line,) = ax.plot(
                    nn, fit["prefactor"] * (1.0 / nn) ** fit["slope"], "--", color=FIT_COLOUR, lw=1.2, zorder=5
                )
                # the label stays one line to fit beside its line; which points entered is in the heading
                slope_labels.append((ax, fit_line, f"slope −{fit['slope']:.2f}" + _r2_text(fit)))
                fit_ranges[m] = _space_fit_range(fit, space_min_k)
                drawn.add("fit")
            ax.axhline(bounds[m], color="black", ls="--", lw=0.9)
            ax.set_xscale("log")
            if kind == "time":
                style.log_ticks(ax, "x", dt[line])
            else:  # the N drawn (not the reference's), the thesis's N = 750 always labelled
                shown_N = N[line & ~failed & (N != ref_N)]
                style.log_ticks(ax, "x", shown_N, integer=True, keep=(THESIS_N,), min_decades=N_TICK_DECADES)
            if any(np.any(np.asarray(ln.get_ydata()) > 0) for ln in ax.get_lines() if len(ln.get_xdata()) > 1):
                ax.set_yscale("log")
            else:
                ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
            ax.set_ylabel(rf"$\varepsilon_{m}$")
            ax.set_xlabel(r"$\Delta t\,/\,T$" if kind == "time" else r"$N$")
            title = rf"$N = {int(N_max)}$" if kind == "time" else rf"$\Delta t = {dt_min:g}\,T$"
            if n_failed_line[kind]:
                title += f" · {n_failed_line[kind]} failed, dropped"
            ax.set_title(title, fontsize=7.5, loc="left", x=0.06, color="#b2182b" if n_failed_line[kind] else "black")

    handles = [
        Line2D([], [], color=colours[kk], ls="", marker=markers[kk], mec="black", mew=0.4, label=rf"$k = {kk}$")
        for kk in ks
    ]
    if "fit" in drawn:
        handles.append(Line2D([], [], color=FIT_COLOUR, ls="--", label="power-law fit"))
    if "saturation" in drawn:
        handles.append(Line2D([], [], color=SATURATION_COLOUR, ls=":", lw=1.4, label="saturation level"))
    handles.append(Line2D([], [], color="black", ls="--", lw=0.9, label="error bound"))
    # the note on the missing plateau (if any) heads the legend below the panels
    note = _saturation_note(an, metrics, ks, lines["time"], failed)
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=len(handles),
        fontsize=7,
        title=note or None,
        title_fontsize=6.5,
    )
    if note:
        info["saturation_note"] = note
    heading = _convergence_heading(info["reference"], iterate, ref_N, fit_ranges)
    info["space_fit_ranges"] = fit_ranges
    if info["n_failed"]:
        heading += (
            f"\n{info['n_failed']} of {info['n_points']} points (iterate = {bool(iterate)}) failed and are not shown"
        )
    info["heading"] = heading
    fig.suptitle(heading, fontsize=7, color="#b2182b" if info["n_failed"] else "black")

    # the Δt panels fit up to two orders k whose lines run close together (and meet at large Δt): a
    # label beside each does not fit, two in a row read as one; one block per panel names each k, its
    # marker in front, in the corner where it covers no data (room made above the data if needed).  The
    # rows are short ("slope" once, in the title): a block wider than its panel sticks out of it, and the
    # layout at saving then narrows every panel to make room for it (the smoke grid's 147 px panels
    # shrank to 61 px under the 155 px rows "k = 1: slope 1.28 (r² = 1.00)")
    if slope_labels or time_labels:
        style.lay_out(fig)  # the final layout, once for all the labels
    for ax, entries in time_labels.items():
        handles = [
            Line2D(
                [],
                [],
                color=FIT_COLOUR,
                ls="--",
                lw=1.2,
                marker=markers[kk],
                ms=4,
                mfc=colours[kk],
                mec="black",
                mew=0.4,
            )
            for kk, _ in entries
        ]
        texts = [text for _, text in entries]

        def block(loc, ax=ax, handles=handles, texts=texts):
            return ax.legend(
                handles,
                texts,
                loc=loc,
                title=TIME_SLOPE_TITLE,
                title_fontsize=6.5,
                alignment="left",
                fontsize=6.5,
                labelcolor=FIT_COLOUR,
                handlelength=2.0,
                handletextpad=0.4,
                borderpad=0.3,
                borderaxespad=0.3,
                labelspacing=0.25,
                frameon=True,
                framealpha=0.9,
                edgecolor="none",
            )

        style.place_clear(ax, block, make_room=True).get_title().set_color(FIT_COLOUR)
    # the N panels' one pooled fit each: its slope beside its line where it covers no data (the fixed
    # offsets of old crossed the error bound); failing that, in a box in a clear corner
    for ax, fit_line, text in slope_labels:
        box = style.clear_text(ax, text, fontsize=6.5, color=FIT_COLOUR)
        style.place_beside(
            ax,
            fit_line,
            text,
            draw=False,
            fontsize=6.5,
            color=FIT_COLOUR,
            zorder=11,
            fallback=lambda ax=ax, box=box: style.place_clear(ax, box, make_room=True),
        )

    k_all = [int(kk) for kk in an["k"].values]
    info["time_slopes"] = {
        m: {kk: fit for kk in k_all if (fit := _fit(an, "time_fit", k=kk, quantity=m))} for m in metrics
    }
    info["mean_time_slope"] = {
        str(kk): (_value(an["mean_time_slope"].sel(k=kk)) if kk in k_all else None) for kk in fit_orders
    }
    info["space_slopes"] = {m: fit for m in metrics if (fit := _fit(an, "space_fit", quantity=m))}
    info["mean_space_slope"] = _value(an["mean_space_slope"])
    info["fit_r2"] = {
        "time": {m: {str(kk): fit["r2"] for kk, fit in fits.items()} for m, fits in info["time_slopes"].items()},
        "space": {m: fit["r2"] for m, fit in info["space_slopes"].items()},
    }
    info["space_panels_exclude_N"] = ref_N
    info["saturation"] = {
        m: {
            "level": float(an["saturation"].sel(quantity=m)),
            "n_points": int(an["saturation_n_points"].sel(quantity=m)),
        }
        for m in metrics
        if int(an["saturation_n_points"].sel(quantity=m))
    }
    met_time = an["bound_met_time_line"]  # NaN: no point of that k on the time line
    info["bounds_met_on_time_line"] = {
        str(kk): {
            m: bool(met_time.sel(k=kk, quantity=m)) for m in metrics if np.isfinite(met_time.sel(k=kk, quantity=m))
        }
        for kk in k_all
        if np.isfinite(met_time.sel(k=kk)).any()
    }
    info["bounds_met_on_space_line_k>=2"] = {
        str(int(nn)): bool(v)
        for nn, v in zip(an["N_grid"].values, an["bound_met_space_line"].values)
        if math.isfinite(v)
    }
    info["n_failed_time_line"] = n_failed_line["time"]
    info["n_failed_space_line"] = n_failed_line["space"]
    info["notes"] = notes
    return FigureResult(fig, info, n_failed=info["n_failed"])


def _sci(x: float) -> str:
    """``x`` as a mathtext 1.2 × 10^n."""
    mantissa, power = f"{x:.1e}".split("e")
    return rf"${mantissa} \times 10^{{{int(power)}}}$"


def _saturation_note(an, metrics, ks, time_line, failed) -> str:
    """Why the Δt panels show no plateau at the saturation levels of the thesis's Fig 3.8 (its caption), from the
    data: the smallest error each Δt panel draws against the thesis's level, and our own plateau (the
    analysis' saturation level) where one was detected.  Empty if the thesis gives no level or no error
    was drawn."""
    k, e_all = an["k_point"].values, an["error"]
    lowest, thesis = [], []
    for m in metrics:
        e = e_all.sel(quantity=m).values
        drawn = e[time_line & ~failed & np.isin(k, ks) & (e > 0)]
        if m not in THESIS_SATURATION or len(drawn) == 0:
            return ""
        lowest.append(float(drawn.min()))
        thesis.append(THESIS_SATURATION[m])
    names = ", ".join(rf"$\varepsilon_{m}$" for m in metrics)
    decades = ", ".join(f"{math.log10(t / lo):.1f}" for t, lo in zip(thesis, lowest))
    lines = [
        f"Δt panels: no plateau at the saturation levels of the thesis's Fig 3.8, {names} "
        f"({', '.join(_sci(t) for t in thesis)}),",
        f"which §3.5.2 ascribes to its linear-solver and Picard tolerances.  Ours fall to "
        f"{', '.join(_sci(lo) for lo in lowest)} ({decades} decades lower)",
        "with the exact Jacobian and a direct banded solve",
    ]
    ours = [
        (m, float(an["saturation"].sel(quantity=m))) for m in metrics if np.isfinite(an["saturation"].sel(quantity=m))
    ]
    if ours:
        found = ", ".join(rf"$\varepsilon_{m}$ at {_sci(level)}" for m, level in ours)
        lines[-1] += f"; the only plateau detected ({found}, dotted) is the precision floor of our solve."
    else:
        lines[-1] += "."
    return "\n".join(lines)


def _space_fit_min_k(an) -> int:
    """The smallest BDF order pooled into the N fits: the analysis' option, else its default."""
    options = an.attrs.get("options", "{}")
    options = json.loads(options) if isinstance(options, str) else dict(options)
    default = inspect.signature(convergence_study).parameters["space_fit_min_k"].default
    return int(options.get("space_fit_min_k", default))


def _space_fit_range(fit: dict, min_k: int) -> str:
    """Which points enter a pooled N fit: its N range (from the fit's 1/N range) and the orders k."""
    n_lo, n_hi = round(1.0 / fit["h_max"]), round(1.0 / fit["h_min"])
    return f"N = {n_lo}–{n_hi}, k ≥ {min_k} ({fit['n_points']} points)"


def _convergence_heading(reference: dict, iterate: bool, ref_N: int, fit_ranges: dict) -> str:
    """The figure's title lines: with or without nonlinear iteration, the reference run, which points the
    N fits pool (one range for all three when they agree) and why they stop short of the finest N drawn."""
    how = "with Newton iteration (thesis: Picard)" if iterate else "without iteration (one linearised solve per step)"
    n_fit_max = round(ref_N / REFERENCE_RESOLUTION_FACTOR)
    ranges = sorted(set(fit_ranges.values()))
    pooled = ranges[0] if len(ranges) == 1 else "; ".join(f"{m}: {r}" for m, r in fit_ranges.items())
    return (
        f"{how} · errors against the reference run Δt = {reference['dt']:g} T, N = {reference['N']}, "
        f"k = {reference['k']}\nN fits (D–F){': ' + pooled if ranges else ''}; N ≤ "
        f"N_ref/{REFERENCE_RESOLUTION_FACTOR:g} = {n_fit_max}: finer N measure the reference itself"
    )


def _r2_text(fit: dict) -> str:
    """The fit's quality beside its slope (r² of the log-log least squares)."""
    r2 = fit.get("r2", math.nan)
    return rf" ($r^2$ = {r2:.2f})" if math.isfinite(r2) else ""


def fig3_8(inputs, options: dict) -> FigureResult:
    """Fig 3.8: ε_R, ε_U, ε_W vs Δt (at N_max) and vs N (at Δt_min), with nonlinear iteration
    (slice ``iterate = 1`` of ``convergence_analysis``)."""
    return _convergence(inputs, options, iterate=bool(options.get("iterate", True)))


def fig3_10(inputs, options: dict) -> FigureResult:
    """Fig 3.10: as Fig 3.8 without nonlinear iteration (one linearised solve per step; slice
    ``iterate = 0``)."""
    return _convergence(inputs, options, iterate=bool(options.get("iterate", False)))


def fig3_9(inputs, options: dict) -> FigureResult:
    """Fig 3.9: (A) wall-clock runtime vs Δt (colour N, marker k, solid iterate / dashed not);
    (B) runtime per step T_run Δt / T_sim (from ``convergence_analysis``)."""
    from matplotlib.lines import Line2D

    an = inputs["convergence_analysis"]
    failed = an["runtime_failed"].values.astype(bool)
    dt, N, k = an["dt"].values, an["N"].values.astype(int), an["k_point"].values.astype(int)
    it = an["point_iterate"].values.astype(bool)
    wall, per_step = an["wall_time"].values, an["time_per_step"].values
    fig, axes = style.figure(1, 2, width="double", height=3.0)
    Ns, ks = sorted(set(N.tolist())), sorted(set(k.tolist()))
    colours = dict(zip(Ns, style.discrete_colours(len(Ns))))
    markers = _k_styles(ks)[1]
    for ax, y in zip(axes, (wall, per_step)):
        for nn in Ns:
            for kk in ks:
                for flag in (True, False):
                    sel = np.flatnonzero((N == nn) & (k == kk) & (it == flag) & ~failed)
                    if len(sel) == 0:
                        continue
                    order = sel[np.argsort(dt[sel])]
                    ax.plot(
                        dt[order],
                        y[order],
                        "-" if flag else "--",
                        color=colours[nn],
                        marker=markers[kk],
                        ms=4,
                        mec="black",
                        mew=0.3,
                        lw=0.9,
                    )
        ax.set_xscale("log")
        ax.set_yscale("log")
        style.log_ticks(ax, "x", dt[~failed])
        ax.set_xlabel(r"$\Delta t\,/\,T$")
        style.annotate_dropped(ax, int(failed.sum()), where="title")
    clock = str(an.attrs.get("runtime_clock", "wall"))
    clock_name = CLOCK_NAMES.get(clock, clock)
    axes[0].set_ylabel(rf"runtime $T_\mathrm{{run}}$ / {clock_name} s")
    axes[1].set_ylabel(rf"$T_\mathrm{{run}}\,\Delta t\,/\,T_\mathrm{{sim}}$ / {clock_name} s")
    ranking = _thesis_ranking(dt, N, k, it, wall, failed)
    sweep = inputs.get("convergence")
    newton = {}
    if sweep is not None and "newton_per_step" in sweep:
        nps = np.asarray(sweep["newton_per_step"].values, float)
        newton = {
            name: _num_or_none(np.nanmedian(nps[(it == flag) & ~failed]))
            for flag, name in ((True, "iterate"), (False, "no_iterate"))
            if ((it == flag) & ~failed).any()
        }
    ratio = float(an["runtime_ratio_median"]) if np.isfinite(an["runtime_ratio_median"]) else None
    reading = _runtime_reading(ranking, ratio, newton)
    if ranking:
        # below the panels (the data fill both): the thesis's comparison of §3.5.2 on our runs, and what it means
        fig.supxlabel(
            f"§3.5.2's comparison, no iteration at Δt = {ranking['dt_no_iterate']:g} against iteration at "
            f"Δt = {ranking['dt_iterate']:g}: thesis (N = {RANKING_N}, its solver) "
            f"{THESIS_RUNTIMES_S['no_iterate']:.0f} s vs {THESIS_RUNTIMES_S['iterate']:.0f} s;\nhere (N = {ranking['N']}, "
            f"k = {ranking['k']}, Newton) {ranking['no_iterate_s']:.3g} s vs {ranking['iterate_s']:.3g} s "
            f"({clock_name} seconds)" + (f".  {reading}" if reading else ""),
            fontsize=7,
        )

    h_N = [Line2D([], [], color=colours[nn], lw=2, label=f"N = {nn}") for nn in Ns]
    h_k = [Line2D([], [], color="0.3", ls="", marker=markers[kk], label=f"k = {kk}") for kk in ks]
    h_it = [
        Line2D([], [], color="0.3", ls="-", label="Newton iteration (thesis: Picard)"),
        Line2D([], [], color="0.3", ls="--", label="no iteration"),
    ]
    # legends above the panels: the data fill the whole plotting area
    axes[0].legend(
        handles=h_N,
        loc="lower left",
        bbox_to_anchor=(0.0, 1.02),
        fontsize=6.5,
        ncols=3,
        borderaxespad=0.0,
        handlelength=1.2,
        columnspacing=0.8,
    )
    # three rows, the k's in the first columns and the line styles together in the last one
    h_styles = [h for h in h_it if (it == (h.get_linestyle() == "-")).any()]
    rows = 3
    blank = Line2D([], [], ls="", label=" ")
    h_k_cols = h_k + [blank] * (-len(h_k) % rows)
    axes[1].legend(
        handles=h_k_cols + h_styles,
        loc="lower left",
        bbox_to_anchor=(0.0, 1.02),
        fontsize=6.5,
        ncols=len(h_k_cols) // rows + 1,
        borderaxespad=0.0,
        handlelength=1.6,
        columnspacing=0.8,
    )

    info: dict[str, Any] = {
        "n_points": int(an.sizes["point"]),
        "n_failed": int(an["runtime_n_failed"]),
        "status_counts": _status_counts(an["status_count_all"]),
    }
    exps = {}
    for flag, name in ((1, "iterate"), (0, "no_iterate")):
        gamma = an["runtime_exponent"].sel(iterate=flag)
        median = an["median_time_per_step"].sel(iterate=flag)
        if np.isfinite(median):  # a value only where at least two runtimes exist
            exps[name] = _value(gamma)
            info[f"median_time_per_step_{name}_s"] = float(median)
    info["runtime_exponent_gamma"] = exps
    if np.isfinite(an["runtime_ratio_median"]):
        info["runtime_ratio_iterate_over_no_iterate_median"] = float(an["runtime_ratio_median"])
    info["total_wall_time_s"] = float(an["total_wall_time"])
    info["runtime_clock"] = clock
    if ranking:
        info["thesis_ranking"] = ranking
    if newton:
        info["median_newton_per_step"] = newton
    if reading:
        info["reading"] = reading
    return FigureResult(fig, info, n_failed=info["n_failed"])


def _runtime_reading(ranking: dict | None, ratio: float | None, newton: dict) -> str:
    """One sentence of interpretation from the data: whether §3.5.2's ordering holds here, what skipping the
    iteration gains at matched (Δt, N, k) (the median runtime ratio), and the Newton solves a step takes."""
    parts = []
    if ranking and ranking["iterate_s"] > 0:
        ours = ranking["no_iterate_s"] / ranking["iterate_s"]
        thesis = THESIS_RUNTIMES_S["no_iterate"] / THESIS_RUNTIMES_S["iterate"]
        same = (ours < 1) == (thesis < 1)
        parts.append(
            f"The ordering is {'the same' if same else 'reversed'}: no iteration takes {ours:.2f}× the iterated "
            f"run here, {thesis:.2f}× in the thesis"
        )
    if ratio is not None:
        gain = 1.0 - 1.0 / ratio
        text = (
            f"at matched (Δt, N, k) skipping the iteration saves only {100 * gain:.0f} % "
            f"(median ratio iterate / no iterate {ratio:.2f})"
        )
        if newton.get("iterate") is not None:
            text += f", since an iterated step takes a median {newton['iterate']:.2f} Newton solves"
            if newton.get("no_iterate") is not None:
                text += f" (without: {newton['no_iterate']:.2f})"
        parts.append(text)
    if not parts:
        return ""
    return ";\n".join(parts) + "."


#: how the axis names the clock of T_run (analysis attr ``runtime_clock``)
CLOCK_NAMES = {"cpu": "CPU", "wall": "wall-clock"}


def _num_or_none(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


# the thesis's runtime comparison (§3.5.2) is defined with the Chapter 3 expectations (one place)
RANKING_K = THESIS_RUNTIME_K
RANKING_N = THESIS_RUNTIME_N
RANKING_DT_NO_ITERATE = THESIS_RUNTIME_DT["no_iterate"]
RANKING_DT_ITERATE = THESIS_RUNTIME_DT["iterate"]


def _thesis_ranking(dt, N, k, it, runtime, failed) -> dict | None:
    """The thesis's comparison (§3.5.2) on our runs: no iteration at Δt = 1e-3 against iteration at
    Δt = 1e-2, at the N nearest 750 and the k nearest 3 where both runs exist; None if none has both."""
    ok = ~failed & np.isfinite(runtime)
    for nn in sorted(set(N[ok].tolist()), key=lambda v: (abs(v - RANKING_N), -v)):
        for kk in sorted(set(k[ok & (N == nn)].tolist()), key=lambda v: abs(v - RANKING_K)):
            on = ok & (N == nn) & (k == kk)
            a = np.flatnonzero(on & ~it & np.isclose(dt, RANKING_DT_NO_ITERATE))
            b = np.flatnonzero(on & it & np.isclose(dt, RANKING_DT_ITERATE))
            if len(a) and len(b):
                return {
                    "N": int(nn),
                    "k": int(kk),
                    "dt_no_iterate": RANKING_DT_NO_ITERATE,
                    "dt_iterate": RANKING_DT_ITERATE,
                    "no_iterate_s": float(runtime[a[0]]),
                    "iterate_s": float(runtime[b[0]]),
                }
    return None
