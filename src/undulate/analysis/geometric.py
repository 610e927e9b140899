"""The purely geometric swimmer of Appendix A.3.1 (Fig A.1): angle of attack and transverse velocity.

A planar centreline with its head fixed at the origin and the head tangent along e1 carries
the curvature wave κ(s, t) = A sin(q s − 2π t) (Eq. A.83, q = 2π/λ, dimensionless time with
f = 1).  With T0 = e1, N0 = e2 the Frenet–Serret solution is (Eqs. A.73–A.75)

    α(s, t) = ∫₀ˢ κ ds',   T = (cos α, sin α),   N = (−sin α, cos α),

and the tangent angle is the angle of attack ψ = α (Eq. A.77).  Integrating the wave exactly,

    α(s, t) = −c [cos(q s − 2π t) − cos(2π t)],   c = A/q,

whereas Eq. A.84 prints α = −c cos(q s − 2π t) without the constant of integration (which keeps
the head tangent fixed).  The thesis figure is presumably drawn from A.84 as printed, so that is
the default; ``integration_constant=True`` gives the exact integral (docs/CHOICES.md E35).

Centreline and velocity follow from r = ∫₀ˢ T ds' (A.66) and u = ∂t r = ∫₀ˢ ∂tT ds' with
∂tT = ∂tα N, i.e. (re-derived here rather than taken from A.86, which does not follow, E35)

    u(s, t) = ∫₀ˢ ∂tα(s', t) (−sin α, cos α) ds',
    ∂tα = −2π c sin(q s − 2π t)  [− 2π c sin(2π t) with the integration constant].

For small c, cos α ≈ 1 and u2 ≈ −c λ [cos(2π t) − cos(q s − 2π t)], so u2,max = 2 c λ for
λ ≤ 2: the bow-shaped u2,max ∝ c λ contours of Fig A.1D.

Eq. A.85 defines the body average ψ̄(t) = c ∫₀¹ |cos(q s − 2π t)| ds at one instant; it equals
(2/π) c whenever the body holds a whole number of wavelengths (λ = 1/n) and is rippled by λ
otherwise, which is the λ modulation of the bands the thesis describes.  Averaged over a period
as well, the ripple vanishes exactly with A.84 (the period mean of |cos(φ − 2π t)| is 2/π for every
phase φ), so the maps are evaluated at one instant by default (``time = 0``) and over a whole
period with ``time = "period"`` (docs/CHOICES.md E35).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import xarray as xr

from ..model.quadrature import cumulative_trapezoid, trapezoid

__all__ = [
    "tangent_angle",
    "tangent_angle_rate",
    "centreline",
    "centreline_velocity",
    "mean_attack_angle",
    "max_transverse_velocity",
    "geometric_maps",
    "PERIOD",
]

TWO_PI = 2.0 * np.pi
PERIOD = "period"


def _phase(s, t, lam):
    s = np.asarray(s, dtype=float)
    t = np.asarray(t, dtype=float)
    return TWO_PI / lam * s - TWO_PI * t


def tangent_angle(s, t, lam: float, c, integration_constant: bool = False) -> np.ndarray:
    """ψ(s, t) = α(s, t) for κ = (2π c/λ) sin(2π s/λ − 2π t); broadcasts s, t and c."""
    c = np.asarray(c, dtype=float)
    angle = -c * np.cos(_phase(s, t, lam))
    if integration_constant:
        angle = angle + c * np.cos(TWO_PI * np.asarray(t, dtype=float))
    return angle


def tangent_angle_rate(s, t, lam: float, c, integration_constant: bool = False) -> np.ndarray:
    """∂tψ(s, t) (the time derivative of :func:`tangent_angle`)."""
    c = np.asarray(c, dtype=float)
    rate = -TWO_PI * c * np.sin(_phase(s, t, lam))
    if integration_constant:
        rate = rate - TWO_PI * c * np.sin(TWO_PI * np.asarray(t, dtype=float))
    return rate


def centreline(s: np.ndarray, t, lam: float, c, integration_constant: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(r1, r2) = ∫₀ˢ (cos ψ, sin ψ) ds' with the head at the origin (Eq. A.66); s is the last axis."""
    psi = tangent_angle(s, t, lam, c, integration_constant)
    return (
        cumulative_trapezoid(np.cos(psi), s, axis=-1),
        cumulative_trapezoid(np.sin(psi), s, axis=-1),
    )


def centreline_velocity(
    s: np.ndarray, t, lam: float, c, integration_constant: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """(u1, u2) = ∫₀ˢ ∂tψ (−sin ψ, cos ψ) ds' (Eq. A.76 with N of Eq. A.75); s is the last axis."""
    psi = tangent_angle(s, t, lam, c, integration_constant)
    rate = tangent_angle_rate(s, t, lam, c, integration_constant)
    return (
        cumulative_trapezoid(-rate * np.sin(psi), s, axis=-1),
        cumulative_trapezoid(rate * np.cos(psi), s, axis=-1),
    )


def _grids(n_s: int, time: float | str, n_t: int) -> tuple[np.ndarray, np.ndarray]:
    """The body nodes and the instants: one instant ``time``, or a whole period (endpoint excluded)."""
    s = np.linspace(0.0, 1.0, n_s)
    if time == PERIOD:
        return s, np.arange(n_t) / n_t
    if isinstance(time, str):
        raise ValueError(f"time must be a number or {PERIOD!r}, got {time!r}")
    return s, np.array([float(time)])


def mean_attack_angle(
    lam: float, c, time: float | str = 0.0, n_s: int = 401, n_t: int = 64, integration_constant: bool = False
) -> np.ndarray:
    """ψ̄ [rad]: the body mean of |ψ| (Eq. A.85) at ``time``, or also averaged over a period; ``c`` may be an array."""
    s, t = _grids(n_s, time, n_t)
    c = np.asarray(c, dtype=float)
    psi = tangent_angle(s, t[:, None], lam, c[..., None, None], integration_constant)
    return trapezoid(np.abs(psi), s).mean(axis=-1)


def max_transverse_velocity(
    lam: float, c, time: float | str = 0.0, n_s: int = 401, n_t: int = 64, integration_constant: bool = False
) -> np.ndarray:
    """u2,max: the maximum of |u2| over the body at ``time`` (or over the body and a whole period)."""
    s, t = _grids(n_s, time, n_t)
    c = np.asarray(c, dtype=float)
    _, u2 = centreline_velocity(s, t[:, None], lam, c[..., None, None], integration_constant)
    return np.abs(u2).max(axis=(-2, -1))


def geometric_maps(
    lam: Sequence[float],
    c: Sequence[float],
    example_c: Sequence[float],
    example_lam: float = 1.0,
    time: float | str = 0.0,
    n_s: int = 401,
    n_t: int = 64,
    integration_constant: bool = False,
) -> xr.Dataset:
    """Everything Fig A.1 shows: example shapes (A), ψ(s) (B), the ψ̄ map (C) and the u2,max map (D)."""
    lam = np.asarray(lam, dtype=float)
    c = np.asarray(c, dtype=float)
    example_c = np.asarray(example_c, dtype=float)
    s = np.linspace(0.0, 1.0, n_s)
    psi_mean = np.array([mean_attack_angle(lam_i, c, time, n_s, n_t, integration_constant) for lam_i in lam])
    u2_max = np.array([max_transverse_velocity(lam_i, c, time, n_s, n_t, integration_constant) for lam_i in lam])
    r1, r2 = centreline(s, 0.0, example_lam, example_c[:, None], integration_constant)
    psi = tangent_angle(s, 0.0, example_lam, example_c[:, None], integration_constant)
    ds = xr.Dataset(
        {
            "psi_mean": (
                ("lam", "c"),
                np.degrees(psi_mean),
                {"units": "deg", "long_name": "body mean angle of attack psi_bar (Eq. A.85)"},
            ),
            "u2_max": (("lam", "c"), u2_max, {"units": "L0/period", "long_name": "maximum transverse velocity u2,max"}),
            "u2_max_norm": (
                ("lam", "c"),
                u2_max / np.nanmax(u2_max),
                {"units": "1", "long_name": "u2,max normalised by its maximum over the grid"},
            ),
            "example_r1": (("example", "s"), r1, {"units": "L0", "long_name": "centreline e1 component at t = 0"}),
            "example_r2": (("example", "s"), r2, {"units": "L0", "long_name": "centreline e2 component at t = 0"}),
            "example_psi": (
                ("example", "s"),
                np.degrees(psi),
                {"units": "deg", "long_name": "angle of attack at t = 0"},
            ),
            "example_psi_body_mean": (
                "example",
                np.degrees(trapezoid(np.abs(psi), s)),
                {"units": "deg", "long_name": "body mean of |psi| at t = 0"},
            ),
        },
        coords={
            "lam": ("lam", lam, {"units": "L0", "long_name": "wavelength lambda"}),
            "c": ("c", c, {"units": "1", "long_name": "shape factor c = A lambda / 2 pi"}),
            "example": ("example", np.arange(len(example_c)), {"long_name": "example shape index"}),
            "example_c": ("example", example_c, {"units": "1", "long_name": "shape factor of the example"}),
            "s": ("s", s, {"units": "L0", "long_name": "arc length s"}),
        },
        attrs={
            "example_lam": float(example_lam),
            "integration_constant": int(integration_constant),
            "time": str(time),
            "n_s": n_s,
            "n_t": n_t,
        },
    )
    return ds
