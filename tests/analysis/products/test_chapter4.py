"""analysis.products.chapter4: the products of Chapter 4 beyond what the figure tests cover."""

import json

import numpy as np
import xarray as xr

from undulate.analysis.products.chapter4 import wave_maps
from undulate.analysis.waves import S_CUT_CODE, kinematics_options


def test_wave_maps_carry_the_wavelength_cutoff_of_the_kinematics():
    keys = ("f", "phase_lag_mean", "phase_lag_std", "A_mean", "A_std", "lam_mean", "lam_std")
    kin = xr.Dataset({k: ("a", np.ones(2)) for k in keys}, coords={"a": [1.0, 2.0]})
    assert wave_maps(kin, 6.0, 1.0).attrs["s_cut"] == S_CUT_CODE  # nothing recorded: the default was used
    kin.attrs["kinematics_options"] = json.dumps(kinematics_options({"s_cut": 0.7}), default=str)
    maps = wave_maps(kin, 6.0, 1.0)
    assert maps.attrs["s_cut"] == 0.7 and maps["lam_rel"].attrs["s_cut"] == 0.7
    assert "s ≤ 0.7" in maps["lam_spread"].attrs["long_name"]


def test_no_wavelength_where_the_wave_travels_tail_to_head():
    """Fig 4.6C's caption: where the wave speed is negative no wavelength exists (white), §4.2."""
    keys = ("f", "phase_lag_mean", "phase_lag_std", "A_mean", "A_std", "lam_std")
    kin = xr.Dataset({k: ("a", np.ones(3)) for k in keys}, coords={"a": [1.0, 2.0, 3.0]})
    kin["lam_mean"] = ("a", np.array([0.9, -0.4, 0.0]))
    maps = wave_maps(kin, 6.0, 1.0)
    assert maps["lam_rel"].values[0] == 0.9 and np.isnan(maps["lam_rel"].values[1:]).all()
    assert np.isfinite(maps["lam_spread"].values[0]) and np.isnan(maps["lam_spread"].values[1:]).all()
    assert maps.attrs["n_backward_wave"] == 2
