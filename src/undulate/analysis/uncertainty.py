"""Beyond the thesis: error bars on the C. elegans conclusions of Chapter 6 (fits, inference, regime, Kc).

Chapter 6 draws its biological conclusions from eight digitised points per gait quantity
(Fang-Yen et al. 2010) fitted by the four-parameter sigmoid of Eq. 6.1, and states them without
uncertainty.  This module attaches an interval to each (docs/CHOICES.md, "Uncertainty of the
Chapter 6 conclusions"):

1. **Fits.**  Each Eq. 6.1 fit gets two answers: the covariance of the least-squares fit with a
   Student-t quantile on ν = n − 4 = 4 degrees of freedom (Wald-t), and a *parametric bootstrap
   with the noise level redrawn*: synthetic data y* = sigmoid(x; θ̂) + σ̃ ε with ε standard normal
   and σ̃² = s² ν / χ²_ν (s² = RSS/ν), refitted by a batched Levenberg–Marquardt
   (:func:`fit_sigmoid_batch`).  For a model linear in θ its percentile interval is exactly the
   t-interval, which a plain parametric bootstrap (σ̃ = s, normal quantiles) undercovers with
   four residual degrees of freedom; for the sigmoid it also carries the curvature of the model.
   The samples θ* are carried to the inflection points b, to log10 µ̄_ip (the mean of the three b,
   §6.2) and to f_c, λ_c, A_c (the fits at µ0).
2. **Propagation through the model.**  First order: the S8 map log10 µ_ip(E, ξ) of the nominal
   gait is held fixed and each sample's log10 µ̄_ip is solved on it for E at ξ = 10^-2 s, ξ at
   E = 10^5 Pa and log10 η of the constant-η line (the functions of
   :mod:`undulate.analysis.inference`).  Second order: the fitted gait enters S8 itself, so for a
   subset of the samples the bodies of the S8 (E, ξ) grid are resimulated at µ = µ̄_ip* with the
   sample's gait at that µ.  µ_ip(E, ξ) = µ̄_ip is the same condition as D_I/D(E, ξ; µ̄_ip) = ½, so
   the zero-error set is found along E and ξ at that one viscosity, instead of along µ for every
   body.  The runs are not made here: :func:`resimulation_points` lists them (the product
   ``uncertainty_resim_points``), the pipeline simulates them through its point store as the
   dependent sweep ``S8_resim`` (cached by point identity, so a rebuild reuses them), and
   :func:`uncertainty` reads that sweep back, checking that it holds exactly its cases.
3. **Regime.**  (a_c, b_c) = (τ f_c, ξ f_c) (Eq. 3.57) of each sample on the S6 regime map:
   P(regime I) and the signed distance (decades, > 0 inside regime I) to the I|II line, for ξ = 0.01 s
   with the inferred E (main row), the thesis's fixed body, ξ = 0.005 s (E6) and the other slenderness
   reading of the drag coefficients (E1) as separate rows.
4. **Kc and the gait transition.**  Kc: the same parametric bootstrap of the pooled speed data around
   the least-squares model, with the model speed U = U* f L0 scaled by each frequency sample;
   U/Umax range of the measured amplitude inside the Fig 6.4 band for each amplitude sample.

:func:`uncertainty` and :func:`resimulation_points` are the registry-facing products
(``undulate.pipeline.catalogue.chapter6``);
:func:`table_rows` turns it into ``results/tables/uncertainty.{csv,md}``.
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Any, Mapping, Sequence

import numpy as np
import xarray as xr
from scipy.special import expit
from scipy.stats import t as student_t

from ..model.parameters import PhysicalParameters
from ..model.results import usable as status_usable
from .costs import dissipation_share
from .defaults import with_defaults
from .drag_fit import kc_interpolant
from .fang_yen import PARAMETERS, QUANTITIES, WATER_VISCOSITY, fits_from_dataset
from .inference import crossing, zero_error_line
from .labels import var_attrs
from .regimes import REGIME_UPPER, distance_to_contour, usable

__all__ = [
    "N_PARAMETERS",
    "sigmoid_rows",
    "fit_sigmoid_batch",
    "covariance_batch",
    "bootstrap_fit",
    "wald_interval",
    "percentile_interval",
    "censored_crossing",
    "beyond",
    "sigmoid_gradient",
    "welch_dof",
    "propagate_map",
    "log10_E_at_xi",
    "regime_probability",
    "signed_distance",
    "characteristic_ab",
    "resimulation_points",
    "POINT_PARAMETERS",
    "uncertainty",
    "table_rows",
    "render_table",
    "format_interval",
    "UNCERTAINTY_DEFAULTS",
]

N_PARAMETERS = len(PARAMETERS)
#: |c| (per decade of µ) above which a refit is a step between two data points (counted, kept)
STEP_SLOPE = 20.0
_LM_MAX_ITER = 200
_LM_TOL = 1e-12

UNCERTAINTY_DEFAULTS = {
    "samples": 2000,  # bootstrap samples of every fit (and of the speed data)
    "resimulate": 50,  # samples whose gait is resimulated on the S8 (E, xi) grid (0: none)
    "level": 0.95,  # central interval level
    "seed": 20240217,
    "xi_alternative": 5.0e-3,  # Tab 6.1's xi (E6), a systematic row
    "thesis_E": 1.21e5,  # the thesis's body of the characteristic point (E7)
}

#: the thesis's numbers (§6.2, Fig 6.3, App. A.4.2) for the table
THESIS = {
    "log10_mu_ip_mean": -0.143,
    "f_c": 1.71,
    "lam_c": 1.46,
    "A_c": 2.94,
    "log10_E_at_xi": 5.42,
    "log10_xi_at_E": -1.7,
    "log10_eta": 3.35,
    "B_tilde": 1.84e-15,
    "Kc_low": 3.25,
    "Kc_high": 4.0,
    "level_A_low": 0.3,
    "level_A_high": 0.6,
}


# ============================================================================ batched fits of Eq. 6.1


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


def sigmoid_gradient(x0: float, params) -> np.ndarray:
    """∂ sigmoid(x0)/∂(a, b, c, d) (for the delta method at one abscissa)."""
    return _model(np.array([float(x0)]), np.atleast_2d(np.asarray(params, float)))[1][0, 0]


def welch_dof(variances: Sequence[float], dofs: Sequence[float]) -> float:
    """Welch–Satterthwaite degrees of freedom of a sum of independent variance estimates."""
    v, n = np.asarray(variances, float), np.asarray(dofs, float)
    return float(np.sum(v) ** 2 / np.sum(v**2 / n))


# ============================================================================ propagation through S8


def log10_E_at_xi(log_ip: xr.DataArray, xi: float, target: float) -> float:
    """log10 E where log10 µ_ip(E, ξ) = ``target`` at ξ (linear in log10 ξ between grid rows, then along E)."""
    log_xi = np.log10(log_ip["xi"].values)
    row = log_ip.assign_coords(xi=log_xi).interp(xi=math.log10(xi)).values
    return censored_crossing(np.log10(log_ip["E"].values), row, target)


def propagate_map(log_ip: xr.DataArray, targets, xi_slice: float, E_slice: float) -> dict[str, np.ndarray]:
    """First order: the nominal map log10 µ_ip(E, ξ) solved for each target log10 µ̄_ip.

    Returns arrays over the targets: ``log10_E_at_xi`` (ξ = ``xi_slice``), ``log10_xi_at_E``
    (E = ``E_slice``), ``log10_eta`` (constant-η line of the zero set) and ``slope`` (free line).
    A target beyond the map's range gives ±inf (:func:`censored_crossing`; η: beyond every body's µ_ip).
    """
    log_ip = log_ip.transpose("E", "xi")
    log_E, log_xi = np.log10(log_ip["E"].values), np.log10(log_ip["xi"].values)
    row = log_ip.sel(xi=xi_slice).values
    col = log_ip.sel(E=E_slice).values
    targets = np.atleast_1d(np.asarray(targets, float))
    out = {k: np.full(targets.shape, np.nan) for k in ("log10_E_at_xi", "log10_xi_at_E", "log10_eta", "slope")}
    for i, t in enumerate(targets):
        if not np.isfinite(t):
            continue
        out["log10_E_at_xi"][i] = censored_crossing(log_E, row, t)
        out["log10_xi_at_E"][i] = censored_crossing(log_xi, col, t)
        line = zero_error_line(log_ip - t)
        out["log10_eta"][i], out["slope"][i] = line.log10_eta, line.slope
        if not len(line.log10_E):
            out["log10_eta"][i] = beyond(log_ip.values, t)
    return out


#: the physical parameters of a resimulated point, in the order of :func:`resimulation_points`'s variables
POINT_PARAMETERS = ("E", "xi", "mu", "f", "lam0", "A0")
#: the label of the trust-check point among the resimulated points
CHECK_LABEL = "check"


def _case_label(k: int, i: int, j: int) -> str:
    return f"case {k}, E[{i}], xi[{j}]"


def _case_points(
    E: np.ndarray, xi: np.ndarray, mu: np.ndarray, gaits: np.ndarray, cases: Sequence[int]
) -> list[tuple[str, tuple[float, ...]]]:
    """(label, (E, ξ, µ, f, λ0, A0)) of every body of the (E, ξ) grid for each case (µ, gait (f, λ0, A0))."""
    return [
        (_case_label(k, i, j), (float(e), float(z), float(m), float(g[0]), float(g[1]), float(g[2])))
        for k, m, g in zip(cases, mu, gaits)
        for i, e in enumerate(E)
        for j, z in enumerate(xi)
    ]


def _resimulated_share(resim: xr.Dataset, points: Sequence[tuple[str, tuple[float, ...]]]) -> dict[str, Any]:
    """D_I/D of each of ``points`` read from the dependent sweep ``resim`` (NaN for a failed run), the number
    of failed runs and where the points are in the sweep.

    Every point must be in the sweep (by label) with exactly the parameters asked for: the sweep was
    built from the same cases, or the product refuses to mix them.  A parameter that varies over the
    sweep is a coordinate of its aggregate, a constant one an attribute.
    """
    labels = [str(v) for v in resim["label"].values] if "label" in resim.coords or "label" in resim else []
    where = {label: i for i, label in enumerate(labels)}
    missing = [label for label, _ in points if label not in where]
    if missing:
        raise ValueError(
            f"uncertainty: the resimulated sweep {resim.attrs.get('sweep', '')!r} has no point {missing[0]!r} "
            f"({len(missing)} of {len(points)} missing): it was built for other cases; rebuild it"
        )
    index = np.array([where[label] for label, _ in points], dtype=int)
    for column, name in enumerate(POINT_PARAMETERS):
        key = name if name in ("lam0", "A0") else f"phys_{name}"
        column_values = resim[key].values if key in resim.variables else np.full(len(labels), resim.attrs[key])
        stored = np.asarray(column_values, float)[index]
        wanted = np.array([values[column] for _, values in points])
        if not np.array_equal(stored, wanted):
            k = int(np.flatnonzero(stored != wanted)[0])
            raise ValueError(
                f"uncertainty: point {points[k][0]!r} of the resimulated sweep has {name} = {stored[k]!r}, this "
                f"product's case {wanted[k]!r}: it was built from other fits or options; rebuild it"
            )
    ok = np.asarray(status_usable(resim["status"].values[index]), bool)
    D_I, D_F = resim["D_I"].values.astype(float)[index], resim["D_F"].values.astype(float)[index]
    share = np.full(len(points), np.nan)
    share[ok] = dissipation_share(D_I[ok], D_F[ok])
    return {"share": share, "n_failed": int(np.sum(~ok)), "index": index}


def _resim_cost(resim: xr.Dataset | None, index: np.ndarray, n_failed: int) -> dict[str, Any]:
    """The cost of the resimulated runs ``index`` of ``resim``: as simulated (from the store), and the last job's work."""
    n = len(index)

    def total(name: str) -> float:
        if resim is None or not n or name not in resim:
            return 0.0
        return float(np.nansum(resim[name].values.astype(float)[index]))

    cpu = total("cpu_time_s")
    return {
        "n_runs": n,
        "n_failed": n_failed,
        "cpu_s": cpu,
        "wall_s": total("wall_time_s"),
        "cpu_per_run_s": cpu / n if n else math.nan,
        "simulated": int(resim.attrs.get("n_simulated", -1)) if resim is not None else 0,
        "reused": int(resim.attrs.get("n_reused", -1)) if resim is not None else 0,
    }


# ============================================================================ regime


def characteristic_ab(E, xi, f_c, mu0: float, L0: float, R: float, drag_parallel: float | None = None):
    """(a_c, b_c) = (τ f_c, ξ f_c), τ = µ0 c∥ L0⁴/(E I) (Eqs. 3.56–3.57); ``drag_parallel`` overrides c∥."""
    phys = PhysicalParameters(L0=L0, R=R)
    c_par = phys.drag_parallel if drag_parallel is None else drag_parallel
    E, xi, f_c = (np.asarray(v, float) for v in (E, xi, f_c))
    with np.errstate(divide="ignore"):  # E censored at 0 or inf (beyond the S8 grid) gives a_c = inf or 0
        tau = mu0 * c_par * L0**4 / (E * phys.second_moment)
    return tau * f_c, xi * f_c


def regime_probability(regime_map: xr.Dataset, a, b, upper: float) -> tuple[float, np.ndarray]:
    """P(U/Umax ≥ ``upper``) over the samples (a, b) (bilinear in log10 a, log10 b) and each sample's U/Umax.

    Samples outside the simulated map are NaN and excluded (their number is NaN in the returned U).
    """
    a, b = np.atleast_1d(np.asarray(a, float)), np.atleast_1d(np.asarray(b, float))
    field = regime_map["U_rel"]
    logged = field.assign_coords(a=np.log10(field["a"].values), b=np.log10(field["b"].values))
    with np.errstate(divide="ignore", invalid="ignore"):
        la, lb = np.log10(a), np.log10(b)
    U = logged.interp(a=xr.DataArray(la, dims="s"), b=xr.DataArray(lb, dims="s")).values
    finite = np.isfinite(U)
    return (float(np.mean(U[finite] >= upper)) if finite.any() else math.nan), U


def signed_distance(regime_map: xr.Dataset, a, b, U, upper: float, line: str = "U_upper") -> np.ndarray:
    """Distance (decades in the log10 a–log10 b plane) of each sample to the I|II line, > 0 in regime I."""
    a, b, U = (np.atleast_1d(np.asarray(v, float)) for v in (a, b, U))
    out = np.array(
        [
            distance_to_contour(regime_map, line, math.log10(x), math.log10(y)) if x > 0 and y > 0 else math.nan
            for x, y in zip(a, b)
        ]
    )
    return np.where(np.isfinite(U), np.where(U >= upper, out, -out), np.nan)


# ============================================================================ the product, step by step


def _fit_uncertainty(fit_ds: xr.Dataset, n: int, level: float, rng) -> dict[str, Any]:
    """Step 1a: the parametric bootstrap of each Eq. 6.1 fit, noise level redrawn (:func:`bootstrap_fit`)."""
    fits = fits_from_dataset(fit_ds)
    x = np.log10(fit_ds["mu"].values)
    quantities = list(QUANTITIES)
    estimate = np.array([fits[q].params for q in quantities])
    samples = np.full((n, len(quantities), N_PARAMETERS), np.nan)
    converged = np.zeros((len(quantities), n), bool)
    cov = np.array([np.asarray(fits[q].covariance) for q in quantities])
    residual_sd = np.zeros(len(quantities))
    for i, q in enumerate(quantities):
        boot = bootstrap_fit(x, fit_ds[f"{q}_data"].values, estimate[i], n, rng)
        # every finite refit is kept: the unconverged ones are still walking out along a flat valley
        # (the transition leaving the data), and dropping them would cut the tail they belong to
        samples[:, i] = np.where(np.all(np.isfinite(boot["samples"]), axis=1)[:, None], boot["samples"], np.nan)
        converged[i] = boot["converged"]
        residual_sd[i] = boot["s"]
    return {
        "x": x,
        "quantities": quantities,
        "estimate": estimate,
        "cov": cov,
        "samples": samples,
        "converged": converged,
        "residual_sd": residual_sd,
        "fits": fits,
    }


def _fit_intervals(fit_ds: xr.Dataset, fu: Mapping[str, Any], level: float) -> dict[str, Any]:
    """Step 1b: per-parameter intervals of the Eq. 6.1 fits and the pointwise band of each fitted curve.

    Wald-t (covariance × t on ν = n − 4 dof) beside the bootstrap percentile interval; the band is
    the pointwise percentile of Eq. 6.1 evaluated on the drawing grid ``mu_curve`` for every sample.
    """
    nu = fit_ds.sizes["point"] - N_PARAMETERS
    stderr = np.sqrt(np.einsum("qii->qi", fu["cov"]))
    wald_lo, wald_hi = wald_interval(fu["estimate"], stderr, nu, level)
    boot_lo, boot_hi = percentile_interval(fu["samples"], level, axis=0)
    log_mu_curve = np.log10(fit_ds["mu_curve"].values)
    curves = sigmoid_rows(log_mu_curve, fu["samples"])  # (sample, quantity, mu_curve)
    band_lo, band_hi = percentile_interval(curves, level, axis=0)
    return {
        "nu": nu,
        "stderr": stderr,
        "wald_lo": wald_lo,
        "wald_hi": wald_hi,
        "boot_lo": boot_lo,
        "boot_hi": boot_hi,
        "log_mu_curve": log_mu_curve,
        "band_lo": band_lo,
        "band_hi": band_hi,
    }


def _mean_inflection(fu: Mapping[str, Any], stderr: np.ndarray, nu: int, level: float) -> dict[str, Any]:
    """Step 1c: log10 µ̄_ip, the mean of the three inflection points b of Eq. 6.1 (§6.2), per sample.

    Its covariance interval uses the Welch–Satterthwaite dof of the sum of the three variances.
    """
    estimate, samples, n_q = fu["estimate"], fu["samples"], len(fu["quantities"])
    ip_var = stderr[:, 1] ** 2 / n_q**2
    ip_hat = float(np.mean(estimate[:, 1]))
    ip_dof = welch_dof(ip_var, [nu] * n_q)
    return {
        "samples": np.mean(samples[:, :, 1], axis=1),
        "hat": ip_hat,
        "dof": ip_dof,
        "wald": wald_interval(ip_hat, math.sqrt(ip_var.sum()), ip_dof, level),
    }


def _fits_at_water(fu: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Step 1d: f_c, λ_c, A_c, the Eq. 6.1 fits at µ0 (water), per sample, with delta-method standard errors."""
    quantities, estimate, samples, cov, fits = fu["quantities"], fu["estimate"], fu["samples"], fu["cov"], fu["fits"]
    x0 = math.log10(WATER_VISCOSITY)
    return {
        "hat": {q: float(fits[q](x0)) for q in quantities},
        "samples": {q: sigmoid_rows(x0, samples[:, i])[:, 0] for i, q in enumerate(quantities)},
        "stderr": {
            q: float(math.sqrt(sigmoid_gradient(x0, estimate[i]) @ cov[i] @ sigmoid_gradient(x0, estimate[i])))
            for i, q in enumerate(quantities)
        },
    }


#: the order of the gait columns of a resimulated case: (f, λ0, A0)
_GAIT_ORDER = ("frequency", "wavelength", "amplitude")


def _check_case(sweep: xr.Dataset, fu: Mapping[str, Any], ip_hat: float) -> tuple[float, list[float]]:
    """The trust check's viscosity (the S8 grid µ nearest µ̄_ip) and the nominal Eq. 6.1 gait (f, λ0, A0) there."""
    order = [fu["quantities"].index(q) for q in _GAIT_ORDER]
    mu_grid = sweep["mu"].values.astype(float)
    mu_check = float(mu_grid[int(np.argmin(np.abs(np.log10(mu_grid) - ip_hat)))])
    return mu_check, [sigmoid_rows(math.log10(mu_check), fu["estimate"][i])[0] for i in order]


def _second_order_cases(fu: Mapping[str, Any], ip: Mapping[str, Any], n_resim: int) -> dict[str, np.ndarray]:
    """Step 2b cases: the first ``n_resim`` samples, then the nominal fits as the last, each with its target
    log10 µ̄_ip*, its Eq. 6.1 gait (f, λ0, A0) at that viscosity and whether it can be simulated (finite)."""
    params = np.concatenate([fu["samples"][:n_resim], fu["estimate"][None]], axis=0)
    targets = np.concatenate([ip["samples"][:n_resim], [ip["hat"]]])
    usable_case = np.isfinite(targets) & np.all(np.isfinite(params), axis=(1, 2))
    order = [fu["quantities"].index(q) for q in _GAIT_ORDER]
    gaits = np.array([[sigmoid_rows(t, p[i])[0] for i in order] for t, p in zip(targets, params)])
    return {"targets": targets, "usable": usable_case, "gaits": gaits}


def _second_order_points(
    sweep: xr.Dataset, fu: Mapping[str, Any], ip: Mapping[str, Any], n_resim: int, xi_slice: float, E_slice: float
) -> dict[str, Any]:
    """Every point step 2b simulates: the (E, ξ) bodies of S8 for each usable case at µ = µ̄_ip* with the
    case's gait, then the trust-check point (nominal gait at one S8 grid point); none if ``n_resim = 0``."""
    E_grid, xi_grid = sweep["E"].values.astype(float), sweep["xi"].values.astype(float)
    if not n_resim:
        return {"E_grid": E_grid, "xi_grid": xi_grid, "usable": np.zeros(1, bool), "cases": [], "check": []}
    c = _second_order_cases(fu, ip, n_resim)
    ok = c["usable"]
    cases = _case_points(E_grid, xi_grid, 10.0 ** c["targets"][ok], c["gaits"][ok], np.flatnonzero(ok))
    mu_check, g = _check_case(sweep, fu, ip["hat"])
    check = _case_points(np.array([E_slice]), np.array([xi_slice]), [mu_check], np.array([g]), [0])
    return {
        "E_grid": E_grid,
        "xi_grid": xi_grid,
        "usable": ok,
        "cases": cases,
        "check": [(CHECK_LABEL, check[0][1])],
        "mu_check": mu_check,
    }


def _zero_set_of_share(share: np.ndarray, E_grid, xi_grid, xi_slice: float, E_slice: float) -> dict[str, float]:
    """Step 2b: D_I/D(E, ξ; µ̄_ip*) = ½ solved along E at ξ_slice, along ξ at E_slice and as a line (Fig 6.3).

    The same condition as µ_ip(E, ξ) = µ̄_ip*, solved at the one viscosity that was resimulated.
    """
    iy, ix = int(np.argmin(np.abs(xi_grid - xi_slice))), int(np.argmin(np.abs(E_grid - E_slice)))
    grid = xr.DataArray(share - 0.5, dims=("E", "xi"), coords={"E": E_grid, "xi": xi_grid})
    line = zero_error_line(grid)
    return {
        "log10_E_at_xi": censored_crossing(np.log10(E_grid), share[:, iy], 0.5),
        "log10_xi_at_E": censored_crossing(np.log10(xi_grid), share[ix, :], 0.5),
        "log10_eta": line.log10_eta if len(line.log10_E) else beyond(share, 0.5),
        "slope": line.slope,
    }


def _second_order(
    sweep: xr.Dataset,
    resim: xr.Dataset | None,
    fu: Mapping[str, Any],
    ip: Mapping[str, Any],
    n_resim: int,
    xi_slice: float,
    E_slice: float,
) -> dict[str, Any]:
    """Step 2b, second order: the S8 (E, ξ) grid resimulated at µ = µ̄_ip* with the sample's Eq. 6.1 gait.

    Cases are the first ``n_resim`` samples, then the nominal gait as the last; their runs are the
    points of the dependent sweep ``resim`` (:func:`resimulation_points` chose them).  ``n_resim = 0``
    leaves every result NaN and reads nothing.
    """
    pts = _second_order_points(sweep, fu, ip, n_resim, xi_slice, E_slice)
    E_grid, xi_grid = pts["E_grid"], pts["xi_grid"]
    resim_out = {k: np.full(n_resim + 1, np.nan) for k in ("log10_E_at_xi", "log10_xi_at_E", "log10_eta", "slope")}
    check_difference = math.nan
    share = np.full((n_resim + 1, len(E_grid), len(xi_grid)), np.nan)
    cost = _resim_cost(None, np.zeros(0, int), 0)
    if n_resim:
        if resim is None:
            raise ValueError("uncertainty: resimulate > 0 needs the resimulated sweep (input 'S8_resim')")
        usable_case = pts["usable"]
        read = _resimulated_share(resim, pts["cases"])
        share[usable_case] = read["share"].reshape(int(usable_case.sum()), len(E_grid), len(xi_grid))
        cost = _resim_cost(resim, read["index"], read["n_failed"])
        check = _resimulated_share(resim, pts["check"])["share"][0]
        s8_share = dissipation_share(usable(sweep, "D_I"), usable(sweep, "D_F")).sel(
            E=E_slice, xi=xi_slice, mu=pts["mu_check"]
        )
        check_difference = float(check - float(s8_share))
        for k in np.flatnonzero(usable_case):
            for key, value in _zero_set_of_share(share[k], E_grid, xi_grid, xi_slice, E_slice).items():
                resim_out[key][k] = value
    return {
        "E_grid": E_grid,
        "xi_grid": xi_grid,
        "resim": resim_out,
        "cost": cost,
        "check_difference": check_difference,
        "share": share,
    }


def _check_body_constants(water: xr.Dataset, mu0: float, L0: float, R: float) -> None:
    """The body constants of S8 must give back the water product's own (a_c, b_c) (Eq. 3.57)."""
    check = np.array(characteristic_ab(float(water["E"]), float(water["xi"]), float(water["f_c"]), mu0, L0, R), float)
    expected = np.array([float(water["a_c"]), float(water["b_c"])])
    if not np.allclose(check, expected, rtol=1e-6):
        raise ValueError(
            f"uncertainty: S8's body constants give (a_c, b_c) = {check}, the water product has "
            f"{expected}: the sweeps disagree on mu0, L0 or R"
        )


def _regime_bodies(
    log_ip: xr.DataArray,
    water: xr.Dataset,
    first: Mapping[str, np.ndarray],
    nominal: Mapping[str, np.ndarray],
    ip: Mapping[str, Any],
    opt: Mapping[str, Any],
    xi_slice: float,
    L0: float,
    R: float,
    n: int,
) -> tuple[dict[str, tuple], dict[str, float]]:
    """Step 3a: the bodies (E, ξ, c∥) of the characteristic point, per sample and nominal, one per regime case.

    ``inferred``: ξ of the water product with E solved on the S8 map (Eq. 3.56's τ through E);
    ``thesis_body``: the thesis's fixed E (E7); ``xi_alternative``: Tab 6.1's ξ (E6);
    ``slenderness``: as ``inferred`` with c∥ from E1's other reading of the slenderness.
    Returns ({case: (E samples, ξ samples, c∥ or None, note)}, {case: nominal E}).
    """
    ip_samples, ip_hat = ip["samples"], ip["hat"]
    xi_w = float(water["xi"])
    on_slice = abs(math.log10(xi_w / xi_slice)) < 1e-6
    E_main = (
        10.0 ** first["log10_E_at_xi"]
        if on_slice
        else 10.0 ** np.array([log10_E_at_xi(log_ip, xi_w, t) for t in ip_samples])
    )
    alt_xi = float(opt["xi_alternative"])
    E_alt = 10.0 ** np.array([log10_E_at_xi(log_ip, alt_xi, t) if np.isfinite(t) else np.nan for t in ip_samples])
    # E1's other reading: ln(1/ε) with ε = 2R/L0, i.e. c∥ = 2π/(ln(L0/2R) − ½): the drag of a body of radius 2R
    slender = PhysicalParameters(L0=L0, R=2.0 * R)
    cases = {
        "inferred": (E_main, np.full(n, xi_w), None, f"xi = {xi_w:g} s (E6), E inferred at that xi, f_c sampled"),
        "thesis_body": (
            np.full(n, float(opt["thesis_E"])),
            np.full(n, xi_w),
            None,
            f"E = {float(opt['thesis_E']):g} Pa, xi = {xi_w:g} s fixed (thesis Fig 6.2), f_c sampled",
        ),
        "xi_alternative": (
            E_alt,
            np.full(n, alt_xi),
            None,
            f"xi = {alt_xi:g} s (Tab 6.1, E6), E inferred at that xi, f_c sampled",
        ),
        "slenderness": (
            E_main,
            np.full(n, xi_w),
            slender.drag_parallel,
            "as 'inferred' with c_par from ln(L0/2R) (E1's other reading; map kept at Kc = 1.51)",
        ),
    }
    E_hat_main = 10.0 ** (nominal["log10_E_at_xi"][0] if on_slice else log10_E_at_xi(log_ip, xi_w, ip_hat))
    E_hat = {
        "inferred": E_hat_main,
        "thesis_body": float(opt["thesis_E"]),
        "xi_alternative": 10.0 ** log10_E_at_xi(log_ip, alt_xi, ip_hat),
        "slenderness": E_hat_main,
    }
    return cases, E_hat


def _regime_on_map(
    water: xr.Dataset,
    cases: Mapping[str, tuple],
    E_hat: Mapping[str, float],
    at_water: Mapping[str, Any],
    L0: float,
    R: float,
    n: int,
) -> dict[str, Any]:
    """Step 3b: (a_c, b_c) = (τ f_c, ξ f_c) (Eqs. 3.56–3.57) of each sample and case on the S6 regime map.

    P(regime I) = fraction of the on-map samples with U/Umax ≥ the water product's ``upper``, and the
    signed distance (decades, > 0 in regime I) to the I|II line; the same for the nominal point.
    """
    upper = float(water.attrs.get("upper", REGIME_UPPER))
    mu0 = WATER_VISCOSITY
    f_c_samples, f_c_hat = at_water["samples"]["frequency"], at_water["hat"]["frequency"]
    a_s = np.full((len(cases), n), np.nan)
    b_s, U_s, dist_s = a_s.copy(), a_s.copy(), a_s.copy()
    p_I = np.full(len(cases), np.nan)
    a_hat, b_hat, U_hat, d_hat = (np.full(len(cases), np.nan) for _ in range(4))
    for j, (name, (E_c, xi_c, c_par, _)) in enumerate(cases.items()):
        a_s[j], b_s[j] = characteristic_ab(E_c, xi_c, f_c_samples, mu0, L0, R, c_par)
        p_I[j], U_s[j] = regime_probability(water, a_s[j], b_s[j], upper)
        dist_s[j] = signed_distance(water, a_s[j], b_s[j], U_s[j], upper)
        ah, bh = characteristic_ab(E_hat[name], xi_c[0], f_c_hat, mu0, L0, R, c_par)
        a_hat[j], b_hat[j] = float(ah), float(bh)
        _, Uh = regime_probability(water, ah, bh, upper)
        U_hat[j] = Uh[0]
        d_hat[j] = signed_distance(water, ah, bh, Uh, upper)[0]
    return {
        "upper": upper,
        "cases": cases,
        "a_s": a_s,
        "b_s": b_s,
        "U_s": U_s,
        "dist_s": dist_s,
        "p_I": p_I,
        "a_hat": a_hat,
        "b_hat": b_hat,
        "U_hat": U_hat,
        "d_hat": d_hat,
    }


def _kc_bootstrap(drag: xr.Dataset, fu: Mapping[str, Any], n: int, rng) -> dict[str, np.ndarray]:
    """Step 4a: Kc by least squares (App. A.4.2) on a parametric bootstrap of the pooled speeds.

    Noise redrawn as for the fits (ν = n − 1); the model speed U = U* f L0 (Eq. 3.77) is scaled by
    each frequency sample's f/f̂ (first order in the gait: U* is not resimulated).  ``Kc_noise``: the
    same bootstrap with the nominal model (speeds only).
    """
    kc_grid = drag["Kc"].values.astype(float)
    model = drag["model_at_data"].transpose("Kc", "point").values.astype(float)
    speed = drag["data_speed"].values.astype(float)
    use = np.all(np.isfinite(model), axis=0) & np.isfinite(speed)
    predict = kc_interpolant(np.sort(kc_grid), model[np.argsort(kc_grid)][:, use])
    fine = drag["Kc_fine"].values.astype(float)
    pred = np.asarray(predict(fine))  # (fine, used points)
    centre = np.asarray(predict(float(drag["Kc_best"])))
    n_kc = int(use.sum())
    nu_kc = n_kc - 1
    s_kc = math.sqrt(float(np.sum((centre - speed[use]) ** 2)) / nu_kc)
    sigma = s_kc * np.sqrt(nu_kc / rng.chisquare(nu_kc, n))
    fake = centre[None, :] + sigma[:, None] * rng.standard_normal((n, n_kc))
    log_mu_data = np.log10(drag["data_mu"].values[use])
    fi = fu["quantities"].index("frequency")
    ratio = sigmoid_rows(log_mu_data, fu["samples"][:, fi]) / fu["fits"]["frequency"](log_mu_data)[None, :]
    kc_samples = np.full(n, np.nan)
    kc_noise = np.full(n, np.nan)
    for k in range(n):
        if np.all(np.isfinite(ratio[k])):
            kc_samples[k] = fine[int(np.argmin(np.sum((pred * ratio[k] - fake[k]) ** 2, axis=1)))]
        kc_noise[k] = fine[int(np.argmin(np.sum((pred - fake[k]) ** 2, axis=1)))]
    return {"samples": kc_samples, "noise": kc_noise}


def _amplitude_levels(gait: xr.Dataset, fu: Mapping[str, Any], n: int) -> dict[str, np.ndarray]:
    """Step 4b: the U/Umax range of each sample's amplitude fit (Eq. 6.1) inside the Fig 6.4 band.

    At each S9 viscosity the sampled A is located among the amplitudes that reach a given U/Umax level
    (``gait_transition``'s ``opt_A``); the lowest and highest level over µ bound the range.
    """
    levels = gait["level"].values.astype(float)
    opt_A = gait["opt_A"].transpose("mu", "level").values.astype(float)
    log_mu_gait = np.log10(gait["mu"].values)
    ai = fu["quantities"].index("amplitude")
    A_samples = sigmoid_rows(log_mu_gait, fu["samples"][:, ai])
    lev = np.full((n, len(log_mu_gait)), np.nan)
    for k in range(n):
        if np.all(np.isfinite(A_samples[k])):
            lev[k] = [crossing(levels, opt_A[i], A_samples[k, i]) for i in range(len(log_mu_gait))]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        level_low, level_high = np.nanmin(lev, axis=1), np.nanmax(lev, axis=1)
    return {"low": level_low, "high": level_high, "inside_fraction": np.mean(np.isfinite(lev), axis=1)}


# ---------------------------------------------------------------------------- assembling the Dataset


def _product_coords(
    fit_ds, inf, water, quantities, second, case_names, n: int, n_resim: int, level: float
) -> dict[str, Any]:
    """The coordinates of the product: fit axes, samples, the S8 (E, ξ) grid, regime cases, the S6 map."""
    return {
        "quantity": ("quantity", quantities, var_attrs("fitted gait quantity")),
        "parameter": (
            "parameter",
            list(PARAMETERS),
            var_attrs("Eq. 6.1 parameter (a amplitude, b log10 mu_ip, c slope, d offset)"),
        ),
        "sample": ("sample", np.arange(n), var_attrs("bootstrap sample")),
        "resample": (
            "resample",
            np.arange(n_resim + 1),
            var_attrs("resimulated case (the first samples, then the nominal gait as the last)"),
        ),
        "point": ("point", np.arange(fit_ds.sizes["point"]), var_attrs("Fang-Yen data point")),
        "mu": ("point", fit_ds["mu"].values, var_attrs("fluid viscosity of the measurement", "Pa s")),
        "mu_curve": fit_ds["mu_curve"],
        "E": ("E", second["E_grid"], var_attrs("Young's modulus E (S8 grid)", "Pa")),
        "xi": ("xi", second["xi_grid"], var_attrs("relative damping xi (S8 grid)", "s")),
        "regime_case": ("regime_case", case_names, var_attrs("body of the characteristic point")),
        "a": water["a"],
        "b": water["b"],
        "manifold_point": inf["manifold_point"],
        "bound": ("bound", ["low", "high"], var_attrs(f"ends of the central {level:.0%} interval")),
    }


def _add_fit_variables(out: xr.Dataset, fit_ds, fu, fi, level: float) -> None:
    """Step 1 into the product: data, Eq. 6.1 estimates, both intervals, bootstrap samples and bands."""
    quantities, samples, fits, nu = fu["quantities"], fu["samples"], fu["fits"], fi["nu"]
    qp = ("quantity", "parameter")
    out["data"] = (
        ("quantity", "point"),
        np.array([fit_ds[f"{q}_data"].values for q in quantities]),
        var_attrs("measured gait quantity (units of the quantity)"),
    )
    out["estimate"] = (qp, fu["estimate"], var_attrs("least-squares Eq. 6.1 parameter"))
    out["stderr"] = (qp, fi["stderr"], var_attrs("standard error from the fit covariance"))
    out["wald_low"] = (qp, fi["wald_lo"], var_attrs(f"lower end, covariance x t_{nu} ({level:.0%})"))
    out["wald_high"] = (qp, fi["wald_hi"], var_attrs(f"upper end, covariance x t_{nu} ({level:.0%})"))
    out["boot_low"] = (qp, fi["boot_lo"], var_attrs(f"lower end, parametric bootstrap percentile ({level:.0%})"))
    out["boot_high"] = (qp, fi["boot_hi"], var_attrs(f"upper end, parametric bootstrap percentile ({level:.0%})"))
    out["boot_sd"] = (qp, np.nanstd(samples, axis=0, ddof=1), var_attrs("standard deviation of the bootstrap samples"))
    out["residual_sd"] = ("quantity", fu["residual_sd"], var_attrs("residual standard deviation s = sqrt(RSS/(n-4))"))
    out["n_converged"] = ("quantity", fu["converged"].sum(axis=1), var_attrs("converged bootstrap refits"))
    out["n_step_like"] = (
        "quantity",
        np.sum(np.abs(samples[:, :, 2]) > STEP_SLOPE, axis=0),
        var_attrs(f"refits with |c| > {STEP_SLOPE:g} per decade (a step between two data points)"),
    )
    out["param_samples"] = (("sample", "quantity", "parameter"), samples, var_attrs("bootstrap Eq. 6.1 parameters"))
    out["fit_curve"] = (
        ("quantity", "mu_curve"),
        np.array([fits[q](fi["log_mu_curve"]) for q in quantities]),
        var_attrs("fitted curve (units of the quantity)"),
    )
    out["band_low"] = (
        ("quantity", "mu_curve"),
        fi["band_lo"],
        var_attrs(f"pointwise {level:.0%} band of the fit, lower"),
    )
    out["band_high"] = (
        ("quantity", "mu_curve"),
        fi["band_hi"],
        var_attrs(f"pointwise {level:.0%} band of the fit, upper"),
    )


def _add_mu_ip_samples(out: xr.Dataset, ip_samples: np.ndarray, level: float) -> None:
    """Step 1c into the product: the log10 µ̄_ip samples, their interval and the range drawn by ext6."""
    out["log10_mu_ip_samples"] = ("sample", ip_samples, var_attrs("log10(mu_ip_bar / Pa s) of each sample"))
    out["log10_mu_ip_interval"] = (
        "bound",
        list(percentile_interval(ip_samples, level)),
        var_attrs(f"log10 mu_ip_bar, bootstrap {level:.0%} interval"),
    )
    out["log10_mu_ip_view"] = (
        "bound",
        list(np.quantile(ip_samples[np.isfinite(ip_samples)], [0.005, 0.98])),
        var_attrs("log10 mu_ip_bar range that holds 97.5 % of the samples (for drawing)"),
    )
    out["log10_mu_ip_beyond_view"] = (
        (),
        float(np.mean(ip_samples > float(out["log10_mu_ip_view"][1]))),
        var_attrs("fraction of the samples above that range"),
    )


def _add_water_variables(out: xr.Dataset, at_water: Mapping[str, Any]) -> None:
    """Step 1d into the product: f_c, λ_c, A_c (fits at µ0), their samples and delta-method errors."""
    for q, name in (("frequency", "f_c"), ("wavelength", "lam_c"), ("amplitude", "A_c")):
        units = QUANTITIES[q][0]
        out[f"{name}_samples"] = (
            "sample",
            at_water["samples"][q],
            var_attrs(f"{name} = fit at mu0 of each sample", units),
        )
        out[name] = ((), at_water["hat"][q], var_attrs(f"{name}: fit at mu0 = {WATER_VISCOSITY:g} Pa s", units))
        out[f"{name}_stderr"] = ((), at_water["stderr"][q], var_attrs(f"delta-method standard error of {name}", units))


def _add_propagation_variables(
    out: xr.Dataset, first, nominal, resim, xi_slice: float, E_slice: float, level: float, n_resim: int
) -> None:
    """Step 2 into the product: first-order, nominal and resimulated E, ξ, η, their intervals and the paired shift.

    The direct solve at µ̄_ip and the map's interpolation along µ differ already for the nominal gait
    (a method offset); the gait's own second-order effect is the paired shift beyond it.
    """
    for key, long_name in (
        ("log10_E_at_xi", f"log10(E / Pa) at xi = {xi_slice:g} s"),
        ("log10_xi_at_E", f"log10(xi / s) at E = {E_slice:g} Pa"),
        ("log10_eta", "log10(eta / Pa s) of the constant-eta line"),
        ("slope", "free slope of the zero-error line"),
    ):
        out[f"first_{key}"] = (
            "sample",
            first[key],
            var_attrs(f"{long_name}, first order (S8 map of the nominal gait)"),
        )
        out[f"nominal_{key}"] = ((), nominal[key][0], var_attrs(f"{long_name}, nominal"))
        out[f"resim_{key}"] = ("resample", resim[key], var_attrs(f"{long_name}, resimulated with the sample's gait"))
        out[f"first_{key}_interval"] = (
            "bound",
            list(percentile_interval(first[key], level)),
            var_attrs(f"{long_name}, first order, {level:.0%} interval"),
        )
        out[f"resim_{key}_interval"] = (
            "bound",
            list(percentile_interval(resim[key][:n_resim], level)),
            var_attrs(f"{long_name}, resimulated, {level:.0%} interval"),
        )
        paired_first = first[key][:n_resim]
        out[f"paired_first_{key}"] = (
            "resample",
            np.concatenate([paired_first, nominal[key]]),
            var_attrs(f"{long_name}, first order for the resimulated cases"),
        )
        offset = resim[key][-1] - nominal[key][0] if n_resim else math.nan
        with np.errstate(invalid="ignore"):
            diff = resim[key][:n_resim] - paired_first - offset
        diff = diff[np.isfinite(diff)]
        out[f"method_offset_{key}"] = (
            (),
            float(offset),
            var_attrs(f"direct minus map solve at the nominal gait, {long_name}"),
        )
        out[f"second_order_shift_{key}"] = (
            (),
            float(np.mean(diff)) if diff.size else math.nan,
            var_attrs(f"mean of resimulated minus first order minus the method offset, {long_name}"),
        )
        out[f"second_order_shift_sd_{key}"] = (
            (),
            float(np.std(diff, ddof=1)) if diff.size > 1 else math.nan,
            var_attrs(f"sd of resimulated minus first order, {long_name}"),
        )


def _add_resimulation_variables(out: xr.Dataset, second, ip, inf, log_ip, n_resim: int) -> None:
    """Step 2b into the product: the resimulated shares and targets, the trust check, the nominal S8 map."""
    out["resim_log10_mu_ip"] = (
        "resample",
        np.concatenate([ip["samples"][:n_resim], [ip["hat"]]]),
        var_attrs("log10 mu_ip_bar of the resimulated case"),
    )
    out["resim_share"] = (
        ("resample", "E", "xi"),
        second["share"],
        var_attrs("D_I/D at mu = mu_ip_bar* with the case's gait"),
    )
    out["resim_check_difference"] = (
        (),
        second["check_difference"],
        var_attrs("resimulated minus S8 D_I/D at one grid body and viscosity (nominal gait)"),
    )
    out["log10_mu_ip_map"] = log_ip.assign_attrs(var_attrs("log10 mu_ip of the nominal gait (S8)"))
    out["line_log10_E"] = inf["line_log10_E"]
    out["line_log10_xi"] = inf["line_log10_xi"]


def _add_regime_variables(out: xr.Dataset, regime: Mapping[str, Any], water: xr.Dataset) -> None:
    """Step 3 into the product: (a_c, b_c) samples, P(regime I), distances, and the S6 map with its lines."""
    rc, U_s, upper = ("regime_case", "sample"), regime["U_s"], regime["upper"]
    out["a_c_samples"] = (rc, regime["a_s"], var_attrs("a_c = tau f_c of each sample"))
    out["b_c_samples"] = (rc, regime["b_s"], var_attrs("b_c = xi f_c of each sample"))
    out["U_rel_samples"] = (rc, U_s, var_attrs("U*/U*max at (a_c, b_c) on the S6 map"))
    out["distance_samples"] = (
        rc,
        regime["dist_s"],
        var_attrs("signed distance to the I|II line (> 0 in regime I)", "decades"),
    )
    out["P_regime_I"] = (
        "regime_case",
        regime["p_I"],
        var_attrs(f"probability of regime I (U/Umax >= {upper:g}) among the samples on the S6 map"),
    )
    out["off_map_fraction"] = (
        "regime_case",
        np.mean(~np.isfinite(U_s), axis=1),
        var_attrs("fraction of (a_c, b_c) samples outside the S6 map (left out of P)"),
    )
    out["a_c"] = ("regime_case", regime["a_hat"], var_attrs("a_c of the nominal fits"))
    out["b_c"] = ("regime_case", regime["b_hat"], var_attrs("b_c of the nominal fits"))
    out["U_rel_c"] = ("regime_case", regime["U_hat"], var_attrs("U*/U*max at the nominal (a_c, b_c)"))
    out["distance_c"] = (
        "regime_case",
        regime["d_hat"],
        var_attrs("signed distance of the nominal point to the I|II line", "decades"),
    )
    out["regime_case_note"] = (
        "regime_case",
        [c[3] for c in regime["cases"].values()],
        var_attrs("how the body is chosen"),
    )
    out["U_rel"] = water["U_rel"]
    for name in str(water.attrs.get("contour_lines", "")).split():
        for suffix in ("x", "y", "segment"):
            out[f"{name}_{suffix}"] = water[f"{name}_{suffix}"]
    out.attrs["contour_lines"] = water.attrs.get("contour_lines", "")


def _add_transition_variables(out: xr.Dataset, kc, levels, drag: xr.Dataset, gait: xr.Dataset) -> None:
    """Step 4 into the product: the Kc samples beside the F-test range, the U/Umax range of the measured A."""
    out["Kc_samples"] = (
        "sample",
        kc["samples"],
        var_attrs("least-squares Kc of each bootstrap (speeds and frequency fit)"),
    )
    out["Kc_noise_samples"] = ("sample", kc["noise"], var_attrs("least-squares Kc of each bootstrap (speeds only)"))
    for name in ("Kc_best", "Kc_low", "Kc_high"):
        out[name] = ((), float(drag[name]), var_attrs(f"{name} of the drag-ratio fit (profile F-test)"))
    out["level_A_low_samples"] = (
        "sample",
        levels["low"],
        var_attrs("lowest U/Umax of the sample's amplitude fit in the band"),
    )
    out["level_A_high_samples"] = (
        "sample",
        levels["high"],
        var_attrs("highest U/Umax of the sample's amplitude fit in the band"),
    )
    out["inside_band_fraction"] = (
        "sample",
        levels["inside_fraction"],
        var_attrs("fraction of the S9 viscosities where the amplitude fit lies in the band"),
    )
    for name in ("level_A_low", "level_A_high"):
        out[name] = ((), float(gait[name]), var_attrs(f"{name} of the nominal fit (gait_transition)"))


def _add_nominal_scalars(out: xr.Dataset, ip: Mapping[str, Any], L0: float, R: float) -> None:
    """The nominal log10 µ̄_ip with its covariance interval (Welch dof), and I = π R⁴/4 for B̃ = η I."""
    ip_wald, ip_dof = ip["wald"], ip["dof"]
    out["log10_mu_ip_mean"] = ((), ip["hat"], var_attrs("log10 mu_ip_bar of the nominal fits"))
    out["log10_mu_ip_wald_low"] = ((), float(ip_wald[0]), var_attrs(f"covariance x t (Welch dof {ip_dof:.1f}), lower"))
    out["log10_mu_ip_wald_high"] = ((), float(ip_wald[1]), var_attrs(f"covariance x t (Welch dof {ip_dof:.1f}), upper"))
    out["second_moment"] = ((), PhysicalParameters(L0=L0, R=R).second_moment, var_attrs("I = pi R^4 / 4", "m4"))


def _add_table(out: xr.Dataset, level: float, nu: int, ip_dof: float) -> None:
    """The rows of :func:`table_rows` stored as ``row_*`` variables (read back by :func:`render_table`)."""
    rows = table_rows(out, level=level, nu=nu, ip_dof=ip_dof)
    for key in rows[0]:
        values = [r[key] for r in rows]
        out[f"row_{key}"] = ("row", values, var_attrs(f"uncertainty table: {key}"))


def _run_attrs(opt, sweep, fi, ip, second, regime, xi_slice, E_slice, n, n_resim, level, tic) -> dict[str, Any]:
    """The product's attributes: the options used, the dofs, the S8 grid and numerics, and the cost of the run."""
    cost = second["cost"]
    return dict(
        level=level,
        samples=n,
        resimulated=n_resim,
        seed=int(opt["seed"]),
        dof_fit=fi["nu"],
        dof_mu_ip_welch=ip["dof"],
        xi_slice=xi_slice,
        E_slice=E_slice,
        upper=regime["upper"],
        grid_S8="x".join(str(v) for v in sweep["U"].shape),
        resim_runs=int(cost["n_runs"]),
        resim_failed=int(cost["n_failed"]),
        resim_cpu_s=round(cost["cpu_s"], 2),
        resim_wall_s=round(cost["wall_s"], 2),
        resim_cpu_per_run_s=round(cost["cpu_per_run_s"], 4),
        resim_simulated=int(cost["simulated"]),
        resim_reused=int(cost["reused"]),
        cpu_time_s=round(time.process_time() - tic, 2),
        method_fit="parametric bootstrap, noise level redrawn (s^2 nu / chi2_nu), batched Levenberg-Marquardt refits",
        numerics=f"N={sweep.attrs.get('N')}, dt={sweep.attrs.get('dt')}, k={sweep.attrs.get('k')}",
    )


def _checked(opt: Mapping[str, Any], what: str) -> tuple[int, int, float]:
    """(samples, resimulate, level) of the options, checked."""
    n, n_resim, level = int(opt["samples"]), int(opt["resimulate"]), float(opt["level"])
    if n < 10 or not 0 < level < 1 or n_resim < 0:
        raise ValueError(f"{what}: need samples >= 10, 0 <= resimulate, 0 < level < 1; got {n}, {n_resim}, {level}")
    return n, min(n_resim, n), level


def _bootstrap(fit_ds: xr.Dataset, n: int, level: float, rng) -> tuple[dict, dict, dict]:
    """Steps 1a–1c: the bootstrap of the fits, their intervals and log10 µ̄_ip (the first draws of ``rng``)."""
    fu = _fit_uncertainty(fit_ds, n, level, rng)
    fi = _fit_intervals(fit_ds, fu, level)
    return fu, fi, _mean_inflection(fu, fi["stderr"], fi["nu"], level)


def resimulation_points(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """The runs of the second order (step 2b) as the points of a dependent sweep (inputs ``fits``,
    ``inference``, ``S8``; the options of :func:`uncertainty`, whose random stream it repeats).

    Dim ``point``: the S8 (E, ξ) bodies at µ = µ̄_ip* with the gait (f, λ0, A0) of each of the first
    ``resimulate`` bootstrap samples and of the nominal fits, then the trust-check point (label
    ``check``); the variables E, xi, mu, f, lam0, A0 are the physical parameters each is simulated
    with (numerics and body constants are S8's: the dependent sweep resolves them as S8's points),
    ``label`` names the point for :func:`uncertainty`.  ``resimulate = 0``: no points.
    """
    opt = with_defaults(UNCERTAINTY_DEFAULTS, options, "uncertainty_resim_points")
    n, n_resim, level = _checked(opt, "uncertainty_resim_points")
    fit_ds, inf, sweep = (inputs[k] for k in ("fits", "inference", "S8"))
    fu, _, ip = _bootstrap(fit_ds, n, level, np.random.default_rng(int(opt["seed"])))
    pts = _second_order_points(sweep, fu, ip, n_resim, float(inf["xi_slice"]), float(inf["E_slice"]))
    rows = pts["cases"] + pts["check"]
    values = np.array([v for _, v in rows], dtype=float).reshape(len(rows), len(POINT_PARAMETERS))
    meta = {
        "E": ("Young's modulus E", "Pa"),
        "xi": ("relative damping xi", "s"),
        "mu": ("fluid viscosity mu = mu_ip_bar of the case", "Pa s"),
        "f": ("undulation frequency f of the case's Eq. 6.1 fit", "Hz"),
        "lam0": ("preferred wavelength lambda0 of the case's Eq. 6.1 fit", "L0"),
        "A0": ("preferred curvature amplitude A0 of the case's Eq. 6.1 fit", "1/L0"),
    }
    out = xr.Dataset(
        {name: ("point", values[:, i], var_attrs(*meta[name])) for i, name in enumerate(POINT_PARAMETERS)},
        coords={"point": ("point", np.arange(len(rows)), var_attrs("resimulated point"))},
    )
    out["label"] = ("point", np.array([label for label, _ in rows], dtype=str), var_attrs("case and S8 body"))
    out.attrs.update(
        samples=n,
        resimulated=n_resim,
        seed=int(opt["seed"]),
        n_cases=int(pts["usable"].sum()) if n_resim else 0,
        grid_S8="x".join(str(v) for v in (len(pts["E_grid"]), len(pts["xi_grid"]))),
        content="points of the uncertainty's second order: S8 bodies at each case's mu_ip_bar and gait, then 'check'",
    )
    return out


def uncertainty(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Uncertainty of every Chapter 6 conclusion (inputs ``fits``, ``S8``, ``inference``, ``water``, ``drag_fit``,
    ``gait``: the Chapter 6 products and the S8 aggregate; ``S8_resim``: the dependent sweep of
    :func:`resimulation_points`, which may be left out when ``resimulate`` is 0).

    Options (defaults in :data:`UNCERTAINTY_DEFAULTS`): ``samples`` (bootstrap samples), ``resimulate``
    (samples resimulated on the S8 (E, ξ) grid; 0 skips the second order), ``level``, ``seed``,
    ``xi_alternative`` (the systematic ξ row, 0.005 s) and ``thesis_E`` (the fixed body of the thesis's
    characteristic point).  The steps are those of the module docstring, drawn in this order from one
    random stream seeded by ``seed``.
    """
    opt = with_defaults(UNCERTAINTY_DEFAULTS, options, "uncertainty")
    n, n_resim, level = _checked(opt, "uncertainty")
    rng = np.random.default_rng(int(opt["seed"]))
    tic = time.process_time()
    fit_ds, inf, water, drag, gait, sweep = (
        inputs[k] for k in ("fits", "inference", "water", "drag_fit", "gait", "S8")
    )
    # 1. fits: bootstrap, intervals, mean inflection point, the fits at µ0
    fu, fi, ip = _bootstrap(fit_ds, n, level, rng)
    at_water = _fits_at_water(fu)
    # 2. first order through the S8 map, then second order from the resimulated sweep
    log_ip = inf["log10_mu_ip"].transpose("E", "xi")
    xi_slice, E_slice = float(inf["xi_slice"]), float(inf["E_slice"])
    first = propagate_map(log_ip, ip["samples"], xi_slice, E_slice)
    nominal = propagate_map(log_ip, [ip["hat"]], xi_slice, E_slice)
    second = _second_order(sweep, inputs.get("S8_resim"), fu, ip, n_resim, xi_slice, E_slice)
    # 3. regime of the characteristic point
    L0, R = float(sweep.attrs["phys_L0"]), float(sweep.attrs["phys_R"])
    _check_body_constants(water, WATER_VISCOSITY, L0, R)
    cases, E_hat = _regime_bodies(log_ip, water, first, nominal, ip, opt, xi_slice, L0, R, n)
    regime = _regime_on_map(water, cases, E_hat, at_water, L0, R, n)
    # 4. Kc (the same random stream, after the fits) and the gait transition
    kc = _kc_bootstrap(drag, fu, n, rng)
    levels = _amplitude_levels(gait, fu, n)
    # assemble
    out = xr.Dataset(
        coords=_product_coords(fit_ds, inf, water, fu["quantities"], second, list(cases), n, n_resim, level)
    )
    _add_fit_variables(out, fit_ds, fu, fi, level)
    _add_mu_ip_samples(out, ip["samples"], level)
    _add_water_variables(out, at_water)
    _add_propagation_variables(out, first, nominal, second["resim"], xi_slice, E_slice, level, n_resim)
    _add_resimulation_variables(out, second, ip, inf, log_ip, n_resim)
    _add_regime_variables(out, regime, water)
    _add_transition_variables(out, kc, levels, drag, gait)
    _add_nominal_scalars(out, ip, L0, R)
    _add_table(out, level, fi["nu"], ip["dof"])
    out.attrs.update(_run_attrs(opt, sweep, fi, ip, second, regime, xi_slice, E_slice, n, n_resim, level, tic))
    return out


# ============================================================================ the table


def _interval(values, level) -> tuple[float, float]:
    lo, hi = percentile_interval(values, level)
    return float(lo), float(hi)


class _Rows:
    """The table being built: each row carries its ``level`` interval and, from samples, the 68 % one."""

    def __init__(self, level: float):
        self.level = level
        self.rows: list[dict[str, Any]] = []

    def add(self, quantity, thesis, reproduced, lo, hi, method, units="1", samples=None) -> None:
        """A row with a given interval [lo, hi]; the 68 % interval from ``samples`` when there are any."""
        lo68, hi68 = _interval(samples, 0.68) if samples is not None else (math.nan, math.nan)
        self.rows.append(
            {
                "quantity": quantity,
                "thesis": float(thesis),
                "reproduced": float(reproduced),
                "low": float(lo),
                "high": float(hi),
                "low_68": lo68,
                "high_68": hi68,
                "method": method,
                "units": units,
            }
        )

    def boot(self, quantity, thesis, reproduced, samples, method, units="1") -> None:
        """A row whose intervals are the percentile intervals of ``samples``."""
        self.add(quantity, thesis, reproduced, *_interval(samples, self.level), method, units, samples=samples)


def _rows_inflection_points(t: _Rows, ds: xr.Dataset, boot: str, pct: str, nu: int, ip_dof: float) -> None:
    """Rows of step 1: each fit's inflection point b (Eq. 6.1) and their mean log10 µ̄_ip (§6.2), both methods."""
    symbol = {"wavelength": "λ", "frequency": "f", "amplitude": "A"}
    for q in ds["quantity"].values:
        e = ds.sel(quantity=q)
        t.boot(
            f"log10 µ_ip of the {symbol[str(q)]} fit (b)",
            math.nan,
            e["estimate"].sel(parameter="b"),
            e["param_samples"].sel(parameter="b").values,
            boot,
        )
        t.add(
            f"log10 µ_ip of the {symbol[str(q)]} fit (b), covariance",
            math.nan,
            e["estimate"].sel(parameter="b"),
            e["wald_low"].sel(parameter="b"),
            e["wald_high"].sel(parameter="b"),
            f"covariance × t_{nu}, {pct}",
        )
    t.boot(
        "log10 µ̄_ip [Pa s]", THESIS["log10_mu_ip_mean"], ds["log10_mu_ip_mean"], ds["log10_mu_ip_samples"].values, boot
    )
    t.add(
        "log10 µ̄_ip [Pa s], covariance",
        THESIS["log10_mu_ip_mean"],
        ds["log10_mu_ip_mean"],
        ds["log10_mu_ip_wald_low"],
        ds["log10_mu_ip_wald_high"],
        f"covariance × t (Welch–Satterthwaite ν = {ip_dof:.1f}), {pct}",
    )


def _rows_water_gait(t: _Rows, ds: xr.Dataset, boot: str, pct: str, nu: int, level: float) -> None:
    """Rows of step 1d: f_c, λ_c, A_c (Eq. 6.1 at µ0, Fig 6.3), bootstrap and delta method × t."""
    k = float(student_t.ppf((1 + level) / 2, nu))
    for name, units, label in (
        ("f_c", "Hz", "f_c = f_fit(µ0) [Hz]"),
        ("lam_c", "L0", "λ_c = λ_fit(µ0) [L0]"),
        ("A_c", "1/L0", "A_c = A_fit(µ0) [1/L0]"),
    ):
        t.boot(label, THESIS[name], ds[name], ds[f"{name}_samples"].values, boot, units)
        t.add(
            label + ", covariance",
            THESIS[name],
            ds[name],
            float(ds[name]) - k * float(ds[f"{name}_stderr"]),
            float(ds[name]) + k * float(ds[f"{name}_stderr"]),
            f"delta method × t_{nu}, {pct}",
            units,
        )


def _rows_material(t: _Rows, ds: xr.Dataset) -> None:
    """Rows of step 2: E at ξ, ξ at E, η of the zero-error manifold (first order, resimulated) and B̃ = η I."""
    n_res = ds.sizes["resample"] - 1
    xi_s, E_s = ds.attrs.get("xi_slice", 1e-2), ds.attrs.get("E_slice", 1e5)
    for key, label, thesis in (
        ("log10_E_at_xi", f"log10 E [Pa] at ξ = {xi_s:g} s", THESIS["log10_E_at_xi"]),
        ("log10_xi_at_E", f"log10 ξ [s] at E = {E_s:g} Pa", THESIS["log10_xi_at_E"]),
        ("log10_eta", "log10 η [Pa s] (constant-η manifold)", THESIS["log10_eta"]),
    ):
        t.boot(
            label,
            thesis,
            ds[f"nominal_{key}"],
            ds[f"first_{key}"].values,
            "first order: µ̄_ip samples on the S8 map of the nominal gait",
        )
        if n_res:
            resim = ds[f"resim_{key}"].values
            t.boot(
                label + f", first order, the {n_res} resimulated samples",
                thesis,
                ds[f"nominal_{key}"],
                ds[f"paired_first_{key}"].values[:-1],
                "first order, same samples as the next row",
            )
            t.boot(
                label + ", resimulated",
                thesis,
                resim[-1],
                resim[:-1],
                f"second order: S8 (E, ξ) grid resimulated with {n_res} sampled gaits at µ̄_ip* "
                f"(paired shift against first order {float(ds[f'second_order_shift_{key}']):+.3f} ± "
                f"{float(ds[f'second_order_shift_sd_{key}']):.3f} (sd) beyond the method offset "
                f"{float(ds[f'method_offset_{key}']):+.3f} of the nominal gait)",
            )
    moment = float(ds["second_moment"])  # I = π R⁴/4
    t.boot(
        "B̃ = η I [N m² s]",
        THESIS["B_tilde"],
        10 ** float(ds["nominal_log10_eta"]) * moment,
        10 ** ds["first_log10_eta"].values * moment,
        "first order, from log10 η",
        "N m2 s",
    )


def _rows_regime(t: _Rows, ds: xr.Dataset, pct: str) -> None:
    """Rows of step 3: P(regime I) and the signed distance to the I|II line for each regime case."""
    for j, case in enumerate(ds["regime_case"].values):
        note = str(ds["regime_case_note"].values[j])
        t.add(
            f"P(regime I) [{case}]",
            math.nan,
            ds["P_regime_I"].values[j],
            math.nan,
            math.nan,
            f"fraction of (a_c, b_c) samples with U/Umax ≥ {ds.attrs.get('upper', REGIME_UPPER):g} "
            f"({float(ds['off_map_fraction'].values[j]):.1%} off the map); {note}",
        )
        t.boot(
            f"distance to the I|II line [decades] [{case}]",
            math.nan,
            ds["distance_c"].values[j],
            ds["distance_samples"].values[j],
            f"signed (> 0 in I), {pct} percentile; {note}",
            "decades",
        )


def _rows_transition(t: _Rows, ds: xr.Dataset, boot: str, pct: str) -> None:
    """Rows of step 4: Kc three ways (App. A.4.2) and the U/Umax range of the measured amplitude (Fig 6.4)."""
    t.boot(
        "Kc (least squares)",
        math.nan,
        ds["Kc_best"],
        ds["Kc_samples"].values,
        f"parametric bootstrap of the speeds with the model scaled by each f sample, {pct} percentile",
    )
    t.boot(
        "Kc (least squares), speeds only",
        math.nan,
        ds["Kc_best"],
        ds["Kc_noise_samples"].values,
        f"parametric bootstrap of the speeds, {pct} percentile",
    )
    t.add(
        "Kc (least squares), profile F-test",
        math.nan,
        ds["Kc_best"],
        ds["Kc_low"],
        ds["Kc_high"],
        f"S(Kc) ≤ S_min (1 + F_1,n-1/(n-1)), {pct} (drag_ratio_fit)",
    )
    t.boot(
        "lowest U/Umax of the measured A",
        THESIS["level_A_low"],
        ds["level_A_low"],
        ds["level_A_low_samples"].values,
        boot + " of the A fit",
    )
    t.boot(
        "highest U/Umax of the measured A",
        THESIS["level_A_high"],
        ds["level_A_high"],
        ds["level_A_high_samples"].values,
        boot + " of the A fit",
    )


def table_rows(ds: xr.Dataset, level: float, nu: int, ip_dof: float) -> list[dict[str, Any]]:
    """Rows (quantity, thesis, reproduced, low, high, method) of ``results/tables/uncertainty``."""
    pct = f"{level:.0%}"
    boot = f"parametric bootstrap ({ds.sizes['sample']} samples, noise redrawn), {pct} percentile"
    t = _Rows(level)
    _rows_inflection_points(t, ds, boot, pct, nu, ip_dof)
    _rows_water_gait(t, ds, boot, pct, nu, level)
    _rows_material(t, ds)
    _rows_regime(t, ds, pct)
    _rows_transition(t, ds, boot, pct)
    return t.rows


def _fmt(value: float) -> str:
    if value == math.inf:
        return "beyond grid (+)"
    if value == -math.inf:
        return "beyond grid (−)"
    if not math.isfinite(value):
        return "–"
    return f"{value:.3g}" if abs(value) < 1e-2 or abs(value) >= 1e4 else f"{value:.3f}"


def format_interval(low: float, high: float) -> str:
    """ "[low, high]" with grid-censored ends spelt out; "–" when there is no interval."""
    low, high = float(low), float(high)
    return "–" if math.isnan(low) or math.isnan(high) else f"[{_fmt(low)}, {_fmt(high)}]"


def render_table(ds: xr.Dataset) -> tuple[str, str]:
    """(csv, markdown) text of the table rows stored in an :func:`uncertainty` product."""
    import csv
    import io

    keys = ("quantity", "thesis", "reproduced", "low", "high", "low_68", "high_68", "method", "units")
    rows = [
        {
            k: ds[f"row_{k}"].values[i].item()
            if hasattr(ds[f"row_{k}"].values[i], "item")
            else ds[f"row_{k}"].values[i]
            for k in keys
        }
        for i in range(ds.sizes["row"])
    ]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(keys), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    level = float(ds.attrs.get("level", 0.95))
    md = [
        f"| quantity | thesis | reproduced | {level:.0%} interval | 68% interval | method |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        md.append(
            f"| {r['quantity']} | {_fmt(float(r['thesis']))} | {_fmt(float(r['reproduced']))} | "
            f"{format_interval(r['low'], r['high'])} | {format_interval(r['low_68'], r['high_68'])} | "
            f"{r['method']} |"
        )
    cost = (
        f"\nCost: {ds.attrs.get('cpu_time_s')} s of CPU for the product; its {ds.attrs.get('resim_runs')} "
        f"resimulated runs (dependent sweep S8_resim) took {ds.attrs.get('resim_cpu_s')} s of CPU when simulated "
        f"({ds.attrs.get('resim_cpu_per_run_s')} s each; {ds.attrs.get('resim_failed')} failed; the sweep's last "
        f"job simulated {ds.attrs.get('resim_simulated')} points and reused {ds.attrs.get('resim_reused')} from "
        f"the point store); S8 grid {ds.attrs.get('grid_S8')}, {ds.attrs.get('numerics')}.\n"
    )
    return buffer.getvalue(), "\n".join(md) + "\n" + cost
