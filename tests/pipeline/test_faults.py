"""Fault injection on small fake-solver sweeps (issue 10, item 2).

Every test counts simulations through the fake solver's ``FAKE_SOLVER_LOG`` (or a counting
wrapper) and asserts the two numbers that matter: points lost (finished points that had to
be simulated again) = 0 and points recomputed needlessly = 0.  The tests that need separate
processes get this module registered as the simulator ``test_faults:slow_simulate_batch`` (this
folder on PYTHONPATH, the module named in ``$UNDULATE_PLUGINS``), which is the fake solver slowed down by ``$FAULT_DELAY`` seconds per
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
from undulate.model.results import Status
from undulate.pipeline import jobs, store
from undulate.pipeline.aggregate import aggregate_sweep
from undulate.pipeline.cache import verify_cache
from undulate.pipeline.chunking import chunk_marker_path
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


jobs.register_simulator(SLOW, slow_simulate_batch)
PLUGINS = {"UNDULATE_PLUGINS": "fake_solver,test_faults"}  # job processes import these, which register


def config(a_values=range(1, 9), chunk_size=8, fields="none", **top):
    return {
        "numerics": dict(NUMERICS),
        "chunk_size": chunk_size,
        **top,
        "sweeps": {
            "f": {
                "fields": fields,
                "axes": [{"name": "a", "values": [float(a) for a in a_values]}, {"name": "A0", "values": [6.0]}],
            }
        },
    }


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
    """Which batch holds each point (a point stored again moves to a new batch)."""
    return {pid: store.linked_batch(results, pid) for pid in ids}


def record_of(results, pid):
    return store.batch_paths(results, store.linked_batch(results, pid))[0]


def fields_of(results, pid):
    return store.batch_paths(results, store.linked_batch(results, pid))[1]


def stored_ok(results, pid):
    try:
        return store.lookup(results, pid) is not None
    except store.CorruptBatch:
        return False


# --------------------------------------------------------------------------- kill -9


@needs_snakemake
def test_kill_9_of_the_process_group_mid_chunk_then_resume(tmp_path):
    """Kill snakemake and its job with SIGKILL to the whole group; the rerun simulates only the rest."""
    results, log = tmp_path / "results", tmp_path / "sims.log"
    cfg = write_cfg(tmp_path, config(simulator=SLOW, sim_batch=1))
    env = smk_env({"FAKE_SOLVER_LOG": str(log), "FAULT_DELAY": "0.25", **PLUGINS}, pythonpath=(HERE,))
    target = str(results / "sweeps" / "f.nc")
    args = [target, "--cores", "1", "--configfile", cfg, "--config", f"results_dir={results}"]
    proc = subprocess.Popen(
        smk_command(tmp_path / "wd", *args),
        cwd=tmp_path,
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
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
    kept = [pid for pid in sweep.point_ids if store.linked_batch(results, pid)]
    assert all(stored_ok(results, pid) for pid in kept)  # nothing half-written
    in_flight = simulated_before - len(kept)
    assert 0 <= in_flight <= 1  # sim_batch 1: at most the point being written is lost
    before = mtimes(results, kept)

    # Snakemake's own lock outlives a kill -9: the documented recovery is --unlock, then rerun
    cp = smk(tmp_path / "wd", *args, "--unlock", env=PLUGINS, pythonpath=(HERE,), cwd=tmp_path)
    assert cp.returncode == 0, cp.stderr[-3000:]
    cp = smk(tmp_path / "wd", *args, env={"FAKE_SOLVER_LOG": str(log), **PLUGINS}, pythonpath=(HERE,), cwd=tmp_path)
    assert cp.returncode == 0, cp.stderr[-3000:]
    resumed = len(sim_lines(log)) - simulated_before
    points_lost = sum(1 for pid in kept if store.linked_batch(results, pid) != before[pid])
    needless = resumed - (len(sweep.point_ids) - len(kept))
    print(
        f"\nkill -9 after {simulated_before} simulations: {len(kept)} files kept, {in_flight} in flight; "
        f"resume simulated {resumed}; points lost {points_lost}, recomputed needlessly {needless}"
    )
    assert (points_lost, needless) == (0, 0)
    with xr.open_dataset(target) as ds:
        assert int((ds.status == 0).sum()) == 8


# --------------------------------------------------------------------------- bad cached files


def _rewrite_record(path, edit):
    """Rewrite a batch record through ``edit(body)`` with a valid checksum (a deliberate edit)."""
    line = path.read_bytes().split(b"\n")[0]
    body = json.loads(line)
    edit(body)
    path.write_bytes(store.record_bytes(body))


def _truncate_fields(results, victim, other):
    data = fields_of(results, victim).read_bytes()
    fields_of(results, victim).write_bytes(data[: len(data) // 2])


def _truncate_record(results, victim, other):
    data = record_of(results, victim).read_bytes()
    record_of(results, victim).write_bytes(data[: len(data) // 2])


def _empty(results, victim, other):
    record_of(results, victim).write_bytes(b"")


def _foreign_record(results, victim, other):
    shutil.copyfile(record_of(results, other), record_of(results, victim))  # another batch's (valid) record


def _foreign_fields(results, victim, other):
    fields_of(results, victim).unlink()
    xr.Dataset({"x": ("i", [1.0, 2.0])}, attrs={"title": "someone else's data"}).to_netcdf(fields_of(results, victim))


def _stale_numerics(results, victim, other):
    _rewrite_record(record_of(results, victim), lambda body: body.update(numerics_version="0-old"))


def _edited_physics(results, victim, other):
    """U = 1000 and W = -5, checksum recomputed: only the plausibility checks can refuse it."""

    def edit(body):
        body["points"][0]["scalars"].update(U=1000.0, W=-5.0)

    _rewrite_record(record_of(results, victim), edit)


def _index_to_foreign(results, victim, other):
    link = store.index_dir(results) / victim
    link.unlink()
    os.symlink(store.linked_batch(results, other), link)  # the index names a batch without the point


DAMAGE = [
    _truncate_fields,
    _truncate_record,
    _empty,
    _foreign_record,
    _foreign_fields,
    _stale_numerics,
    _edited_physics,
    _index_to_foreign,
]


@pytest.mark.parametrize("damage", DAMAGE, ids=[d.__name__.lstrip("_") for d in DAMAGE])
def test_bad_stored_batch_is_moved_aside_and_only_its_point_is_simulated_again(tmp_path, damage, capfd):
    sweep = expand_sweep(config(range(1, 5), chunk_size=4, fields=["kappa"]), "f")
    run_sweep(sweep, tmp_path, Counter(), batch_size=1)  # one batch per point
    victim, other = sweep.point_ids[1], sweep.point_ids[2]
    bad_record = record_of(tmp_path, victim)
    damage(tmp_path, victim, other)
    store._VERIFIED.clear()  # as a new job process
    untouched = [pid for pid in sweep.point_ids if pid != victim]
    before = mtimes(tmp_path, untouched)

    sim, chunk_log = Counter(), tmp_path / "chunk.log"
    manifests = run_sweep(sweep, tmp_path, sim, log_file=chunk_log, batch_size=1)
    assert [victim] == [m for man in manifests for m in man["simulated"]]
    assert len(sim.calls) == 1  # needless recomputations 0
    assert mtimes(tmp_path, untouched) == before  # points lost 0
    quarantined = {pid: why for man in manifests for pid, why in man["quarantined"].items()}
    assert list(quarantined) == [victim]
    assert f"bad stored batch of point {victim}" in chunk_log.read_text()
    err = capfd.readouterr().err
    assert f"stored point {victim} is bad" in err and "python -m undulate cache verify" in err  # loud
    if damage is not _index_to_foreign:  # there the damaged thing is the link; the batch it names is another's
        assert bad_record.name in quarantined[victim]
        kept = sorted(p.name for p in (tmp_path / "quarantine").iterdir())
        assert kept and all(name.startswith(bad_record.stem) for name in kept)  # the moved-aside batch
    assert stored_ok(tmp_path, victim)


def test_edited_point_is_refused_by_the_plausibility_checks(tmp_path):
    sweep = expand_sweep(config(range(1, 2), chunk_size=1), "f")
    run_sweep(sweep, tmp_path, Counter())
    pid = sweep.point_ids[0]
    _edited_physics(tmp_path, pid, None)
    store._VERIFIED.clear()
    with pytest.raises(store.CorruptBatch, match="negative actuation work W = -5.0"):
        store.lookup(tmp_path, pid)
    for status, scalars, needle in (
        ("ok", {"U": 0.1, "W": 1.0, "D_I": 0.2, "D_F": -1.2}, "positive internal dissipation"),
        ("ok", {"U": 0.1, "W": 1.0, "D_I": -0.2, "D_F": 0.1}, "positive fluid dissipation"),
        ("ok", {"U": None, "W": 1.0, "D_I": -0.5, "D_F": -0.5}, "U = nan is not finite"),
        ("ok", {"U": 0.1, "W": 1.0, "D_I": -0.5, "D_F": -0.5, "V_change": 5.0}, "energy balance"),
        ("diverged", {"U": 0.3}, "carries a finite U"),
    ):
        assert needle in store.implausible(status, scalars)
    assert store.implausible("retried", {"U": 0.1, "W": 1.0, "D_I": -0.5, "D_F": -0.5, "V_change": 0.0}) is None


FLIP_SCRIPT = """
import json, shutil, sys
from pathlib import Path
import numpy as np
from undulate.pipeline import store
results, pids, n = Path(sys.argv[1]), json.loads(sys.argv[2]), int(sys.argv[3])
record, fields = store.batch_paths(results, store.linked_batch(results, pids[0]))
pristine = {p: p.read_bytes() for p in (record, fields)}
rng = np.random.default_rng(20261217)
tried = caught = 0
for i in range(n):
    path = (record, fields)[i % 2]
    data = bytearray(pristine[path])
    offset = int(rng.integers(len(data)))
    data[offset] ^= 1 << int(rng.integers(8))  # one flipped bit
    path.write_bytes(bytes(data))
    store._VERIFIED.clear()
    tried += 1
    try:
        datasets = dict(store.load_points(results, pids))
    except store.CorruptBatch:
        caught += 1
    else:
        print("NOT CAUGHT", path.name, offset, file=sys.stderr)
    for p, raw in pristine.items():
        p.write_bytes(raw)
store._VERIFIED.clear()
assert all(ds is not None for ds in dict(store.load_points(results, pids)).values())  # pristine reads back
print(json.dumps({"tried": tried, "caught": caught, "record_bytes": len(pristine[record]),
                  "fields_bytes": len(pristine[fields])}))
"""


def test_every_flipped_byte_of_a_stored_batch_is_caught_without_a_crash(tmp_path):
    """400 seeded single-bit flips, alternately in the record and the fields file of one batch;
    in a separate process, so a crash (a segfault in the HDF5 library) would show as its exit status."""
    sweep = expand_sweep(config(range(1, 5), chunk_size=4, fields=["kappa", "r2"]), "f")
    run_sweep(sweep, tmp_path, Counter())
    assert len({store.linked_batch(tmp_path, pid) for pid in sweep.point_ids}) == 1  # one batch of 4 points
    cp = subprocess.run(
        [sys.executable, "-c", FLIP_SCRIPT, str(tmp_path), json.dumps(sweep.point_ids), "400"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert cp.returncode == 0, f"crashed with exit status {cp.returncode}: {cp.stderr[-2000:]}"
    outcome = json.loads(cp.stdout.splitlines()[-1])
    print(f"\nbyte flips: {outcome}")
    assert outcome["tried"] == 400 and outcome["caught"] == 400, cp.stderr[-2000:]


def test_cache_verify_reports_and_the_next_run_recovers(tmp_path):
    """Without a chunk job noticing: `cache verify` quarantines, drops what holds the point, reports orphans."""
    cfg = config(range(1, 5), chunk_size=4, fields=["kappa"])
    sweep = expand_sweep(cfg, "f")
    run_sweep(sweep, tmp_path, Counter(), batch_size=1)
    old = config([9.0])
    old["sweeps"] = {"old": old["sweeps"]["f"]}
    extra = expand_sweep(old, "old")  # a sweep since removed from the config: its point is orphaned
    run_sweep(extra, tmp_path, Counter())
    (tmp_path / "sweeps").mkdir()
    aggregate = tmp_path / "sweeps" / "f.nc"
    aggregate_sweep(sweep, tmp_path).to_netcdf(aggregate)
    victim = sweep.point_ids[0]
    record, fields = record_of(tmp_path, victim), fields_of(tmp_path, victim)
    _truncate_fields(tmp_path, victim, None)

    dry = verify_cache(tmp_path, cfg, dry_run=True)
    assert (len(dry.good), [p.stem for p, _, _, _ in dry.corrupt], dry.corrupt[0][2]) == (4, [record.stem], None)
    assert dry.corrupt[0][3] == [victim] and dry.found
    assert record.exists() and fields.exists() and aggregate.exists()  # a dry run moves nothing

    report = verify_cache(tmp_path, cfg)
    assert report.orphaned == extra.point_ids
    assert not record.exists() and not fields.exists() and all(p.exists() for p in report.corrupt[0][2])
    assert aggregate in report.invalidated and not aggregate.exists()  # so the workflow rebuilds it
    assert "4 good, 1 corrupt batches, 0 missing points, 1 orphaned" in report.summary()
    again = verify_cache(tmp_path, cfg)  # the victim's link now leads nowhere: missing, reported again
    assert again.missing == [victim] and again.found
    sim = Counter()
    run_sweep(sweep, tmp_path, sim)
    assert len(sim.calls) == 1
    final = verify_cache(tmp_path, cfg)
    assert (final.corrupt, final.missing, final.found) == ([], [], False)


def test_cache_verify_command_line(tmp_path, capsys, monkeypatch):
    from undulate.pipeline.cache import main

    sweep = expand_sweep(config(range(1, 3), chunk_size=2), "f")
    run_sweep(sweep, tmp_path, Counter(), batch_size=1)
    _empty(tmp_path, sweep.point_ids[0], None)
    assert main(["verify", str(tmp_path), "--dry-run"]) == 1
    assert "1 good, 1 corrupt batches" in capsys.readouterr().out
    assert main(["verify", str(tmp_path), "--json", str(tmp_path / "r.json")]) == 1  # found something: non-zero
    assert json.loads((tmp_path / "r.json").read_text())["corrupt"][0]["reason"] == "empty record"
    assert main(["verify", str(tmp_path / "nowhere")]) == 2
    assert "no results directory" in capsys.readouterr().err
    run_sweep(sweep, tmp_path, Counter())  # healed
    assert main(["verify", str(tmp_path)]) == 0
    # configs are read as Snakemake reads them: config/config.yaml first, then --configfile over it
    repo = HERE.parents[1]
    monkeypatch.chdir(repo)
    smoke_only = tmp_path / "smoke_only.yaml"
    smoke_only.write_text("chunk_size: 18\n")  # names no sweeps: alone it would fail
    assert main(["verify", str(tmp_path), "--configfile", str(smoke_only)]) == 0
    assert "orphaned" in capsys.readouterr().out


def test_forget_simulates_exactly_those_points_again(tmp_path, capsys):
    from undulate.pipeline.cache import main

    sweep = expand_sweep(config(range(1, 4), chunk_size=4), "f")
    manifests = run_sweep(sweep, tmp_path, Counter())
    manifest = chunk_marker_path(tmp_path, "f", sweep.chunk_names[0])
    assert main(["forget", str(tmp_path), sweep.point_ids[0]]) == 0
    assert not manifest.exists() and "forgot 1 points" in capsys.readouterr().out
    sim = Counter()
    run_sweep(sweep, tmp_path, sim)
    assert [p.a for p in sim.calls] == [sweep.point(sweep.point_ids[0]).params.a] and manifests


def test_forget_names_the_removed_aggregate_among_the_targets_to_rebuild(tmp_path, capsys):
    """Snakemake does not rebuild a missing intermediate file whose consumers are up to date (a full
    run reported "Nothing to be done" after a forget), so the command printed requests the aggregate."""
    from undulate.pipeline.cache import main

    sweep = expand_sweep(config(range(1, 4), chunk_size=4), "f")
    run_sweep(sweep, tmp_path, Counter())
    aggregate = tmp_path / "sweeps" / "f.nc"
    aggregate.parent.mkdir(parents=True, exist_ok=True)
    aggregate_sweep(sweep, tmp_path).to_netcdf(aggregate)
    assert main(["forget", str(tmp_path), sweep.point_ids[0]]) == 0
    command = capsys.readouterr().out.splitlines()[-1].split("with: ", 1)[1]
    assert not aggregate.exists()
    assert command.startswith("snakemake ") and str(aggregate.resolve()) in command.split()


# --------------------------------------------------------------------------- transient failures


@pytest.mark.parametrize(
    "error",
    [MemoryError("cannot allocate"), KeyboardInterrupt(), OSError(28, "No space left")],
    ids=["MemoryError", "KeyboardInterrupt", "OSError"],
)
def test_a_transient_failure_is_never_stored_as_a_failed_point(tmp_path, error):
    def flaky(params):
        if any(p.a == 2.0 for p in params):
            raise error
        return fake_solver.simulate_batch(params)

    sweep = expand_sweep(config(range(1, 4), chunk_size=4), "f")
    with pytest.raises(type(error)):
        run_sweep(sweep, tmp_path, Counter(flaky))
    stored = {pid: store.lookup(tmp_path, pid) for pid in sweep.point_ids}
    a2 = [pid for pid in sweep.point_ids if sweep.point(pid).params.a == 2.0][0]
    assert stored[a2] is None  # not a permanent failure: the next run simulates it
    assert not chunk_marker_path(tmp_path, "f", sweep.chunk_names[0]).exists()
    sim = Counter()
    run_sweep(sweep, tmp_path, sim)
    assert a2 in {p.point_id for p in [sweep.point(pid) for pid in sweep.point_ids]}
    assert 2.0 in [p.a for p in sim.calls] and store.lookup(tmp_path, a2).status == "ok"


def test_a_batch_too_big_for_memory_is_split_into_single_points(tmp_path):
    def small_memory(params):
        if len(params) > 1:
            raise MemoryError("batch too big")
        return fake_solver.simulate_batch(params)

    sweep = expand_sweep(config(range(1, 4), chunk_size=4), "f")
    manifests = run_sweep(sweep, tmp_path, Counter(small_memory))
    assert sum(m["counts"]["ok"] for m in manifests) == 3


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
    assert int(failed.status) == Status.FAILED and bool(failed.U.isnull())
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
    cp = smk(
        tmp_path / "wd",
        str(results / "sweeps" / "f.nc"),
        "--cores",
        "1",
        "--configfile",
        write_cfg(tmp_path, config(simulator="fake_solver:simulate_batch")),
        "--config",
        f"results_dir={results}",
        env={"FAKE_SOLVER_LOG": str(log)},
    )
    assert cp.returncode != 0
    out = cp.stdout + cp.stderr
    assert "results directory" in out and "cannot be written" in out and "NotADirectoryError" not in out
    assert sim_lines(log) == []


# --------------------------------------------------------------------------- concurrency

_RUN_CHUNKS = """
import json, os, pathlib, sys, time, yaml
from undulate.pipeline import jobs
from undulate.pipeline.sweeps import expand_sweep
cfg = yaml.safe_load(open(sys.argv[1]))
sweep = expand_sweep(cfg, "f")
# start line: both processes begin simulating together, however long each took to start up
barrier = pathlib.Path(sys.argv[3])
(barrier / str(os.getpid())).touch()
deadline = time.monotonic() + 60
while len(list(barrier.iterdir())) < 2 and time.monotonic() < deadline:
    time.sleep(0.01)
out = [jobs.run_chunk(sweep, c, sys.argv[2], simulator=cfg["simulator"], batch_size=1)["simulated"]
       for c in sweep.chunk_names]
print(json.dumps(sum(out, [])))
"""


def test_two_processes_on_the_same_results_simulate_each_point_once(tmp_path):
    """Per-point locks: the second process skips points in flight, waits for them, reuses the files."""
    results, log = tmp_path / "results", tmp_path / "sims.log"
    cfg = write_cfg(tmp_path, config(simulator=SLOW))
    env = smk_env({"FAKE_SOLVER_LOG": str(log), "FAULT_DELAY": "0.15", **PLUGINS}, pythonpath=(HERE,))
    barrier = tmp_path / "started"
    barrier.mkdir()
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _RUN_CHUNKS, cfg, str(results), str(barrier)],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    outputs = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), [err[-2000:] for _, err in outputs]
    mine, theirs = (set(json.loads(out.splitlines()[-1])) for out, _ in outputs)
    sweep = expand_sweep(config(), "f")
    assert len(sim_lines(log)) == 8 and not mine & theirs and mine | theirs == set(sweep.point_ids)
    assert mine and theirs  # both did work: they really ran at the same time
    assert verify_cache(results).corrupt == [] and not list((results / "points").rglob(".*.part"))


@pytest.mark.slow  # two concurrent workflow runs; the lock logic itself is tested by the two-process test above
@needs_snakemake
def test_two_workflow_invocations_at_once_share_the_work_and_corrupt_nothing(tmp_path):
    """Two `snakemake` runs (own working dirs, as on two machines) on one results/ at the same time."""
    results, log = tmp_path / "results", tmp_path / "sims.log"
    cfg = write_cfg(tmp_path, config(simulator=SLOW, sim_batch=1))
    target = str(results / "sweeps" / "f.nc")
    env = smk_env({"FAKE_SOLVER_LOG": str(log), "FAULT_DELAY": "0.2", **PLUGINS}, pythonpath=(HERE,))
    procs = [
        subprocess.Popen(
            smk_command(
                tmp_path / f"wd{i}", target, "--cores", "1", "--configfile", cfg, "--config", f"results_dir={results}"
            ),
            cwd=tmp_path,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        for i in range(2)
    ]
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
    env = smk_env({"FAKE_SOLVER_LOG": str(log), "FAULT_DELAY": "0.15", **PLUGINS}, pythonpath=(HERE,))
    barrier = tmp_path / "started"
    barrier.mkdir()
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _RUN_CHUNKS, c, str(results / "r"), str(barrier)],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for c in configs
    ]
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
    cp = smk(
        tmp_path / "wd",
        str(results / "sweeps" / "g.nc"),
        str(results / "sweeps" / "h.nc"),
        "--cores",
        "2",
        "--configfile",
        write_cfg(tmp_path, cfg),
        "--config",
        f"results_dir={results}",
        env={"FAKE_SOLVER_LOG": str(log), "FAULT_DELAY": "0.2", **PLUGINS},
        pythonpath=(HERE,),
        cwd=tmp_path,
    )
    assert cp.returncode == 0, cp.stderr[-3000:]
    a_values = sorted(float(line.split()[4]) for line in sim_lines(log))
    assert a_values == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
    with xr.open_dataset(results / "sweeps" / "g.nc") as g, xr.open_dataset(results / "sweeps" / "h.nc") as h:
        shared = g.sel(a=[3.0, 4.0, 5.0, 6.0])
        assert (shared.point_id.values == h.sel(a=[3.0, 4.0, 5.0, 6.0]).point_id.values).all()
        assert (shared.U.values == h.sel(a=[3.0, 4.0, 5.0, 6.0]).U.values).all()
