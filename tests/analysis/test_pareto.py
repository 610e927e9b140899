"""Pareto fronts of gait-modulation strategies (undulate.analysis.pareto)."""

import math

import numpy as np
import pytest
import xarray as xr

from undulate.analysis import pareto as pa


def candidates(speed, cot, curve=None, gait=None):
    speed, cot = np.asarray(speed, float), np.asarray(cot, float)
    gait = np.column_stack([np.ones_like(speed), np.ones_like(speed), speed]) if gait is None else gait
    return pa.Candidates(gait, speed, cot, np.zeros(len(speed), int) if curve is None else np.asarray(curve))


def test_cheapest_at_interpolates_along_a_curve():
    c = candidates([0.2, 0.6, 1.0], [0.2, 0.6, 1.0])
    cot, gait = pa.cheapest_at(c, 0.5)
    assert cot == pytest.approx(0.5)  # on the segment, not the next faster sample (0.6)
    assert gait[2] == pytest.approx(0.5)


def test_front_is_the_cheapest_gait_at_least_that_fast():
    # two curves: a cheap slow one and an expensive fast one; below 0.3 the cheap one wins, above its
    # top speed only the fast one is feasible; beyond everything the front is NaN
    c = pa.Candidates.join([candidates([0.1, 0.3], [0.1, 0.2]), candidates([0.2, 1.0], [0.5, 1.5])])
    values = pa.front(c, [0.05, 0.25, 0.5, 1.0, 1.2])
    np.testing.assert_allclose(values[:4], [0.1, 0.175, 0.5 + 1.0 * (0.3 / 0.8), 1.5])
    assert math.isnan(values[4])
    assert np.all(np.diff(values[:4]) >= 0)  # a front never falls with the required speed


def test_segments_do_not_join_different_curves():
    c = pa.Candidates.join([candidates([0.1], [0.1]), candidates([1.0], [0.2])])
    cot, _ = pa.cheapest_at(c, 0.5)
    assert cot == pytest.approx(0.2)  # no fictitious segment from (0.1, 0.1) to (1.0, 0.2)


def _shape_grid(x):
    """An S4-like aggregate over (x, lam0, A0) with the numerics of a very cheap simulation."""
    lam0, A0 = np.array([0.5, 1.0, 1.5, 2.0]), np.array([2.0, 5.0, 8.0, 11.0])
    X, L, A = np.meshgrid(x, lam0, A0, indexing="ij")
    c = A * L / (2 * np.pi)
    U = 0.1 / (1 + (X / 30) ** 1.5) * np.clip(1 - ((L - 1.1) / 0.8) ** 2 - ((c - 1.4) / 0.9) ** 2, 0.02, None)
    W = 3.0 * c**2 * (1 + 0.3 * L)
    dims = ("x", "lam0", "A0")
    return xr.Dataset(
        {"U": (dims, U), "W": (dims, W), "status": (dims, np.zeros(U.shape, np.int8))},
        coords={"x": x, "lam0": lam0, "A0": A0, "a": (dims, X), "b": (dims, 10**-2.5 * X)},
        attrs={"N": 17, "dt": 0.05, "dt_report": 0.05, "k": 1, "iterate": 0, "T": 3.0},
    )


def test_refined_joint_optimum_is_feasible_and_not_worse_than_the_simulated_grid_optimum():
    S4 = _shape_grid(np.array([1.0, 3.0, 10.0, 30.0]))
    fm = xr.Dataset(attrs={"x_c": 3.0})
    out = pa.pareto(
        {"S4": S4, "frequency_modulation": fm},
        {"targets": [0.6], "population": 5, "generations": 1, "refine": 31, "front_levels": (0.2, 0.4, 0.6, 0.8)},
    )
    assert list(out["site"].values) == ["characteristic"]
    assert out.attrs["n_simulations"] <= 2 * 10  # two cases × (5 + 5) candidates at most
    for case in out["case"].values:
        sub = out.sel(site="characteristic", case=case, target=0.6)
        assert float(sub["refined_U"]) >= 0.6 * (1 - pa.FEASIBLE_TOL)
        if bool(sub["grid_feasible"]):
            assert float(sub["refined_COT"]) <= float(sub["grid_COT_simulated"]) + 1e-12
        # the joint strategy is never worse than a single-parameter one on the grid front
        assert (
            float(sub["strategy_COT"].sel(strategy="joint"))
            <= float(sub["strategy_COT"].sel(strategy="waveform")) + 1e-12
        )
    for name in out.data_vars:
        assert "long_name" in out[name].attrs and "units" in out[name].attrs
