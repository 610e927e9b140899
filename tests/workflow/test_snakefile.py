"""The Snakemake workflow: config errors stop the run before any job, the full DAG builds in
seconds, and (with a fake solver) caching, extension and single-point targets behave."""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
TESTS = REPO / "tests"


def _snakemake_exe():
    exe = shutil.which("snakemake") or str(Path(sys.executable).with_name("snakemake"))
    return exe if Path(exe).exists() else None


SNAKEMAKE = _snakemake_exe()
pytestmark = pytest.mark.skipif(SNAKEMAKE is None, reason="snakemake is not installed")


def smk(*args, env=None, timeout=300):
    full_env = {**os.environ, "PYTHONPATH": f"{TESTS}{os.pathsep}{os.environ.get('PYTHONPATH', '')}", **(env or {})}
    return subprocess.run([SNAKEMAKE, *args], cwd=REPO, capture_output=True, text=True, env=full_env, timeout=timeout)


def write_cfg(tmp_path, data, name="extra.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return str(path)


@pytest.mark.parametrize("extra, needle", [
    ({"bogus_key": 1}, "bogus_key"),
    ({"chunk_size": "ten"}, "chunk_size"),
    ({"numerics": {"N": 0}}, "N"),
    ({"sweeps": {"bad": {"axes": [{"name": "a", "linspace": {"start": 2.0, "stop": 1.0, "num": 3}}]}}}, "sweeps.bad"),
    ({"sweeps": {"bad": {"axes": [{"name": "a", "valeus": [1.0]}]}}}, "valeus"),
])
def test_config_errors_stop_before_any_job(tmp_path, extra, needle):
    results = tmp_path / "results"
    cp = smk("all_figures", "--cores", "1", "--configfile", write_cfg(tmp_path, extra),
             "--config", f"results_dir={results}")
    assert cp.returncode != 0
    assert needle in cp.stdout + cp.stderr
    assert not results.exists()  # nothing ran


def test_full_config_dry_run_builds_in_seconds(tmp_path):
    tic = time.perf_counter()
    cp = smk("all_figures", "all_sweeps", "-n", "--quiet", "rules", "--config", f"results_dir={tmp_path / 'r'}")
    elapsed = time.perf_counter() - tic
    assert cp.returncode == 0, cp.stderr
    assert "simulate_chunk" in cp.stdout and "fig3_10" in cp.stdout and "video3_1" in cp.stdout
    assert elapsed < 30, f"DAG of the full config took {elapsed:.1f} s"


THESIS_SCALE = {
    "chunk_size": 20,  # many small jobs: the hard case for DAG building
    "sweeps": {
        "S2": {"fixed": {"lam0": 1.0, "c0": 1.0},
               "axes": [{"name": "a", "step": {"start": -2, "stop": 4, "step": 0.1}, "param": None},
                        {"name": "b", "step": {"start": -3, "stop": 0, "step": 0.1}, "param": None}],
               "derived": [{"rule": "tests_log10_ab"}]},
        "S4": {"axes": [{"name": "x", "logspace": {"start": 0, "stop": 2.5, "num": 30}},
                        {"name": "A0", "step": {"start": 1, "stop": 15, "step": 1}},
                        {"name": "lam0", "linspace": {"start": 0.5, "stop": 2.0, "num": 16}}],
               "derived": [{"rule": "frequency_diagonal", "args": {"a_c": 1.0, "b_c": 0.0032}}]},
        "S9": {"preset": "c_elegans",
               "axes": [{"name": "mu", "logspace": {"start": -3, "stop": 1, "num": 21}},
                        {"name": "lam0", "linspace": {"start": 0.5, "stop": 2.0, "num": 16}},
                        {"name": "c0", "linspace": {"start": 0.4, "stop": 2.0, "num": 17}}]},
        "S8": {"preset": "c_elegans",
               "axes": [{"name": "E", "logspace": {"start": 4, "stop": 6, "num": 11}},
                        {"name": "xi", "logspace": {"start": -3, "stop": -1, "num": 11}},
                        {"name": "mu", "logspace": {"start": -3, "stop": 1, "num": 21}}]},
        "S5": {"preset": "c_elegans",
               "axes": [{"name": "mu_rel", "logspace": {"start": 0, "stop": 4, "num": 20}, "paired": {"mu": 1e-3}},
                        {"name": "c0", "step": {"start": 0.5, "stop": 1.6, "step": 0.1}},
                        {"name": "lam0", "linspace": {"start": 0.5, "stop": 2.0, "num": 16}}]},
        "S6": {"axes": [{"name": "a", "logspace": {"start": -2, "stop": 3, "num": 51}},
                        {"name": "b", "logspace": {"start": -3, "stop": 0, "num": 31}}]},
    }
}


def test_thesis_scale_dag_builds_in_seconds(tmp_path):
    """~24,000 points (the size of every sweep of FIGURES.md §3) must not make the DAG slow."""
    plugin = tmp_path / "tests_rules.py"
    plugin.write_text("from undulate.pipeline.sweeps import register_derived\n"
                      "@register_derived('tests_log10_ab')\n"
                      "def f(point):\n    return {'a': 10.0 ** point['a'], 'b': 10.0 ** point['b']}\n")
    cfg = write_cfg(tmp_path, THESIS_SCALE)
    # the derived rule is given as module:function so job processes can import it
    data = yaml.safe_load(Path(cfg).read_text())
    data["sweeps"]["S2"]["derived"] = [{"rule": "tests_rules:f"}]
    Path(cfg).write_text(yaml.safe_dump(data))
    tic = time.perf_counter()
    cp = smk("all_sweeps", "-n", "--quiet", "rules", "--configfile", cfg, "--config", f"results_dir={tmp_path / 'r'}",
             env={"PYTHONPATH": f"{tmp_path}{os.pathsep}{TESTS}"})
    elapsed = time.perf_counter() - tic
    assert cp.returncode == 0, cp.stderr[-3000:]
    n_jobs = int([line for line in cp.stdout.splitlines() if line.startswith("simulate_chunk")][0].split()[1])
    assert 500 < n_jobs < 3000
    assert elapsed < 60, f"thesis-scale DAG took {elapsed:.1f} s"


TINY = {
    "sweeps": {"tiny": {
        "fixed": {"N": 10, "dt": 0.01, "T": 2.0, "dt_report": 0.02},
        "chunk_size": 2,
        "axes": [{"name": "a", "values": [1.0, 2.0, 3.0]}, {"name": "A0", "values": [6.0, 0.0]}],
    }}
}


def test_pipeline_with_fake_solver_caches_extends_and_recomputes(tmp_path):
    results = tmp_path / "results"
    log = tmp_path / "sims.log"
    env = {"UNDULATE_SIMULATE_BATCH": "fake_solver:simulate_batch", "FAKE_SOLVER_LOG": str(log)}
    target = str(results / "sweeps" / "tiny.nc")
    cfg = write_cfg(tmp_path, TINY)
    args = ("--cores", "2", "--configfile", cfg, "--config", f"results_dir={results}")

    cp = smk(target, *args, env=env)
    assert cp.returncode == 0, cp.stderr[-3000:]
    assert len(log.read_text().splitlines()) == 6
    import xarray as xr

    with xr.open_dataset(target) as ds:
        assert ds.attrs["n_failed"] == 3 and ds.U.shape == (3, 2)

    # second invocation: nothing to do
    cp = smk(target, *args, env=env)
    assert cp.returncode == 0 and "Nothing to be done" in cp.stdout + cp.stderr

    # one more axis value: only the two new points are simulated
    bigger = yaml.safe_load(yaml.safe_dump(TINY))
    bigger["sweeps"]["tiny"]["axes"][0]["values"].append(4.0)
    cfg2 = write_cfg(tmp_path, bigger, "bigger.yaml")
    cp = smk(target, "--cores", "2", "--configfile", cfg2, "--config", f"results_dir={results}", env=env)
    assert cp.returncode == 0, cp.stderr[-3000:]
    lines = log.read_text().splitlines()
    assert len(lines) == 8 and all(line.split()[4] == "4.0" for line in lines[6:])

    # a single point recomputed on its own
    with xr.open_dataset(target) as ds:
        pid = str(ds.point_id.values[0, 0])
    cp = smk(str(results / "points" / f"{pid}.nc"), "--force", "--cores", "1", "--configfile", cfg2,
             "--config", f"results_dir={results}", env=env)
    assert cp.returncode == 0, cp.stderr[-3000:]
    assert len(log.read_text().splitlines()) == 9
    # ... which drops the stale aggregate; the next run rebuilds it, simulating nothing
    assert not Path(target).exists()
    cp = smk(target, "--cores", "1", "--configfile", cfg2, "--config", f"results_dir={results}", env=env)
    assert cp.returncode == 0, cp.stderr[-3000:]
    assert Path(target).exists()
    assert len(log.read_text().splitlines()) == 9


def test_schema_knows_every_parameter():
    """The schema lists parameter names explicitly (additionalProperties: false): keep it in step."""
    from undulate.model.parameters import parameter_names

    schema = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())
    assert set(schema["$defs"]["parameters"]["properties"]) == set(parameter_names())
