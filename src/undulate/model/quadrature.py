"""Cumulative trapezoid integrals, written here rather than imported from ``scipy.integrate``.

Importing ``scipy.integrate`` costs a process 0.4–0.9 s (it pulls in ``scipy.special`` and the ODE
solvers), and every simulation job, every job that reads results and the workflow's parsing would pay
it for one cumulative sum.  :func:`cumulative_trapezoid` does scipy's operations in scipy's order, so
it gives the same bits (tests/model/test_quadrature.py).
"""

from __future__ import annotations

import numpy as np

__all__ = ["cumulative_trapezoid"]


def cumulative_trapezoid(y, x=None, *, dx: float = 1.0, axis: int = -1) -> np.ndarray:
    """∫ y from the first sample to each along ``axis`` by the trapezoid rule, starting at 0: the
    samples at ``x`` (1-d, as long as that axis), or equally spaced by ``dx``.  As
    ``scipy.integrate.cumulative_trapezoid(y, x, dx=dx, axis=axis, initial=0)``."""
    y = np.asarray(y)
    if y.ndim == 0 or y.shape[axis] == 0:
        raise ValueError("cumulative_trapezoid: at least one sample is required along the axis")
    if x is None:
        d = dx
    else:
        x = np.asarray(x)
        if x.ndim != 1 or x.shape[0] != y.shape[axis]:
            raise ValueError(
                f"cumulative_trapezoid: x must be 1-d with the axis's {y.shape[axis]} samples, got shape {x.shape}"
            )
        shape = [1] * y.ndim
        shape[axis] = -1
        d = np.diff(x).reshape(shape)
    upper = [slice(None)] * y.ndim
    lower = [slice(None)] * y.ndim
    upper[axis] = slice(1, None)
    lower[axis] = slice(None, -1)
    res = np.cumsum(d * (y[tuple(upper)] + y[tuple(lower)]) / 2.0, axis=axis)
    start = list(res.shape)
    start[axis] = 1
    return np.concatenate((np.zeros(start, dtype=res.dtype), res), axis=axis)
