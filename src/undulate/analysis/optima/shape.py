"""Shape optima over labelled Datasets: fastest (D16), optimal per speed level (D17), most
cost-effective (D18) waveforms, the optimal branch followed across a dim and the shape maps.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
import xarray as xr

from .. import costs
from .slices import map_slices, slice_coords
from .surface import (
    ON_BOUND_TOL,
    REFINE,
    ShapeSurface,
    amplitude_from_shape_factor,
    amplitude_limit,
    shape_factor_from_amplitude,
)

__all__ = [
    "SPEED_LEVELS",
    "OPTIMAL_F_LIMIT",
    "RIVAL_TOL",
    "shape_optima",
    "grid_edge",
    "track_optimal_branch",
    "shape_maps",
]


#: speed levels U/Umax of the optimal waveforms (§5.2.2; the author's contour levels)
SPEED_LEVELS = (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)


#: the optimal waveforms are those of a swimmer not power-limited, f/f_c below this (§5.2.2, Fig 5.3D–F)
OPTIMAL_F_LIMIT = 4.0


#: the optimum of a speed level is not unique when another local minimum costs less than this much more work
RIVAL_TOL = 0.02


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
        ).assign_coords(slice_coords(sub, (x, y)))

    out = map_slices(ds[names], (x, y), one)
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


class _SliceVariables:
    """The variables of one slice's optima being built: ``put`` one, or a whole ``waveform`` at once."""

    def __init__(self, surface: ShapeSurface, x: str, y: str, names: Sequence[str], other, other_fn, attrs):
        self.surface, self.x, self.y, self.names = surface, x, y, names
        self.other, self.other_fn, self.attrs = other, other_fn, attrs
        self.data: dict[str, xr.Variable] = {}

    def put(self, name, dims, value, units, long_name) -> None:
        self.data[name] = xr.Variable(dims, value, attrs={"units": units, "long_name": long_name})

    def waveform(self, prefix, dims, xs, ys, what) -> None:
        """The shape (x, y, the other amplitude) of a waveform and every surface variable at it."""
        xs, ys = np.asarray(xs, float), np.asarray(ys, float)
        for name, values in ((self.x, xs), (self.y, ys)):
            self.put(f"{prefix}_{name}", dims, values, _meta(name, {})[0], f"{what}: {_meta(name, {})[1]}")
        if self.other is not None:
            vals = np.array(
                [self.other_fn(a, b) if np.isfinite(a) else math.nan for a, b in zip(xs.ravel(), ys.ravel())]
            )
            self.put(
                f"{prefix}_{self.other}",
                dims,
                vals.reshape(xs.shape),
                _meta(self.other, {})[0],
                f"{what}: {_meta(self.other, {})[1]}",
            )
        ok = np.isfinite(xs)
        for name in self.names:
            vals = np.full(xs.shape, np.nan)
            vals[ok] = self.surface(name, xs[ok], ys[ok])
            units, long_name = _meta(name, self.attrs)
            self.put(f"{prefix}_{name}", dims, vals, units, f"{what}: {long_name}")


def _put_fastest(v: _SliceVariables, sub: xr.Dataset, top: Mapping, COT_max: float, cap) -> None:
    """D16 into the slice: the fastest waveform, whether it sits on the power limit or on a grid edge."""
    x, y = v.x, v.y
    v.waveform("fastest", (), top["x"], top["y"], "fastest preferred waveform (D16)")
    v.put("fastest_COT", (), COT_max, "1", "COT* = W*/U* of the fastest waveform")
    v.put("fastest_reason", (), np.array(top["reason"], dtype=object), "", "why the fastest waveform is missing")
    limited = (
        cap is not None
        and np.isfinite(top["y"])
        and (
            (y == "A0" and top["y"] >= cap * (1 - ON_BOUND_TOL))
            or (y == "c0" and amplitude_from_shape_factor(top["y"], top["x"]) >= cap * (1 - ON_BOUND_TOL))
        )
    )
    v.put("power_limited", (), bool(limited), "1", "fastest waveform sits on the power limit A0 = cap")
    edge = grid_edge(top["x"], top["y"], sub[x].values, sub[y].values, x, y)
    v.put(
        "fastest_on_grid_edge",
        (),
        np.int8(bool(edge)),
        "1",
        "1 if the fastest waveform sits on an edge of the shape grid (the optimum may lie beyond it)",
    )
    v.put("fastest_grid_edge", (), np.array(edge, dtype=object), "", "which edge the fastest waveform sits on")


def _put_optimal_on_levels(
    v: _SliceVariables, levels: np.ndarray, U_max: float, work: str, speed: str, cot_max: tuple[float, float], bmr
) -> None:
    """D17 into the slice: the optimal waveform of each speed level, its relative COT and its runner-up."""
    COT_max, COT_max_bmr = cot_max
    on_level = [v.surface.optimal_on_level(lv, U_max, speed, work) for lv in levels]
    v.waveform(
        "opt",
        ("level",),
        [o["x"] for o in on_level],
        [o["y"] for o in on_level],
        "optimal waveform on the speed level (D17)",
    )
    U_opt = levels * U_max
    W_opt = v.data[f"opt_{work}"].values
    v.put("opt_COT_rel", ("level",), (W_opt / U_opt) / COT_max, "1", "COT_opt/COT_max without BMR")
    v.put("opt_COT_bmr_rel", ("level",), ((W_opt + bmr) / U_opt) / COT_max_bmr, "1", "COT_opt/COT_max with the BMR")
    v.put(
        "opt_reason",
        ("level",),
        np.array([o["reason"] for o in on_level], dtype=object),
        "",
        "why the optimal waveform of a level is missing",
    )
    v.put(
        "opt_n_minima",
        ("level",),
        np.array([o["n_minima"] for o in on_level], int),
        "1",
        "local minima of the work along the speed level's contour lines",
    )
    v.put(
        "opt_rival_W_rel",
        ("level",),
        np.array([o["rival"] for o in on_level], float),
        "1",
        "work of the runner-up local minimum on the speed level over that of the optimum",
    )
    for name, key in ((v.x, "rival_x"), (v.y, "rival_y")):
        v.put(
            f"opt_rival_{name}",
            ("level",),
            np.array([o[key] for o in on_level], float),
            _meta(name, {})[0],
            f"runner-up local minimum on the speed level: {_meta(name, {})[1]}",
        )


def _put_cheapest(
    v: _SliceVariables, sub: xr.Dataset, top: Mapping, speed: str, work: str, COT_max_bmr: float, bmr
) -> None:
    """D18 into the slice: the most cost-effective waveform with the BMR, relative to the fastest."""
    x, y, U_max = v.x, v.y, top["U"]
    low = (
        v.surface.cheapest(bmr, speed, work)
        if np.isfinite(U_max)
        else {"x": math.nan, "y": math.nan, "reason": top["reason"]}
    )
    v.waveform("min", (), low["x"], low["y"], "most cost-effective waveform with BMR (D18)")
    U_min, W_min = float(v.data[f"min_{speed}"].values), float(v.data[f"min_{work}"].values)
    low_edge = grid_edge(low["x"], low["y"], sub[x].values, sub[y].values, x, y)
    v.put(
        "min_on_grid_edge",
        (),
        np.int8(bool(low_edge)),
        "1",
        "1 if the most cost-effective waveform sits on an edge of the shape grid",
    )
    v.put(
        "min_grid_edge", (), np.array(low_edge, dtype=object), "", "which edge the most cost-effective waveform sits on"
    )
    v.put("min_U_rel", (), U_min / U_max, "1", "U_min/U_max")
    v.put("min_COT_rel", (), ((W_min + bmr) / U_min) / COT_max_bmr, "1", "COT_min/COT_max with the BMR")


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
    """D16–D18 of one 2-D shape slice, relative to its fastest waveform (COT_max with and without the BMR)."""
    v = _SliceVariables(surface, x, y, (speed, work, *carry), other, other_fn, attrs)
    top = surface.fastest(speed)
    U_max = top["U"]
    W_max = float(surface(work, top["x"], top["y"])) if np.isfinite(U_max) else math.nan
    COT_max = W_max / U_max if U_max > 0 else math.nan
    bmr_value = float(bmr) if bmr is not None else (bmr_fraction * W_max if bmr_fraction is not None else 0.0)
    COT_max_bmr = (W_max + bmr_value) / U_max if U_max > 0 else math.nan
    _put_fastest(v, sub, top, COT_max, cap)
    _put_optimal_on_levels(v, levels, U_max, work, speed, (COT_max, COT_max_bmr), bmr_value)
    _put_cheapest(v, sub, top, speed, work, COT_max_bmr, bmr_value)
    v.put("bmr", (), bmr_value, "1", "basal metabolic rate BMR* per period used for D18")
    v.put("n_missing", (), int(surface.n_missing.get(speed, 0)), "1", "failed grid points bridged in the spline")
    return xr.Dataset(v.data)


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
        return out.assign_coords(slice_coords(sub, (x, y)))

    return map_slices(ds[[speed, work]], (x, y), one)
