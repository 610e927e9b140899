import json
import subprocess
import sys

import pytest
import xarray as xr

from undulate.cli import main


def test_simulate_prints_one_json_line_and_writes_netcdf(tmp_path, capsys):
    out = tmp_path / "run.nc"
    status = main(
        ["simulate", "--preset", "showcase", "--set", "N=33", "--set", "dt=0.02", "--set", "T=2", "--out", str(out)]
    )
    assert status == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    record = json.loads(lines[0])
    for key in (
        "U",
        "W",
        "D_I",
        "D_F",
        "power_balance_error",
        "energy_balance_error",
        "R_final",
        "wall_time_s",
        "status",
    ):
        assert key in record
    assert record["status"] == "ok" and 0.09 < record["U"] < 0.11
    ds = xr.open_dataset(out)
    assert float(ds["U"]) == pytest.approx(record["U"], rel=1e-12)
    assert {"t", "s"} <= set(ds.dims)  # plus t_last for the step-resolution last-period energies
    assert all("units" in ds[v].attrs and "long_name" in ds[v].attrs for v in ds.data_vars)
    assert ds.attrs["N"] == 33 and "undulate_version" in ds.attrs
    ds.close()
    assert [p.name for p in tmp_path.iterdir()] == ["run.nc"]  # no temporary left behind


@pytest.mark.parametrize(
    "args, name",
    [
        (["--set", "a=0"], "a"),
        (["--set", "N=2"], "N"),
        (["--set", "dt=-1"], "dt"),
        (["--set", "b=nan"], "b"),
        (["--set", "wobble=3"], "wobble"),
        (["--set", "A0=1", "--set", "c0=1"], "c0"),
        (["--set", "a=1", "--set", "a=2"], "a"),
    ],
)
def test_bad_parameters_exit_nonzero_naming_the_parameter_and_write_nothing(tmp_path, capsys, args, name):
    out = tmp_path / "run.nc"
    status = main(["simulate", *args, "--out", str(out)])
    assert status == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"'{name}'" in err
    assert not out.exists()


def test_malformed_assignment_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as info:
        main(["simulate", "--set", "N"])
    assert info.value.code == 2


def test_diverged_run_reports_status_and_exits_nonzero(tmp_path, capsys):
    # an absurd actuation amplitude tears the rod apart; no retry so it fails fast
    out = tmp_path / "run.nc"
    status = main(
        [
            "simulate",
            "--set",
            "A0=1e4",
            "--set",
            "N=17",
            "--set",
            "dt=0.02",
            "--set",
            "T=1",
            "--set",
            "retry=false",
            "--out",
            str(out),
        ]
    )
    assert status == 3
    record = json.loads(capsys.readouterr().out)
    assert record["status"] == "diverged" and record["parameters"]["A0"] == 1e4
    assert not out.exists()


def test_module_entry_point_runs():
    proc = subprocess.run(
        [sys.executable, "-m", "undulate", "simulate", "--set", "a=0"], capture_output=True, text=True
    )
    assert proc.returncode == 2 and "parameter 'a'" in proc.stderr


def test_simulate_kinematics_flag_adds_point_kinematics(capsys):
    from undulate.analysis.waves import KINEMATICS_META

    status = main(["simulate", "--set", "N=33", "--set", "dt=0.02", "--set", "T=3", "--kinematics"])
    assert status == 0
    record = json.loads(capsys.readouterr().out.strip())
    assert record["status"] == "ok" and "U" in record
    assert set(KINEMATICS_META) <= set(record) and "notes" not in record
    assert record["kinematics_notes"] == {}
    assert record["f"] == pytest.approx(1.0, abs=1e-2)
    assert 0.9 < record["lam_mean"] < 1.1 and 0 < record["A_mean"] <= 2 * 3.1416 * 1.05


def test_simulate_without_kinematics_flag_has_no_kinematics(capsys):
    assert main(["simulate", "--set", "N=17", "--set", "dt=0.02", "--set", "T=1"]) == 0
    record = json.loads(capsys.readouterr().out.strip())
    assert "f" not in record and "kinematics_notes" not in record


def test_diverged_run_with_kinematics_reports_nan_reasons(capsys):
    status = main(
        [
            "simulate",
            "--set",
            "A0=1e4",
            "--set",
            "N=17",
            "--set",
            "dt=0.02",
            "--set",
            "T=1",
            "--set",
            "retry=false",
            "--kinematics",
        ]
    )
    assert status == 3
    record = json.loads(capsys.readouterr().out)
    assert record["f"] is None and "diverged" in record["kinematics_notes"]["f"]


def test_cache_verify_is_a_cli_command(tmp_path, capsys):
    from undulate.pipeline.store import batch_paths

    record, fields = batch_paths(tmp_path, "0123456789abcdef")
    record.parent.mkdir(parents=True)
    record.write_bytes(b"")  # an empty record: a truncated batch
    fields.write_bytes(b"")
    assert main(["cache", "verify", str(tmp_path), "--dry-run"]) == 1
    out = capsys.readouterr().out
    assert "1 corrupt" in out and "0123456789abcdef" in out


@pytest.mark.parametrize("setting, name", [("T=1e9", "T"), ("dt=1e-9", "dt"), ("N=1e8", "N"), ("dt_report=0.01", None)])
def test_sizes_that_cannot_be_allocated_are_refused_before_allocating(setting, name):
    """A huge T, a tiny dt or N = 1e8: exit 2 with one line naming the parameter, in seconds, before
    any array is allocated (no MemoryError traceback, no hang)."""
    import time

    args = ["simulate", "--set", setting] + (["--set", "T=1e7"] if name is None else [])
    tic = time.perf_counter()
    cp = subprocess.run([sys.executable, "-m", "undulate", *args], capture_output=True, text=True, timeout=120)
    assert cp.returncode == 2 and cp.stdout == ""
    message = cp.stderr.strip()
    assert len(message.splitlines()) == 1 and "Traceback" not in message and "GiB" in message
    assert f"parameter '{name or 'T'}'" in message
    assert time.perf_counter() - tic < 60


def test_the_size_check_names_the_growth_and_passes_what_fits():
    from undulate.cli import check_size
    from undulate.model.parameters import ParameterError, make_parameters, output_bytes

    small = make_parameters(N=33, T=2.0)
    check_size(small, available=output_bytes(small))  # exactly fits
    with pytest.raises(ParameterError) as err:
        check_size(small, available=output_bytes(small) - 1)
    assert err.value.name in ("N", "T", "dt", "dt_report")
    with pytest.raises(ParameterError) as err:
        check_size(make_parameters(N=4000, T=2.0), available=10**6)
    assert err.value.name == "N"
    with pytest.raises(ParameterError) as err:
        check_size(make_parameters(T=5000.0), available=10**6)
    assert err.value.name == "T"
