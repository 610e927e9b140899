"""Body-window statistics: window-normalised mean and standard deviation along s (Eqs. 4.4–4.6, E10)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .conventions import BODY_WINDOW
from .run import _window_mask


def body_stats(values, s, window: tuple[float, float] = BODY_WINDOW, weighting: str = "trapezoid") -> tuple[Any, Any]:
    """Mean and standard deviation of ``values`` (..., ns) over the nodes with s in ``window``.

    ``weighting="trapezoid"``: the window-normalised integrals of Eqs. 4.4–4.6 (their 1/0.8 factor is
    implicit in the thesis, E10), trapezoid rule over the window nodes, so graded or resampled meshes
    give the same answer.  ``weighting="nodes"``: the arithmetic node mean of the thesis code.
    NaN inside the window propagates.  Returns floats for 1-D input, arrays otherwise.
    """
    values = np.asarray(values, dtype=float)
    s = np.asarray(s, dtype=float)
    sel = _window_mask(s, window)
    if not sel.any():
        nan = np.full(values.shape[:-1], np.nan)
        return (float(nan), float(nan)) if values.ndim == 1 else (nan, nan)
    v = values[..., sel]
    if weighting == "trapezoid" and sel.sum() > 1:
        x = s[sel]
        w = np.empty_like(x)
        w[1:-1] = 0.5 * (x[2:] - x[:-2])
        w[0], w[-1] = 0.5 * (x[1] - x[0]), 0.5 * (x[-1] - x[-2])
    elif weighting in ("trapezoid", "nodes"):
        w = np.ones(sel.sum())
    else:
        raise ValueError(f"weighting must be 'trapezoid' or 'nodes', got {weighting!r}")
    w = w / w.sum()
    mean = v @ w
    std = np.sqrt(np.maximum((v - mean[..., None]) ** 2 @ w, 0.0))
    if values.ndim == 1:
        return float(mean), float(std)
    return mean, std
