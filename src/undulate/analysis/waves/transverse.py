"""Maximum transverse centreline velocity u_T,max (Eq. 5.6, D14, E18)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ...model import kinematics
from .attack import _swimming_axes
from .conventions import WHOLE_BODY
from .estimates import TransverseVelocity, _Estimate
from .run import _as_run, _Missing, _Run, _window_mask


def transverse_velocity_max(
    ds, *, statistic: str = "time_mean", window: tuple[float, float] = WHOLE_BODY
) -> TransverseVelocity:
    """u_T,max (L0/period) of u_T = u·e_W over the last period, e_W = e1 × e_S (second PCA axis).

    ``statistic="time_mean"`` (thesis code, docs/CHOICES.md E18): time mean of the body maximum of the signed u_T;
    ``statistic="global"`` (Eq. 5.6): maximum over body and period.  The code's second SVD axis has an
    arbitrary sign; e1 × e_S fixes it, and for a periodic, mirror-symmetric gait the time mean of the
    body maximum does not depend on it.
    """
    _uT_statistic(statistic)
    try:
        run = _as_run(ds)
    except _Missing as err:
        return TransverseVelocity(math.nan, None, None, statistic, str(err))
    est = _transverse_velocity_max(run, statistic, window)
    if est.values is None:
        return TransverseVelocity(math.nan, None, None, statistic, est.reason)
    da = xr.DataArray(
        est.values,
        coords={"t": est.extra["t"], "s": run.s},
        dims=("t", "s"),
        name="uT",
        attrs={"units": "1", "long_name": "transverse centreline velocity u·e_W T / L0"},
    )
    return TransverseVelocity(est.mean, da, est.extra["e_W"], statistic)


def _uT_statistic(statistic: str) -> str:
    if statistic not in ("time_mean", "global"):
        raise ValueError(f"statistic must be 'time_mean' or 'global', got {statistic!r}")
    return statistic


def _transverse_velocity_max(run: _Run, statistic: str, window: tuple[float, float]) -> _Estimate:
    """:func:`transverse_velocity_max` on plain arrays: ``mean`` = u_T,max, ``values`` = u_T(t, s)
    over the last period; ``extra``: t (its times), e_W."""
    try:
        _, e_W = _swimming_axes(run)
        last = run.last_period()
        uT = kinematics.project(run.field("u2")[last], run.field("u3")[last], e_W)
    except _Missing as err:
        return _Estimate.failed(str(err))
    t = run.t[last]
    body_max = np.max(uT[:, _window_mask(run.s, window)], axis=1)
    if statistic == "global":
        value = float(np.max(body_max))
    else:
        value = kinematics.time_average(t, body_max, t[0], t[-1])
    return _Estimate(value, math.nan, uT, extra={"t": t, "e_W": e_W})
