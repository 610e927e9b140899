"""Scale-out (issue 10, item 5): part of the smoke pipeline through Snakemake's cluster-generic
executor with profiles/cluster-generic/submit.sh (each job a separate process in its own scratch
directory with a clean environment; results/ the only shared state) gives the same outputs as a
local run: identical aggregate numbers (every variable but wall time) and identical figure
sidecars.  Marked ``cluster`` (minutes; run with ``pytest -m cluster -s`` to see the timings);
the SLURM profile's dry run is cheap and runs by default.

The subset exercises every kind of job: simulation chunks (real solver, smoke numerics), sweep
aggregates, an analysis product and a figure with its sidecar (fig3_5 from the showcase run),
plus the 16-point S3 and 4-point S2_diag smoke sweeps.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

sys.path.insert(0, str(Path(__file__).resolve().parent))
from smk_helpers import REPO, SNAKEMAKE, smk  # noqa: E402

pytestmark = pytest.mark.skipif(SNAKEMAKE is None, reason="snakemake is not installed")

PROFILE = REPO / "profiles" / "cluster-generic"
TARGET_SWEEPS = ("showcase", "S3", "S2_diag")
TARGET_FIGURE = "fig3_5"
#: differ between any two runs by design: wall times, creation times and the config hash (which
#: covers results_dir, different for the two runs)
VOLATILE_VARIABLES = {"wall_time_s"}
VOLATILE_ATTRS = {"created", "config_hash", "render_time_s"}


def _plugin_installed(name: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(name) is not None


def _targets(results: Path) -> list[str]:
    return [str(results / "sweeps" / f"{name}.nc") for name in TARGET_SWEEPS] + [TARGET_FIGURE]


def _normalise(value, results: Path):
    if isinstance(value, dict):
        return {k: _normalise(v, results) for k, v in value.items() if k not in VOLATILE_ATTRS}
    if isinstance(value, list):
        return [_normalise(v, results) for v in value]
    if isinstance(value, str):
        return value.replace(str(results), "<results>")
    return value


def _assert_same_dataset(local: Path, remote: Path) -> None:
    with xr.open_dataset(local) as a, xr.open_dataset(remote) as b:
        assert set(a.variables) == set(b.variables), local.name
        for name in a.variables:
            if name in VOLATILE_VARIABLES:
                continue
            x, y = a[name].values, b[name].values
            same = np.array_equal(x, y, equal_nan=True) if x.dtype.kind == "f" else np.array_equal(x, y)
            assert same, f"{local.name}: {name} differs between the local and the cluster run"
        assert _normalise(a.attrs, local.parents[1]) == _normalise(b.attrs, remote.parents[1]), local.name


@pytest.mark.cluster
@pytest.mark.skipif(
    not _plugin_installed("snakemake_executor_plugin_cluster_generic"),
    reason="pip install snakemake-executor-plugin-cluster-generic",
)
def test_cluster_generic_run_matches_a_local_run(tmp_path):
    smoke = str(REPO / "config" / "smoke.yaml")
    local, remote = tmp_path / "local" / "results", tmp_path / "cluster" / "results"

    tic = time.perf_counter()
    cp = smk(
        tmp_path / "wd_local",
        *_targets(local),
        "--cores",
        "2",
        "--configfile",
        smoke,
        "--config",
        f"results_dir={local}",
        timeout=3600,
    )
    local_s = time.perf_counter() - tic
    assert cp.returncode == 0, cp.stderr[-3000:]

    spool = tmp_path / "spool"
    env = {"UNDULATE_CLUSTER_SPOOL": str(spool), "UNDULATE_CLUSTER_SCRATCH": str(tmp_path)}
    tic = time.perf_counter()
    cp = smk(
        tmp_path / "wd_cluster",
        *_targets(remote),
        "--profile",
        str(PROFILE),
        "--cluster-generic-submit-cmd",
        str(PROFILE / "submit.sh"),
        "--cluster-generic-status-cmd",
        str(PROFILE / "status.sh"),
        "--configfile",
        smoke,
        "--config",
        f"results_dir={remote}",
        env=env,
        timeout=3600,
    )
    cluster_s = time.perf_counter() - tic
    assert cp.returncode == 0, cp.stdout[-3000:] + cp.stderr[-3000:]
    print(f"\nlocal run {local_s:.0f} s, cluster-generic run {cluster_s:.0f} s")

    # every job really went through the stand-in batch system, each in a scratch dir now removed
    states = sorted(spool.glob("*.status"))
    assert states and all(p.read_text().strip() == "success" for p in states)
    logs = [p.read_text() for p in spool.glob("*.log")]
    assert sum("Working directory: " + str(tmp_path / "undulate-job.") in text for text in logs) == len(states)
    assert not list(tmp_path.glob("undulate-job.*"))

    for name in TARGET_SWEEPS:
        _assert_same_dataset(local / "sweeps" / f"{name}.nc", remote / "sweeps" / f"{name}.nc")
    _assert_same_dataset(local / "analysis" / "showcase_energy.nc", remote / "analysis" / "showcase_energy.nc")
    sidecars = [json.loads((r / "figures" / f"{TARGET_FIGURE}.json").read_text()) for r in (local, remote)]
    assert _normalise(sidecars[0], local) == _normalise(sidecars[1], remote)
    expected = set()
    for name in TARGET_SWEEPS:
        with xr.open_dataset(local / "sweeps" / f"{name}.nc") as ds:
            expected |= (
                {str(v) for v in np.ravel(ds["point_id"].values)} if "point_id" in ds else {ds.attrs["point_id"]}
            )
    for results in (local, remote):
        assert {p.stem for p in (results / "points").glob("*.nc")} == expected


@pytest.mark.skipif(
    not _plugin_installed("snakemake_executor_plugin_slurm"), reason="pip install snakemake-executor-plugin-slurm"
)
def test_slurm_profile_builds_the_dag_and_every_job_declares_its_resources(tmp_path):
    """The profile's default resources are replaced by a sentinel: a job showing it declared nothing."""
    sentinel = "99999"
    cp = smk(
        tmp_path / "wd",
        "all_figures",
        "--profile",
        str(REPO / "profiles" / "slurm"),
        "-n",
        "--default-resources",
        f"runtime={sentinel}",
        f"mem_mb={sentinel}",
        "--configfile",
        str(REPO / "config" / "smoke.yaml"),
        "--config",
        f"results_dir={tmp_path / 'r'}",
        timeout=600,
    )
    out = cp.stdout + cp.stderr
    assert cp.returncode == 0, out[-3000:]
    local = ("all_figures:", "all_sweeps:")  # localrules: run by the main process, never submitted
    jobs = [block for block in out.split("\nrule ")[1:] if not block.startswith(local)]
    assert any(b.startswith("simulate_chunk") for b in jobs) and any(b.startswith(TARGET_FIGURE) for b in jobs)
    for block in jobs:
        resources = next(line for line in block.splitlines() if line.strip().startswith("resources:"))
        assert "runtime=" in resources and "mem_mb=" in resources, block[:300]
        assert f"runtime={sentinel}" not in resources and f"mem_mb={sentinel}" not in resources, block[:300]
