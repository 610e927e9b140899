"""Preferred-curvature wave κ0(s, t) that drives the undulation (thesis §3.2)."""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit, vectorize

from .compile_flags import FASTMATH
from .parameters import Parameters
from .quadrature import cumulative_trapezoid

__all__ = [
    "mask",
    "ramp",
    "ramp_value",
    "wave_value",
    "wave_phases",
    "wave_from_phases",
    "curvature_wave",
    "preferred_curvature",
    "radius_profile",
    "body_wave",
]


def mask(s: np.ndarray, s_head: float = 0.05, s_tail: float = 0.95, width: float = 0.01) -> np.ndarray:
    """Head/tail onset mask σ_H(s) σ_T(s) (Eq. 3.82); width Δs = 0.01 as in the thesis code (E4)."""
    s = np.asarray(s, dtype=float)
    # logistic written with tanh: no overflow for tiny widths
    sig_head = 0.5 * (1.0 + np.tanh((s - s_head) / (2.0 * width)))
    sig_tail = 0.5 * (1.0 - np.tanh((s - s_tail) / (2.0 * width)))
    return sig_head * sig_tail


@njit(cache=True, fastmath=FASTMATH)
def ramp_value(t: float, time: float, width: float) -> float:
    """Temporal switch-on m_t(t) = 1/(1 + exp(−(t − time)/width)) at one time (docs/CHOICES.md E5),
    written with tanh: no overflow for tiny widths."""
    return 0.5 * (1.0 + math.tanh((t - time) / (2.0 * width)))


@njit(cache=True, fastmath=FASTMATH)
def wave_value(envelope: float, q0: float, s: float, t: float, ramp: float) -> float:
    """κ0 = m_t(t) · envelope · sin(q0 s − 2π t) (Eq. 3.68) at one node and time, with the switch-on
    factor ``ramp`` = m_t(t) (1 without the ramp): the one formula of the wave, used by the compiled
    time step (through :func:`wave_from_phases`) and, through :func:`curvature_wave`, by everything else."""
    space, time = wave_phases(q0, s, t)
    return wave_from_phases(envelope, math.sin(space), math.cos(space), math.sin(time), math.cos(time), ramp)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def wave_phases(q0: float, s: float, t: float) -> tuple[float, float]:
    """The two phases of the wave, q0 s and 2π t."""
    return q0 * s, 2.0 * math.pi * t


@njit(cache=True, fastmath=FASTMATH, inline="always")
def wave_from_phases(envelope, sin_space, cos_space, sin_time, cos_time, ramp):
    """:func:`wave_value` from the sines and cosines of its phases: sin(q0 s − 2π t) = sin q0 s cos 2πt −
    cos q0 s sin 2πt, so the time step evaluates the sines of the nodes once per run and of the time
    once per step, not N − 2 sines per step (docs/CHOICES.md, "Compiled time step")."""
    return envelope * (sin_space * cos_time - cos_space * sin_time) * ramp


def _ramp(t, time, width):
    return ramp_value(t, time, width)


def ramp(t: np.ndarray | float, time: float = 0.5, width: float = 0.1) -> np.ndarray:
    """Temporal switch-on m_t(t) = 1/(1 + exp(−(t − 0.5)/0.1)) of the thesis code (docs/CHOICES.md E5)."""
    return _ufunc(_ramp, "float64(float64, float64, float64)")(np.asarray(t, dtype=float), time, width)


@functools.cache
def _ufunc(function, signature):
    """``function`` as a compiled ufunc, built on first use: building the two ufuncs of this module
    when it is imported cost every job 0.2 s, and most jobs evaluate neither."""
    return vectorize([signature], cache=True)(function)


def curvature_wave(envelope, q0, s, t, ramp_on, ramp_time, ramp_width):
    """κ0 = m_t(t) · envelope(s) · sin(q0 s − 2π t) (Eq. 3.68) as a ufunc of :func:`wave_value`.

    Every argument broadcasts, so one run is evaluated at many times (:func:`preferred_curvature`).
    """
    compiled = _ufunc(_curvature_wave, "float64(float64, float64, float64, float64, boolean, float64, float64)")
    return compiled(envelope, q0, s, t, ramp_on, ramp_time, ramp_width)


def _curvature_wave(envelope, q0, s, t, ramp_on, ramp_time, ramp_width):
    return wave_value(envelope, q0, s, t, ramp_value(t, ramp_time, ramp_width) if ramp_on else 1.0)


def preferred_curvature(params: Parameters, s: np.ndarray, t: float | np.ndarray) -> np.ndarray:
    """κ0(s, t) = m_t(t) σ_H(s) σ_T(s) A0 sin(q0 s − 2π t) (Eqs. 3.68, 3.82).

    ``t`` may be a scalar or an array; with an array the result has shape (len(t), len(s)).
    """
    s = np.asarray(s, dtype=float)
    t_arr = np.asarray(t, dtype=float)
    envelope = params.A0 * mask(s, params.s_head, params.s_tail, params.mask_width)
    if t_arr.ndim:
        t_arr = t_arr[..., None]
    return curvature_wave(envelope, params.q0, s, t_arr, params.ramp, params.ramp_time, params.ramp_width)


def radius_profile(name: str, s: np.ndarray, floor: float = 1e-2) -> np.ndarray:
    """Radius shape function φ(s) ∈ (0, 1] (§3.1.3, docs/CHOICES.md E11).

    ``uniform``: φ ≡ 1, the thesis default.  ``spheroid``: prolate-spheroid
    profile φ = sqrt(1 − (2s − 1)²), floored at ``floor`` so that the rigidities
    (∝ φ², φ⁴) stay positive at the tips.
    """
    s = np.asarray(s, dtype=float)
    if name == "uniform":
        return np.ones_like(s)
    if name == "spheroid":
        return np.maximum(np.sqrt(np.clip(1.0 - (2.0 * s - 1.0) ** 2, 0.0, None)), floor)
    raise ValueError(f"unknown radius profile {name!r}")


def body_wave(c0: float, lam0: float = 1.0, n: int = 401) -> tuple[np.ndarray, np.ndarray]:
    """Centreline of a rod whose curvature is exactly the unmasked wave at t = 0.

    Tangent angle α(s) = ∫ A0 sin(q0 s') ds' with A0 = c0 q0 (App. A.3.1, Eq. A.66), then
    r(s) = ∫ (sin α, cos α) ds'; returns the transverse and longitudinal coordinates.
    """
    q0 = 2 * np.pi / lam0
    s = np.linspace(0.0, 1.0, n)
    alpha = c0 * (1.0 - np.cos(q0 * s))
    return cumulative_trapezoid(np.sin(alpha), s), cumulative_trapezoid(np.cos(alpha), s)
