"""Fixtures for the figure tests."""

import pytest

from synthetic_data import synthetic_convergence, synthetic_showcase


@pytest.fixture
def showcase_nc(tmp_path):
    path = tmp_path / "showcase.nc"
    synthetic_showcase().to_netcdf(path)
    return path


@pytest.fixture
def convergence_nc(tmp_path):
    path = tmp_path / "convergence.nc"
    synthetic_convergence(n_failed=3).to_netcdf(path)
    return path
