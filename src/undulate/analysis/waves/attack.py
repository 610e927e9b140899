"""Angle of attack ψ between the tangent and the swimming direction (Eqs. 5.4–5.5, D13, E13, E18)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ...model import kinematics
from .conventions import ROUNDOFF_CURVATURE, WHOLE_BODY
from .estimates import AngleOfAttack, _Estimate
from .run import _as_run, _Missing, _Run, _window_mask
from .statistics import body_stats


def _swimming_axes(run: _Run) -> tuple[np.ndarray, np.ndarray]:
    """e_S (first PCA axis of the last-period centroid path, along the net displacement; docs/CHOICES.md E13) and
    e_W = e1 × e_S (the in-plane perpendicular).  Computed once per run (ψ and u_T both need it)."""
    if "axes" not in run._cache:
        try:
            run._cache["axes"] = _swimming_axes_of(run)
        except _Missing as err:
            run._cache["axes"] = err
    axes = run._cache["axes"]
    if isinstance(axes, _Missing):
        raise _Missing(str(axes))
    return axes


def _swimming_axes_of(run: _Run) -> tuple[np.ndarray, np.ndarray]:
    last = run.last_period()
    R = kinematics.centroid(run.field("r2")[last], run.field("r3")[last], run.s)
    net = R[-1] - R[0]
    spread = np.ptp(R, axis=0).max()
    if not np.all(np.isfinite(R)) or spread <= ROUNDOFF_CURVATURE:
        raise _Missing("the centroid does not move in the last period; no swimming direction")
    t = run.t[last]
    e_S = kinematics.swimming_direction_pca(t, R, t0=float(t[0]), period=float(t[-1] - t[0]))
    if np.linalg.norm(net) <= ROUNDOFF_CURVATURE:
        raise _Missing("no net displacement over the last period; swimming direction undefined")
    return e_S, kinematics.transverse_direction(e_S)


def angle_of_attack(ds, *, window: tuple[float, float] = WHOLE_BODY, weighting: str = "trapezoid") -> AngleOfAttack:
    """ψ(s, t) = arccos(t·e_S / |t|) ∈ [0, π] over the last period (Eq. 5.4, rad).

    The tangent points tail → head, t = −∂s r (the swimmer moves head first, so ψ is small for a
    straight rod), and e_S is the PCA swimming direction (E13).  ψ̄ is the time mean of the body mean
    of |ψ| (Eq. 5.5; |ψ| = ψ here), ψ_max the time mean of the body maximum (thesis code, docs/CHOICES.md E18).
    ``window`` is the body range (Eq. 5.5 integrates over the whole body).
    """
    try:
        run = _as_run(ds)
    except _Missing as err:
        return AngleOfAttack(math.nan, math.nan, None, None, str(err))
    est = _angle_of_attack(run, window, weighting)
    da = None
    if est.values is not None:
        da = xr.DataArray(
            est.values,
            coords={"t": est.extra["t"], "s": run.s},
            dims=("t", "s"),
            name="psi",
            attrs={"units": "rad", "long_name": "angle of attack ψ between tail→head tangent and e_S"},
        )
    return AngleOfAttack(est.mean, est.extra.get("max", math.nan), da, est.extra.get("e_S"), est.reason)


def _angle_of_attack(run: _Run, window: tuple[float, float], weighting: str) -> _Estimate:
    """:func:`angle_of_attack` on plain arrays: ``mean`` = ψ̄, ``values`` = ψ(t, s) over the last
    period; ``extra``: max (ψ_max), t (the times of ψ), e_S."""
    try:
        e_S, _ = _swimming_axes(run)
    except _Missing as err:
        return _Estimate.failed(str(err))
    last = run.last_period()
    r2, r3 = run.field("r2")[last], run.field("r3")[last]
    t2 = -np.gradient(r2, run.s, axis=1)
    t3 = -np.gradient(r3, run.s, axis=1)
    norm = np.hypot(t2, t3)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_psi = (t2 * e_S[0] + t3 * e_S[1]) / norm
    psi = np.arccos(np.clip(cos_psi, -1.0, 1.0))
    t = run.t[last]
    if not np.all(np.isfinite(psi)):
        return _Estimate.failed("degenerate tangent (zero length) in the last period", psi, t=t, e_S=e_S)
    body_mean, _ = body_stats(np.abs(psi), run.s, window, weighting)
    body_max = np.max(psi[:, _window_mask(run.s, window)], axis=1)
    mean = kinematics.time_average(t, body_mean, t[0], t[-1])
    peak = kinematics.time_average(t, body_max, t[0], t[-1])
    return _Estimate(mean, math.nan, psi, extra={"max": peak, "t": t, "e_S": e_S})
