"""Chapter 3 figures: the axis labels, sidecar readers and BDF-order styles that more than one figure group uses."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from ...pipeline.io import finite_or_none
from .. import style

T_LABEL = r"$t\,/\,T$"
S_LABEL = r"$s\,/\,L_0$"


def json_value(da) -> Any:
    """A scalar DataArray as a JSON value: float/int, None for NaN."""
    v = da.values.item() if hasattr(da, "values") else da
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def notes_of(attrs, key) -> list:
    notes = attrs.get(key, "[]")
    return list(json.loads(notes) if isinstance(notes, str) else notes)


# convergence and runtime


def k_styles(ks) -> tuple[dict, dict]:
    """Colour and marker per BDF order, fixed by k itself (same k looks the same in every figure)."""
    n = max(5, max(ks, default=1))
    palette = style.discrete_colours(n)
    return ({kk: palette[(kk - 1) % n] for kk in ks}, {kk: style.MARKERS[(kk - 1) % len(style.MARKERS)] for kk in ks})


def status_counts(counts) -> dict:
    """{status label: count} of a status_count DataArray, statuses that occur only."""
    return {str(label): int(n) for label, n in zip(counts["status"].values, counts.values) if n}


def median_newton_per_step(sweep, it, failed) -> dict:
    """Median Newton solves per step with and without iteration, where the sweep records them."""
    if sweep is None or "newton_per_step" not in sweep:
        return {}
    nps = np.asarray(sweep["newton_per_step"].values, float)
    return {
        name: finite_or_none(np.nanmedian(nps[(it == flag) & ~failed]))
        for flag, name in ((True, "iterate"), (False, "no_iterate"))
        if ((it == flag) & ~failed).any()
    }
