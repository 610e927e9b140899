"""Named constants of the wave-kinematics estimators: windows, cutoffs, tolerances (each with its
thesis passage or docs/CHOICES.md entry)."""

from __future__ import annotations

#: Body window s ∈ [0.1, 0.9] of every body mean/std (thesis §4.1, Eq. 4.4).
BODY_WINDOW = (0.1, 0.9)


#: The time unit is the undulation period of κ0, so the preferred frequency is f0 = 1 (§3.5).
PERIOD = 1.0


#: Frequency window t ≥ 1 (thesis code, docs/CHOICES.md E17): skips the switch-on ramp of κ0 (E5).
FREQUENCY_START = 1.0


#: A frequency needs at least two periods of data: with fewer the periodogram peak is a
#: few-cycle fit that cannot distinguish f from its neighbours reliably.
MIN_FREQUENCY_SPAN = 2.0


#: Zero-padding factor of the coarse periodogram (bin = 1 / (8 × span)) before the refinement.
FREQUENCY_PADDING = 8


#: The refinement scans ±2 coarse bins in this many steps and interpolates the best one.
FREQUENCY_REFINE_STEPS = 21


#: Phase-lag window t ≥ 2 (thesis code, docs/CHOICES.md E16).
PHASE_START = 2.0


#: Extra lag samples beyond ±half a period, so that a peak at ±π still has two neighbours
#: for the parabolic interpolation.
LAG_MARGIN = 3


#: Wavelength cutoffs: anterior mean over s ≤ 0.5 (thesis code) or s ≤ 0.7 (thesis text, Fig 4.4D);
#: docs/CHOICES.md E15.
S_CUT_CODE = 0.5


S_CUT_TEXT = 0.7


#: Linking distance of zero-curvature points in the (s, t) plane: the thesis code's DBSCAN eps = 0.1
#: (D12), widened on coarse grids to 1.5 × the 90th percentile of the nearest-neighbour distance so
#: that neighbouring points of one isoline stay linked whatever N and λ.
ISOLINE_EPS = 0.1


ISOLINE_EPS_SPACING = 1.5


#: Rising and falling zeros never belong to one isoline; this coordinate offset keeps them apart.
DIRECTION_SEPARATION = 10.0


#: Clusters with fewer points are noise (the thesis code's DBSCAN uses min_samples = 3).
MIN_ISOLINE_POINTS = 3


#: At least this many isolines must survive; a single one cannot be told from a transient.
MIN_ISOLINES = 2


#: RMS scatter (periods) the smoothing spline t(s) may leave; the thesis code's splrep(s=0.001) on its
#: ≈750 points (N = 250, three isolines) corresponds to ≈1e-3 periods.  Fixing the RMS rather than the
#: total keeps the fit independent of N.
SPLINE_RMS = 1e-3


#: dt/ds counts as reversed when it has the opposite sign of its median and exceeds this fraction of
#: |median| (a mere divergence λ → ∞, dt/ds → 0, must not count).
REVERSAL_FRACTION = 0.05


#: Nodes whose curvature amplitude is below this fraction of the body maximum carry no wave
#: (the free ends, where κ = 0 is a boundary condition).
ZERO_AMPLITUDE_FRACTION = 1e-3


#: Smaller curvature (1/L0) is round-off of a rod at rest.
ROUNDOFF_CURVATURE = 1e-12


#: ψ is averaged over the whole body (Eq. 5.5) and u_T is maximised over the whole body (Eq. 5.6).
WHOLE_BODY = (0.0, 1.0)


#: Tolerance on s when selecting window nodes (s may be float32: 0.1 → 0.099999994).
S_TOL = 1e-6


#: Attributes without which κ0 cannot be rebuilt (the mask and ramp settings default to the code's).
GAIT_KEYS = ("A0", "lam0")
