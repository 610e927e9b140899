"""Trapezoid integrals, written here rather than imported from ``scipy.integrate`` or taken from numpy.

Importing ``scipy.integrate`` costs a process 0.4–0.9 s (it pulls in ``scipy.special`` and the ODE
solvers), and every simulation job, every job that reads results and the workflow's parsing would pay
it for one cumulative sum.  :func:`cumulative_trapezoid` does scipy's operations in scipy's order, so
it gives the same bits (tests/model/test_quadrature.py).  :func:`trapezoid` does ``numpy.trapezoid``'s
operations in its order in one buffer: numpy's allocates three temporaries of the integrand's size, and
on a run's (501, 129) centreline that took 0.77 ms against 0.17 ms, the same bits.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cumulative_trapezoid", "trapezoid"]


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


def trapezoid(y, x) -> np.ndarray:
    """∫ y dx along the last axis by the trapezoid rule, the samples at ``x`` (1-d, as long as that axis):
    ``numpy.trapezoid(y, x, axis=-1)``, the same operations in the same order, so the same bits."""
    y = np.asarray(y, dtype=float)
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or y.ndim == 0 or x.shape[0] != y.shape[-1]:
        raise ValueError(f"trapezoid: x must be 1-d with the last axis's samples, got {x.shape} for {y.shape}")
    terms = np.add(y[..., 1:], y[..., :-1])
    np.multiply(np.diff(x), terms, out=terms)
    np.divide(terms, 2.0, out=terms)
    return terms.sum(axis=-1)
