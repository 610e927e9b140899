"""The Snakemake workflow: config errors stop the run before any job, the full DAG builds in
seconds with one rule per registry entry, and (with the fake solver chosen by the config key
``simulator``) caching, extension, single-point targets and the cache check behave.  Every run
uses its own working directory (tests/workflow/smk_helpers.py)."""

import json
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
import xarray as xr
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from smk_helpers import REPO, SNAKEMAKE, sim_lines, smk, write_cfg  # noqa: E402

from undulate.pipeline import catalogue  # noqa: E402

pytestmark = pytest.mark.skipif(SNAKEMAKE is None, reason="snakemake is not installed")
FAKE = {"simulator": "fake_solver:simulate_batch"}


@pytest.mark.parametrize(
    "extra, needle",
    [
        ({"bogus_key": 1}, "bogus_key"),
        ({"numerics": {"N": 0}}, "N"),
        ({"sweeps": {"bad": {"axes": [{"name": "a", "valeus": [1.0]}]}}}, "valeus"),
        ({"simulator": "os:system"}, "not a registered simulator"),  # config is data: nothing is imported
    ],
)
def test_config_errors_stop_before_any_job(tmp_path, extra, needle):
    """A few representative cases end to end; tests/pipeline/test_bad_input.py generates hundreds in-process."""
    results = tmp_path / "results"
    cp = smk(
        tmp_path / "wd",
        "all_figures",
        "--cores",
        "1",
        "--configfile",
        write_cfg(tmp_path, extra),
        "--config",
        f"results_dir={results}",
    )
    assert cp.returncode != 0
    assert needle in cp.stdout + cp.stderr and "Traceback" not in cp.stdout + cp.stderr
    assert not results.exists()  # nothing ran


def _jobs_per_rule(d3dag_stdout):
    """{rule: count} of the jobs in the DAG that `snakemake --d3dag` prints as JSON (its nodes name
    their rule), read as data: the test does not depend on Snakemake's console wording."""
    (graph,) = [json.loads(line) for line in d3dag_stdout.splitlines() if line.startswith('{"nodes"')]
    return dict(Counter(node["value"]["rule"] for node in graph["nodes"]))


def _file_stamps(folder):
    """{path: (size, mtime_ns)} of every file below ``folder``: what a run that has nothing to do leaves alone."""
    return {p: (p.stat().st_size, p.stat().st_mtime_ns) for p in Path(folder).rglob("*") if p.is_file()}


@pytest.mark.slow  # a wall-clock bound on a full-configuration DAG: 46 s under load, a benchmark more than a test
def test_thesis_scale_dag_builds_in_seconds(tmp_path):
    """The full config (~24,000 points) with 20-point chunks (many small jobs, the hard case):
    every registered figure and analysis is a rule of its own, and the DAG still builds fast."""
    cfg = write_cfg(tmp_path, {"chunk_size": 20})
    tic = time.perf_counter()
    cp = smk(
        tmp_path / "wd",
        "all_figures",
        "all_sweeps",
        "--d3dag",
        "--configfile",
        str(REPO / "config" / "config.yaml"),
        cfg,
        "--config",
        f"results_dir={tmp_path / 'r'}",
    )
    elapsed = time.perf_counter() - tic
    assert cp.returncode == 0, cp.stderr[-3000:]
    rules = _jobs_per_rule(cp.stdout)
    assert {fig.id for fig in catalogue.FIGURES} <= set(rules)
    assert {f"analysis_{a.id}" for a in catalogue.ANALYSES} <= set(rules)
    assert {f"dependent_{d.id}" for d in catalogue.DEPENDENT_SWEEPS} <= set(rules)
    assert 500 < rules["simulate_chunk"] < 3000
    assert elapsed < 60, f"thesis-scale DAG took {elapsed:.1f} s"


TINY = {
    **FAKE,
    "sweeps": {
        "tiny": {
            "fixed": {"N": 10, "dt": 0.01, "T": 2.0, "dt_report": 0.02},
            "chunk_size": 2,
            "axes": [{"name": "a", "values": [1.0, 2.0, 3.0]}, {"name": "A0", "values": [6.0, 0.0]}],
        }
    },
}


@pytest.mark.slow  # six workflow runs: ~20 s on an idle machine, 1-2 min on a loaded one
def test_pipeline_with_fake_solver_caches_extends_and_recomputes(tmp_path):
    results = tmp_path / "results"
    log = tmp_path / "sims.log"
    env = {"FAKE_SOLVER_LOG": str(log)}
    wd = tmp_path / "wd"
    target = str(results / "sweeps" / "tiny.nc")
    cfg = write_cfg(tmp_path, TINY)
    args = ("--cores", "2", "--configfile", cfg, "--config", f"results_dir={results}")

    cp = smk(wd, target, *args, env=env)
    assert cp.returncode == 0, cp.stderr[-3000:]
    assert len(sim_lines(log)) == 6

    with xr.open_dataset(target) as ds:
        assert ds.attrs["n_failed"] == 3 and ds.U.shape == (3, 2)

    # second invocation: nothing to do, so no file of the results is written (and nothing simulated)
    before = _file_stamps(results)
    cp = smk(wd, target, *args, env=env)
    assert cp.returncode == 0, cp.stderr[-3000:]
    assert _file_stamps(results) == before and len(sim_lines(log)) == 6

    # one more axis value: only the two new points are simulated
    bigger = yaml.safe_load(yaml.safe_dump(TINY))
    bigger["sweeps"]["tiny"]["axes"][0]["values"].append(4.0)
    cfg2 = write_cfg(tmp_path, bigger, "bigger.yaml")
    cp = smk(wd, target, "--cores", "2", "--configfile", cfg2, "--config", f"results_dir={results}", env=env)
    assert cp.returncode == 0, cp.stderr[-3000:]
    lines = sim_lines(log)
    assert len(lines) == 8 and all(line.split()[4] == "4.0" for line in lines[6:])

    # a single point simulated again on request (points are not rule outputs: `cache forget`)
    from undulate.pipeline.cache import main as cache_main

    with xr.open_dataset(target) as ds:
        pid = str(ds.point_id.values[0, 0])
    assert cache_main(["forget", str(results), pid]) == 0
    assert not Path(target).exists()  # the aggregate holding it is dropped, so the next run rebuilds it
    cp = smk(wd, target, "--cores", "1", "--configfile", cfg2, "--config", f"results_dir={results}", env=env)
    assert cp.returncode == 0, cp.stderr[-3000:]
    assert Path(target).exists()
    assert len(sim_lines(log)) == 9  # that point only


@pytest.mark.slow  # three workflow runs (115 s under load); the verify command itself: test_faults
def test_check_cache_target_reports_and_quarantines(tmp_path):
    """`snakemake check_cache` on a store with one truncated batch record (written here, in-process)."""
    import fake_solver
    from undulate.pipeline import jobs, store
    from undulate.pipeline.sweeps import expand_sweep

    results = tmp_path / "results"
    cfg = write_cfg(tmp_path, TINY)
    sweep = expand_sweep({**yaml.safe_load((REPO / "config" / "config.yaml").read_text()), **TINY}, "tiny")
    for chunk in sweep.chunk_names:
        jobs.run_chunk(sweep, chunk, results, simulate_batch=fake_solver.simulate_batch, batch_size=1)
    victim = store.batch_paths(results, store.linked_batch(results, sweep.point_ids[0]))[0]
    victim.write_bytes(victim.read_bytes()[:100])
    cp = smk(tmp_path / "wd", "check_cache", "--cores", "1", "--configfile", cfg, "--config", f"results_dir={results}")
    assert cp.returncode != 0  # it found something: the job fails, loudly
    assert "5 good, 1 corrupt batches, 0 missing points, 0 orphaned" in cp.stdout + cp.stderr
    report = json.loads((results / "logs" / "check_cache.json").read_text())
    assert report["n_good"] == 5 and [Path(c["file"]).name for c in report["corrupt"]] == [victim.name]
    assert report["orphaned"] == [] and report["checked_references"]
    assert "5 good, 1 corrupt batches" in (results / "logs" / "check_cache.log").read_text()
    assert not victim.exists() and len(list((results / "quarantine").iterdir())) == 1
    cp = smk(tmp_path / "wd", "check_cache", "--cores", "1", "--configfile", cfg, "--config", f"results_dir={results}")
    assert cp.returncode != 0 and "1 missing points" in cp.stdout + cp.stderr  # until a run heals it
    cp = smk(
        tmp_path / "wd",
        str(results / "sweeps" / "tiny.nc"),
        "--cores",
        "1",
        "--configfile",
        cfg,
        "--config",
        f"results_dir={results}",
    )
    assert cp.returncode == 0, cp.stderr[-3000:]
    cp = smk(tmp_path / "wd", "check_cache", "--cores", "1", "--configfile", cfg, "--config", f"results_dir={results}")
    assert cp.returncode == 0, cp.stderr[-3000:]


def test_schema_knows_every_parameter():
    """The schema lists parameter names explicitly (additionalProperties: false): keep it in step."""
    from undulate.model.parameters import parameter_names

    schema = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())
    assert set(schema["$defs"]["parameters"]["properties"]) == set(parameter_names())


def test_parsing_the_workflow_imports_neither_xarray_nor_pandas():
    """Every Snakemake invocation imports what the Snakefile and its rule files import; xarray with pandas
    would add 0.3 s to each (a dry run of the S2 benchmark: 2.71 -> 2.25 s, medians of 5)."""
    import re
    import subprocess

    sources = [REPO / "Snakefile", *sorted((REPO / "workflow" / "rules").glob("*.smk"))]
    imports = sorted(
        {
            line.strip()
            for path in sources
            for line in path.read_text().splitlines()
            if re.match(r"\s*(from|import) undulate", line)
        }
    )
    assert len(imports) >= 5, imports  # the registry, the config, the sweeps, the jobs, the plans
    code = "\n".join([*imports, "import sys", "print(sorted(m for m in ('xarray', 'pandas') if m in sys.modules))"])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO)
    assert out.stdout.strip() == "[]", (out.stdout, imports)
