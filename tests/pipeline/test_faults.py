"""Fault injection on small fake-solver sweeps (issue 10, item 2).

Every test counts simulations through the fake solver's ``FAKE_SOLVER_LOG`` (or a counting
wrapper) and asserts the two numbers that matter: points lost (finished points that had to
be simulated again) = 0 and points recomputed needlessly = 0.  The tests that need separate
processes import this module as the simulator ``test_faults:slow_simulate_batch`` (this
folder on PYTHONPATH), which is the fake solver slowed down by ``$FAULT_DELAY`` seconds per
point so that a kill or a second process lands mid-chunk.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

import fake_solver
from undulate.pipeline import jobs
from undulate.pipeline.aggregate import aggregate_sweep
from undulate.pipeline.cache import verify_cache
from undulate.pipeline.sweeps import expand_sweep

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "workflow"))
from smk_helpers import SNAKEMAKE, sim_lines, smk, smk_command, smk_env, write_cfg  # noqa: E402

needs_snakemake = pytest.mark.skipif(SNAKEMAKE is None, reason="snakemake is not installed")

NUMERICS = {"N": 10, "dt": 0.01, "k": 2, "iterate": False, "T": 2.0, "dt_report": 0.02}
SLOW = "test_faults:slow_simulate_batch"


def slow_simulate_batch(params_list):
    """The fake solver, ``$FAULT_DELAY`` s per point (logged when the point is done)."""
    out = []
    for params in params_list:
        time.sleep(float(os.environ.get("FAULT_DELAY", "0")))
        out.extend(fake_solver.simulate_batch([params]))
    return out


def config(a_values=range(1, 9), chunk_size=8, **top):
    return {"numerics": dict(NUMERICS), "chunk_size": chunk_size, **top,
            "sweeps": {"f": {"axes": [{"name": "a", "values": [float(a) for a in a_values]},
                                      {"name": "A0", "values": [6.0]}]}}}


class Counter:
    """A simulate_batch that counts the points it is given."""

    def __init__(self, inner=fake_solver.simulate_batch):
        self.inner = inner
        self.calls: list = []

    def __call__(self, params):
        self.calls.extend(params)
        return self.inner(params)


def run_sweep(sweep, results, sim, **kw):
    return [jobs.run_chunk(sweep, c, results, simulate_batch=sim, **kw) for c in sweep.chunk_names]


def mtimes(results, ids):
    return {pid: jobs.point_path(results, pid).stat().st_mtime_ns for pid in ids}


# --------------------------------------------------------------------------- kill -9


@needs_snakemake
def test_kill_9_of_the_process_group_mid_chunk_then_resume(tmp_path):
    """Kill snakemake and its job with SIGKILL to the whole group; the rerun simulates only the rest."""
    results, log = tmp_path / "results", tmp_path / "sims.log"
    cfg = write_cfg(tmp_path, config(simulator=SLOW, sim_batch=1))
    env = smk_env({"FAKE_SOLVER_LOG": str(log), "FAULT_DELAY": "0.25"}, pythonpath=(HERE,))
    target = str(results / "sweeps" / "f.nc")
    args = [target, "--cores", "1", "--configfile", cfg, "--config", f"results_dir={results}"]
    proc = subprocess.Popen(smk_command(tmp_path / "wd", *args), cwd=tmp_path, env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while len(sim_lines(log)) < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    simulated_before = len(sim_lines(log))
    time.sleep(0.5)
    assert len(sim_lines(log)) == simulated_before, "a job survived the kill of its process group"
    assert 3 <= simulated_before < 8, "the kill did not land mid-chunk"

    sweep = expand_sweep(config(), "f")
    kept = [pid for pid in sweep.point_ids if jobs.point_path(results, pid).exists()]
    assert all(jobs.verify_point_file(jobs.point_path(results, pid))[0] for pid in kept)  # nothing half-written
    in_flight = simulated_before - len(kept)
    assert 0 <= in_flight <= 1  # sim_batch 1: at most the point being written is lost
    before = mtimes(results, kept)

    # Snakemake's own lock outlives a kill -9: the documented recovery is --unlock, then rerun
    cp = smk(tmp_path / "wd", *args, "--unlock", cwd=tmp_path)
    assert cp.returncode == 0, cp.stderr[-3000:]
    cp = smk(tmp_path / "wd", *args, env={"FAKE_SOLVER_LOG": str(log)}, pythonpath=(HERE,), cwd=tmp_path)
    assert cp.returncode == 0, cp.stderr[-3000:]
    resumed = len(sim_lines(log)) - simulated_before
    points_lost = sum(1 for pid in kept if jobs.point_path(results, pid).stat().st_mtime_ns != before[pid])
    needless = resumed - (len(sweep.point_ids) - len(kept))
    print(f"\nkill -9 after {simulated_before} simulations: {len(kept)} files kept, {in_flight} in flight; "
          f"resume simulated {resumed}; points lost {points_lost}, recomputed needlessly {needless}")
    assert (points_lost, needless) == (0, 0)
    with xr.open_dataset(target) as ds:
        assert int((ds.status == 0).sum()) == 8


# --------------------------------------------------------------------------- bad cached files


def _truncate(path, other):
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _empty(path, other):
    path.write_bytes(b"")


def _foreign_point(path, other):
    shutil.copyfile(other, path)  # another point's (valid) file under this name


def _foreign_file(path, other):
    xr.Dataset({"x": ("i", [1.0, 2.0])}, attrs={"title": "someone else's data"}).to_netcdf(path)


def _stale_numerics(path, other):
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    ds.attrs["numerics_version"] = "0-old"
    path.unlink()
    ds.to_netcdf(path)


@pytest.mark.parametrize("damage", [_truncate, _empty, _foreign_point, _foreign_file, _stale_numerics],
                         ids=["truncated", "empty", "foreign-point", "foreign-file", "stale-numerics"])
def test_bad_cached_file_is_moved_aside_and_only_it_is_simulated_again(tmp_path, damage):
    sweep = expand_sweep(config(range(1, 5), chunk_size=4), "f")
    run_sweep(sweep, tmp_path, Counter())
    victim, other = sweep.point_ids[1], sweep.point_ids[2]
    damage(jobs.point_path(tmp_path, victim), jobs.point_path(tmp_path, other))
    untouched = [pid for pid in sweep.point_ids if pid != victim]
    before = mtimes(tmp_path, untouched)

    sim, chunk_log = Counter(), tmp_path / "chunk.log"
    manifests = run_sweep(sweep, tmp_path, sim, log_file=chunk_log)
    assert [jobs.point_path(tmp_path, victim).stem] == [m for man in manifests for m in man["simulated"]]
    assert len(sim.calls) == 1  # needless recomputations 0
    assert mtimes(tmp_path, untouched) == before  # points lost 0
    quarantined = {pid: why for man in manifests for pid, why in man["quarantined"].items()}
    assert list(quarantined) == [victim] and f"{victim}.nc" in quarantined[victim]
    assert f"bad cached file of point {victim}" in chunk_log.read_text()
    kept = list((tmp_path / "quarantine").iterdir())
    assert len(kept) == 1 and kept[0].name.startswith(f"{victim}.nc.")  # the moved-aside copy
    assert jobs.verify_point_file(jobs.point_path(tmp_path, victim))[0]


def test_cache_verify_reports_and_the_next_run_recovers(tmp_path):
    """Without a chunk job noticing: `cache verify` quarantines, drops what holds the point, reports orphans."""
    cfg = config(range(1, 5), chunk_size=4)
    sweep = expand_sweep(cfg, "f")
    run_sweep(sweep, tmp_path, Counter())
    old = config([9.0])
    old["sweeps"] = {"old": old["sweeps"]["f"]}
    extra = expand_sweep(old, "old")  # a sweep since removed from the config: its point is orphaned
    run_sweep(extra, tmp_path, Counter())
    (tmp_path / "sweeps").mkdir()
    aggregate = tmp_path / "sweeps" / "f.nc"
    aggregate_sweep(sweep, tmp_path).to_netcdf(aggregate)
    victim = sweep.point_ids[0]
    _truncate(jobs.point_path(tmp_path, victim), None)

    dry = verify_cache(tmp_path, cfg, dry_run=True)
    assert (len(dry.good), [p.stem for p, _, _ in dry.corrupt], dry.corrupt[0][2]) == (4, [victim], None)
    assert jobs.point_path(tmp_path, victim).exists() and aggregate.exists()  # a dry run moves nothing

    report = verify_cache(tmp_path, cfg)
    assert [p.stem for p in report.orphaned] == extra.point_ids
    assert not jobs.point_path(tmp_path, victim).exists() and report.corrupt[0][2].exists()
    assert aggregate in report.invalidated and not aggregate.exists()  # so the workflow rebuilds it
    assert "4 good, 1 corrupt, 1 orphaned" in report.summary()
    sim = Counter()
    run_sweep(sweep, tmp_path, sim)
    assert len(sim.calls) == 1 and verify_cache(tmp_path, cfg).corrupt == []


def test_cache_verify_command_line(tmp_path, capsys):
    from undulate.pipeline.cache import main

    sweep = expand_sweep(config(range(1, 3), chunk_size=2), "f")
    run_sweep(sweep, tmp_path, Counter())
    _empty(jobs.point_path(tmp_path, sweep.point_ids[0]), None)
    assert main(["verify", str(tmp_path), "--dry-run"]) == 1
    assert "1 good, 1 corrupt" in capsys.readouterr().out
    assert main(["verify", str(tmp_path), "--json", str(tmp_path / "r.json")]) == 0
    assert json.loads((tmp_path / "r.json").read_text())["corrupt"][0]["reason"] == "empty file"
    assert main(["verify", str(tmp_path / "nowhere")]) == 2
    assert "no results directory" in capsys.readouterr().err


# --------------------------------------------------------------------------- solver exception


def test_solver_exception_is_a_failed_point_and_the_sweep_completes(tmp_path):
    def buggy(params):
        if any(p.a == 3.0 for p in params):
            raise FloatingPointError("solver bug: singular Jacobian")  # not a SimulationFailure
        return fake_solver.simulate_batch(params)

    sweep = expand_sweep(config(range(1, 7), chunk_size=3), "f")
    sim = Counter(buggy)
    manifests = run_sweep(sweep, tmp_path, sim, log_file=tmp_path / "chunk.log")
    assert sum(m["n_points"] for m in manifests) == 6 and sum(m["counts"]["failed"] for m in manifests) == 1
    ds = aggregate_sweep(sweep, tmp_path)
    failed = ds.sel(a=3.0, A0=6.0)
    assert int(failed.status) == jobs.STATUS_CODES["failed"] and bool(failed.U.isnull())
    assert "FloatingPointError: solver bug: singular Jacobian" in str(failed.message.values)
    assert int((ds.status == 0).sum()) == 5
    assert "failed point" in (tmp_path / "chunk.log").read_text()
    # the failure is cached like a result: a rerun simulates nothing
    again = Counter(buggy)
    run_sweep(sweep, tmp_path, again)
    assert again.calls == []


# --------------------------------------------------------------------------- unwritable results/


def test_results_dir_below_a_file_fails_before_any_simulation(tmp_path):
    (tmp_path / "a_file").write_text("not a directory")
    sweep = expand_sweep(config(range(1, 3), chunk_size=2), "f")
    sim = Counter()
    with pytest.raises(jobs.ResultsDirError, match="not writable.*nothing was simulated"):
        run_sweep(sweep, tmp_path / "a_file" / "results", sim)
    with pytest.raises(jobs.ResultsDirError, match="not a directory"):
        jobs.check_results_dir(tmp_path / "a_file" / "results")
    assert sim.calls == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes through permission bits")
def test_read_only_points_folder_fails_before_any_simulation(tmp_path):
    (tmp_path / "points").mkdir()
    (tmp_path / "points").chmod(0o555)
    sim = Counter()
    try:
        with pytest.raises(jobs.ResultsDirError, match="not writable"):
            run_sweep(expand_sweep(config(range(1, 3)), "f"), tmp_path, sim)
    finally:
        (tmp_path / "points").chmod(0o755)
    assert sim.calls == []


@needs_snakemake
def test_workflow_refuses_an_unwritable_results_dir_in_one_line(tmp_path):
    (tmp_path / "a_file").write_text("")
    results, log = tmp_path / "a_file" / "results", tmp_path / "sims.log"
    cp = smk(tmp_path / "wd", str(results / "sweeps" / "f.nc"), "--cores", "1", "--configfile",
             write_cfg(tmp_path, config(simulator="fake_solver:simulate_batch")),
             "--config", f"results_dir={results}", env={"FAKE_SOLVER_LOG": str(log)})
    assert cp.returncode != 0
    out = cp.stdout + cp.stderr
    assert "results directory" in out and "cannot be written" in out and "NotADirectoryError" not in out
    assert sim_lines(log) == []


# --------------------------------------------------------------------------- concurrency

_RUN_CHUNKS = """
import json, sys, yaml
from undulate.pipeline import jobs
from undulate.pipeline.sweeps import expand_sweep
cfg = yaml.safe_load(open(sys.argv[1]))
sweep = expand_sweep(cfg, "f")
out = [jobs.run_chunk(sweep, c, sys.argv[2], simulator=cfg["simulator"], batch_size=1)["simulated"]
       for c in sweep.chunk_names]
print(json.dumps(sum(out, [])))
"""


def test_two_processes_on_the_same_results_simulate_each_point_once(tmp_path):
    """Per-point locks: the second process skips points in flight, waits for them, reuses the files."""
    results, log = tmp_path / "results", tmp_path / "sims.log"
    cfg = write_cfg(tmp_path, config(simulator=SLOW))
    env = smk_env({"FAKE_SOLVER_LOG": str(log), "FAULT_DELAY": "0.15"}, pythonpath=(HERE,))
    procs = [subprocess.Popen([sys.executable, "-c", _RUN_CHUNKS, cfg, str(results)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outputs = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), [err[-2000:] for _, err in outputs]
    mine, theirs = (set(json.loads(out.splitlines()[-1])) for out, _ in outputs)
    sweep = expand_sweep(config(), "f")
    assert len(sim_lines(log)) == 8 and not mine & theirs and mine | theirs == set(sweep.point_ids)
    assert mine and theirs  # both did work: they really ran at the same time
    assert verify_cache(results).corrupt == [] and not list((results / "points").glob(".*.part"))


@pytest.mark.slow  # two concurrent workflow runs; the lock logic itself is tested by the two-process test above
@needs_snakemake
def test_two_workflow_invocations_at_once_share_the_work_and_corrupt_nothing(tmp_path):
    """Two `snakemake` runs (own working dirs, as on two machines) on one results/ at the same time."""
    results, log = tmp_path / "results", tmp_path / "sims.log"
    cfg = write_cfg(tmp_path, config(simulator=SLOW, sim_batch=1))
    target = str(results / "sweeps" / "f.nc")
    env = smk_env({"FAKE_SOLVER_LOG": str(log), "FAULT_DELAY": "0.2"}, pythonpath=(HERE,))
    procs = [subprocess.Popen(smk_command(tmp_path / f"wd{i}", target, "--cores", "1", "--configfile", cfg,
                                          "--config", f"results_dir={results}"),
                              cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
             for i in range(2)]
    outputs = [p.communicate(timeout=240)[0] for p in procs]
    assert all(p.returncode == 0 for p in procs), [out[-2000:] for out in outputs]
    assert len(sim_lines(log)) == 8  # needless recomputations 0
    assert verify_cache(results).corrupt == []
    with xr.open_dataset(target) as ds:
        assert int((ds.status == 0).sum()) == 8


def test_two_sweeps_sharing_points_in_two_processes_simulate_each_shared_point_once(tmp_path):
    """Sweeps g (a = 1..6) and h (a = 3..8) in two processes at once: the 4 shared points run once."""
    results, log = tmp_path / "results", tmp_path / "sims.log"
    cfg = config(simulator=SLOW)
    axis = cfg["sweeps"].pop("f")["axes"]
    configs = []
    for name, values in (("g", [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]), ("h", [3.0, 4.0, 5.0, 6.0, 7.0, 8.0])):
        one = {**cfg, "sweeps": {"f": {"axes": [{**axis[0], "values": values}, axis[1]]}}}
        configs.append(write_cfg(tmp_path, one, f"{name}.yaml"))
    env = smk_env({"FAKE_SOLVER_LOG": str(log), "FAULT_DELAY": "0.15"}, pythonpath=(HERE,))
    procs = [subprocess.Popen([sys.executable, "-c", _RUN_CHUNKS, c, str(results / "r")], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for c in configs]
    outputs = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), [err[-2000:] for _, err in outputs]
    assert sorted(float(line.split()[4]) for line in sim_lines(log)) == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
    assert verify_cache(results / "r").corrupt == []


@pytest.mark.slow  # the same through one workflow run with two parallel chunk jobs
@needs_snakemake
def test_two_sweeps_sharing_points_simulate_each_shared_point_once(tmp_path):
    """Sweeps g (a = 1..6) and h (a = 3..8) run in parallel jobs; the 4 shared points run once."""
    results, log = tmp_path / "results", tmp_path / "sims.log"
    cfg = config(simulator=SLOW, sim_batch=1)
    axis = cfg["sweeps"].pop("f")["axes"]
    cfg["sweeps"]["g"] = {"axes": [{**axis[0], "values": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]}, axis[1]]}
    cfg["sweeps"]["h"] = {"axes": [{**axis[0], "values": [3.0, 4.0, 5.0, 6.0, 7.0, 8.0]}, axis[1]]}
    cp = smk(tmp_path / "wd", str(results / "sweeps" / "g.nc"), str(results / "sweeps" / "h.nc"), "--cores", "2",
             "--configfile", write_cfg(tmp_path, cfg), "--config", f"results_dir={results}",
             env={"FAKE_SOLVER_LOG": str(log), "FAULT_DELAY": "0.2"}, pythonpath=(HERE,), cwd=tmp_path)
    assert cp.returncode == 0, cp.stderr[-3000:]
    a_values = sorted(float(line.split()[4]) for line in sim_lines(log))
    assert a_values == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
    with xr.open_dataset(results / "sweeps" / "g.nc") as g, xr.open_dataset(results / "sweeps" / "h.nc") as h:
        shared = g.sel(a=[3.0, 4.0, 5.0, 6.0])
        assert (shared.point_id.values == h.sel(a=[3.0, 4.0, 5.0, 6.0]).point_id.values).all()
        assert (shared.U.values == h.sel(a=[3.0, 4.0, 5.0, 6.0]).U.values).all()
