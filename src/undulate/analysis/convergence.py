"""Convergence analysis of the discretisation (thesis §3.5.2, Figs 3.8 and 3.10).

Relative errors against a reference run (Eq. 3.99)::

    ε_R = |R − R_ref| / |R_ref|,   ε_U = |U − U_ref| / U_ref,   ε_W = |W − W_ref| / W_ref

with R the final centroid, U the mean swimming speed and W the actuation work over the
last period.  On a line of a resolution parameter h (Δt, or 1/N) the errors follow a power
law ε ∝ h^α until they reach a floor set by other error sources (solver tolerances, the
reference's own error); :func:`detect_saturation` splits a line into its power-law part
and its plateau, :func:`fit_power_law` fits the exponent on the power-law part only.

Input contract: an aggregated ``convergence`` dataset with a single dim ``point`` and
variables/coordinates ``dt``, ``N``, ``k``, ``iterate`` (0/1), ``U``, ``W``, ``R_final2``,
``R_final3``, ``status`` and ``is_reference`` along ``point``.  The sweep-level product built on
these functions (fits per BDF order and quantity, saturation levels, runtimes) is
:func:`undulate.analysis.chapter3.convergence`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.results import usable as status_usable

__all__ = [
    "METRICS",
    "relative_error",
    "failed_mask",
    "resolution_changed",
    "select_reference",
    "convergence_errors",
    "PowerLawFit",
    "fit_power_law",
    "Saturation",
    "detect_saturation",
]

#: metric name → variables it is computed from
METRICS = {"R": ("R_final2", "R_final3"), "U": ("U",), "W": ("W",)}


def relative_error(value: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """|v − v_ref| / |v_ref|; for vectors (last axis = components) the Euclidean norm is used."""
    value = np.asarray(value, dtype=float)
    reference = np.asarray(reference, dtype=float)
    if reference.ndim == 0:
        return np.abs(value - reference) / np.abs(reference)
    return np.linalg.norm(value - reference, axis=-1) / np.linalg.norm(reference)


def _status_ok(ds) -> np.ndarray:
    """True where the ``status`` variable says the point succeeded (names or CF-flagged codes)."""
    if "status" not in ds.variables:
        return np.ones(ds.sizes["point"], dtype=bool)
    return np.asarray(status_usable(ds["status"]).values).ravel()


def resolution_changed(ds) -> np.ndarray:
    """Points whose run used another Δt or N than requested (``dt_used``/``N_used``, e.g. after a retry)."""
    changed = np.zeros(ds.sizes["point"], dtype=bool)
    for want, used in (("dt", "dt_used"), ("N", "N_used")):
        if want in ds.variables and used in ds.variables:
            w = np.asarray(ds[want].values, dtype=float)
            u = np.asarray(ds[used].values, dtype=float)
            changed |= np.isfinite(u) & ~np.isclose(u, w, rtol=1e-9, atol=0)
    return changed


def failed_mask(ds, variables=("U", "W", "R_final2", "R_final3"), check_resolution: bool = True) -> np.ndarray:
    """Points without a usable result: bad status, any non-finite required number, or (for a
    convergence study) a run that silently used a different Δt/N than its coordinates say."""
    bad = ~_status_ok(ds)
    for v in variables:
        if v in ds.variables:
            bad |= ~np.isfinite(np.asarray(ds[v].values, dtype=float))
    if check_resolution:
        bad |= resolution_changed(ds)
    return bad


def _flag(ds, name: str) -> np.ndarray:
    if name not in ds.variables:
        return np.zeros(ds.sizes["point"], dtype=bool)
    return np.asarray(ds[name].values).astype(bool)


def select_reference(ds, iterate: bool | None = None) -> int:
    """Index along ``point`` of the reference run to use for ``iterate``.

    Uses the reference with the matching ``iterate`` flag if there is one, otherwise the
    single reference (thesis E42: the reference for the no-iteration figure is unstated).
    Without an ``is_reference`` marker the finest run (min Δt, max N, max k, preferring the
    matching ``iterate``) is taken.  Raises ``ValueError`` if the reference failed.
    """
    refs = np.flatnonzero(_flag(ds, "is_reference"))
    if len(refs) == 0:
        dt = np.asarray(ds["dt"].values, dtype=float)
        N = np.asarray(ds["N"].values, dtype=float)
        k = np.asarray(ds["k"].values, dtype=float)
        it_match = np.zeros_like(dt)
        if iterate is not None and "iterate" in ds.variables:
            it_match = (np.asarray(ds["iterate"].values).astype(bool) == bool(iterate)).astype(float)
        order = np.lexsort((-it_match, -k, -N, dt))  # last key is primary: smallest dt first
        refs = order[:1]
    elif len(refs) > 1 and iterate is not None and "iterate" in ds.variables:
        it = np.asarray(ds["iterate"].values).astype(bool)
        matching = [i for i in refs if it[i] == bool(iterate)]
        refs = np.array(matching[:1] or refs[:1])
    ref = int(refs[0])
    if failed_mask(ds)[ref]:
        raise ValueError(f"the reference run (point {ref}) failed; convergence errors are undefined")
    return ref


def convergence_errors(ds, reference: int):
    """Dataset of ε_R, ε_U, ε_W along ``point`` relative to point ``reference`` (NaN where failed)."""
    import xarray as xr

    failed = failed_mask(ds)
    R = np.stack([np.asarray(ds["R_final2"].values, float), np.asarray(ds["R_final3"].values, float)], axis=-1)
    out = {
        "eps_R": relative_error(R, R[reference]),
        "eps_U": relative_error(np.asarray(ds["U"].values, float), float(ds["U"].values[reference])),
        "eps_W": relative_error(np.asarray(ds["W"].values, float), float(ds["W"].values[reference])),
    }
    data = {}
    for name, val in out.items():
        val = np.where(failed, np.nan, val)
        data[name] = ("point", val, {"long_name": f"relative error of {name[4:]} (Eq. 3.99)", "units": "1"})
    res = xr.Dataset(data, coords={c: ds[c] for c in ("dt", "N", "k", "iterate") if c in ds.variables})
    res["failed"] = ("point", failed)
    return res


@dataclass
class PowerLawFit:
    """ε ≈ prefactor · h^slope fitted in log–log space."""

    slope: float
    prefactor: float
    n_points: int
    h_min: float
    h_max: float
    r2: float = float("nan")

    def __call__(self, h):
        return self.prefactor * np.asarray(h, dtype=float) ** self.slope

    def to_dict(self) -> dict:
        return {
            "slope": self.slope,
            "prefactor": self.prefactor,
            "n_points": self.n_points,
            "h_min": self.h_min,
            "h_max": self.h_max,
            "r2": self.r2,
        }


def _valid(h, err):
    h = np.asarray(h, dtype=float)
    err = np.asarray(err, dtype=float)
    ok = np.isfinite(h) & np.isfinite(err) & (h > 0) & (err > 0)
    return h[ok], err[ok]


def fit_power_law(h, err) -> PowerLawFit | None:
    """Least-squares line through (log h, log ε); non-positive/non-finite points are ignored.

    Returns ``None`` with fewer than two usable points.
    """
    h, err = _valid(h, err)
    if len(h) < 2 or np.ptp(np.log(h)) == 0:
        return None
    x, y = np.log(h), np.log(err)
    slope, icpt = np.polyfit(x, y, 1)
    resid = y - (slope * x + icpt)
    ss_tot = np.sum((y - y.mean()) ** 2)
    r2 = 1 - np.sum(resid**2) / ss_tot if ss_tot > 0 else float("nan")
    return PowerLawFit(float(slope), float(np.exp(icpt)), int(len(h)), float(h.min()), float(h.max()), float(r2))


@dataclass
class Saturation:
    """Split of one convergence line into its power-law and plateau parts."""

    power_law: np.ndarray  # boolean mask over the input points (power-law regime)
    plateau: np.ndarray  # boolean mask (saturated regime)
    level: float  # mean error over the plateau (NaN if none)
    fit: PowerLawFit | None = None
    notes: list = field(default_factory=list)

    @property
    def saturated(self) -> bool:
        return bool(self.plateau.any())


def detect_saturation(h, err, min_slope: float = 0.5, knee_factor: float = 3.0) -> Saturation:
    """Find where a convergence line stops following its power law.

    The points are walked from coarse (large h) to fine.  A refinement step whose local
    log–log slope is below ``min_slope`` (the error fell by less than (h_i/h_{i+1})^min_slope,
    or grew) marks the start of the plateau: that point and every finer one are saturated.
    The last point before it (the knee) is moved to the plateau as well if its error is
    within ``knee_factor`` of the plateau's median, since the floor is then already
    reached there.  The saturation level is the arithmetic mean of the plateau errors
    (as the thesis averages "the data points in the saturation regime"), and the power
    law is fitted on the remaining points (needs at least two).

    Non-positive or non-finite errors (e.g. the reference itself, failed points) are
    excluded from both parts.
    """
    h = np.asarray(h, dtype=float)
    err = np.asarray(err, dtype=float)
    usable = np.isfinite(h) & np.isfinite(err) & (h > 0) & (err > 0)
    idx = np.flatnonzero(usable)
    idx = idx[np.argsort(-h[idx])]  # coarse → fine
    power = np.zeros(len(h), dtype=bool)
    plateau = np.zeros(len(h), dtype=bool)
    notes = []
    start = len(idx)
    for j in range(1, len(idx)):
        a, b = idx[j - 1], idx[j]
        local = np.log(err[a] / err[b]) / np.log(h[a] / h[b])
        if local < min_slope:
            start = j
            break
    power[idx[:start]] = True
    plateau[idx[start:]] = True
    if start < len(idx) and start >= 1:
        knee = idx[start - 1]
        med = np.median(err[idx[start:]])
        if err[knee] <= knee_factor * med:
            power[knee] = False
            plateau[knee] = True
            notes.append("knee point assigned to plateau")
    level = float(np.mean(err[plateau])) if plateau.any() else float("nan")
    fit = fit_power_law(h[power], err[power]) if power.sum() >= 2 else None
    if fit is None and power.any():
        notes.append("fewer than two points in the power-law regime; no fit")
    return Saturation(power_law=power, plateau=plateau, level=level, fit=fit, notes=notes)
