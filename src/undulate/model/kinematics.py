"""Centroid kinematics of the swimmer from stored centreline fields (thesis §3.1.5, §3.5.1).

All quantities are dimensionless (lengths in L0, times in the undulation period), and
the motion lies in the e2–e3 plane (docs/CHOICES.md E12), so vectors are 2-arrays of their
(e2, e3) components.

* centroid R(t) = ∫ r(s, t) ds / L0 by the trapezoid rule over the nodes (Eq. 3.44);
* swimming direction e_S = (R(t0 + 1) − R(t0)) / |…| over one period (Eq. 3.46) and the
  PCA variant of the thesis code (first principal axis of R over the period, oriented
  along the net displacement; docs/CHOICES.md E13);
* transverse direction e_T = e1 × e_S, the in-plane unit vector perpendicular to e_S;
* ∂tR by second-order finite differences, U(t) = ∂tR·e_S (Eq. 3.45), mean U over the
  period by the trapezoid rule (Eqs. 3.47, 3.76);
* transverse velocities e_T·u(s, t) of the centreline and e_T·∂tR of the centroid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .quadrature import trapezoid

__all__ = [
    "centroid",
    "interpolate_in_s",
    "time_derivative",
    "swimming_direction",
    "swimming_direction_pca",
    "transverse_direction",
    "project",
    "time_average",
    "Kinematics",
    "from_dataset",
]


def centroid(r2: np.ndarray, r3: np.ndarray, s: np.ndarray) -> np.ndarray:
    """R(t) (Eq. 3.44): trapezoid integral of r over s divided by the body length.

    ``r2``, ``r3`` have shape (..., N) with s along the last axis; returns shape (..., 2).
    """
    s = np.asarray(s, dtype=float)
    length = s[-1] - s[0]
    R2 = trapezoid(r2, s) / length
    R3 = trapezoid(r3, s) / length
    return np.stack([R2, R3], axis=-1)


def interpolate_in_s(field: np.ndarray, s: np.ndarray, s_at: float) -> np.ndarray:
    """Linear interpolation of ``field`` (..., N) at body coordinate ``s_at`` (e.g. midpoint 0.5)."""
    s = np.asarray(s, dtype=float)
    j = int(np.clip(np.searchsorted(s, s_at) - 1, 0, len(s) - 2))
    w = (s_at - s[j]) / (s[j + 1] - s[j])
    field = np.asarray(field, dtype=float)
    return (1 - w) * field[..., j] + w * field[..., j + 1]


def time_derivative(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """∂t x along axis 0 by second-order differences (one-sided second order at the ends)."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if len(t) < 3:
        return np.gradient(x, t, axis=0)
    return np.gradient(x, t, axis=0, edge_order=2)


def _interp_vector(t: np.ndarray, R: np.ndarray, t_at: float) -> np.ndarray:
    return np.array([np.interp(t_at, t, R[:, i]) for i in range(R.shape[1])])


def _default_window(t: np.ndarray, period: float) -> tuple[float, float]:
    return float(t[-1] - period), float(t[-1])


def swimming_direction(t: np.ndarray, R: np.ndarray, t0: float | None = None, period: float = 1.0) -> np.ndarray:
    """e_S = (R(t0 + T) − R(t0)) / |R(t0 + T) − R(t0)| (Eq. 3.46); default t0 = t_end − T.

    Raises ``ValueError`` if the net displacement vanishes (no direction defined).
    """
    t = np.asarray(t, dtype=float)
    R = np.asarray(R, dtype=float)
    if t0 is None:
        t0 = _default_window(t, period)[0]
    d = _interp_vector(t, R, t0 + period) - _interp_vector(t, R, t0)
    norm = np.linalg.norm(d)
    if not np.isfinite(norm) or norm == 0:
        raise ValueError("net displacement over the period is zero or not finite; e_S undefined")
    return d / norm


def swimming_direction_pca(t: np.ndarray, R: np.ndarray, t0: float | None = None, period: float = 1.0) -> np.ndarray:
    """First principal axis of R(t) over [t0, t0 + T], oriented along the net displacement (code variant, E13)."""
    t = np.asarray(t, dtype=float)
    R = np.asarray(R, dtype=float)
    if t0 is None:
        t0 = _default_window(t, period)[0]
    sel = (t >= t0 - 1e-9) & (t <= t0 + period + 1e-9)
    X = R[sel] - R[sel].mean(axis=0)
    _, _, vt = np.linalg.svd(X, full_matrices=False)
    axis = vt[0]
    net = R[sel][-1] - R[sel][0]
    if np.dot(axis, net) < 0:
        axis = -axis
    return axis / np.linalg.norm(axis)


def transverse_direction(e_S: np.ndarray) -> np.ndarray:
    """e_T = e1 × e_S: e_S rotated by +90° in the e2–e3 plane, so (e_S, e_T) is orthonormal."""
    e_S = np.asarray(e_S, dtype=float)
    return np.array([-e_S[1], e_S[0]])


def project(v2: np.ndarray, v3: np.ndarray, e: np.ndarray) -> np.ndarray:
    """e·v for a vector field given by its e2, e3 components (any shape)."""
    return e[0] * np.asarray(v2, dtype=float) + e[1] * np.asarray(v3, dtype=float)


def time_average(t: np.ndarray, x: np.ndarray, t0: float, t1: float) -> float:
    """Trapezoid mean of x(t) over [t0, t1] (samples inside the window, tolerance 1e-9)."""
    t = np.asarray(t, dtype=float)
    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    if sel.sum() < 2:
        raise ValueError(f"fewer than two samples in [{t0}, {t1}]")
    ts = t[sel]
    return float(trapezoid(np.asarray(x)[sel], ts) / (ts[-1] - ts[0]))


@dataclass
class Kinematics:
    """Centroid kinematics of one run (all arrays over the dataset's t samples)."""

    t: np.ndarray
    s: np.ndarray
    R: np.ndarray  # (nt, 2) centroid
    midpoint: np.ndarray  # (nt, 2) r(0.5, t)
    dRdt: np.ndarray  # (nt, 2)
    e_S: np.ndarray
    e_S_pca: np.ndarray
    e_T: np.ndarray
    U_t: np.ndarray  # ∂tR·e_S
    UT_t: np.ndarray  # e_T·∂tR
    U: float  # mean of U(t) over the analysis window
    U_pca: float
    window: tuple[float, float]

    def transverse_velocity(self, u2: np.ndarray, u3: np.ndarray) -> np.ndarray:
        """e_T·u(s, t) for centreline velocity fields (nt, N)."""
        return project(u2, u3, self.e_T)


def from_dataset(ds, period: float = 1.0, t0: float | None = None) -> Kinematics:
    """Kinematics from a single-run dataset (variables ``r2``, ``r3`` over (t, s)).

    The analysis window is [t0, t0 + period], by default the last period.
    """
    t = np.asarray(ds["t"].values, dtype=float)
    s = np.asarray(ds["s"].values, dtype=float)
    r2 = np.asarray(ds["r2"].transpose("t", "s").values, dtype=float)
    r3 = np.asarray(ds["r3"].transpose("t", "s").values, dtype=float)
    R = centroid(r2, r3, s)
    mid = np.stack([interpolate_in_s(r2, s, 0.5), interpolate_in_s(r3, s, 0.5)], axis=-1)
    if t0 is None:
        t0 = _default_window(t, period)[0]
    window = (float(t0), float(t0 + period))
    dRdt = time_derivative(t, R)
    e_S = swimming_direction(t, R, t0, period)
    e_pca = swimming_direction_pca(t, R, t0, period)
    e_T = transverse_direction(e_S)
    U_t = dRdt @ e_S
    UT_t = dRdt @ e_T
    return Kinematics(
        t=t,
        s=s,
        R=R,
        midpoint=mid,
        dRdt=dRdt,
        e_S=e_S,
        e_S_pca=e_pca,
        e_T=e_T,
        U_t=U_t,
        UT_t=UT_t,
        U=time_average(t, U_t, *window),
        U_pca=time_average(t, dRdt @ e_pca, *window),
        window=window,
    )
