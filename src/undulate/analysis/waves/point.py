"""Everything for one sweep point: the options, :func:`point_kinematics` (the scalars every sweep
stores) and its labelled form."""

from __future__ import annotations

import json
import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ...model.results import usable as status_usable
from ..defaults import with_defaults
from .amplitude import _amplitude
from .attack import _angle_of_attack
from .conventions import (
    BODY_WINDOW,
    FREQUENCY_START,
    MIN_FREQUENCY_SPAN,
    PHASE_START,
    S_CUT_CODE,
    SPLINE_RMS,
    WHOLE_BODY,
)
from .frequency import _frequency
from .phase import _phase_lag, _phase_method
from .run import _Missing, _Run
from .transverse import _transverse_velocity_max, _uT_statistic
from .wavelength import _wavelength

#: The keys of point_kinematics (besides "notes") with their units and long names.
KINEMATICS_META: dict[str, tuple[str, str]] = {
    "f": ("1", "undulation frequency f / f0, body mean of the κ periodogram peak (D9)"),
    "A_mean": ("1", "body-mean curvature amplitude Ā L0 over s ∈ [0.1, 0.9] (Eq. 4.5, D11)"),
    "A_std": ("1", "standard deviation σA L0 of the curvature amplitude over s ∈ [0.1, 0.9] (Eq. 4.5)"),
    "phase_lag_mean": ("rad", "body-mean phase lag φ̄ of κ behind κ0 (Eqs. 4.1–4.4, D10)"),
    "phase_lag_std": ("rad", "standard deviation σφ of the phase lag over the body (Eq. 4.4)"),
    "lam_mean": ("1", "anterior mean wavelength λ̄ / L0 up to s_cut (Eq. 4.6, D12)"),
    "lam_std": ("1", "anterior standard deviation σλ / L0 of the wavelength (Eq. 4.6)"),
    "psi_mean": ("rad", "mean angle of attack ψ̄ over body and last period (Eq. 5.5, D13)"),
    "psi_max": ("rad", "time mean over the last period of the body maximum of ψ (D13, E18)"),
    "uT_max": ("1", "maximum transverse centreline velocity u_T,max T / L0 (Eq. 5.6, D14, E18)"),
    "c_mean": ("1", "emergent shape factor c = Ā λ̄ / (2π) (§5.2.2)"),
}


KINEMATICS_KEYS = tuple(KINEMATICS_META)


#: the options of point_kinematics and their defaults (declared for config checks in pipeline.catalogue)
DEFAULT_OPTIONS = {
    "window": BODY_WINDOW,  # body window of f, A, φ and the lower end of the λ window
    "weighting": "trapezoid",  # body_stats weighting
    "frequency_start": FREQUENCY_START,
    "amplitude_estimator": "max",
    "phase_start": PHASE_START,
    "phase_method": "auto",
    "s_cut": S_CUT_CODE,
    "spline_rms": SPLINE_RMS,
    "psi_window": WHOLE_BODY,
    "uT_statistic": "time_mean",
}


def kinematics_options(options: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The options :func:`point_kinematics` uses: ``options`` over the defaults (unknown ones refused)."""
    return with_defaults(DEFAULT_OPTIONS, options, "point_kinematics")


def point_kinematics(ds: xr.Dataset, **options) -> dict[str, Any]:
    """Body-wave kinematics of one run as plain floats (NaN when absent) plus ``notes``.

    Keys: f [1/period], A_mean, A_std [κ L0, like A0], phase_lag_mean, phase_lag_std [rad],
    lam_mean, lam_std [L0], psi_mean, psi_max [rad], uT_max [L0/period], c_mean = Ā λ̄ / (2π) [1],
    and ``notes`` = {key: reason} for every NaN.  Options (defaults): window (0.1, 0.9),
    weighting "trapezoid", frequency_start 1.0, amplitude_estimator "max", phase_start 2.0,
    phase_method "auto", s_cut 0.5, spline_rms 1e-3, psi_window (0, 1), uT_statistic "time_mean".
    Datasets whose ``status`` attribute is not ok/retried give all NaN.
    """
    opt = with_defaults(DEFAULT_OPTIONS, options, "point_kinematics")
    out: dict[str, Any] = {key: math.nan for key in KINEMATICS_KEYS}
    notes: dict[str, str] = {}
    status = ds.attrs.get("status", "ok")  # synthetic datasets carry no status: nothing says they failed
    if not status_usable(status):
        reason = f"simulation status {status!r}" + (f": {ds.attrs['message']}" if ds.attrs.get("message") else "")
        out["notes"] = {key: reason for key in KINEMATICS_KEYS}
        return out
    try:
        run = _Run.from_dataset(ds)
    except _Missing as err:
        out["notes"] = {key: str(err) for key in KINEMATICS_KEYS}
        return out
    window, weighting = tuple(opt["window"]), opt["weighting"]

    def put(keys, values, reason):
        for key, value in zip(keys, values):
            out[key] = float(value)
            if not math.isfinite(out[key]):
                notes[key] = reason or "not finite"

    # the array estimators behind the public functions: the numbers without the labelled profiles
    f = _frequency(run, opt["frequency_start"], window, weighting, MIN_FREQUENCY_SPAN)
    put(("f",), (f.mean,), f.reason)
    A = _amplitude(run, opt["amplitude_estimator"], window, weighting, opt["frequency_start"])
    put(("A_mean", "A_std"), (A.mean, A.std), A.reason)
    phi = _phase_lag(run, opt["phase_start"], _phase_method(opt["phase_method"]), window, weighting)
    put(("phase_lag_mean", "phase_lag_std"), (phi.mean, phi.std), phi.reason)
    lam = _wavelength(run, opt["s_cut"], window, weighting, opt["spline_rms"])
    put(("lam_mean", "lam_std"), (lam.mean, lam.std), lam.reason)
    psi = _angle_of_attack(run, tuple(opt["psi_window"]), weighting)
    put(("psi_mean", "psi_max"), (psi.mean, psi.extra.get("max", math.nan)), psi.reason)
    uT = _transverse_velocity_max(run, _uT_statistic(opt["uT_statistic"]), tuple(opt["psi_window"]))
    put(("uT_max",), (uT.mean,), uT.reason)
    out["c_mean"] = out["A_mean"] * out["lam_mean"] / (2 * np.pi)
    if not math.isfinite(out["c_mean"]):
        notes["c_mean"] = "; ".join(f"{k}: {notes[k]}" for k in ("A_mean", "lam_mean") if k in notes) or "not finite"
    out["notes"] = notes
    return out


def kinematics_dataset(ds: xr.Dataset, **options) -> xr.Dataset:
    """point_kinematics as a Dataset of 0-d variables with units/long_name; notes as a JSON attribute."""
    values = point_kinematics(ds, **options)
    data = {
        key: ((), values[key], {"units": units, "long_name": long_name})
        for key, (units, long_name) in KINEMATICS_META.items()
    }
    out = xr.Dataset(data)
    out.attrs["notes"] = json.dumps(values["notes"], ensure_ascii=False)
    out.attrs["options"] = json.dumps({**DEFAULT_OPTIONS, **options}, default=str)
    return out
