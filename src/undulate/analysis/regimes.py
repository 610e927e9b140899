"""Dynamical regimes of the (a, b) plane (thesis §4.2, Figs 4.5–4.7) and contour lines stored as data.

Regimes (thesis §4.2, docs/CHOICES.md D15/E21), from the normalised speed U/Umax with
Umax the largest finite U of the plotted grid:

* **I** pass-through: U/Umax ≥ ``upper`` (0.95);
* **II** low-pass: ``lower`` < U/Umax < ``upper``;
* **III** struggle: U/Umax ≤ ``lower`` (0.05);

and sub-regimes from the relative amplitude spread σA/Ā of the emergent curvature (E14):
**a** homogeneous (σA/Ā ≤ ``homogeneity``, 0.15) and **b** heterogeneous (> 0.15).  The
combined classes of Fig 4.6E are Ia, IIa, IIb and III (the struggle regime is not split);
a heterogeneous pass-through point would be class Ib, which the thesis does not show — it
is kept as its own class so that it is counted rather than hidden.

Contour lines as data
---------------------
Every regime boundary is computed ONCE here, with contourpy in the plotting coordinates
(log10 a, log10 b), and stored in the Dataset, so that every figure of every chapter draws
the same lines.  A line named ``<name>`` is stored as

* dimension ``vertex_<name>`` (length = number of vertices over all its pieces; may be 0);
* ``<name>_x``, ``<name>_y`` (float, along ``vertex_<name>``): vertex coordinates in the
  plotting space (attrs ``transform``: ``"log10"`` or ``"linear"``, ``coordinate``: the grid
  coordinate, e.g. ``"a"``);
* ``<name>_segment`` (int, along ``vertex_<name>``): index of the connected piece the vertex
  belongs to (0, 1, …; pieces are stored one after another, each in drawing order);
* attrs on ``<name>_x``: ``field`` (the contoured variable), ``level``, ``long_name``.

The Dataset attribute ``contour_lines`` lists the stored names.  :func:`contour_lines`
computes such variables for any 2-D field (Chapters 5 and 6 reuse it), and
:func:`contour_segments` reads them back as a list of ``(n, 2)`` vertex arrays.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
import xarray as xr

from ..model.results import usable as status_usable

__all__ = [
    "REGIMES",
    "SUBREGIMES",
    "COMBINED_REGIMES",
    "usable",
    "plot_coordinate",
    "classify_speed",
    "classify_homogeneity",
    "combine_regimes",
    "contour_lines",
    "contour_segments",
    "regime_map",
    "pick_regime_points",
    "REGIME_POINT_CLASSES",
]

#: speed regimes: code → label (0 = no valid speed)
#: regime thresholds on U/Umax: I at or above REGIME_UPPER, III at or below REGIME_LOWER (§4.2, D15, E21)
REGIME_UPPER, REGIME_LOWER = 0.95, 0.05
REGIMES = {0: "undefined", 1: "I", 2: "II", 3: "III"}
#: homogeneity sub-regimes: code → letter
SUBREGIMES = {0: "undefined", 1: "a", 2: "b"}
#: combined classes of Fig 4.6E: code → label
COMBINED_REGIMES = {0: "undefined", 1: "Ia", 2: "Ib", 3: "IIa", 4: "IIb", 5: "III"}
_COMBINED_CODE = {label: code for code, label in COMBINED_REGIMES.items()}

#: the four classes of Fig 4.7 and the label each representative point gets
REGIME_POINT_CLASSES = (("Ia", "I"), ("IIa", "IIa"), ("IIb", "IIb"), ("III", "III"))


def usable(ds: xr.Dataset, variable: str) -> xr.DataArray:
    """``ds[variable]`` where the point succeeded (status ok/retried) and the value is finite, NaN elsewhere."""
    values = ds[variable].astype(float)
    ok = np.isfinite(values)
    if "status" in ds:
        ok = ok & status_usable(ds["status"])
    return values.where(ok)


def plot_coordinate(values, log: bool) -> np.ndarray:
    """A grid coordinate in plotting space: log10 for log axes (values must be > 0)."""
    values = np.asarray(values, dtype=float)
    if log:
        if np.any(values <= 0):
            raise ValueError("a log10 plotting coordinate needs positive values")
        return np.log10(values)
    return values


def classify_speed(u_ratio, upper: float = REGIME_UPPER, lower: float = REGIME_LOWER) -> np.ndarray:
    """Regime codes (1 = I, 2 = II, 3 = III, 0 = NaN) of normalised speeds U/Umax (§4.2, E21)."""
    if not 0 < lower < upper <= 1:
        raise ValueError(f"need 0 < lower < upper <= 1, got lower={lower}, upper={upper}")
    u = np.asarray(u_ratio, dtype=float)
    codes = np.full(u.shape, 2, dtype=np.int8)
    codes[u >= upper] = 1
    codes[u <= lower] = 3
    codes[~np.isfinite(u)] = 0
    return codes


def classify_homogeneity(spread, threshold: float = 0.15) -> np.ndarray:
    """Sub-regime codes (1 = a homogeneous σA/Ā ≤ threshold, 2 = b heterogeneous, 0 = NaN)."""
    x = np.asarray(spread, dtype=float)
    codes = np.where(x <= threshold, 1, 2).astype(np.int8)
    codes[~np.isfinite(x)] = 0
    return codes


def combine_regimes(speed_codes, homogeneity_codes) -> np.ndarray:
    """Combined class codes of :data:`COMBINED_REGIMES` (III is not split; 0 where either is undefined)."""
    speed = np.asarray(speed_codes)
    homog = np.asarray(homogeneity_codes)
    out = np.zeros(speed.shape, dtype=np.int8)
    for label, s_code, h_code in (("Ia", 1, 1), ("Ib", 1, 2), ("IIa", 2, 1), ("IIb", 2, 2)):
        out[(speed == s_code) & (homog == h_code)] = _COMBINED_CODE[label]
    out[(speed == 3) & (homog != 0)] = _COMBINED_CODE["III"]
    return out


def _flags(mapping: Mapping[int, str], long_name: str) -> dict:
    codes = sorted(mapping)
    return {
        "flag_values": np.array(codes, dtype=np.int8),
        "flag_meanings": " ".join(mapping[c] for c in codes),
        "long_name": long_name,
        "units": "1",
    }


def contour_lines(
    field: xr.DataArray,
    level: float,
    name: str,
    *,
    x: str = "a",
    y: str = "b",
    log_x: bool = True,
    log_y: bool = True,
    long_name: str = "",
) -> dict[str, xr.DataArray]:
    """The iso-line ``field == level`` as the stored-vertex variables of the module docstring.

    ``field`` has dims ``(x, y)`` in either order; NaN cells are masked (no line crosses
    them).  The line is computed by contourpy (linear interpolation along cell edges) on
    the grid in plotting coordinates (log10 of ``x``/``y`` where ``log_x``/``log_y``).
    Returns ``{f"{name}_x", f"{name}_y", f"{name}_segment"}`` DataArrays along ``vertex_<name>``.
    """
    import contourpy

    grid = field.transpose(y, x)
    xs = plot_coordinate(grid[x].values, log_x)
    ys = plot_coordinate(grid[y].values, log_y)
    z = np.ma.masked_invalid(np.asarray(grid.values, dtype=float))
    pieces: Sequence[np.ndarray] = []
    if z.count() >= 4 and np.ma.min(z) <= level <= np.ma.max(z):
        generator = contourpy.contour_generator(xs, ys, z, line_type=contourpy.LineType.Separate)
        pieces = [np.asarray(p, dtype=float) for p in generator.lines(level) if len(p) >= 2]
    vertices = np.concatenate(pieces) if pieces else np.zeros((0, 2))
    segment = (
        np.concatenate([np.full(len(p), i, dtype=np.int32) for i, p in enumerate(pieces)])
        if pieces
        else np.zeros(0, dtype=np.int32)
    )
    dim = f"vertex_{name}"
    space = {True: "log10", False: "linear"}
    common = {"field": field.name or "", "level": float(level), "units": "1"}
    return {
        f"{name}_x": xr.DataArray(
            vertices[:, 0],
            dims=dim,
            attrs={
                **common,
                "coordinate": x,
                "transform": space[log_x],
                "long_name": f"{long_name or name}: {space[log_x]} {x} of the vertices",
            },
        ),
        f"{name}_y": xr.DataArray(
            vertices[:, 1],
            dims=dim,
            attrs={
                **common,
                "coordinate": y,
                "transform": space[log_y],
                "long_name": f"{long_name or name}: {space[log_y]} {y} of the vertices",
            },
        ),
        f"{name}_segment": xr.DataArray(
            segment,
            dims=dim,
            attrs={"units": "1", "long_name": f"{long_name or name}: index of the connected piece of each vertex"},
        ),
    }


def contour_segments(ds: xr.Dataset, name: str) -> list[np.ndarray]:
    """The stored line ``name`` as a list of ``(n, 2)`` arrays in plotting coordinates (may be empty)."""
    if f"{name}_x" not in ds:
        raise KeyError(f"no stored contour line {name!r}; stored: {ds.attrs.get('contour_lines', '')}")
    xv = np.asarray(ds[f"{name}_x"].values, dtype=float)
    yv = np.asarray(ds[f"{name}_y"].values, dtype=float)
    seg = np.asarray(ds[f"{name}_segment"].values)
    return [np.column_stack([xv[seg == i], yv[seg == i]]) for i in np.unique(seg)]


def distance_to_contour(ds: xr.Dataset, name: str, x: float, y: float) -> float:
    """Shortest distance from (x, y) to the contour pieces of ``ds[name]`` in the map's own axes; NaN without one."""
    pieces = contour_segments(ds, name)
    if not pieces:
        return math.nan
    vertices = np.concatenate(pieces)
    return float(np.min(np.hypot(vertices[:, 0] - x, vertices[:, 1] - y)))


def _add_subregimes(out: xr.Dataset, U: xr.DataArray, kin: xr.Dataset, homogeneity: float, x: str, y: str) -> tuple:
    """σA/Ā, the homogeneity (a/b) and the combined regime of Fig 4.6E; returns the homogeneous line to store."""
    A_mean = usable(kin, "A_mean").transpose(x, y)
    A_std = usable(kin, "A_std").transpose(x, y)
    spread = (A_std / A_mean).where(np.isfinite(U))
    out["sigma_A_rel"] = spread.assign_attrs(units="1", long_name="relative amplitude spread σA/Ā (E14)")
    homog = classify_homogeneity(spread.values, homogeneity)
    out["homogeneity"] = ((x, y), homog, _flags(SUBREGIMES, "a homogeneous (σA/Ā ≤ threshold), b heterogeneous"))
    out["regime_combined"] = (
        (x, y),
        combine_regimes(out["regime"].values, homog),
        _flags(COMBINED_REGIMES, "combined regime of Fig 4.6E"),
    )
    return ("sigma_A_rel", homogeneity, f"σA/Ā = {homogeneity:g} (homogeneous | heterogeneous)")


def regime_map(
    sweep: xr.Dataset,
    kin: xr.Dataset | None = None,
    *,
    upper: float = REGIME_UPPER,
    lower: float = REGIME_LOWER,
    homogeneity: float = 0.15,
    x: str = "a",
    y: str = "b",
    log_x: bool = True,
    log_y: bool = True,
) -> xr.Dataset:
    """Regimes I/II/III (and Ia/IIa/IIb/III with ``kin``) over a 2-D sweep, with their boundary lines.

    ``sweep`` is a sweep aggregate with dims ``x``, ``y`` and variables ``U``, ``status``;
    ``kin`` its kinematics aggregate (``A_mean``, ``A_std``) or ``None`` (then no
    sub-regimes and no homogeneity line).  Failed points (status not ok/retried, or
    non-finite U) are regime 0 and counted in attr ``n_failed``.

    Returns dims ``(x, y)`` with ``U``, ``U_rel`` = U/Umax, ``regime`` (codes of
    :data:`REGIMES`), and with ``kin``: ``sigma_A_rel`` = σA/Ā, ``homogeneity`` (codes of
    :data:`SUBREGIMES`), ``regime_combined`` (codes of :data:`COMBINED_REGIMES`); plus the
    stored lines ``U_upper`` (U/Umax = upper), ``U_lower`` (U/Umax = lower) and
    ``homogeneous`` (σA/Ā = homogeneity), see the module docstring.
    """
    U = usable(sweep, "U").transpose(x, y)
    if not np.isfinite(U.values).any():
        raise ValueError("the sweep has no valid speed U (every point failed)")
    i_max = np.nanargmax(U.values)
    ix, iy = np.unravel_index(i_max, U.shape)
    U_max = float(U.values[ix, iy])
    u_rel = U / U_max
    coords = {x: U[x], y: U[y]}
    out = xr.Dataset(coords=coords)
    out["U"] = U.assign_attrs(units="1", long_name="swimming speed U* (valid points)")
    out["U_rel"] = u_rel.assign_attrs(units="1", long_name="normalised swimming speed U/Umax")
    out["regime"] = (
        (x, y),
        classify_speed(u_rel.values, upper, lower),
        _flags(REGIMES, "speed regime: I pass-through, II low-pass, III struggle (§4.2)"),
    )
    lines = {
        "U_upper": ("U_rel", upper, f"U/Umax = {upper:g} (regime I | II)"),
        "U_lower": ("U_rel", lower, f"U/Umax = {lower:g} (regime II | III)"),
    }
    if kin is not None:
        lines["homogeneous"] = _add_subregimes(out, U, kin, homogeneity, x, y)
    for name, (variable, level, long_name) in lines.items():
        out = out.assign(
            contour_lines(out[variable], level, name, x=x, y=y, log_x=log_x, log_y=log_y, long_name=long_name)
        )
    n_failed = int((~np.isfinite(U.values)).sum())
    out.attrs.update(
        upper=float(upper),
        lower=float(lower),
        homogeneity_threshold=float(homogeneity),
        U_max=U_max,
        U_max_at_x=float(U[x].values[ix]),
        U_max_at_y=float(U[y].values[iy]),
        x=x,
        y=y,
        x_transform="log10" if log_x else "linear",
        y_transform="log10" if log_y else "linear",
        contour_lines=" ".join(lines),
        n_points=int(U.size),
        n_failed=n_failed,
        has_subregimes=int(kin is not None),
        regime_definition="I: U/Umax >= upper; II: lower < U/Umax < upper; III: U/Umax <= lower (docs/CHOICES.md E21)",
    )
    return out


def _edge_distance(px: np.ndarray, py: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Distance to the outside of the grid: half a cell beyond its outermost points."""
    hx = 0.5 * (np.min(np.diff(xs)) if len(xs) > 1 else 1.0)
    hy = 0.5 * (np.min(np.diff(ys)) if len(ys) > 1 else 1.0)
    return np.minimum.reduce([px - xs.min() + hx, xs.max() - px + hx, py - ys.min() + hy, ys.max() - py + hy])


def pick_regime_points(
    regime_ds: xr.Dataset, classes: Sequence[tuple[str, str]] = REGIME_POINT_CLASSES, edge_is_boundary: bool = True
) -> xr.Dataset:
    """One grid point deep inside each combined class (Fig 4.7), deterministic.

    For every grid point of a class the distance (in plotting coordinates, i.e. decades of
    a and b) to the nearest grid point of any other class — failed points included — and,
    with ``edge_is_boundary``, to the outside of the grid is computed; the point with the
    largest distance is chosen, ties going to the first in (x, y) grid order.  A class
    absent from the grid is skipped and listed in attr ``missing_classes``.

    Returns a Dataset over dim ``point`` with data variables ``a``, ``b`` (the grid
    coordinates, named after the regime map's ``x``/``y``) and ``label`` — the shape of a
    :class:`~undulate.pipeline.catalogue.DependentSweep` source.  The class, its distance
    and the selection rule are attributes (data variables would be read as parameters).
    """
    if "regime_combined" not in regime_ds:
        raise ValueError("the regime map has no sub-regimes (it was computed without kinematics)")
    x, y = regime_ds.attrs.get("x", "a"), regime_ds.attrs.get("y", "b")
    codes = regime_ds["regime_combined"].transpose(x, y).values
    xs = plot_coordinate(regime_ds[x].values, regime_ds.attrs.get("x_transform", "log10") == "log10")
    ys = plot_coordinate(regime_ds[y].values, regime_ds.attrs.get("y_transform", "log10") == "log10")
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    px_all, py_all, c_all = gx.ravel(), gy.ravel(), codes.ravel()
    chosen_x, chosen_y, labels, classes_found, distances, missing = [], [], [], [], [], []
    for class_label, point_label in classes:
        code = _COMBINED_CODE[class_label]
        inside = np.flatnonzero(c_all == code)
        if len(inside) == 0:
            missing.append(class_label)
            continue
        outside = np.flatnonzero(c_all != code)
        px, py = px_all[inside], py_all[inside]
        if len(outside):
            d = np.hypot(px[:, None] - px_all[outside][None, :], py[:, None] - py_all[outside][None, :]).min(axis=1)
        else:
            d = np.full(len(inside), np.inf)
        if edge_is_boundary:
            d = np.minimum(d, _edge_distance(px, py, xs, ys))
        best = inside[int(np.argmax(d))]
        i, j = np.unravel_index(best, codes.shape)
        chosen_x.append(float(regime_ds[x].values[i]))
        chosen_y.append(float(regime_ds[y].values[j]))
        labels.append(point_label)
        classes_found.append(class_label)
        distances.append(float(d.max()))
    n = len(labels)
    out = xr.Dataset(
        {
            x: ("point", np.array(chosen_x, dtype=float), {"units": "1", "long_name": f"{x} of the regime point"}),
            y: ("point", np.array(chosen_y, dtype=float), {"units": "1", "long_name": f"{y} of the regime point"}),
            "label": ("point", np.array(labels, dtype=object), {"units": "1", "long_name": "regime of the point"}),
        },
        coords={"point": np.arange(n)},
    )
    out.attrs.update(
        classes=" ".join(classes_found),
        missing_classes=" ".join(missing),
        distance_decades=np.array(distances, dtype=float),
        selection=(
            "grid point of the class farthest (in decades of the plotting coordinates) from every other "
            "class" + (" and from the grid edge" if edge_is_boundary else "") + "; ties: first in grid order"
        ),
    )
    return out
