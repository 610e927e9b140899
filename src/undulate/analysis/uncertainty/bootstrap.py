"""Batched least-squares fits of the sigmoid of Eq. 6.1 and their parametric bootstrap.

Many data sets are fitted at once by one vectorised Levenberg–Marquardt (:func:`fit_sigmoid_batch`),
which is what makes thousands of bootstrap refits (:func:`bootstrap_fit`) cheap.
"""

from __future__ import annotations

import numpy as np
from scipy.special import expit

from ..fang_yen import PARAMETERS

__all__ = ["N_PARAMETERS", "sigmoid_rows", "fit_sigmoid_batch", "covariance_batch", "bootstrap_fit", "sigmoid_gradient"]


N_PARAMETERS = len(PARAMETERS)


_LM_MAX_ITER = 200


_LM_TOL = 1e-12


def _model(x: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 6.1 values (B, n) and Jacobian (B, n, 4) for parameter rows P (B, 4); overflow-free via expit."""
    a, b, c, d = (P[:, i : i + 1] for i in range(N_PARAMETERS))
    s = expit(c * (x[None, :] - b))
    ds = s * (1.0 - s)
    values = a * s + d
    J = np.stack([s, -a * c * ds, a * (x[None, :] - b) * ds, np.ones_like(s)], axis=-1)
    return values, J


def sigmoid_rows(x, P) -> np.ndarray:
    """Eq. 6.1 at abscissae ``x`` (n,) for parameter rows ``P`` (..., 4): values (..., n), overflow-free."""
    P = np.asarray(P, float)
    x = np.atleast_1d(np.asarray(x, float))
    a, b, c, d = (P[..., i, None] for i in range(N_PARAMETERS))
    return a * expit(c * (x - b)) + d


def fit_sigmoid_batch(x, Y, p0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares fits of Eq. 6.1 to every row of ``Y`` (B, n) at abscissae ``x`` (n,).

    Levenberg–Marquardt with Marquardt's diagonal scaling and one damping factor per row, all rows
    advanced together; ``p0`` is (4,) or (B, 4).  Returns (parameters (B, 4), residual sums of
    squares (B,), converged (B,) bool: a row stops when no step lowers its RSS any more or the
    relative decrease falls below 1e-12).
    """
    x = np.asarray(x, dtype=float)
    Y = np.atleast_2d(np.asarray(Y, dtype=float))
    if Y.shape[1] != x.size:
        raise ValueError(f"Y has {Y.shape[1]} columns for {x.size} abscissae")
    B = Y.shape[0]
    P = np.array(np.broadcast_to(np.asarray(p0, dtype=float), (B, N_PARAMETERS)))
    values, J = _model(x, P)
    r = Y - values
    rss = np.sum(r * r, axis=1)
    lam = np.full(B, 1e-3)
    active = np.isfinite(rss)
    converged = np.zeros(B, bool)
    for _ in range(_LM_MAX_ITER):
        idx = np.flatnonzero(active)
        if not idx.size:
            break
        Ji, ri = J[idx], r[idx]
        A = np.einsum("bni,bnj->bij", Ji, Ji)
        g = np.einsum("bni,bn->bi", Ji, ri)
        diag = np.einsum("bii->bi", A)
        M = A + lam[idx, None, None] * (np.eye(N_PARAMETERS)[None] * np.maximum(diag, 1e-12)[:, :, None])
        with np.errstate(all="ignore"):
            try:
                step = np.linalg.solve(M, g[..., None])[..., 0]
            except np.linalg.LinAlgError:  # a singular row: solve one by one, NaN for the singular ones
                step = np.array([np.linalg.lstsq(m, v, rcond=None)[0] for m, v in zip(M, g)])
            trial = P[idx] + step
            v_new, J_new = _model(x, trial)
        r_new = Y[idx] - v_new
        rss_new = np.sum(r_new * r_new, axis=1)
        better = np.isfinite(rss_new) & (rss_new <= rss[idx])
        gain = np.where(better, (rss[idx] - rss_new) / np.maximum(rss[idx], 1e-300), 0.0)
        acc = idx[better]
        P[acc], J[acc], r[acc], rss[acc] = trial[better], J_new[better], r_new[better], rss_new[better]
        lam[idx] = np.where(better, np.maximum(lam[idx] / 10.0, 1e-12), lam[idx] * 10.0)
        done = (better & (gain < _LM_TOL)) | (lam[idx] > 1e12)
        converged[idx[done]] = True
        active[idx[done]] = False
    return P, rss, converged & np.all(np.isfinite(P), axis=1)


def covariance_batch(x, P: np.ndarray, rss: np.ndarray) -> np.ndarray:
    """s² (JᵀJ)⁻¹ per row (B, 4, 4), s² = RSS/(n − 4): curve_fit's ``absolute_sigma=False`` covariance."""
    x = np.asarray(x, dtype=float)
    _, J = _model(x, np.atleast_2d(P))
    A = np.einsum("bni,bnj->bij", J, J)
    s2 = np.asarray(rss, float) / (x.size - N_PARAMETERS)
    with np.errstate(all="ignore"):
        inv = np.linalg.pinv(A)
    return inv * s2[:, None, None]


def bootstrap_fit(
    x, y, estimate, n_samples: int, rng: np.random.Generator, redraw_sigma: bool = True
) -> dict[str, np.ndarray]:
    """Parametric bootstrap of Eq. 6.1 fits: y* = sigmoid(x; θ̂) + σ̃ ε, refitted from θ̂.

    σ̃ = s √(ν/χ²_ν) with s² = RSS/ν, ν = n − 4 (``redraw_sigma``), else σ̃ = s.  ``y`` (n,) with
    ``estimate`` (4,) gives ``samples`` (n_samples, 4); ``y`` (M, n) with ``estimate`` (M, 4) bootstraps M
    data sets at once, ``samples`` (M, n_samples, 4).  Also returns ``converged`` (same leading shape),
    ``sigma`` (the σ̃ drawn) and ``s`` (per data set).
    """
    x = np.asarray(x, float)
    single = np.ndim(y) == 1
    Y = np.atleast_2d(np.asarray(y, float))
    theta = np.atleast_2d(np.asarray(estimate, float))
    M, n_points = Y.shape
    nu = n_points - N_PARAMETERS
    if nu < 1:
        raise ValueError(f"need more than {N_PARAMETERS} points for a sigmoid bootstrap, got {n_points}")
    if theta.shape != (M, N_PARAMETERS):
        raise ValueError(f"estimate must be ({M}, {N_PARAMETERS}) for {M} data set(s), got {theta.shape}")
    centre = _model(x, theta)[0]  # (M, n)
    s = np.sqrt(np.sum((Y - centre) ** 2, axis=1) / nu)  # (M,)
    sigma = s[:, None] * (np.sqrt(nu / rng.chisquare(nu, (M, n_samples))) if redraw_sigma else 1.0)
    fake = centre[:, None, :] + np.broadcast_to(sigma, (M, n_samples))[..., None] * rng.standard_normal(
        (M, n_samples, n_points)
    )
    P, _, ok = fit_sigmoid_batch(x, fake.reshape(-1, n_points), np.repeat(theta, n_samples, axis=0))
    P, ok = P.reshape(M, n_samples, N_PARAMETERS), ok.reshape(M, n_samples)
    sigma = np.broadcast_to(sigma, (M, n_samples))
    if single:
        return {"samples": P[0], "converged": ok[0], "sigma": sigma[0], "s": float(s[0])}
    return {"samples": P, "converged": ok, "sigma": sigma, "s": s}


def sigmoid_gradient(x0: float, params) -> np.ndarray:
    """∂ sigmoid(x0)/∂(a, b, c, d) (for the delta method at one abscissa)."""
    return _model(np.array([float(x0)]), np.atleast_2d(np.asarray(params, float)))[1][0, 0]
