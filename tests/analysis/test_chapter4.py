"""analysis.chapter4: the products of Chapter 4 beyond what the figure tests cover."""

import json

import numpy as np
import xarray as xr

from undulate.analysis.chapter4 import wave_maps
from undulate.analysis.waves import S_CUT_CODE, kinematics_options


def test_wave_maps_carry_the_wavelength_cutoff_of_the_kinematics():
    keys = ("f", "phase_lag_mean", "phase_lag_std", "A_mean", "A_std", "lam_mean", "lam_std")
    kin = xr.Dataset({k: ("a", np.ones(2)) for k in keys}, coords={"a": [1.0, 2.0]})
    assert wave_maps(kin, 6.0, 1.0).attrs["s_cut"] == S_CUT_CODE  # nothing recorded: the default was used
    kin.attrs["kinematics_options"] = json.dumps(kinematics_options({"s_cut": 0.7}), default=str)
    maps = wave_maps(kin, 6.0, 1.0)
    assert maps.attrs["s_cut"] == 0.7 and maps["lam_rel"].attrs["s_cut"] == 0.7
    assert "s ≤ 0.7" in maps["lam_spread"].attrs["long_name"]
