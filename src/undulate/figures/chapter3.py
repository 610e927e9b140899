"""Chapter 3 figures: actuation (3.3B, 3.4B), showcase run (3.5–3.7, Video 3.1), convergence (3.8–3.10).

Every function takes ``(datasets, config)`` — the already opened input datasets by name
(``showcase``, ``convergence``, as declared in undulate.pipeline.catalogue.chapter3) and a dict of options — and returns a
:class:`~undulate.figures.FigureResult` (figure, optional animation, sidecar info).
:func:`undulate.figures.render_figure` opens the inputs and writes the outputs.

Input contract
==============
Showcase figures (3.5, 3.6, 3.7, Video 3.1): ONE single-run dataset as written by
``SimulationResult.to_dataset()`` (docs/ARCHITECTURE.md, "Single-run dataset"):

* dims ``t`` (output samples, t = 0 included, unit = undulation period) and ``s``
  (N nodes on [0, 1], unit = L0);
* fields (t, s): ``r2``, ``r3``, ``kappa``, ``kappa0``, ``sigma2``, ``sigma3``,
  ``u2``, ``u3`` (``u*`` optional: recomputed from r if absent);
* time series (t): ``W_dot``, ``D_I_dot``, ``D_F_dot``, ``V_dot``, ``V`` (``V`` optional:
  then ΔV is the integral of ``V_dot``);
* optional scalars ``U``, ``W`` ... (compared with our own recomputation in the sidecar);
* attrs: parameters (``T``, ``dt``, ``N``, ``k``, ...) and ``status``.

Time samples with non-finite centreline values are dropped, counted in the sidecar and
noted on the figure.

Convergence / runtime figures (3.8, 3.9, 3.10): ONE aggregated netCDF of sweep
``convergence`` with a single dim ``point`` and, along ``point``:

* coordinates ``dt``, ``N``, ``k``, ``iterate`` (0/1 or bool; absent = all one kind),
  ``is_reference`` (bool/int; one reference per ``iterate`` value or a single one used for
  both figures; absent = the finest run is taken);
* variables ``U``, ``W``, ``R_final2``, ``R_final3``, ``wall_time_s`` and ``status``
  (strings ``ok``/``retried``/``diverged``/…, or integer codes with CF ``flag_values`` /
  ``flag_meanings``, else 0 = ok); failed points have NaN numbers;
* optional ``T`` (simulated periods, for the per-step runtime; else attr ``T``, else 5).

A point is *failed* if its status is not ok/retried or any of U, W, R_final is
non-finite; failed points are dropped, counted per panel and annotated.  The
reference point itself has zero error and is left out of the log–log plots (not a failure).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.integrate import cumulative_trapezoid

from ..model import kinematics
from . import style
from ..model.actuation import body_wave, mask
from ..analysis import convergence as conv
from . import FigureResult

__all__ = ["fig3_3", "fig3_4", "fig3_5", "fig3_6", "fig3_7", "video3_1", "fig3_8", "fig3_9", "fig3_10"]

T_LABEL = r"$t\,/\,T$"
S_LABEL = r"$s\,/\,L_0$"
BOUNDS = {"R": 1e-2, "U": 1e-3, "W": 1e-3}
SATURATION_COLOUR = "#b8860b"  # dark goldenrod: the thesis's yellow, visible on white and in grey
FIT_COLOUR = "#d62728"


# ----------------------------------------------------------------------------------------
# analytic figures


def fig3_3(datasets, config: dict) -> FigureResult:
    """Fig 3.3B: centrelines whose curvature is the (unmasked) preferred wave at t = 0, several c0."""
    c0s = [float(c) for c in config.get("c0", (0.4, 0.8, 1.2, 1.6))]
    lam0 = float(config.get("lam0", 1.0))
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
    ax.text(0.5, 0.0, rf"$\lambda_0 = {lam0:g}\,L_0$; dot: head ($s = 0$)", transform=ax.transAxes, ha="center",
            va="top", fontsize=7)
    return FigureResult(fig, {"c0": c0s, "lam0": lam0, "extents": extents})


def fig3_4(datasets, config: dict) -> FigureResult:
    """Fig 3.4B: mask σ_H σ_T (Eq. 3.82) with the code's Δs = 0.01 and the thesis text's 0.1."""
    s_head = float(config.get("s_head", 0.05))
    s_tail = float(config.get("s_tail", 0.95))
    widths = [float(w) for w in config.get("widths", (0.01, 0.1))]
    s = np.linspace(0, 1, 1001)
    fig, axes = style.figure(1, 1, width="single", height=2.4, panel_labels=["B"])
    ax = axes[0]
    styles = ["-", "--", ":", "-."]
    at_ends = {}
    for w, ls in zip(widths, styles):
        m = mask(s, s_head, s_tail, w)
        ax.plot(s, m, ls, color="black" if ls == "-" else "0.45", label=rf"$\Delta s = {w:g}$")
        at_ends[f"{w:g}"] = {"s=0": float(m[0]), "s=1": float(m[-1]), "max": float(m.max())}
    for x in (s_head, s_tail):
        ax.axvline(x, color="0.7", lw=0.7, ls=":")
    ax.set_xlabel(S_LABEL)
    ax.set_ylabel(r"$\sigma_H(s)\,\sigma_T(s)$")
    ax.set_xlim(0, 1)
    ax.set_ylim(-0.02, 1.05)
    ax.legend(loc="center")
    return FigureResult(fig, {"s_head": s_head, "s_tail": s_tail, "mask": at_ends,
                              "notes": ["thesis text Δs = 0.1 violates zero end torque (E4); code value 0.01 is the default"]})


# ----------------------------------------------------------------------------------------
# showcase run


def _single(datasets) -> Any:
    return datasets["showcase"]


def _clean_showcase(ds):
    """Drop time samples with non-finite centreline values; return (ds, n_dropped, notes)."""
    notes = []
    status = str(ds.attrs.get("status", "ok"))
    missing = [v for v in ("r2", "r3") if v not in ds.variables]
    if missing:
        raise ValueError(f"showcase dataset has no centreline fields {missing} (run status: {status})")
    if status not in conv.OK_STATUSES:
        notes.append(f"run status: {status}")
    finite = np.isfinite(ds["r2"].values).all(axis=ds["r2"].get_axis_num("s")) & np.isfinite(
        ds["r3"].values).all(axis=ds["r3"].get_axis_num("s"))
    n_drop = int((~finite).sum())
    if n_drop:
        ds = ds.isel(t=np.flatnonzero(finite))
        notes.append(f"{n_drop} time samples with non-finite centreline dropped")
    if ds.sizes["t"] < 3:
        raise ValueError("showcase dataset has fewer than 3 finite time samples")
    return ds, n_drop, notes


def _period(config, ds) -> float:
    return float(config.get("period", 1.0))


def _nearest(t: np.ndarray, value: float) -> int:
    return int(np.argmin(np.abs(t - value)))


def _velocity_fields(ds):
    if "u2" in ds and "u3" in ds:
        return ds["u2"].transpose("t", "s").values, ds["u3"].transpose("t", "s").values
    t = ds["t"].values
    return (kinematics.time_derivative(t, ds["r2"].transpose("t", "s").values),
            kinematics.time_derivative(t, ds["r3"].transpose("t", "s").values))


def _scalar(ds, name):
    if name in ds.variables and ds[name].ndim == 0:
        v = float(ds[name].values)
        return v if math.isfinite(v) else None
    return None


def fig3_5(datasets, config: dict) -> FigureResult:
    """Fig 3.5: (A) centroid and midpoint trajectories, (B) U(t) and its mean, (C) e_T·u(s) at the
    start and middle of the last period, (D) e_T·∂tR over the last period."""
    ds, n_drop, notes = _clean_showcase(_single(datasets))
    period = _period(config, ds)
    kin = kinematics.from_dataset(ds, period=period)
    t = kin.t
    t0, t1 = kin.window
    fig, axes = style.figure(2, 2, width="double", height=5.0)
    axA, axB, axC, axD = axes

    axA.plot(kin.R[:, 0], kin.R[:, 1], "-", color="C0", label=r"centroid $\mathbf{R}(t)$")
    axA.plot(kin.midpoint[:, 0], kin.midpoint[:, 1], "--", color="C1", lw=1.0, label=r"midpoint $\mathbf{r}(0.5, t)$")
    axA.plot(*kin.R[0], "o", color="C0", ms=3)
    axA.set_aspect("equal", adjustable="datalim")
    axA.set_xlabel(r"$\mathbf{e}_2\,/\,L_0$")
    axA.set_ylabel(r"$\mathbf{e}_3\,/\,L_0$")
    axA.legend(loc="lower left", fontsize=7, frameon=True, framealpha=0.9, edgecolor="none")

    axB.plot(t, kin.U_t, "-", color="C0", label=r"$U(t) = \mathbf{e}_S\cdot\partial_t\mathbf{R}$")
    axB.axhline(kin.U, color="black", ls="--", lw=1.0, label=rf"$\bar U = {kin.U:.3f}$")
    axB.set_xlabel(T_LABEL)
    axB.set_ylabel(r"$U\,/\,(L_0 f)$")
    axB.set_xlim(t[0], t[-1])
    style.sci_axis(axB)
    lo, hi = np.nanmin(kin.U_t), np.nanmax(kin.U_t)
    axB.set_ylim(min(0.0, lo - 0.05 * (hi - lo)), max(hi + 0.1 * (hi - lo), 1.1 * kin.U))
    axB.legend(loc="lower right")

    u2, u3 = _velocity_fields(ds)
    uT = kin.transverse_velocity(u2, u3)
    i_start, i_mid = _nearest(t, t0), _nearest(t, t0 + 0.5 * period)
    axC.plot(kin.s, uT[i_start], "-", color="C0", label=rf"$t = {t[i_start]:.2f}$ (onset)")
    axC.plot(kin.s, uT[i_mid], "--", color="C2", label=rf"$t = {t[i_mid]:.2f}$ (mid-period)")
    axC.axhline(0, color="0.7", lw=0.6)
    axC.set_xlabel(S_LABEL)
    axC.set_ylabel(r"$\mathbf{e}_T\cdot\mathbf{u}\,/\,(L_0 f)$")
    axC.set_xlim(0, 1)
    axC.legend(loc="lower center", bbox_to_anchor=(0.55, 1.0), ncols=2, fontsize=7, borderaxespad=0.1)

    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    axD.plot(t[sel] - t0, kin.UT_t[sel], "-", color="C0")
    axD.axhline(0, color="0.7", lw=0.6)
    axD.set_xlabel(rf"$(t - {t0:g}\,T)\,/\,T$")
    axD.set_ylabel(r"$\mathbf{e}_T\cdot\partial_t\mathbf{R}\,/\,(L_0 f)$")
    axD.set_xlim(0, period)
    style.sci_axis(axD)
    style.annotate_dropped(axA, n_drop, "non-finite sample")

    ut_mean = kinematics.time_average(t, kin.UT_t, t0, t1)
    ut_amp = float(np.max(np.abs(kin.UT_t[sel])))
    info = {
        "window": [t0, t1],
        "U": kin.U,
        "U_pca": kin.U_pca,
        "U_dataset": _scalar(ds, "U"),
        "U_pca_dataset": _scalar(ds, "U_pca"),
        "e_S": kin.e_S.tolist(),
        "e_S_pca": kin.e_S_pca.tolist(),
        "angle_eS_vs_pca_deg": float(np.degrees(np.arccos(np.clip(kin.e_S @ kin.e_S_pca, -1, 1)))),
        "R_start": kin.R[0].tolist(),
        "R_end": kin.R[-1].tolist(),
        "transverse_centroid_velocity": {"max_abs": ut_amp, "mean": ut_mean, "max_abs_over_U": ut_amp / kin.U},
        "transverse_centreline_velocity_max_abs": float(np.max(np.abs(uT[[i_start, i_mid]]))),
        "n_dropped_samples": n_drop,
        "notes": notes,
    }
    return FigureResult(fig, info, n_failed=n_drop)


def _kymo(ax, t, s, field, cmap, label, vlim=None):
    vmax = vlim if vlim is not None else float(np.nanmax(np.abs(field))) or 1.0
    mesh = ax.pcolormesh(t, s, field.T, cmap=cmap, vmin=-vmax, vmax=vmax, shading="nearest", rasterized=True)
    cb = ax.figure.colorbar(mesh, ax=ax, pad=0.02, aspect=25)
    cb.set_label(label)
    cb.formatter.set_powerlimits((-2, 3))
    cb.formatter.set_useMathText(True)
    cb.update_ticks()
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel(S_LABEL)
    return vmax


def fig3_6(datasets, config: dict) -> FigureResult:
    """Fig 3.6: kymograms of κ̄1, κ0, σ̄2, σ̄3 (t horizontal, s vertical; κ and κ0 share colour limits)."""
    ds, n_drop, notes = _clean_showcase(_single(datasets))
    t = ds["t"].values
    s = ds["s"].values
    fields = {name: ds[name].transpose("t", "s").values for name in ("kappa", "kappa0", "sigma2", "sigma3")}
    bad = {name: int((~np.isfinite(f)).sum()) for name, f in fields.items()}
    fig, axes = style.figure(2, 2, width="double", height=4.6)
    kmax = float(max(np.nanmax(np.abs(fields["kappa"])), np.nanmax(np.abs(fields["kappa0"]))))
    labels = {
        "kappa": r"body curvature $\bar\kappa\,L_0$",
        "kappa0": r"preferred curvature $\kappa_0\,L_0$",
        "sigma2": r"shear strain $\bar\sigma_2$",
        "sigma3": r"stretch strain $\bar\sigma_3$",
    }
    amps = {}
    for ax, name in zip(axes, fields):
        f = np.where(np.isfinite(fields[name]), fields[name], np.nan)
        amps[name] = _kymo(ax, t, s, f, style.SIGNED_CMAP, labels[name],
                           vlim=kmax if name.startswith("kappa") else None)
        style.annotate_dropped(ax, bad[name], "non-finite value")
    style.annotate_dropped(axes[0], n_drop, "non-finite sample")
    ratio = max(amps["sigma2"], amps["sigma3"]) / amps["kappa"] if amps["kappa"] else float("nan")
    info = {"max_abs": amps, "max_sigma_over_max_kappa": ratio, "n_dropped_samples": n_drop,
            "non_finite_values": bad, "notes": notes}
    return FigureResult(fig, info, n_failed=n_drop)


def fig3_7(datasets, config: dict) -> FigureResult:
    """Fig 3.7: (A) Ẇ, Ḋ = Ḋ_I + Ḋ_F, V̇; (B) (Ẇ + Ḋ − V̇)/avg Ẇ; (C) W, D, ΔV from t = T − 1 (Eq. 3.98);
    (D) (W + D − ΔV)/W(T)."""
    ds, n_drop, notes = _clean_showcase(_single(datasets))
    period = _period(config, ds)
    t = ds["t"].values.astype(float)
    W_dot = ds["W_dot"].values.astype(float)
    D_dot = ds["D_I_dot"].values.astype(float) + ds["D_F_dot"].values.astype(float)
    V_dot = ds["V_dot"].values.astype(float)
    finite = np.isfinite(W_dot) & np.isfinite(D_dot) & np.isfinite(V_dot)
    n_bad = int((~finite).sum())
    if n_bad:
        notes.append(f"{n_bad} time samples with non-finite powers dropped")
    t, W_dot, D_dot, V_dot = t[finite], W_dot[finite], D_dot[finite], V_dot[finite]
    V = ds["V"].values.astype(float)[finite] if "V" in ds else None
    t0 = float(t[-1] - period)
    win = t >= t0 - 1e-9
    mean_W_dot = kinematics.time_average(t, W_dot, t0, t[-1])
    resid_p = (W_dot + D_dot - V_dot) / mean_W_dot

    if "W_last" in ds:
        # accumulated by the solver at every time step: the residual is the scheme's, not the
        # quadrature error of integrating the coarser output samples
        tw = ds["t_last"].values.astype(float)
        W = ds["W_last"].values.astype(float)
        D = ds["D_I_last"].values.astype(float) + ds["D_F_last"].values.astype(float)
        dV = ds["V_change_last"].values.astype(float)
        dV_source = "solver, every time step"
    else:  # datasets without the solver's step-resolution energies: integrate the output samples
        tw = t[win]
        W = cumulative_trapezoid(W_dot[win], tw, initial=0.0)
        D = cumulative_trapezoid(D_dot[win], tw, initial=0.0)
        if V is not None and np.isfinite(V[win]).all():
            dV = V[win] - V[win][0]
            dV_source = "V"
        else:
            dV = cumulative_trapezoid(V_dot[win], tw, initial=0.0)
            dV_source = "integral of V_dot"
    resid_e = (W + D - dV) / W[-1]

    fig, axes = style.figure(2, 2, width="double", height=4.8)
    axA, axB, axC, axD = axes
    col = style.POWER_COLOURS
    axA.plot(t, W_dot, "-", color=col["W"], label=r"$\dot W$")
    axA.plot(t, D_dot, "--", color=col["D"], label=r"$\dot D = \dot D_I + \dot D_F$")
    axA.plot(t, V_dot, ":", color=col["V"], label=r"$\dot V$")
    axA.axhline(0, color="0.75", lw=0.5)
    axA.set_xlabel(T_LABEL)
    axA.set_ylabel("power (dimensionless)")
    axA.set_xlim(t[0], t[-1])
    axA.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=3, borderaxespad=0.1)

    axB.plot(t, resid_p, "-", color="black", lw=1.0)
    axB.set_xlabel(T_LABEL)
    axB.set_ylabel(r"$(\dot W + \dot D - \dot V)\,/\,\mathrm{avg}(\dot W)$")
    axB.set_xlim(t[0], t[-1])
    style.sci_axis(axB)

    x = tw - t0
    axC.plot(x, W, "-", color=col["W"], label=r"$W(t)$")
    axC.plot(x, D, "--", color=col["D"], label=r"$D(t)$")
    axC.plot(x, dV, ":", color=col["V"], label=r"$\Delta V(t)$")
    axC.axhline(0, color="0.75", lw=0.5)
    axC.set_xlabel(rf"$(t - {t0:g}\,T)\,/\,T$")
    axC.set_ylabel("energy (dimensionless)")
    axC.set_xlim(0, period)
    axC.legend(loc="upper left")

    axD.plot(x, resid_e, "-", color="black", lw=1.0)
    axD.set_xlabel(rf"$(t - {t0:g}\,T)\,/\,T$")
    axD.set_ylabel(r"$(W + D - \Delta V)\,/\,W(T)$")
    axD.set_xlim(0, period)
    style.sci_axis(axD)
    style.annotate_dropped(axA, n_drop + n_bad, "non-finite sample")

    info = {
        "window": [t0, float(t[-1])],
        "mean_W_dot_last_period": mean_W_dot,
        "power_residual_max_abs_last_period": float(np.max(np.abs(resid_p[win]))),
        "power_residual_max_abs_after_first_period": float(np.max(np.abs(resid_p[t >= t[0] + period]))),
        "energy_residual_max_abs": float(np.max(np.abs(resid_e))),
        "energy_residual_final": float(resid_e[-1]),
        "W": float(W[-1]), "D": float(D[-1]), "delta_V": float(dV[-1]),
        "D_monotone_decreasing": bool(np.all(np.diff(D) <= 1e-12 * abs(D[-1]))),
        "D_dot_max": float(np.max(D_dot)),
        "delta_V_source": dV_source,
        "dataset_scalars": {k: _scalar(ds, k) for k in ("W", "D_I", "D_F", "V_change", "power_balance_error",
                                                        "energy_balance_error")},
        "n_dropped_samples": n_drop + n_bad,
        "notes": notes,
    }
    return FigureResult(fig, info, n_failed=n_drop + n_bad)


def video3_1(datasets, config: dict) -> FigureResult:
    """Video 3.1: the centreline over the run with a trail of the centroid (animated GIF)."""
    from matplotlib.animation import FuncAnimation

    ds, n_drop, notes = _clean_showcase(_single(datasets))
    kin = kinematics.from_dataset(ds, period=_period(config, ds))
    t = kin.t
    r2 = ds["r2"].transpose("t", "s").values
    r3 = ds["r3"].transpose("t", "s").values
    n_frames_max = int(config.get("frames", 125))
    stride = max(1, int(config.get("stride", math.ceil(len(t) / n_frames_max))))
    frames = list(range(0, len(t), stride))
    if frames[-1] != len(t) - 1:
        frames.append(len(t) - 1)
    fps = int(config.get("fps", 20))

    fig, axes = style.figure(1, 1, width=float(config.get("width", 4.0)), height=float(config.get("height", 4.0)),
                             panel_labels=False)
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
        trail.set_data(kin.R[: i + 1, 0], kin.R[: i + 1, 1])
        cent.set_data([kin.R[i, 0]], [kin.R[i, 1]])
        stamp.set_text(rf"$t = {t[i]:.2f}\,T$")
        return body, head, trail, cent, stamp

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    draw(frames[-1])
    info = {"frames": len(frames), "fps": fps, "stride": stride, "U": kin.U, "n_dropped_samples": n_drop,
            "notes": notes}
    return FigureResult(fig, info, animation=anim, fps=fps, n_failed=n_drop)


# ----------------------------------------------------------------------------------------
# convergence and runtime


def _coord(ds, name, default=None):
    if name in ds.variables:
        return np.asarray(ds[name].values)
    if default is None:
        raise KeyError(f"convergence dataset lacks '{name}'")
    return np.full(ds.sizes["point"], default)


def _status_counts(ds, subset) -> dict:
    if "status" not in ds.variables:
        return {}
    vals = np.asarray(ds["status"].values)[subset]
    out: dict[str, int] = {}
    for v in vals:
        key = v.decode() if isinstance(v, bytes) else str(v)
        out[key] = out.get(key, 0) + 1
    return out


def _k_styles(ks) -> tuple[dict, dict]:
    """Colour and marker per BDF order, fixed by k itself (same k looks the same in every figure)."""
    n = max(5, max(ks, default=1))
    palette = style.discrete_colours(n)
    return ({kk: palette[(kk - 1) % n] for kk in ks},
            {kk: style.MARKERS[(kk - 1) % len(style.MARKERS)] for kk in ks})


def _finest(values: np.ndarray, other: np.ndarray, largest: bool) -> float:
    """Largest (or smallest) value of ``values`` at which ``other`` takes at least two values."""
    cands = sorted(set(values.tolist()), reverse=largest)
    for v in cands:
        if len(set(other[np.isclose(values, v)].tolist())) >= 2:
            return float(v)
    return float(cands[0])


def _subset_iterate(ds, iterate: bool) -> tuple[np.ndarray, bool]:
    """Mask of points with this iterate flag; (all points, False) when the flag is absent."""
    if "iterate" not in ds.variables:
        return np.ones(ds.sizes["point"], dtype=bool), False
    return np.asarray(ds["iterate"].values).astype(bool) == bool(iterate), True


def _convergence(datasets, config: dict, iterate: bool) -> FigureResult:
    ds = datasets["convergence"]
    if "point" not in ds.dims:
        raise ValueError("convergence dataset must have a 'point' dimension")
    bounds = {**BOUNDS, **config.get("bounds", {})}
    fit_orders = [int(k) for k in config.get("fit_orders", (1, 2))]
    min_slope = float(config.get("min_slope", 0.5))
    space_fit_min_k = int(config.get("space_fit_min_k", 2))
    subset, has_flag = _subset_iterate(ds, iterate)
    failed = conv.failed_mask(ds)
    dt = _coord(ds, "dt").astype(float)
    N = _coord(ds, "N").astype(float)
    k = _coord(ds, "k").astype(int)
    notes = []
    if not has_flag:
        notes.append("dataset has no 'iterate' coordinate; all points used")

    fig, axes = style.figure(2, 3, width="double", height=4.9)
    metrics = ("R", "U", "W")
    ylabels = {m: rf"$\varepsilon_{m}$" for m in metrics}
    info: dict[str, Any] = {"iterate": bool(iterate), "n_points": int(subset.sum()),
                            "n_failed": int((failed & subset).sum()),
                            "status_counts": _status_counts(ds, subset), "bounds": bounds}
    if subset.sum() == 0 or (~failed & subset).sum() == 0:
        for ax in axes:
            ax.text(0.5, 0.5, "no successful points", ha="center", va="center", transform=ax.transAxes)
        info["notes"] = notes + ["no successful points for this iterate value"]
        return FigureResult(fig, info, n_failed=info["n_failed"])

    ref = conv.select_reference(ds, iterate if has_flag else None)
    ref_iter = bool(np.asarray(ds["iterate"].values)[ref]) if has_flag else None
    if has_flag and ref_iter != bool(iterate):
        notes.append(f"no reference with iterate={bool(iterate)}; using the iterate={ref_iter} reference (E42)")
    errs = conv.convergence_errors(ds, ref)
    ref_flag = np.zeros(ds.sizes["point"], dtype=bool)
    ref_flag[ref] = True
    if "is_reference" in ds.variables:
        ref_flag |= np.asarray(ds["is_reference"].values).astype(bool)
    n_changed = int((conv.resolution_changed(ds) & subset).sum())
    if n_changed:
        notes.append(f"{n_changed} points ran at another dt/N than requested (retry) and were dropped")
    info["reference"] = {"point": ref, "dt": float(dt[ref]), "N": int(N[ref]), "k": int(k[ref]), "iterate": ref_iter,
                         "U": float(ds["U"].values[ref]), "W": float(ds["W"].values[ref]),
                         "R_final": [float(ds["R_final2"].values[ref]), float(ds["R_final3"].values[ref])]}

    # the finest resolution that still has a line through it (the reference may sit off the grid)
    N_max = _finest(N[subset], dt[subset], largest=True)
    dt_min = _finest(dt[subset], N[subset], largest=False)
    lines = {
        "time": subset & np.isclose(N, N_max),
        "space": subset & np.isclose(dt, dt_min, rtol=1e-9, atol=0),
    }
    info["N_max"], info["dt_min"] = int(N_max), dt_min
    ks = sorted(set(k[subset & ~ref_flag].tolist())) or sorted(set(k[subset].tolist()))
    colours, markers = _k_styles(ks)

    drawn: set = set()
    time_fits: dict = {m: {} for m in metrics}
    space_fits: dict = {}
    saturation: dict = {}
    bounds_met: dict = {}
    for row, kind in enumerate(("time", "space")):
        line = lines[kind]
        for col, m in enumerate(metrics):
            ax = axes[3 * row + col]
            e = errs[f"eps_{m}"].values
            n_fail_panel = int((line & failed).sum())
            pooled_h, pooled_e, plateau_e = [], [], []
            for kk in ks:
                sel = np.flatnonzero(line & (k == kk) & ~failed)
                if len(sel) == 0:
                    continue
                xs = dt[sel] if kind == "time" else N[sel]
                hs = dt[sel] if kind == "time" else 1.0 / N[sel]
                es = e[sel]
                positive = es > 0
                order = np.argsort(xs)
                ax.plot(xs[order][positive[order]], es[order][positive[order]], "-", color=colours[kk], lw=0.6,
                        alpha=0.6, marker=markers[kk], ms=4.5, mfc=colours[kk], mec="black", mew=0.4,
                        label=rf"$k = {kk}$")
                sat = conv.detect_saturation(hs, es, min_slope=min_slope)
                if sat.saturated:
                    plateau_e.extend(es[sat.plateau].tolist())
                if kind == "time":
                    if sat.fit is not None:
                        time_fits[m][kk] = sat.fit.to_dict()
                    if kk in fit_orders and sat.fit is not None:
                        hh = np.array([sat.fit.h_min, sat.fit.h_max])
                        ax.plot(hh, sat.fit(hh), "--", color=FIT_COLOUR, lw=1.2, zorder=5)
                        hm = math.sqrt(hh[0] * hh[1])
                        ax.annotate(rf"${sat.fit.slope:.2f}$", (hm, sat.fit(hm)), fontsize=7, color=FIT_COLOUR,
                                    xytext=(4, -9), textcoords="offset points")
                        drawn.add("fit")
                    finite = np.isfinite(es)
                    bounds_met.setdefault(str(kk), {})[m] = bool(np.all(es[finite] <= bounds[m])) if finite.any() else None
                elif kk >= space_fit_min_k:
                    # ε(h) ∝ h^β − h_ref^β: within a factor 2 of the reference's resolution the
                    # error measures the reference, not the convergence, so those points are left
                    # out; k = 1 is left out too, its Δt_min time error is a floor (Fig 3.8F)
                    usable = hs >= 2.0 * (1.0 / N[ref]) * (1 - 1e-9)
                    if usable.sum() >= 2:
                        sat = conv.detect_saturation(hs[usable], es[usable], min_slope=min_slope)
                        if sat.fit is not None and sat.power_law.sum() >= 2:
                            pooled_h.extend(hs[usable][sat.power_law].tolist())
                            pooled_e.extend(es[usable][sat.power_law].tolist())
            if kind == "time" and plateau_e:
                level = float(np.mean(plateau_e))
                saturation[m] = {"level": level, "n_points": len(plateau_e)}
                ax.axhline(level, color=SATURATION_COLOUR, ls=":", lw=1.4, zorder=4)
                drawn.add("saturation")
            if kind == "space":
                fit = conv.fit_power_law(pooled_h, pooled_e)
                if fit is not None:
                    space_fits[m] = fit.to_dict()
                    nn = np.array([1.0 / fit.h_max, 1.0 / fit.h_min])
                    ax.plot(nn, fit(1.0 / nn), "--", color=FIT_COLOUR, lw=1.2, zorder=5)
                    nm = math.sqrt(nn[0] * nn[1])
                    ax.annotate(rf"$-{fit.slope:.2f}$", (nm, fit(1.0 / nm)), fontsize=7, color=FIT_COLOUR,
                                xytext=(4, 3), textcoords="offset points")
                    drawn.add("fit")
            ax.axhline(bounds[m], color="black", ls="--", lw=0.9)
            ax.set_xscale("log")
            style.log_ticks(ax, "x", dt[line] if kind == "time" else N[line], integer=(kind == "space"))
            if any(np.any(np.asarray(ln.get_ydata()) > 0) for ln in ax.get_lines() if len(ln.get_xdata()) > 1):
                ax.set_yscale("log")
            else:
                ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes)
            ax.set_ylabel(ylabels[m])
            ax.set_xlabel(r"$\Delta t\,/\,T$" if kind == "time" else r"$N$")
            title = rf"$N = {int(N_max)}$" if kind == "time" else rf"$\Delta t = {dt_min:g}\,T$"
            if n_fail_panel:
                title += f" · {n_fail_panel} failed, dropped"
            ax.set_title(title, fontsize=7.5, loc="left", x=0.06, color="#b2182b" if n_fail_panel else "black")

    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=colours[kk], ls="", marker=markers[kk], mec="black", mew=0.4, label=rf"$k = {kk}$")
               for kk in ks]
    if "fit" in drawn:
        handles.append(Line2D([], [], color=FIT_COLOUR, ls="--", label="power-law fit"))
    if "saturation" in drawn:
        handles.append(Line2D([], [], color=SATURATION_COLOUR, ls=":", lw=1.4, label="saturation level"))
    handles.append(Line2D([], [], color="black", ls="--", lw=0.9, label="error bound"))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=7)
    if info["n_failed"]:
        fig.suptitle(f"{info['n_failed']} of {info['n_points']} points (iterate = {bool(iterate)}) failed and are "
                     "not shown", fontsize=7, color="#b2182b", x=0.99, ha="right")

    def _avg(values):
        values = [v for v in values if v is not None and math.isfinite(v)]
        return float(np.mean(values)) if values else None

    info["time_slopes"] = time_fits
    info["mean_time_slope"] = {str(kk): _avg([time_fits[m][kk]["slope"] for m in metrics if kk in time_fits[m]])
                               for kk in fit_orders}
    info["space_slopes"] = space_fits
    info["mean_space_slope"] = _avg([f["slope"] for f in space_fits.values()])
    info["saturation"] = saturation
    info["bounds_met_on_time_line"] = bounds_met
    space_ok = {}
    for nn in sorted(set(N[lines["space"]].tolist())):
        sel = lines["space"] & np.isclose(N, nn) & ~failed & (k >= 2)
        if sel.any():
            space_ok[str(int(nn))] = bool(all(np.all(errs[f"eps_{m}"].values[sel] <= bounds[m]) for m in metrics))
    info["bounds_met_on_space_line_k>=2"] = space_ok
    info["n_failed_time_line"] = int((lines["time"] & failed).sum())
    info["n_failed_space_line"] = int((lines["space"] & failed).sum())
    info["notes"] = notes
    return FigureResult(fig, info, n_failed=info["n_failed"])


def fig3_8(datasets, config: dict) -> FigureResult:
    """Fig 3.8: ε_R, ε_U, ε_W vs Δt (at N_max) and vs N (at Δt_min), with nonlinear iteration."""
    return _convergence(datasets, config, iterate=bool(config.get("iterate", True)))


def fig3_10(datasets, config: dict) -> FigureResult:
    """Fig 3.10: as Fig 3.8 without nonlinear iteration (one linearised solve per step)."""
    return _convergence(datasets, config, iterate=bool(config.get("iterate", False)))


def _simulated_time(ds, config) -> np.ndarray:
    n = ds.sizes["point"]
    if "T" in ds.variables and ds["T"].ndim == 1:
        return np.asarray(ds["T"].values, dtype=float)
    if "T" in ds.attrs:
        return np.full(n, float(ds.attrs["T"]))
    return np.full(n, float(config.get("T_sim", 5.0)))


def fig3_9(datasets, config: dict) -> FigureResult:
    """Fig 3.9: (A) wall-clock runtime vs Δt (colour N, marker k, solid iterate / dashed not);
    (B) runtime per step T_run Δt / T_sim."""
    ds = datasets["convergence"]
    failed = conv.failed_mask(ds, variables=("wall_time_s",))
    dt = _coord(ds, "dt").astype(float)
    N = _coord(ds, "N").astype(int)
    k = _coord(ds, "k").astype(int)
    it = _coord(ds, "iterate", default=1).astype(bool)
    wall = np.asarray(ds["wall_time_s"].values, dtype=float)
    T_sim = _simulated_time(ds, config)
    per_step = wall * dt / T_sim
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
                    ax.plot(dt[order], y[order], "-" if flag else "--", color=colours[nn], marker=markers[kk],
                            ms=4, mec="black", mew=0.3, lw=0.9)
        ax.set_xscale("log")
        ax.set_yscale("log")
        style.log_ticks(ax, "x", dt[~failed])
        ax.set_xlabel(r"$\Delta t\,/\,T$")
        style.annotate_dropped(ax, int(failed.sum()), where="title")
    axes[0].set_ylabel(r"runtime $T_\mathrm{run}$ / s")
    axes[1].set_ylabel(r"$T_\mathrm{run}\,\Delta t\,/\,T_\mathrm{sim}$ / s")
    from matplotlib.lines import Line2D

    h_N = [Line2D([], [], color=colours[nn], lw=2, label=f"N = {nn}") for nn in Ns]
    h_k = [Line2D([], [], color="0.3", ls="", marker=markers[kk], label=f"k = {kk}") for kk in ks]
    h_it = [Line2D([], [], color="0.3", ls="-", label="iteration"), Line2D([], [], color="0.3", ls="--",
                                                                           label="no iteration")]
    # legends above the panels: the data fill the whole plotting area
    axes[0].legend(handles=h_N, loc="lower left", bbox_to_anchor=(0.0, 1.02), fontsize=6.5, ncols=3,
                   borderaxespad=0.0, handlelength=1.2, columnspacing=0.8)
    axes[1].legend(handles=h_k + [h for h in h_it if (it == (h.get_linestyle() == "-")).any()],
                   loc="lower left", bbox_to_anchor=(0.0, 1.02), fontsize=6.5, ncols=4, borderaxespad=0.0,
                   handlelength=1.6, columnspacing=0.8)

    info: dict[str, Any] = {"n_points": int(ds.sizes["point"]), "n_failed": int(failed.sum()),
                            "status_counts": _status_counts(ds, np.ones(ds.sizes["point"], bool))}
    exps = {}
    for flag in (True, False):
        sel = (it == flag) & ~failed
        if sel.sum() >= 2:
            # pooled slope of log T_run vs log Δt with one offset per (N, k) line
            x, y, groups = np.log(dt[sel]), np.log(wall[sel]), N[sel] * 100 + k[sel]
            xc, yc = x.copy(), y.copy()
            for g in np.unique(groups):
                gi = groups == g
                xc[gi] -= x[gi].mean()
                yc[gi] -= y[gi].mean()
            exps["iterate" if flag else "no_iterate"] = float(np.sum(xc * yc) / np.sum(xc * xc)) if np.sum(
                xc * xc) > 0 else None
            info[f"median_time_per_step_{'iterate' if flag else 'no_iterate'}_s"] = float(np.median(per_step[sel]))
    info["runtime_exponent_gamma"] = exps
    # runtime ratio iterate / no iterate at matched (dt, N, k)
    ratios = []
    for i in np.flatnonzero(it & ~failed):
        j = np.flatnonzero(~it & ~failed & np.isclose(dt, dt[i]) & (N == N[i]) & (k == k[i]))
        if len(j):
            ratios.append(wall[i] / wall[j[0]])
    if ratios:
        info["runtime_ratio_iterate_over_no_iterate_median"] = float(np.median(ratios))
    info["total_wall_time_s"] = float(np.nansum(wall[~failed]))
    return FigureResult(fig, info, n_failed=info["n_failed"])
