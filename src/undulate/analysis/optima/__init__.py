"""Fastest and optimal gaits: optima of speed and cost over shape, frequency and viscosity.

Thesis §5.2–5.3.  The derived quantities are numbered as in docs/CHOICES.md:

* D16 fastest preferred waveform: maximum of a bicubic spline of U over the shape grid
  (λ0, c0) or (λ0, A0), refined, then a bounded maximisation started at the refined argmax;
  the emergent waveform (λ, A, c, ψ̄, …) is the spline of the kinematics at that point;
* D17 optimal waveform on a speed level ℓ: the minimum of the work W along the contour
  U/Umax = ℓ (minimum W at constant U is minimum COT = W/U, §5.2.2);
* D18 most cost-effective waveform with a basal metabolic rate: argmin of (W + BMR)/U (Eq. 4.11);
* D19 f_max and f_min along a frequency line; D20/D21 the normalised physical COT against
  frequency and viscosity with the BMR bookkeeping β = BMR·T_c/W_c (:func:`normalised_cot`).

Layers: :class:`ShapeSurface` (module ``surface``) works on one 2-D slice (numpy); :func:`shape_optima`,
:func:`shape_maps` (module ``shape``) and :func:`frequency_optima` (module ``frequency``) apply it over
every extra dim of a labelled Dataset (frequency for S4, viscosity for S5; module ``slices``) and return
labelled Datasets.  A quantity that does not exist (a speed level the grid never reaches, a failed
slice) is NaN with a reason.

This package re-exports the public names of its modules.
"""

from __future__ import annotations

from .frequency import frequency_optima, normalised_cot, normalised_met
from .shape import OPTIMAL_F_LIMIT, SPEED_LEVELS, grid_edge, shape_maps, shape_optima, track_optimal_branch
from .surface import REFINE, ShapeSurface, amplitude_from_shape_factor, mask_failed, shape_factor_from_amplitude

__all__ = [
    "SPEED_LEVELS",
    "REFINE",
    "ShapeSurface",
    "mask_failed",
    "shape_optima",
    "shape_maps",
    "normalised_cot",
    "normalised_met",
    "frequency_optima",
    "track_optimal_branch",
    "amplitude_from_shape_factor",
    "shape_factor_from_amplitude",
    "grid_edge",
    "OPTIMAL_F_LIMIT",
]
