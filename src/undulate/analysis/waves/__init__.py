"""Body-wave kinematics of one run: f, A(s), φ(s), λ(s), ψ and u_T,max (thesis §4.1–4.2, Eqs. 5.4–5.6).

Input is a single-run dataset as the pipeline caches it (``SimulationResult.to_dataset()``): dims ``t``
(time in periods) and ``s`` (arc length / L0, head at 0) and the fields ``kappa`` (κ̄1 L0), ``r2``, ``r3``,
``u2``, ``u3``; ``kappa0`` may be absent and is then rebuilt from the parameters in ``ds.attrs``.  The
stored window may be the whole run, t ≥ 1 or only the last period, sampled every 0.01 or 0.02 periods,
with any number of nodes, in float32 or float64.

Every estimator returns NaN together with a reason (never an invented number) when the quantity does
not exist or the stored window is too short.  Conventions (details and thesis passages in
docs/CHOICES.md; "E#" are its text-vs-code choices):

* body window s ∈ [0.1, 0.9] (thesis §4.1, Eq. 4.4) and body means/standard deviations as window-normalised
  integrals, trapezoid rule over the nodes (Eqs. 4.4–4.6 divided by the window length, E10);
* f: periodogram peak of κ(s, ·) over t ≥ 1 (D9, E17), refined to a least-squares sinusoid fit;
* A(s): time maximum of |κ| over the last period (thesis code, docs/CHOICES.md E14) or the Fourier amplitude at f = 1
  (thesis text, ``estimator="fft"``);
* φ(s): argmax of the Pearson-normalised cross-correlation of κ0 and κ (Eqs. 4.1–4.3, E16) over t ≥ 2,
  positive when κ lags κ0 (E12), wrapped to (−π, π]; its body mean/std on the branch of least spread;
* λ(s): zero-curvature isolines of the last period, aligned, smoothing spline t(s), λ = 1/(dt/ds)
  (Eq. 4.6, D12), anterior mean up to s_cut = 0.5 (code) or 0.7 (text) (E15);
* ψ: cos ψ = t·e_S/|t| with t = −∂s r (tail → head) and e_S the PCA swimming direction of the last
  period (Eqs. 5.4–5.5, D13, E13, E18);
* u_T,max: time mean over the last period of the body maximum of u·e_W (thesis code, D14/E18) or the
  global maximum of Eq. 5.6.

Units: times in periods, lengths in L0, curvature in 1/L0, angles in radians.

The estimators live one quantity per module (``frequency``, ``amplitude``, ``phase``, ``wavelength``,
``attack``, ``transverse``) over the shared ``conventions``, ``run``, ``estimates`` and ``statistics``;
``point`` assembles them into the per-point scalars.  This package face re-exports the public API.
"""

from __future__ import annotations

from .amplitude import amplitude, curvature_power_spectrum
from .attack import angle_of_attack
from .conventions import (
    BODY_WINDOW,
    DIRECTION_SEPARATION,
    FREQUENCY_PADDING,
    FREQUENCY_REFINE_STEPS,
    FREQUENCY_START,
    GAIT_KEYS,
    ISOLINE_EPS,
    ISOLINE_EPS_SPACING,
    LAG_MARGIN,
    MIN_FREQUENCY_SPAN,
    MIN_ISOLINE_POINTS,
    MIN_ISOLINES,
    PERIOD,
    PHASE_START,
    REVERSAL_FRACTION,
    ROUNDOFF_CURVATURE,
    S_CUT_CODE,
    S_CUT_TEXT,
    S_TOL,
    SPLINE_RMS,
    WHOLE_BODY,
    ZERO_AMPLITUDE_FRACTION,
)
from .estimates import AngleOfAttack, BodyEstimate, PhaseLag, TransverseVelocity, Wavelength
from .frequency import frequency
from .phase import cross_correlation, phase_lag
from .point import (
    DEFAULT_OPTIONS,
    KINEMATICS_KEYS,
    KINEMATICS_META,
    kinematics_dataset,
    kinematics_options,
    point_kinematics,
)
from .statistics import body_stats
from .transverse import transverse_velocity_max
from .wavelength import wavelength

__all__ = [
    "BODY_WINDOW",
    "KINEMATICS_META",
    "KINEMATICS_KEYS",
    "BodyEstimate",
    "PhaseLag",
    "Wavelength",
    "AngleOfAttack",
    "TransverseVelocity",
    "body_stats",
    "frequency",
    "amplitude",
    "curvature_power_spectrum",
    "phase_lag",
    "cross_correlation",
    "wavelength",
    "angle_of_attack",
    "transverse_velocity_max",
    "point_kinematics",
    "kinematics_dataset",
    "PERIOD",
    "FREQUENCY_START",
    "MIN_FREQUENCY_SPAN",
    "FREQUENCY_PADDING",
    "FREQUENCY_REFINE_STEPS",
    "PHASE_START",
    "LAG_MARGIN",
    "S_CUT_CODE",
    "S_CUT_TEXT",
    "ISOLINE_EPS",
    "ISOLINE_EPS_SPACING",
    "DIRECTION_SEPARATION",
    "MIN_ISOLINE_POINTS",
    "MIN_ISOLINES",
    "SPLINE_RMS",
    "REVERSAL_FRACTION",
    "ZERO_AMPLITUDE_FRACTION",
    "ROUNDOFF_CURVATURE",
    "WHOLE_BODY",
    "S_TOL",
    "GAIT_KEYS",
    "kinematics_options",
    "DEFAULT_OPTIONS",
]
