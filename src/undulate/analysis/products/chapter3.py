"""Chapter 3 analysis products: the showcase run (Figs 3.5–3.7, Video 3.1) and the convergence and
runtime study (Figs 3.8–3.10).

Two sweep-level products, registered in ``undulate.pipeline.catalogue.chapter3``:

* :func:`showcase_energy` (``results/analysis/showcase_energy.nc``) — from the single-run
  ``showcase`` aggregate: centroid kinematics (Eqs. 3.44–3.47), strain and curvature maxima, the
  power balance Ẇ + Ḋ − V̇ and the energy balance W + D − ΔV over the last period (Eq. 3.98).
* :func:`convergence` (``results/analysis/convergence.nc``) — from the ``convergence`` aggregate:
  relative errors against the reference run (Eq. 3.99), power-law slopes in Δt per BDF order
  and in N, saturation levels, error-bound checks and the solver's runtime exponents.

Headline variables (what the Chapter 3 rows of the headline table read)
========================================================================
``showcase_energy`` (scalars):
  ``U`` mean speed U* over the last period (L0 f); ``power_residual_max`` max |Ẇ + Ḋ − V̇| / avg Ẇ
  over the last period; ``energy_residual_max`` max |W + D − ΔV| / W(T) over the last period;
  ``V_change`` ΔV over the last period and ``V_change_relative`` = ΔV / W.
``convergence`` (dims ``iterate`` = [1, 0] (Picard iteration on / off), ``quantity`` = [R, U, W],
``k`` = the BDF orders of the study):
  ``time_slope(k, quantity, iterate)`` slope of log ε against log Δt on the N = N_max line;
  ``mean_time_slope(k, iterate)`` its mean over R, U, W (thesis 1.00 for k = 1, 2.06 for k = 2 in the
  text, 2.08 in the caption: docs/CHOICES.md E37);
  ``space_slope(quantity, iterate)`` slope of log ε against log(1/N) on the Δt = Δt_min line, pooled
  over k ≥ ``space_fit_min_k``; ``mean_space_slope(iterate)`` its mean (thesis 2.18);
  ``saturation(quantity, iterate)`` mean error on the plateaus of the Δt lines (thesis 2.81e-4,
  1.71e-5, 5.32e-8 for R, U, W; NaN where no line saturates);
  ``runtime_ratio_median`` median runtime iterate / no iterate at matched (Δt, N, k) (thesis: skipping
  the iteration is at least 10 % faster), ``runtime_exponent(iterate)`` γ of T_run ∝ Δt^γ.
A failed reference run leaves the errors and fits of that iterate value NaN (``reference_point`` = −1,
the reason in the notes); the runtime variables are computed regardless.

Options (``config["analysis"][id]``)
====================================
``showcase_energy``: ``period`` (1.0, the undulation period in units of T; the analysis window is
the last period of the run).
``convergence``: ``bounds`` ({R: 1e-2, U: 1e-3, W: 1e-3}, the error bounds of §3.5.2),
``min_slope`` (0.5, local slope below which a refinement step counts as saturated),
``space_fit_min_k`` (2, smallest BDF order pooled into the space fit), ``T_sim`` (5.0, simulated
periods when the aggregate carries neither a ``T`` variable nor attribute).

Input contracts
===============
``showcase``: ONE single-run dataset as written by ``SimulationResult.to_dataset()``: dims ``t``
(unit T, t = 0 included) and ``s`` (N nodes on [0, 1], unit L0); fields (t, s) ``r2``, ``r3``,
``kappa``, ``kappa0``, ``sigma2``, ``sigma3`` and optionally ``u2``, ``u3`` (else recomputed
from r); time series (t) ``W_dot``, ``D_I_dot``, ``D_F_dot``, ``V_dot`` and optionally ``V``;
optionally the solver's step-resolution energies ``W_last``, ``D_I_last``, ``D_F_last``,
``V_change_last`` over ``t_last``; optional scalars ``U``, ``U_pca``, ``W``, … and attr ``status``.
Time samples with a non-finite centreline are dropped (and counted), as are samples with
non-finite powers for the balances.

``convergence``: ONE aggregate with a single dim ``point`` and, along it, ``dt``, ``N``, ``k``,
``iterate`` (0/1 or bool; absent = one kind), ``is_reference`` (absent = the finest run is the
reference), ``U``, ``W``, ``R_final2``, ``R_final3``, ``wall_time_s``, ``status`` (strings or
integer codes, see :func:`undulate.analysis.convergence.failed_mask`) and optionally ``T``.  A
point is failed if its status is not ok/retried, a required number is non-finite or it ran at
another Δt/N than requested; failed points get NaN errors and are counted.
"""

from __future__ import annotations

import json
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ..convergence import (
    DEFAULT_BOUNDS,
    QUANTITIES,
    convergence_study,
    failed_mask,
    point_column,
    runtime_study,
    status_labels,
)
from ..labels import var_attrs
from ..showcase import COMPONENTS, centroid_kinematics, clean_showcase, energy_balance, field_maxima

__all__ = ["showcase_energy", "convergence"]


def showcase_energy(inputs: Mapping[str, Any], options: dict) -> xr.Dataset:
    """Analysis ``showcase_energy``: everything Figs 3.5–3.7 and Video 3.1 show of the showcase run.

    Merges :func:`centroid_kinematics`, :func:`field_maxima` and :func:`energy_balance` of the
    cleaned run.  Attrs ``sample_notes`` and ``power_notes`` are JSON lists of what was dropped.
    """
    period = float(options.get("period", 1.0))
    ds, n_drop, notes = clean_showcase(inputs["showcase"])
    energy, power_notes = energy_balance(ds, period)
    out = xr.merge([centroid_kinematics(ds, period), field_maxima(ds), energy], combine_attrs="override")
    out["n_dropped_samples"] = ((), n_drop, var_attrs("time samples with a non-finite centreline, dropped"))
    out.attrs = {
        "delta_V_source": energy.attrs["delta_V_source"],
        "sample_notes": json.dumps(notes),
        "power_notes": json.dumps(notes + power_notes),
    }
    return out


#: units and long names of the variables of :func:`convergence`, with their dims
_CONVERGENCE_VARS = {
    "error": (
        ("iterate", "quantity", "point"),
        "1",
        "relative error against the reference of the point's iterate value (Eq. 3.99; NaN: failed)",
    ),
    "on_time_line": (("iterate", "point"), "1", "1 if the point is on the time line N = N_max"),
    "on_space_line": (("iterate", "point"), "1", "1 if the point is on the space line dt = dt_min"),
    "k_present": (("iterate", "k"), "1", "1 if BDF order k has non-reference points"),
    "n_points": (("iterate",), "1", "points with this iterate value"),
    "n_failed": (("iterate",), "1", "failed points with this iterate value"),
    "reference_point": (("iterate",), "1", "index along point of the reference run"),
    "reference_iterate": (("iterate",), "1", "iterate flag of the reference run (-1: dataset has none)"),
    "reference_dt": (("iterate",), "T", "time step of the reference run"),
    "reference_N": (("iterate",), "1", "number of nodes of the reference run"),
    "reference_k": (("iterate",), "1", "BDF order of the reference run"),
    "reference_U": (("iterate",), "L0 T-1", "mean speed U of the reference run"),
    "reference_W": (("iterate",), "1", "work W of the reference run"),
    "reference_R_final": (("iterate", "component"), "L0", "final centroid of the reference run"),
    "N_max": (("iterate",), "1", "N of the time line (finest N with at least two dt)"),
    "dt_min": (("iterate",), "T", "dt of the space line (finest dt with at least two N)"),
    "n_resolution_changed": (("iterate",), "1", "points run at another dt/N than requested (dropped)"),
    "time_slope": (("iterate", "k", "quantity"), "1", "slope of log error vs log dt on the time line"),
    "time_fit_prefactor": (("iterate", "k", "quantity"), "1", "prefactor C of error = C dt^slope"),
    "time_fit_n_points": (("iterate", "k", "quantity"), "1", "points in the time power-law fit"),
    "time_fit_h_min": (("iterate", "k", "quantity"), "T", "smallest dt in the time fit"),
    "time_fit_h_max": (("iterate", "k", "quantity"), "T", "largest dt in the time fit"),
    "time_fit_r2": (("iterate", "k", "quantity"), "1", "coefficient of determination of the time fit"),
    "mean_time_slope": (("iterate", "k"), "1", "mean over R, U, W of the time slopes of BDF order k"),
    "space_slope": (
        ("iterate", "quantity"),
        "1",
        "slope of log error vs log(1/N) on the space line, pooled over k >= space_fit_min_k",
    ),
    "space_fit_prefactor": (("iterate", "quantity"), "1", "prefactor C of error = C (1/N)^slope"),
    "space_fit_n_points": (("iterate", "quantity"), "1", "points in the pooled space fit"),
    "space_fit_k_min": (("iterate", "quantity"), "1", "smallest BDF order k with points in the pooled space fit"),
    "space_fit_h_min": (("iterate", "quantity"), "1", "smallest 1/N in the space fit"),
    "space_fit_h_max": (("iterate", "quantity"), "1", "largest 1/N in the space fit"),
    "space_fit_r2": (("iterate", "quantity"), "1", "coefficient of determination of the space fit"),
    "mean_space_slope": (("iterate",), "1", "mean over R, U, W of the space slopes"),
    "saturation": (("iterate", "quantity"), "1", "saturation level: mean error on the plateaus of the time lines"),
    "saturation_n_points": (("iterate", "quantity"), "1", "plateau points averaged into the saturation level"),
    "bound_met_time_line": (
        ("iterate", "k", "quantity"),
        "1",
        "1 if every finite error of the time line of k is within the bound, 0 if not",
    ),
    "bound_met_space_line": (
        ("iterate", "N_grid"),
        "1",
        "1 if every error at this N on the space line (k >= 2) is within its bound",
    ),
    "n_failed_time_line": (("iterate",), "1", "failed points on the time line"),
    "n_failed_space_line": (("iterate",), "1", "failed points on the space line"),
}


def _status_counts(ds: xr.Dataset, iterate: np.ndarray) -> tuple[list[str], dict[str, tuple]]:
    """The sweep's status labels and the points per status, per iterate value and over the whole sweep."""
    data: dict[str, tuple] = {}
    statuses = status_labels(ds) if "status" in ds.variables else np.array([], dtype=str)
    labels = sorted(set(statuses.tolist()))
    if "iterate" in ds.variables:
        subsets = [iterate == flag for flag in (True, False)]
    else:
        subsets = [np.ones(ds.sizes["point"], bool)] * 2
    data["status_count"] = (
        ("iterate", "status"),
        np.array([[int((statuses[sub] == lab).sum()) for lab in labels] for sub in subsets], dtype=int).reshape(
            2, len(labels)
        ),
        {"units": "1", "long_name": "points per status with this iterate value"},
    )
    data["status_count_all"] = (
        "status",
        np.array([int((statuses == lab).sum()) for lab in labels], dtype=int),
        {"units": "1", "long_name": "points per status over the whole sweep"},
    )
    return labels, data


def _runtime_variables(runtime: Mapping[str, Any]) -> dict[str, tuple]:
    """The variables of :func:`runtime_study` with their dims, units and long names (Fig 3.9)."""
    data: dict[str, tuple] = {}
    runtime_meta = {
        "runtime_failed": ("point", "1", "1 if the point has no usable runtime"),
        "wall_time": ("point", "s", f"runtime T_run of the run ({runtime['clock']} seconds)"),
        "T_sim": ("point", "T", "simulated time T_sim"),
        "time_per_step": ("point", "s", "runtime per time step T_run dt / T_sim"),
        "runtime_exponent": ("iterate", "1", "runtime exponent gamma of T_run ∝ dt^gamma (pooled over N, k)"),
        "median_time_per_step": ("iterate", "s", "median runtime per step"),
        "runtime_ratio_median": ((), "1", "median runtime ratio iterate / no iterate at matched (dt, N, k)"),
        "total_wall_time": ((), "s", f"total runtime of the successful runs ({runtime['clock']} seconds)"),
        "runtime_n_failed": ((), "1", "points without a usable runtime"),
    }
    for name, (dims, units, ln) in runtime_meta.items():
        data[name] = (dims, runtime[name], {"units": units, "long_name": ln})

    return data


def _convergence_coords(ds: xr.Dataset, labels: list[str], iterate: np.ndarray) -> dict[str, tuple]:
    """The coordinates of the product: iterate, quantity, BDF order, the N grid, components, statuses, points."""
    all_k = sorted(set(point_column(ds, "k").astype(int).tolist()))
    return {
        "iterate": (
            "iterate",
            [1, 0],
            {"units": "1", "long_name": "Picard iteration (1: on, Fig 3.8; 0: off, Fig 3.10)"},
        ),
        "quantity": ("quantity", list(QUANTITIES), {"units": "", "long_name": "compared quantity (R, U, W)"}),
        "k": ("k", all_k, {"units": "1", "long_name": "BDF order"}),
        "N_grid": (
            "N_grid",
            sorted(set(point_column(ds, "N").astype(float).tolist())),
            {"units": "1", "long_name": "number of nodes N"},
        ),
        "component": ("component", list(COMPONENTS), {"units": "", "long_name": "lab-frame component"}),
        "status": ("status", labels, {"units": "", "long_name": "status label of the sweep"}),
        "dt": ("point", point_column(ds, "dt").astype(float), {"units": "T", "long_name": "time step"}),
        "N": ("point", point_column(ds, "N").astype(int), {"units": "1", "long_name": "number of nodes"}),
        "k_point": ("point", point_column(ds, "k").astype(int), {"units": "1", "long_name": "BDF order of the run"}),
        "point_iterate": (
            "point",
            iterate.astype(np.int8),
            {"units": "1", "long_name": "Picard iteration of the run (1: on; all 1 without the flag)"},
        ),
        "failed": (
            "point",
            failed_mask(ds).astype(np.int8),
            {"units": "1", "long_name": "1 if the point has no usable result for the errors"},
        ),
    }


def convergence(inputs: Mapping[str, Any], options: dict) -> xr.Dataset:
    """Analysis ``convergence``: Figs 3.8 (iterate = 1), 3.10 (iterate = 0) and 3.9 (runtime).

    Dims: ``point`` (the sweep's points, coordinates ``dt``, ``N``, ``k``, ``point_iterate``,
    ``is_reference``), ``iterate`` = [1, 0], ``quantity`` = [R, U, W], ``k`` (BDF orders),
    ``N_grid`` (the N values), ``component`` = [e2, e3], ``status`` (status labels of the sweep).
    The variables of one iterate value are those of :func:`convergence_study`, the runtime ones
    those of :func:`runtime_study`; attr ``notes_iterate_<1|0>`` is a JSON list of notes.
    """
    ds = inputs["convergence"]
    if "point" not in ds.dims:
        raise ValueError("convergence dataset must have a 'point' dimension")
    bounds = {**DEFAULT_BOUNDS, **options.get("bounds", {})}
    min_slope = float(options.get("min_slope", 0.5))
    space_fit_min_k = int(options.get("space_fit_min_k", 2))
    studies = [convergence_study(ds, flag, bounds, min_slope, space_fit_min_k) for flag in (True, False)]
    data = {
        name: (dims, np.stack([np.asarray(study[name]) for study in studies]), {"units": units, "long_name": ln})
        for name, (dims, units, ln) in _CONVERGENCE_VARS.items()
    }

    iterate = point_column(ds, "iterate", default=1).astype(bool)
    labels, counts = _status_counts(ds, iterate)
    data.update(counts)
    data["bound"] = ("quantity", [bounds[m] for m in QUANTITIES], {"units": "1", "long_name": "error bound (§3.5.2)"})

    runtime = runtime_study(ds, float(options.get("T_sim", 5.0)))
    data.update(_runtime_variables(runtime))
    coords = _convergence_coords(ds, labels, iterate)
    attrs = {
        "has_iterate_flag": int("iterate" in ds.variables),
        "runtime_clock": runtime["clock"],
        **{f"notes_iterate_{flag}": json.dumps(study["notes"]) for flag, study in zip((1, 0), studies)},
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)
