"""The numerics of the sweeps behind a figure, as the sidecars and the report state them."""

import json

import numpy as np
import xarray as xr

from undulate.figures.numerics import figure_numerics, numerics_text, sweeps_of
from undulate.pipeline.catalogue import figure


def _aggregate(path, attrs, coords=None):
    path.parent.mkdir(parents=True, exist_ok=True)
    xr.Dataset({"U": (("point",), np.zeros(3))}, coords=coords or {"point": np.arange(3)}, attrs=attrs).to_netcdf(path)


def test_the_sweeps_behind_a_figure_are_found_through_the_analyses():
    assert sweeps_of(figure("fig4_5").inputs)[0] == "S2"  # regimes ← (S2, kin S2)
    assert "S5" in sweeps_of(figure("fig5_7").inputs)
    assert "convergence" in sweeps_of(figure("fig3_9").inputs)


def test_figure_numerics_read_the_aggregates_and_state_fields_and_varying_parameters(tmp_path):
    fields = {"variables": ["kappa"], "window": 1.0, "s_report": 65, "dt": 0.02, "dtype": "float32"}
    _aggregate(
        tmp_path / "sweeps" / "S2.nc",
        {"N": 129, "dt": 0.01, "k": 4, "iterate": 1, "T": 5.0, "dt_report": 0.01, "fields": json.dumps(fields)},
    )
    n = figure_numerics("fig4_5", {"regimes": tmp_path / "analysis" / "regimes.nc"})
    assert (
        n["S2"]["N"] == 129 and n["S2"]["k"] == 4 and n["S2"]["fields"] == {"window": 1.0, "every": 0.02, "nodes": 65}
    )
    assert numerics_text(n) == "S2: N = 129, Δt = 0.01, k = 4, iterated; fields every 0.02 T on 65 nodes from t = 1"
    # a parameter that varies over the sweep is a coordinate: its range is reported
    _aggregate(
        tmp_path / "sweeps" / "convergence.nc",
        {"T": 5.0, "fields": json.dumps({"variables": []})},
        coords={
            "point": np.arange(3),
            "N": ("point", [50, 100, 200]),
            "dt": ("point", [0.02, 0.01, 0.005]),
            "k": ("point", [1, 2, 3]),
            "iterate": ("point", [0, 1, 1]),
        },
    )
    text = numerics_text(figure_numerics("fig3_9", {"convergence": tmp_path / "sweeps" / "convergence.nc"}))
    assert text == "convergence: N = 50…200, Δt = 0.005…0.02, k = 1…3, with and without iteration"
