"""One 2-D slice of a shape grid (numpy): :class:`ShapeSurface` and the amplitude bookkeeping.

The spline surface of every variable over (λ0, c0) or (λ0, A0), its fastest point (D16), the
cheapest point on a speed level (D17) and with a BMR (D18); failed grid points are bridged.
"""

from __future__ import annotations

import math
from typing import Callable, Mapping, Sequence

import contourpy
import numpy as np
import xarray as xr
from scipy.interpolate import RectBivariateSpline
from scipy.optimize import minimize, minimize_scalar

from ...model.results import usable as status_usable
from .. import costs

__all__ = [
    "REFINE",
    "ON_BOUND_TOL",
    "LEVEL_TOL",
    "SAME_MINIMUM",
    "amplitude_from_shape_factor",
    "shape_factor_from_amplitude",
    "mask_failed",
    "ShapeSurface",
    "amplitude_limit",
]


#: points per axis of the refined spline grid (D16: the author refines to 100 × 100)
REFINE = 100


#: relative tolerance for "the optimum sits on the power limit"
ON_BOUND_TOL = 1e-6


#: a point counts as on the speed level when |U/Umax − ℓ| is below this
LEVEL_TOL = 1e-7


#: two local minima closer than this (unit-scaled shape box) are one
SAME_MINIMUM = 1e-3


def amplitude_from_shape_factor(c0, lam0):
    """A0 = 2π c0/λ0 (§3.2: c0 = A0/q0 with q0 = 2π/λ0)."""
    return 2 * np.pi * np.asarray(c0) / np.asarray(lam0)


def shape_factor_from_amplitude(A0, lam0):
    """c0 = A0 λ0/(2π)."""
    return np.asarray(A0) * np.asarray(lam0) / (2 * np.pi)


def mask_failed(ds: xr.Dataset, variables: Sequence[str] | None = None) -> xr.Dataset:
    """``ds`` with every data variable (or ``variables``) set to NaN where ``status`` is not ok/retried."""
    if "status" not in ds:
        return ds
    good = status_usable(ds["status"])
    names = [v for v in (variables or ds.data_vars) if v != "status" and np.issubdtype(ds[v].dtype, np.floating)]
    out = ds.copy()
    for name in names:
        out[name] = ds[name].where(good)
    return out


def _fill_missing(values: np.ndarray) -> tuple[np.ndarray | None, int]:
    """NaN cells replaced by their nearest finite neighbour (index distance), so that a spline can be fitted.

    A spline cannot carry holes; a failed point is bridged by its neighbour and counted
    (the maps show it as missing; docs/CHOICES.md, "D16–D19: how the optima are computed").
    """
    finite = np.isfinite(values)
    n_missing = int((~finite).sum())
    if not finite.any():
        return None, n_missing
    if n_missing == 0:
        return values, 0
    from scipy.interpolate import NearestNDInterpolator

    idx = np.argwhere(finite)
    fill = NearestNDInterpolator(idx, values[finite])
    out = values.copy()
    out[~finite] = fill(np.argwhere(~finite))
    return out, n_missing


class ShapeSurface:
    """Splines of sweep variables over one 2-D shape slice and their optima (D16–D18).

    ``x``, ``y`` are the grid axes (x = λ0, y = c0 or A0 in the thesis), ``fields`` maps a variable
    name to its values on the grid (shape ``(len(x), len(y))``; NaN = failed, bridged by
    :func:`_fill_missing`).  The spline degree is cubic, lowered to ``n − 1`` on an axis with fewer
    than four points.  ``feasible(x, y) -> bool array`` restricts every optimum (the power limit
    A0 ≤ 12 of Fig 5.3, as :func:`amplitude_limit` builds it); ``constraint`` is the same limit as
    ``g(x, y) ≥ 0`` for the local polish.
    """

    def __init__(
        self,
        x: np.ndarray,
        y: np.ndarray,
        fields: Mapping[str, np.ndarray],
        *,
        refine: int = REFINE,
        feasible: Callable | None = None,
        constraint: Callable | None = None,
    ):
        x, y = np.asarray(x, float), np.asarray(y, float)
        if len(x) < 2 or len(y) < 2:
            raise ValueError(f"a shape surface needs at least 2 points per axis, got {len(x)} x {len(y)}")
        ox, oy = np.argsort(x), np.argsort(y)
        self.x, self.y = x[ox], y[oy]
        self.degree = (min(3, len(x) - 1), min(3, len(y) - 1))
        self.splines: dict[str, RectBivariateSpline | None] = {}
        self.n_missing: dict[str, int] = {}
        for name, values in fields.items():
            grid = np.asarray(values, float)[np.ix_(ox, oy)]
            filled, n_missing = _fill_missing(grid)
            self.n_missing[name] = n_missing
            self.splines[name] = (
                None
                if filled is None
                else RectBivariateSpline(self.x, self.y, filled, kx=self.degree[0], ky=self.degree[1])
            )
        self.fine_x = np.linspace(self.x[0], self.x[-1], refine)
        self.fine_y = np.linspace(self.y[0], self.y[-1], refine)
        self._feasible = feasible
        self._constraint = constraint
        fx, fy = np.meshgrid(self.fine_x, self.fine_y, indexing="ij")
        self.fine_mask = np.ones(fx.shape, bool) if feasible is None else np.asarray(feasible(fx, fy), bool)

    # ------------------------------------------------------------------ evaluation

    def has(self, name: str) -> bool:
        return self.splines.get(name) is not None

    def __call__(self, name: str, x, y) -> np.ndarray:
        """Spline ``name`` at the points (x, y) (NaN if the variable had no finite value)."""
        spline = self.splines.get(name)
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        if spline is None:
            return np.full(x.shape, np.nan)
        return spline(x.ravel(), y.ravel(), grid=False).reshape(x.shape)

    def fine(self, name: str) -> np.ndarray:
        """``name`` on the refined grid (shape (refine, refine), indexed [x, y]); NaN where infeasible."""
        spline = self.splines.get(name)
        if spline is None:
            return np.full(self.fine_mask.shape, np.nan)
        values = spline(self.fine_x, self.fine_y)
        return np.where(self.fine_mask, values, np.nan)

    # ------------------------------------------------------------------ local polish

    def _scale(self, p):
        return np.array([(p[0] - self.x[0]) / (self.x[-1] - self.x[0]), (p[1] - self.y[0]) / (self.y[-1] - self.y[0])])

    def _unscale(self, u):
        return self.x[0] + u[0] * (self.x[-1] - self.x[0]), self.y[0] + u[1] * (self.y[-1] - self.y[0])

    def _polish(
        self, objective: Callable, start: tuple[float, float], on_level: Callable | None = None
    ) -> tuple[float, float]:
        """Bounded local minimisation of ``objective(x, y)`` from ``start`` in the unit-scaled box.

        ``on_level(x, y) = 0`` is an optional equality constraint (the speed level of D17).
        The result replaces ``start`` only if it is feasible and not worse.
        """
        constraints = []
        if self._constraint is not None:
            constraints.append({"type": "ineq", "fun": lambda u: float(self._constraint(*self._unscale(u)))})
        if on_level is not None:
            constraints.append({"type": "eq", "fun": lambda u: float(on_level(*self._unscale(u)))})
        res = minimize(
            lambda u: float(objective(*self._unscale(u))),
            self._scale(start),
            method="SLSQP",
            bounds=[(0.0, 1.0), (0.0, 1.0)],
            constraints=constraints,
            options={"ftol": 1e-12},
        )
        best = self._unscale(np.clip(res.x, 0.0, 1.0))
        feasible = self._feasible is None or bool(self._feasible(np.array(best[0]), np.array(best[1])))
        if on_level is not None:
            feasible = feasible and abs(float(on_level(*best))) <= LEVEL_TOL
        if feasible and np.isfinite(res.fun) and objective(*best) <= objective(*start):
            return float(best[0]), float(best[1])
        return float(start[0]), float(start[1])

    # ------------------------------------------------------------------ optima

    def fastest(self, speed: str = "U") -> dict:
        """D16: the preferred waveform of maximum ``speed``: (x, y, speed, reason)."""
        values = self.fine(speed)
        if not np.isfinite(values).any():
            return {"x": math.nan, "y": math.nan, "U": math.nan, "reason": f"no finite {speed} on the grid"}
        i, j = np.unravel_index(np.nanargmax(values), values.shape)
        x, y = self._polish(lambda a, b: -self(speed, a, b), (self.fine_x[i], self.fine_y[j]))
        return {"x": x, "y": y, "U": float(self(speed, x, y)), "reason": ""}

    def optimal_on_level(self, level: float, speed_max: float, speed: str = "U", work: str = "W") -> dict:
        """D17: minimum of ``work`` on the contour speed/speed_max = level (contourpy on the refined grid).

        The global minimum of :meth:`minima_on_level`, with ``rival``: the work of the runner-up local
        minimum over that of the optimum (NaN if there is only one) and its position ``rival_x``, ``rival_y``.
        A level no contour reaches gives NaN and the reason.
        """
        found = self.minima_on_level(level, speed_max, speed, work)
        if isinstance(found, dict):
            return {**found, "rival": math.nan, "rival_x": math.nan, "rival_y": math.nan, "n_minima": 0}
        best = dict(found[0])
        second = found[1] if len(found) > 1 else None
        best.update(
            rival=second["W"] / best["W"] if second else math.nan,
            rival_x=second["x"] if second else math.nan,
            rival_y=second["y"] if second else math.nan,
            n_minima=len(found),
        )
        return best

    def minima_on_level(self, level: float, speed_max: float, speed: str = "U", work: str = "W") -> list | dict:
        """Every local minimum of ``work`` along the contour lines speed/speed_max = level, lowest first.

        Each contour line is a path parametrised by its arc length (in the unit-scaled box); every sampled
        local minimum of the work spline along it is refined by a bounded 1-D minimisation and polished on
        the exact spline contour.  Two local minima of similar work make the optimum jump between them
        when a parameter changes (:func:`track_optimal_branch`).  No contour: a dict with NaN and the reason.
        """
        nan = {"x": math.nan, "y": math.nan, "W": math.nan}
        rel = self.fine(speed) / speed_max
        if not np.isfinite(rel).any() or not np.isfinite(speed_max):
            return {**nan, "reason": "no finite speed on the grid"}
        lo, hi = np.nanmin(rel), np.nanmax(rel)
        if not lo <= level <= hi:
            return {**nan, "reason": f"U/Umax = {level:g} not crossed: the grid spans [{lo:.3g}, {hi:.3g}]"}
        gen = contourpy.contour_generator(
            x=self.fine_x, y=self.fine_y, z=np.ma.masked_invalid(rel.T), line_type=contourpy.LineType.Separate
        )
        found: list[dict] = []
        for line in gen.lines(level):
            if len(line) < 2:
                continue
            u = self._scale(line.T).T
            arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(u, axis=0).T))])
            if arc[-1] <= 0:
                continue

            def on_path(t, line=line, arc=arc):
                return np.interp(t, arc, line[:, 0]), np.interp(t, arc, line[:, 1])

            sampled = self(work, line[:, 0], line[:, 1])
            padded = np.concatenate([[np.inf], np.where(np.isfinite(sampled), sampled, np.inf), [np.inf]])
            local = np.flatnonzero(
                (padded[1:-1] <= padded[:-2]) & (padded[1:-1] < padded[2:]) & np.isfinite(padded[1:-1])
            )
            for k in local:
                res = minimize_scalar(
                    lambda t: float(self(work, *on_path(t))),
                    method="bounded",
                    bounds=(arc[max(k - 1, 0)], arc[min(k + 1, len(arc) - 1)]),
                    options={"xatol": 1e-6 * arc[-1]},
                )
                t_best = res.x if res.fun <= sampled[k] else arc[k]
                # the path interpolates the contour linearly between cell edges, so its minimum sits
                # within a refined cell of the true one; finish on the exact spline contour
                x, y = self._polish(
                    lambda a, b: self(work, a, b),
                    on_path(t_best),
                    on_level=lambda a, b: self(speed, a, b) / speed_max - level,
                )
                w = float(self(work, x, y))
                if not np.isfinite(w):
                    continue
                here = self._scale((x, y))
                if any(np.hypot(*(here - self._scale((f["x"], f["y"])))) < SAME_MINIMUM for f in found):
                    continue
                found.append({"x": float(x), "y": float(y), "W": w, "reason": ""})
        if not found:
            return {**nan, "reason": f"U/Umax = {level:g}: no contour line"}
        return sorted(found, key=lambda f: f["W"])

    def cheapest(self, bmr: float, speed: str = "U", work: str = "W") -> dict:
        """D18: the waveform of minimum (work + bmr)/speed (Eq. 4.11), refined like :meth:`fastest`."""
        cot = costs.cot(self.fine(work), self.fine(speed), bmr)
        if not np.isfinite(cot).any():
            return {"x": math.nan, "y": math.nan, "reason": "no point with U > 0"}
        i, j = np.unravel_index(np.nanargmin(cot), cot.shape)

        def objective(a, b):
            value = costs.cot(self(work, a, b), self(speed, a, b), bmr)
            return float(value) if np.isfinite(value) else np.inf

        x, y = self._polish(objective, (self.fine_x[i], self.fine_y[j]))
        return {"x": x, "y": y, "reason": ""}


def amplitude_limit(x_dim: str, y_dim: str, cap: float | None):
    """``(feasible, constraint)`` of the power limit A0 ≤ cap (Fig 5.3) in the (x, y) shape coordinates.

    On an (λ0, A0) grid this is a bound on A0; on (λ0, c0) it is A0 = 2π c0/λ0 ≤ cap.
    """
    if cap is None:
        return None, None
    if y_dim == "A0":
        return (lambda x, y: y <= cap * (1 + ON_BOUND_TOL)), (lambda x, y: cap - y)
    if y_dim == "c0" and x_dim == "lam0":
        return (
            (lambda x, y: amplitude_from_shape_factor(y, x) <= cap * (1 + ON_BOUND_TOL)),
            (lambda x, y: cap - amplitude_from_shape_factor(y, x)),
        )
    raise ValueError(f"the power limit needs shape axes (lam0, A0) or (lam0, c0), got ({x_dim}, {y_dim})")
