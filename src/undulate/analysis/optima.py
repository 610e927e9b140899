"""Fastest and optimal gaits: optima of speed and cost over shape, frequency and viscosity.

Thesis §5.2–5.3.  The derived quantities are numbered as in docs/CHOICES.md:

* D16 fastest preferred waveform: maximum of a bicubic spline of U over the shape grid
  (λ0, c0) or (λ0, A0), refined, then a bounded maximisation started at the refined argmax;
  the emergent waveform (λ, A, c, ψ̄, …) is the spline of the kinematics at that point;
* D17 optimal waveform on a speed level ℓ: the minimum of the work W along the contour
  U/Umax = ℓ (minimum W at constant U is minimum COT = W/U, §5.2.2);
* D18 most cost-effective waveform with a basal metabolic rate: argmin of (W + BMR)/U (Eq. 4.11);
* D19 f_max and f_min along a frequency line; D20/D21 the normalised physical COT against
  frequency and viscosity with the BMR bookkeeping β = BMR·T_c/W_c (:func:`normalised_cot`).

Layers: :class:`ShapeSurface` works on one 2-D slice (numpy); :func:`shape_optima`,
:func:`shape_maps` and :func:`frequency_optima` apply it over every extra dim of a labelled
Dataset (frequency for S4, viscosity for S5) and return labelled Datasets.  A quantity that
does not exist (a speed level the grid never reaches, a failed slice) is NaN with a reason.
"""

from __future__ import annotations

import math
from typing import Callable, Mapping, Sequence

import contourpy
import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline, RectBivariateSpline
from scipy.optimize import minimize, minimize_scalar

from ..model.results import usable as status_usable
from . import costs

__all__ = [
    "SPEED_LEVELS",
    "REFINE",
    "ShapeSurface",
    "mask_failed",
    "shape_optima",
    "shape_maps",
    "normalised_cot",
    "normalised_met",
    "frequency_optima",
    "track_optimal_branch",
    "amplitude_from_shape_factor",
    "shape_factor_from_amplitude",
    "grid_edge",
]

#: speed levels U/Umax of the optimal waveforms (§5.2.2; the author's contour levels)
SPEED_LEVELS = (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
#: the optimal waveforms are those of a swimmer not power-limited, f/f_c below this (§5.2.2, Fig 5.3D–F)
OPTIMAL_F_LIMIT = 4.0
#: points per axis of the refined spline grid (D16: the author refines to 100 × 100)
REFINE = 100
#: relative tolerance for "the optimum sits on the power limit"
ON_BOUND_TOL = 1e-6
#: a point counts as on the speed level when |U/Umax − ℓ| is below this
LEVEL_TOL = 1e-7
#: two local minima closer than this (unit-scaled shape box) are one
SAME_MINIMUM = 1e-3
#: the optimum of a speed level is not unique when another local minimum costs less than this much more work
RIVAL_TOL = 0.02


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
    (the maps show it as missing; docs/CHOICES.md "Chapter 5: failed points in the splines").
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


# ---------------------------------------------------------------------------- xarray layer


def _map_slices(ds: xr.Dataset, core: Sequence[str], fn: Callable[[xr.Dataset], xr.Dataset]) -> xr.Dataset:
    """Apply ``fn`` to every 2-D ``core`` slice of ``ds``; the extra dims come back as labelled dims."""
    extra = [d for d in ds.dims if d not in core and any(d in ds[v].dims for v in ds.data_vars)]
    if not extra:
        return fn(ds)
    dim = extra[0]
    parts = [_map_slices(ds.isel({dim: i}), core, fn) for i in range(ds.sizes[dim])]
    return xr.concat(parts, dim=ds[dim], coords="different", compat="equals")


def _slice_coords(sub: xr.Dataset, core: Sequence[str]) -> dict:
    """Scalar coordinates of a slice (e.g. a, b, mu_rel of one frequency), without the core axes."""
    return {name: c for name, c in sub.coords.items() if not set(c.dims) & set(core) and name not in core}


def _other_amplitude(x_dim: str, y_dim: str):
    """(name, fn(x, y)) of the amplitude the grid does not span (A0 for a c0 grid and vice versa)."""
    if (x_dim, y_dim) == ("lam0", "c0"):
        return "A0", lambda x, y: float(amplitude_from_shape_factor(y, x))
    if (x_dim, y_dim) == ("lam0", "A0"):
        return "c0", lambda x, y: float(shape_factor_from_amplitude(y, x))
    return None, None


_META = {
    "U": ("L0/period", "swimming speed U*"),
    "W": ("1", "actuation work W* per period"),
    "COT": ("1", "cost of transport COT* = W*/U*"),
    "lam0": ("L0", "preferred wavelength lambda0"),
    "c0": ("1", "preferred shape factor c0"),
    "A0": ("1", "preferred curvature amplitude A0 (units of 1/L0)"),
}


def _meta(name: str, attrs: Mapping[str, Mapping[str, str]]) -> tuple[str, str]:
    if name in attrs:
        return str(attrs[name].get("units", "1")), str(attrs[name].get("long_name", name))
    return _META.get(name, ("1", name))


def shape_optima(
    ds: xr.Dataset,
    x: str = "lam0",
    y: str = "c0",
    *,
    speed: str = "U",
    work: str = "W",
    carry: Sequence[str] = (),
    levels: Sequence[float] = SPEED_LEVELS,
    bmr_fraction: float | None = 0.1,
    bmr: float | None = None,
    amplitude_cap: float | None = None,
    refine: int = REFINE,
) -> xr.Dataset:
    """Fastest (D16), optimal per speed level (D17) and most cost-effective (D18) preferred waveforms.

    ``ds`` holds ``speed``, ``work`` and the ``carry`` variables (emergent kinematics such as
    ``lam_mean``, ``A_mean``, ``c_mean``, ``psi_mean``, ``uT_max``, the internal share
    ``D_I_share``) over the shape dims ``x``, ``y`` and any extra dims (frequency, viscosity),
    over which the result is vectorised.  Failed points must already be NaN (:func:`mask_failed`).

    The BMR of D18 is ``bmr`` if given, else ``bmr_fraction`` × W at the fastest waveform of each
    slice (Figs 5.2E, 5.5E/F; docs/CHOICES.md E34).  ``amplitude_cap`` is the power limit A0 ≤ cap.

    Returns, per slice: ``fastest_<x|y|A0|c0|U|W|COT|carry>``; over dim ``level``:
    ``opt_<…>``, ``opt_COT_rel`` = COT_opt/COT_max, ``opt_COT_bmr_rel`` (with the BMR) and
    ``opt_reason``; ``min_<…>``, ``min_U_rel`` = U_min/U_max, ``min_COT_rel``; ``bmr``;
    ``power_limited`` (fastest on the cap), ``fastest_on_grid_edge``/``fastest_grid_edge`` and
    ``min_on_grid_edge`` (optimum on an edge of the shape grid, :func:`grid_edge`) and ``n_missing``
    (NaN grid cells bridged).
    """
    names = [speed, work, *carry]
    missing = [n for n in names if n not in ds]
    if missing:
        raise KeyError(f"shape_optima needs variables {missing}; the dataset has {sorted(ds.data_vars)}")
    levels = np.asarray(levels, float)
    attrs = {n: ds[n].attrs for n in names}
    feasible, constraint = amplitude_limit(x, y, amplitude_cap)
    other, other_fn = _other_amplitude(x, y)

    def one(sub: xr.Dataset) -> xr.Dataset:
        sub2 = sub[names].transpose(x, y)
        surface = ShapeSurface(
            sub2[x].values,
            sub2[y].values,
            {n: sub2[n].values for n in names},
            refine=refine,
            feasible=feasible,
            constraint=constraint,
        )
        return _slice_optima(
            surface, sub2, x, y, speed, work, carry, levels, bmr_fraction, bmr, amplitude_cap, other, other_fn, attrs
        ).assign_coords(_slice_coords(sub, (x, y)))

    out = _map_slices(ds[names], (x, y), one)
    out = out.assign_coords(level=("level", levels, {"units": "1", "long_name": "speed level U/Umax"}))
    out.attrs.update(
        shape_x=x,
        shape_y=y,
        speed=speed,
        work=work,
        refine=refine,
        shape_x_span=float(np.ptp(ds[x].values)),
        shape_y_span=float(np.ptp(ds[y].values)),
        amplitude_cap=float("nan") if amplitude_cap is None else float(amplitude_cap),
        bmr_fraction=float("nan") if bmr_fraction is None else float(bmr_fraction),
    )
    return out


def _slice_optima(
    surface: ShapeSurface,
    sub: xr.Dataset,
    x: str,
    y: str,
    speed: str,
    work: str,
    carry: Sequence[str],
    levels: np.ndarray,
    bmr_fraction,
    bmr,
    cap,
    other,
    other_fn,
    attrs,
) -> xr.Dataset:
    data: dict[str, xr.Variable] = {}

    def put(name, dims, value, units, long_name):
        data[name] = xr.Variable(dims, value, attrs={"units": units, "long_name": long_name})

    top = surface.fastest(speed)
    U_max = top["U"]
    W_max = float(surface(work, top["x"], top["y"])) if np.isfinite(U_max) else math.nan
    COT_max = W_max / U_max if U_max > 0 else math.nan
    bmr_value = float(bmr) if bmr is not None else (bmr_fraction * W_max if bmr_fraction is not None else 0.0)
    COT_max_bmr = (W_max + bmr_value) / U_max if U_max > 0 else math.nan

    def waveform(prefix, dims, xs, ys, what):
        xs, ys = np.asarray(xs, float), np.asarray(ys, float)
        for name, values in ((x, xs), (y, ys)):
            put(f"{prefix}_{name}", dims, values, _meta(name, {})[0], f"{what}: {_meta(name, {})[1]}")
        if other is not None:
            vals = np.array([other_fn(a, b) if np.isfinite(a) else math.nan for a, b in zip(xs.ravel(), ys.ravel())])
            put(
                f"{prefix}_{other}", dims, vals.reshape(xs.shape), _meta(other, {})[0], f"{what}: {_meta(other, {})[1]}"
            )
        ok = np.isfinite(xs)
        for name in (speed, work, *carry):
            vals = np.full(xs.shape, np.nan)
            vals[ok] = surface(name, xs[ok], ys[ok])
            units, long_name = _meta(name, attrs)
            put(f"{prefix}_{name}", dims, vals, units, f"{what}: {long_name}")

    waveform("fastest", (), top["x"], top["y"], "fastest preferred waveform (D16)")
    put("fastest_COT", (), COT_max, "1", "COT* = W*/U* of the fastest waveform")
    put("fastest_reason", (), np.array(top["reason"], dtype=object), "", "why the fastest waveform is missing")
    limited = (
        cap is not None
        and np.isfinite(top["y"])
        and (
            (y == "A0" and top["y"] >= cap * (1 - ON_BOUND_TOL))
            or (y == "c0" and amplitude_from_shape_factor(top["y"], top["x"]) >= cap * (1 - ON_BOUND_TOL))
        )
    )
    put("power_limited", (), bool(limited), "1", "fastest waveform sits on the power limit A0 = cap")
    edge = grid_edge(top["x"], top["y"], sub[x].values, sub[y].values, x, y)
    put(
        "fastest_on_grid_edge",
        (),
        np.int8(bool(edge)),
        "1",
        "1 if the fastest waveform sits on an edge of the shape grid (the optimum may lie beyond it)",
    )
    put("fastest_grid_edge", (), np.array(edge, dtype=object), "", "which edge the fastest waveform sits on")

    on_level = [surface.optimal_on_level(lv, U_max, speed, work) for lv in levels]
    waveform(
        "opt",
        ("level",),
        [o["x"] for o in on_level],
        [o["y"] for o in on_level],
        "optimal waveform on the speed level (D17)",
    )
    U_opt = levels * U_max
    W_opt = data[f"opt_{work}"].values
    put("opt_COT_rel", ("level",), (W_opt / U_opt) / COT_max, "1", "COT_opt/COT_max without BMR")
    put("opt_COT_bmr_rel", ("level",), ((W_opt + bmr_value) / U_opt) / COT_max_bmr, "1", "COT_opt/COT_max with the BMR")
    put(
        "opt_reason",
        ("level",),
        np.array([o["reason"] for o in on_level], dtype=object),
        "",
        "why the optimal waveform of a level is missing",
    )
    put(
        "opt_n_minima",
        ("level",),
        np.array([o["n_minima"] for o in on_level], int),
        "1",
        "local minima of the work along the speed level's contour lines",
    )
    put(
        "opt_rival_W_rel",
        ("level",),
        np.array([o["rival"] for o in on_level], float),
        "1",
        "work of the runner-up local minimum on the speed level over that of the optimum",
    )
    for name, key in ((x, "rival_x"), (y, "rival_y")):
        put(
            f"opt_rival_{name}",
            ("level",),
            np.array([o[key] for o in on_level], float),
            _meta(name, {})[0],
            f"runner-up local minimum on the speed level: {_meta(name, {})[1]}",
        )

    low = (
        surface.cheapest(bmr_value, speed, work)
        if np.isfinite(U_max)
        else {"x": math.nan, "y": math.nan, "reason": top["reason"]}
    )
    waveform("min", (), low["x"], low["y"], "most cost-effective waveform with BMR (D18)")
    U_min, W_min = float(data[f"min_{speed}"].values), float(data[f"min_{work}"].values)
    low_edge = grid_edge(low["x"], low["y"], sub[x].values, sub[y].values, x, y)
    put(
        "min_on_grid_edge",
        (),
        np.int8(bool(low_edge)),
        "1",
        "1 if the most cost-effective waveform sits on an edge of the shape grid",
    )
    put(
        "min_grid_edge", (), np.array(low_edge, dtype=object), "", "which edge the most cost-effective waveform sits on"
    )
    put("min_U_rel", (), U_min / U_max, "1", "U_min/U_max")
    put("min_COT_rel", (), ((W_min + bmr_value) / U_min) / COT_max_bmr, "1", "COT_min/COT_max with the BMR")
    put("bmr", (), bmr_value, "1", "basal metabolic rate BMR* per period used for D18")
    put("n_missing", (), int(surface.n_missing.get(speed, 0)), "1", "failed grid points bridged in the spline")
    return xr.Dataset(data)


def grid_edge(x0: float, y0: float, xs: np.ndarray, ys: np.ndarray, x: str, y: str) -> str:
    """ "c0 = 1.6 (max)"-style names of the shape-grid edges the point (x0, y0) sits on ("" if interior or NaN).

    On an edge within ON_BOUND_TOL of the axis span: the optimisers are bounded by the grid, so an optimum
    beyond the grid is returned exactly on its edge.
    """
    if not (np.isfinite(x0) and np.isfinite(y0)):
        return ""
    hits = []
    for name, value, axis in ((x, x0, np.asarray(xs, float)), (y, y0, np.asarray(ys, float))):
        lo, hi = float(np.nanmin(axis)), float(np.nanmax(axis))
        tol = ON_BOUND_TOL * max(hi - lo, 1e-12)
        if value <= lo + tol:
            hits.append(f"{name} = {lo:g} (min)")
        if value >= hi - tol:
            hits.append(f"{name} = {hi:g} (max)")
    return ", ".join(hits)


def track_optimal_branch(out: xr.Dataset, dim: str, *, rival_tol: float = RIVAL_TOL) -> xr.Dataset:
    """Where the optimal waveform of a speed level (D17) jumps between local minima along ``dim``.

    ``out`` is a :func:`shape_optima` result with an extra dim (viscosity for Figs 5.7/5.8).  Between
    neighbouring slices the optimum is on the same branch if it lies nearer (unit-scaled shape box) to the
    previous optimum than to the previous runner-up, and the previous runner-up is not nearer to the previous
    optimum's successor; otherwise the optimum switched to the other local minimum (``opt_switch`` at the
    later slice).  ``opt_unique`` is False where the runner-up costs less than ``rival_tol`` more work.
    Adds ``opt_switch``, ``opt_unique`` (dims ``dim``, level) and the attribute ``rival_tol``.
    """
    x, y = out.attrs["shape_x"], out.attrs["shape_y"]
    order = [dim, "level"]
    ox, oy = out[f"opt_{x}"].transpose(*order).values, out[f"opt_{y}"].transpose(*order).values
    rx, ry = out[f"opt_rival_{x}"].transpose(*order).values, out[f"opt_rival_{y}"].transpose(*order).values
    sx, sy = float(out.attrs["shape_x_span"]), float(out.attrs["shape_y_span"])

    def dist(ax, ay, bx, by):
        return np.hypot((ax - bx) / sx, (ay - by) / sy)

    switch = np.zeros(ox.shape, bool)
    to_prev = dist(ox[1:], oy[1:], ox[:-1], oy[:-1])
    to_prev_rival = dist(ox[1:], oy[1:], rx[:-1], ry[:-1])
    rival_to_prev = dist(rx[1:], ry[1:], ox[:-1], oy[:-1])
    with np.errstate(invalid="ignore"):
        switch[1:] = (to_prev_rival < to_prev) | (rival_to_prev < to_prev)
    rival = out["opt_rival_W_rel"].transpose(*order).values
    unique = ~(np.isfinite(rival) & (rival - 1.0 < rival_tol))
    result = out.copy()
    result["opt_switch"] = xr.Variable(
        order,
        switch,
        attrs={
            "units": "1",
            "long_name": "the optimal waveform jumped to another local minimum of W since the previous slice",
        },
    )
    result["opt_unique"] = xr.Variable(
        order,
        unique,
        attrs={"units": "1", "long_name": f"no other local minimum within {rival_tol:.0%} of the optimal work"},
    )
    result.attrs["rival_tol"] = rival_tol
    return result


def shape_maps(
    ds: xr.Dataset,
    x: str = "lam0",
    y: str = "c0",
    *,
    speed: str = "U",
    work: str = "W",
    bmr_fraction: float = 0.1,
    refine: int = REFINE,
    amplitude_cap: float | None = None,
) -> xr.Dataset:
    """U/Umax, COT/COT_max and (W + BMR)/U / COT_max,BMR on the refined spline grid (Figs 5.2, 5.5).

    Dims ``<x>_fine``, ``<y>_fine`` (plus any extra dims); the normalisations are those of the
    thesis captions (Umax and COT_max from the fastest waveform, BMR = bmr_fraction·W_max, E34).
    Drawn with the optimum markers of :func:`shape_optima`, which lie on these contours.
    """
    feasible, constraint = amplitude_limit(x, y, amplitude_cap)

    def one(sub: xr.Dataset) -> xr.Dataset:
        sub2 = sub[[speed, work]].transpose(x, y)
        surface = ShapeSurface(
            sub2[x].values,
            sub2[y].values,
            {n: sub2[n].values for n in (speed, work)},
            refine=refine,
            feasible=feasible,
            constraint=constraint,
        )
        top = surface.fastest(speed)
        U_max = top["U"]
        W_max = float(surface(work, top["x"], top["y"]))
        bmr = bmr_fraction * W_max
        U, W = surface.fine(speed), surface.fine(work)
        cot = costs.cot(W, U) / costs.cot(W_max, U_max)
        cot_bmr = costs.cot(W, U, bmr) / costs.cot(W_max, U_max, bmr)
        dims = (f"{x}_fine", f"{y}_fine")
        out = xr.Dataset(
            {
                "U_rel": (dims, U / U_max, {"units": "1", "long_name": "U/Umax"}),
                "COT_rel": (dims, cot, {"units": "1", "long_name": "COT/COT_max (BMR = 0)"}),
                "COT_bmr_rel": (
                    dims,
                    cot_bmr,
                    {"units": "1", "long_name": f"COT/COT_max (BMR = {bmr_fraction:g} W_max)"},
                ),
            },
            coords={
                dims[0]: (dims[0], surface.fine_x, {"units": _meta(x, {})[0], "long_name": _meta(x, {})[1]}),
                dims[1]: (dims[1], surface.fine_y, {"units": _meta(y, {})[0], "long_name": _meta(y, {})[1]}),
            },
        )
        return out.assign_coords(_slice_coords(sub, (x, y)))

    return _map_slices(ds[[speed, work]], (x, y), one)


# ---------------------------------------------------------------------------- physical bookkeeping


def normalised_cot(U, W, *, f_rel=1.0, mu_rel=1.0, beta: float = 0.0, U_ref=1.0, W_ref=1.0):
    """Physical COT relative to a reference gait (Eqs. 5.2, 5.8 with the BMR; docs/CHOICES.md D20/D21).

    U, W are the dimensionless U*, W*; f_rel = f/f_ref, mu_rel = µ/µ_ref; β = BMR·T_ref/W_ref.
    Work per period scales as µ f W*, so W/W_ref = mu_rel·f_rel·W*/W*_ref, and the basal cost of
    one period is BMR·T = β W_ref/f_rel; the distance per period is U* L0.  Hence

        COT/COT_ref = [mu_rel f_rel W*/W*_ref + β/f_rel] / [(U*/U*_ref)(1 + β)],

    which is Eq. 5.2 (mu_rel = 1) and Eq. 5.8 (f_rel from the adaptation) for β = 0.
    """
    work = mu_rel * f_rel * (W / W_ref)
    return costs.cot(work, U / U_ref, beta / f_rel) / costs.cot(1.0, 1.0, beta)


def normalised_met(W, *, f_rel=1.0, mu_rel=1.0, beta: float, W_ref=1.0):
    """MET = 1 + power/BMR (Eq. 4.13) with power/BMR = mu_rel f_rel² (W*/W*_ref)/β (D20 bookkeeping)."""
    return costs.met(mu_rel * f_rel**2 * (W / W_ref), beta)


def _interior_extremum(log_f: np.ndarray, values: np.ndarray, kind: str) -> tuple[float, str]:
    """Refined extremum of ``values`` over ``log_f``: cubic spline, bounded search around the sample extremum."""
    ok = np.isfinite(values)
    if ok.sum() < 2:
        return math.nan, "fewer than two finite points on the frequency line"
    lf, v = log_f[ok], values[ok]
    k = int(np.argmax(v) if kind == "max" else np.argmin(v))
    spline = CubicSpline(lf, v) if len(v) >= 4 else None
    sign = -1.0 if kind == "max" else 1.0
    if k in (0, len(v) - 1):
        # a sampled extremum on a line end may still be an interior one between the end and its neighbour:
        # the spline's slope at the end points back into the line there (Fig 6.2's f_max)
        inner = k + 1 if k == 0 else k - 1
        slope = float(spline(lf[k], 1)) if spline is not None else 0.0
        if spline is None or sign * slope * (lf[k] - lf[inner]) <= 0:
            return float(10 ** lf[k]), f"{kind} at the {'lower' if k == 0 else 'upper'} end of the frequency line"
        bounds = (min(lf[k], lf[inner]), max(lf[k], lf[inner]))
    elif spline is None:  # three points: the vertex of the parabola through them
        a, b, _ = np.polyfit(lf[k - 1 : k + 2], v[k - 1 : k + 2], 2)
        return float(10 ** np.clip(-b / (2 * a), lf[k - 1], lf[k + 1])), ""
    else:
        bounds = (lf[k - 1], lf[k + 1])
    res = minimize_scalar(lambda t: sign * float(spline(t)), bounds=bounds, method="bounded", options={"xatol": 1e-8})
    return float(10**res.x), ""


def _log_spline_at(log_f, values, at):
    ok = np.isfinite(values)
    if ok.sum() < 2:
        return math.nan
    lf, v = log_f[ok], values[ok]
    if len(v) >= 4:
        return float(CubicSpline(lf, v, extrapolate=False)(at))
    return float(np.interp(at, lf, v, left=np.nan, right=np.nan))


def frequency_optima(
    U: xr.DataArray,
    W: xr.DataArray,
    f_rel: xr.DataArray,
    betas: Sequence[float],
    *,
    dim: str | None = None,
    mu_rel: xr.DataArray | float = 1.0,
) -> xr.Dataset:
    """f_max, f_min(β) and the normalised COT along a frequency line (D19, D20), vectorised over other dims.

    ``U``, ``W`` (dimensionless U*, W*) and ``f_rel`` = f/f_c share the frequency dim ``dim``; the
    reference gait is f_rel = 1 (interpolated in log f if it is not a sample).  The physical speed
    per body length is U = U* f (Eq. 3.77), so U/U_c = f_rel U*/U*_c.  f_max maximises U, f_min(β)
    minimises COT/COT_c with the BMR β = BMR·T_c/W_c (:func:`normalised_cot`); both are refined by
    a cubic spline in log f.  An extremum at an end of the line is reported there, with a reason.
    """
    dim = dim or f_rel.dims[0]
    betas = np.asarray(betas, float)
    ds = xr.Dataset({"U": U, "W": W, "f_rel": f_rel * xr.ones_like(U)})
    if isinstance(mu_rel, xr.DataArray):
        ds["_mu_rel"] = mu_rel * xr.ones_like(U)

    def one(sub: xr.Dataset) -> xr.Dataset:
        f = sub["f_rel"].values
        order = np.argsort(f)
        f, u, w = f[order], sub["U"].values[order], sub["W"].values[order]
        mu = sub["_mu_rel"].values[order] if "_mu_rel" in sub else np.full_like(f, float(mu_rel))
        lf = np.log10(f)
        U_c, W_c = _log_spline_at(lf, u, 0.0), _log_spline_at(lf, w, 0.0)
        speed = f * u / U_c
        f_max, reason_max = _interior_extremum(lf, speed, "max")
        speed_at_max = _log_spline_at(lf, speed, math.log10(f_max)) if np.isfinite(f_max) else math.nan
        cot = np.stack([normalised_cot(u, w, f_rel=f, mu_rel=mu, beta=b, U_ref=U_c, W_ref=W_c) for b in betas])
        f_min, reasons, speed_at_min, met_at_min = [], [], [], []
        for row in cot:
            fm, why = _interior_extremum(lf, row, "min")
            f_min.append(fm)
            reasons.append(why)
            speed_at_min.append(_log_spline_at(lf, speed, math.log10(fm)) if np.isfinite(fm) else math.nan)
        for b, fm in zip(betas, f_min):
            w_at = _log_spline_at(lf, w, math.log10(fm)) if np.isfinite(fm) else math.nan
            mu_at = _log_spline_at(lf, mu, math.log10(fm)) if np.isfinite(fm) else math.nan
            met_at_min.append(
                float(normalised_met(w_at, f_rel=fm, mu_rel=mu_at, beta=b, W_ref=W_c)) if b > 0 else math.inf
            )
        f_min = np.array(f_min)
        inverse = np.argsort(order)
        return xr.Dataset(
            {
                "U_phys_rel": (
                    dim,
                    speed[inverse],
                    {"units": "1", "long_name": "physical speed U/U_c = (f/f_c)(U*/U*_c)"},
                ),
                "COT_rel": (
                    ("beta", dim),
                    cot[:, inverse],
                    {"units": "1", "long_name": "COT/COT_c (Eq. 5.2 with BMR)"},
                ),
                "f_max": ((), f_max, {"units": "1", "long_name": "f_max/f_c (maximum physical speed, D19)"}),
                "U_max_rel": ((), speed_at_max, {"units": "1", "long_name": "U_max/U_c"}),
                "f_max_reason": ((), np.array(reason_max, dtype=object), {"units": "", "long_name": "note on f_max"}),
                "f_max_on_line_end": (
                    (),
                    np.int8(bool(reason_max)),
                    {
                        "units": "1",
                        "long_name": "1 if f_max sits on an end of the frequency line (the maximum may lie beyond)",
                    },
                ),
                "f_min": ("beta", f_min, {"units": "1", "long_name": "f_min/f_c (minimum COT with BMR, D19)"}),
                "f_min_rel": ("beta", f_min / f_max, {"units": "1", "long_name": "f_min/f_max"}),
                "U_at_f_min": (
                    "beta",
                    np.array(speed_at_min) / speed_at_max,
                    {"units": "1", "long_name": "U/U_max at f_min"},
                ),
                "MET_at_f_min": ("beta", np.array(met_at_min), {"units": "1", "long_name": "MET at f_min (Eq. 4.13)"}),
                "f_min_reason": ("beta", np.array(reasons, dtype=object), {"units": "", "long_name": "note on f_min"}),
                "U_c": ((), U_c, {"units": "L0/period", "long_name": "U*_c at f = f_c"}),
                "W_c": ((), W_c, {"units": "1", "long_name": "W*_c at f = f_c"}),
            }
        ).assign_coords({k: v for k, v in sub.coords.items() if dim not in v.dims and k != dim})

    core = (dim,)
    out = _map_slices(ds, core, one)
    return out.assign_coords({dim: ds[dim], "beta": ("beta", betas, {"units": "1", "long_name": "BMR T_c/W_c"})})
