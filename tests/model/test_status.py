"""The one status vocabulary (undulate.model.results.Status) and its usable() helper."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from undulate.model.results import (
    FAILED,
    STATUS_FLAG_MEANINGS,
    STATUS_FLAG_VALUES,
    USABLE,
    USABLE_CODES,
    Status,
    status_attrs,
    usable,
)

SRC = Path(__file__).resolve().parents[2] / "src"


def test_the_codes_are_pinned():
    """Aggregates already written store these codes: changing one misreads every old file."""
    assert {s.label: int(s) for s in Status} == {
        "ok": 0,
        "retried": 1,
        "diverged": 2,
        "failed": 3,
        "missing": 4,
        "absent": 5,
    }
    assert USABLE == {Status.OK, Status.RETRIED} and FAILED == {Status.DIVERGED, Status.FAILED}
    assert USABLE_CODES == (0, 1)
    assert STATUS_FLAG_VALUES == (0, 1, 2, 3, 4, 5)
    assert STATUS_FLAG_MEANINGS == "ok retried diverged failed missing absent"


def test_usable_reads_names_codes_and_cf_flags():
    assert usable("ok") and usable("retried") and usable(b"retried") and usable(Status.RETRIED) and usable(1)
    assert not any(usable(x) for x in ("diverged", "failed", "missing", "absent", 2, 3, "nonsense"))
    codes = np.array([[0, 1, 2], [3, 4, 5]], dtype=np.int8)
    assert usable(codes).tolist() == [[True, True, False], [False, False, False]]
    ds = xr.Dataset({"status": (("x", "y"), codes, status_attrs())})
    flags = usable(ds)
    assert flags.dims == ("x", "y") and flags.values.tolist() == [[True, True, False], [False, False, False]]
    # a file that says its codes differently is read by name, through its own flag_meanings
    other = xr.DataArray(
        np.array([0, 1, 2]), dims="p", attrs={"flag_values": [0, 1, 2], "flag_meanings": "diverged ok retried"}
    )
    assert usable(other).values.tolist() == [False, True, True]
    names = xr.DataArray(np.array(["ok", "failed", "retried"]), dims="p")
    assert usable(names).values.tolist() == [True, False, True]
    assert usable(xr.Dataset(attrs={"status": "diverged"})) is False
    assert flags.name == "usable" and flags.dtype == bool  # a mask that joins a dataset under its own name
    grid = np.array([["ok", "failed"], ["retried", "missing"]])
    assert usable(grid).tolist() == [[True, False], [True, False]]
    assert status_attrs()["long_name"]  # CF: the flag variable says what it is
    assert usable(xr.Dataset()) is True  # nothing says it failed (synthetic data)


def test_aggregates_write_cf_flags_from_the_vocabulary(tmp_path):
    import fake_solver
    from undulate.pipeline import jobs
    from undulate.pipeline.aggregate import aggregate_sweep
    from undulate.pipeline.sweeps import expand_sweep

    config = {
        "numerics": {"N": 10, "dt": 0.01, "k": 2, "iterate": False, "T": 2.0, "dt_report": 0.02},
        "sweeps": {"s": {"axes": [{"name": "a", "values": [1.0, 2.0]}, {"name": "A0", "values": [6.0, 0.0]}]}},
    }
    sweep = expand_sweep(config, "s")
    jobs.run_points(sweep.points, tmp_path, sweep.fields, simulate_batch=fake_solver.simulate_batch)
    ds = aggregate_sweep(sweep, tmp_path, config)
    assert list(ds.status.attrs["flag_values"]) == list(STATUS_FLAG_VALUES)
    assert ds.status.attrs["flag_values"].dtype == ds.status.dtype == np.int8  # CF: flags of the variable's type
    assert ds.status.attrs["flag_meanings"] == STATUS_FLAG_MEANINGS
    assert usable(ds).sel(A0=6.0).all() and not usable(ds).sel(A0=0.0).any()  # A0 = 0 diverges in the fake


def test_swapping_two_codes_fails_the_pin_test(tmp_path):
    """A copy of the package with the codes of retried and diverged swapped must fail this module."""
    copy = tmp_path / "src"
    shutil.copytree(SRC / "undulate", copy / "undulate", ignore=shutil.ignore_patterns("__pycache__"))
    results = copy / "undulate" / "model" / "results.py"
    text = results.read_text()
    assert "    RETRIED = 1" in text and "    DIVERGED = 2" in text
    results.write_text(
        text.replace("    RETRIED = 1", "    RETRIED = 2").replace("    DIVERGED = 2", "    DIVERGED = 1", 1)
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(copy), str(Path(__file__).parents[1])])}
    probe = subprocess.run(
        [
            sys.executable,
            "-c",
            "import undulate, undulate.model.results as r; print(undulate.__file__, int(r.Status.RETRIED))",
        ],
        env=env,
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert probe.returncode == 0 and str(copy) in probe.stdout and probe.stdout.split()[-1] == "2", probe.stderr
    cp = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "--rootdir",
            str(tmp_path),
            f"{__file__}::test_the_codes_are_pinned",
        ],
        env=env,
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert cp.returncode != 0 and "1 failed" in cp.stdout, cp.stdout[-2000:]


def test_every_spelling_a_file_uses_reads_as_the_same_status():
    """Names in any case, padded fixed-width bytes, codes of any integer type and members all name
    one status; a name outside the vocabulary is an error, not a silent failure."""
    for s in Status:
        spellings = (s, s.label, s.label.upper(), f" {s.label} ", s.label.encode() + b"   ", int(s), np.int8(int(s)))
        assert all(Status.of(x) is s for x in spellings), s
        assert usable(s) is (s in USABLE) and usable(s.label.upper()) is (s in USABLE)
    with pytest.raises(ValueError, match="unknown point status 'okay'.*retried"):
        Status.of("okay")
    names = np.array(["OK", " Retried", "DIVERGED", "failed "])  # as a hand-edited or padded file spells them
    assert usable(names).tolist() == [True, True, False, False]
    assert usable(np.array([b"retried ", b"diverged"])).tolist() == [True, False]


def test_usable_reads_partial_flag_attributes_and_prefers_the_status_variable():
    # flag_values without flag_meanings say nothing about the names: the vocabulary's codes hold
    codes_only = xr.DataArray(np.array([0, 1, 2, 3], dtype=np.int8), dims="p", attrs={"flag_values": [0, 1, 2, 3]})
    assert usable(codes_only).values.tolist() == [True, True, False, False]
    # a dataset with a per-point status variable is read per point, whatever its summary attribute says
    ds = xr.Dataset({"status": ("p", np.array([0, 2], dtype=np.int8), status_attrs())}, attrs={"status": "ok"})
    assert usable(ds).values.tolist() == [True, False]
