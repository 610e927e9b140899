"""Interval constructions: percentile, Wald-t with Welch–Satterthwaite dof, and crossings censored
at the ends of a simulated grid.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from scipy.stats import t as student_t

from ..inference import crossing

__all__ = ["percentile_interval", "censored_crossing", "beyond", "wald_interval", "welch_dof"]


def percentile_interval(samples, level: float, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Central ``level`` interval of the samples along ``axis``, NaN samples left out.

    Quantiles are order statistics (``inverted_cdf``), so samples censored at ±inf (beyond a
    simulated grid, see :func:`censored_crossing`) give an infinite end instead of a wrong finite one.
    """
    values = np.moveaxis(np.asarray(samples, float), axis, 0)
    q = [(1 - level) / 2, (1 + level) / 2]
    flat = values.reshape(values.shape[0], int(np.prod(values.shape[1:], dtype=int)))
    lo, hi = np.full(flat.shape[1], np.nan), np.full(flat.shape[1], np.nan)
    for j in range(flat.shape[1]):
        column = flat[:, j][~np.isnan(flat[:, j])]
        if column.size:
            lo[j], hi[j] = np.quantile(column, q, method="inverted_cdf")
    shape = values.shape[1:]
    return lo.reshape(shape), hi.reshape(shape)


def censored_crossing(x, y, level: float) -> float:
    """:func:`~undulate.analysis.inference.crossing` of an increasing curve, censored at the grid ends.

    Where y never reaches ``level`` the crossing lies beyond the sampled x: +inf if every finite y is
    below it, −inf if every one is above (NaN if there are no finite y).  Used for quantities that
    grow with the level they are solved for (µ_ip grows with E and ξ; D_I/D grows with E and ξ).
    """
    value = crossing(x, y, level)
    return value if np.isfinite(value) else beyond(y, level)


def beyond(values, level: float) -> float:
    """+inf if every finite value is below ``level``, −inf if every one is above, NaN otherwise."""
    finite = np.asarray(values, float)
    finite = finite[np.isfinite(finite)]
    if finite.size and np.all(finite < level):
        return math.inf
    if finite.size and np.all(finite > level):
        return -math.inf
    return math.nan


def wald_interval(estimate, stderr, dof: float, level: float) -> tuple[np.ndarray, np.ndarray]:
    """estimate ± t_dof((1 + level)/2) · stderr."""
    k = student_t.ppf((1 + level) / 2, dof)
    estimate, stderr = np.asarray(estimate, float), np.asarray(stderr, float)
    return estimate - k * stderr, estimate + k * stderr


def welch_dof(variances: Sequence[float], dofs: Sequence[float]) -> float:
    """Welch–Satterthwaite degrees of freedom of a sum of independent variance estimates."""
    v, n = np.asarray(variances, float), np.asarray(dofs, float)
    return float(np.sum(v) ** 2 / np.sum(v**2 / n))
