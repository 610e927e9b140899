"""Reproducible to the bit (issue 10, item 4): the same point simulated twice, in one process or
in two, gives identical numbers in every variable except the wall time.  The cache relies on
it: a point's id stands for its result, whichever job, batch or machine computed it."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import xarray as xr

from undulate.model.parameters import make_parameters
from undulate.model.solver import simulate, simulate_batch

#: small but complete: Newton iteration on, BDF order 2, two periods
POINT = {"a": 1.0, "b": 0.01, "N": 33, "dt": 0.02, "k": 2, "T": 2.0, "iterate": True}
OTHER = {**POINT, "a": 3.0, "b": 0.1}
#: the only variable allowed to differ between two runs
NOT_REPRODUCIBLE = {"wall_time_s", "cpu_time_s"}


def assert_bit_identical(first: xr.Dataset, second: xr.Dataset) -> None:
    assert set(first.variables) == set(second.variables)
    for name in first.variables:
        if name in NOT_REPRODUCIBLE:
            continue
        a, b = first[name].values, second[name].values
        assert a.dtype == b.dtype and a.shape == b.shape, name
        if a.dtype.kind == "f":
            # same bits, NaN where NaN (array_equal with equal_nan would also accept -0.0 == 0.0)
            assert np.array_equal(
                a.view(np.uint64 if a.itemsize == 8 else np.uint32), b.view(np.uint64 if b.itemsize == 8 else np.uint32)
            ), f"{name} differs"
        else:
            assert np.array_equal(a, b), f"{name} differs"
    assert first.attrs == second.attrs


def test_same_point_twice_in_one_process_alone_and_inside_a_batch():
    params = make_parameters(**POINT)
    alone = simulate(params).to_dataset()
    in_batch = simulate_batch([make_parameters(**OTHER), params, make_parameters(**OTHER)])[1].to_dataset()
    assert alone.sizes["t"] > 10 and float(alone["U"]) > 0
    assert_bit_identical(alone, in_batch)
    assert not np.array_equal(alone["r2"].values, simulate(make_parameters(**OTHER)).to_dataset()["r2"].values)


def test_same_point_in_two_processes(tmp_path):
    """Two `python -m undulate simulate` processes (different thread settings and hash seeds)."""
    args = [f"--set={key}={value}" for key, value in POINT.items()]
    files = []
    for i, threads in enumerate(("1", "2")):
        out = tmp_path / f"run{i}.nc"
        env = {**os.environ, "OMP_NUM_THREADS": threads, "OPENBLAS_NUM_THREADS": threads, "PYTHONHASHSEED": str(i + 1)}
        cp = subprocess.run(
            [sys.executable, "-m", "undulate", "simulate", *args, "--out", str(out)],
            capture_output=True,
            text=True,
            env=env,
            timeout=120,
        )
        assert cp.returncode == 0, cp.stderr
        files.append(out)
    with xr.open_dataset(files[0]) as first, xr.open_dataset(files[1]) as second:
        assert_bit_identical(first.load(), second.load())
        # ... and identical to this process's run (the netCDF round trip of float64 is exact)
        here = simulate(make_parameters(**POINT)).to_dataset()
        assert_bit_identical(first.load(), _as_written(here, tmp_path))


def _as_written(ds: xr.Dataset, folder) -> xr.Dataset:
    path = folder / "here.nc"
    ds.to_netcdf(path)
    with xr.open_dataset(path) as back:
        return back.load()
