"""Figs 3.5–3.7 and Video 3.1: the showcase run's kinematics, kymograms and power and energy balances."""

from __future__ import annotations

import math

import numpy as np

from .. import FigureResult, frame_indices, style
from .common import S_LABEL, T_LABEL, json_value, notes_of

__all__ = ["fig3_5", "fig3_6", "fig3_7", "video3_1"]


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

    return FigureResult(fig, _kinematics_info(an), n_failed=n_drop)


def _kinematics_info(an) -> dict:
    """Fig 3.5's sidecar: the swimming direction and speed, the centroid's path and transverse velocities."""
    return {
        "window": [float(an["window_start"]), float(an["window_end"])],
        "U": float(an["U"]),
        "U_pca": float(an["U_pca"]),
        "U_dataset": json_value(an["U_dataset"]),
        "U_pca_dataset": json_value(an["U_pca_dataset"]),
        "e_S": an["e_S"].values.tolist(),
        "e_S_pca": an["e_S_pca"].values.tolist(),
        "angle_eS_vs_pca_deg": float(an["angle_eS_vs_pca"]),
        "R_start": an["R"].values[0].tolist(),
        "R_end": an["R"].values[-1].tolist(),
        "transverse_centroid_velocity": {
            "max_abs": float(an["UT_max_abs"]),
            "mean": float(an["UT_mean"]),
            "max_abs_over_U": float(an["UT_max_abs_over_U"]),
        },
        "transverse_centreline_velocity_max_abs": float(an["uT_max_abs"]),
        "n_dropped_samples": int(an["n_dropped_samples"]),
        "notes": notes_of(an.attrs, "sample_notes"),
    }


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
        "notes": notes_of(an.attrs, "sample_notes"),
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
            k: json_value(an[f"{k}_dataset"])
            for k in ("W", "D_I", "D_F", "V_change", "power_balance_error", "energy_balance_error")
        },
        "n_dropped_samples": n_dropped,
        "notes": notes_of(an.attrs, "power_notes"),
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
    frames, stride = frame_indices(len(t), int(options.get("frames", 125)), options.get("stride"))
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
        "notes": notes_of(an.attrs, "sample_notes"),
    }
    return FigureResult(fig, info, animation=anim, fps=fps, n_failed=n_drop)
