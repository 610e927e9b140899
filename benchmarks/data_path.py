"""Per-point cost of the data path (store, verify, kinematics) against the previous release.

Simulates 256 points of sweep S2 (config/config.yaml, default numerics: every 7th point of the
61 x 31 grid) once, then times, in fresh processes alternating previous (A) and current (B),
median of ``--repeats`` (>= 3) each:

write       storing the 256 simulated points (batch_size 64, as config.yaml's sim_batch);
verify      a second pass over the same points, all cached, in a new process state (what a
            rerun pays before it knows nothing needs simulating);
kinematics  the data path of the wave kinematics: previous = reopening each point file; current =
            the per-point views of a batch's fields while in memory (what simulate jobs do), and,
            after an edit of the kinematics code, reading the stored fields back (one file per batch);
estimator   the kinematics estimators themselves (`analysis.waves.point_kinematics` of each version,
            not part of the data path; printed for scale).

It prints the numerics, the per-point milliseconds and ratios, and that U, W and the kinematics
agree between the two versions.  The previous release is extracted with `git archive` into a
temporary directory.

Usage: python benchmarks/data_path.py [--repeats 3] [--previous cb4c10c] [--points 256] [--results PICKLE]
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BATCH = 64


def _sweep(n_points: int):
    import yaml

    import undulate.pipeline  # noqa: F401  (registers the derived rules)
    from undulate.pipeline.sweeps import expand_sweep

    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    sweep = expand_sweep(config, "S2")
    return config, sweep, sweep.points[::7][:n_points]


def _simulate(n_points: int, path: Path) -> dict:
    from undulate.model.solver import simulate_batch

    config, sweep, points = _sweep(n_points)
    tic = _now()
    results = []
    for i in range(0, len(points), BATCH):
        results += simulate_batch([p.params for p in points[i : i + BATCH]])
    sim = time.perf_counter() - tic[0]
    with open(path, "wb") as fh:
        pickle.dump({p.point_id: r for p, r in zip(points, results)}, fh, protocol=pickle.HIGHEST_PROTOCOL)
    return {
        "numerics": config["numerics"],
        "fields": sweep.fields.to_dict(),
        "n_points": len(points),
        "simulation_ms_per_point": 1e3 * sim / len(points),
    }


def _now() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def _put(out: dict, key: str, tic: tuple[float, float], sim_wall: float = 0.0) -> None:
    """Wall and CPU seconds since ``tic`` (CPU: this process only, what a loaded machine does not inflate)."""
    wall, cpu = _now()
    out[key] = wall - tic[0] - sim_wall
    out[f"{key}_cpu"] = cpu - tic[1]


def _drop_unknown_scalars(results) -> None:
    """Results simulated by the current code carry scalars the previous release cannot write
    (``cpu_time_s`` is newer than cb4c10c): keep only those it has metadata for."""
    from undulate.model import results as previous_results

    known = previous_results._SCALAR_META
    for result in results:
        scalars = getattr(result, "_scalars", None)
        if scalars is not None:
            for name in [name for name in scalars if name not in known]:
                del scalars[name]


def _child(version: str, pickle_path: str, workdir: str) -> None:
    """One measurement in this process (``version`` is "previous" or "current")."""
    import numpy as np

    from undulate.analysis.waves import point_kinematics
    from undulate.pipeline import jobs

    _, sweep, points = _sweep(10**9)
    with open(pickle_path, "rb") as fh:
        results = pickle.load(fh)
    points = [p for p in points if p.point_id in results]
    n = len(points)
    if version == "previous":
        _drop_unknown_scalars(results.values())

    def lookup(params_list):
        from undulate.pipeline.identity import point_id

        return [results[point_id(p)] for p in params_list]

    results_dir = Path(workdir)
    out: dict = {"version": version, "n": n}
    tic = _now()
    first = jobs.run_points(points, results_dir, sweep.fields, simulate_batch=lookup, batch_size=BATCH)
    _put(out, "write", tic, first["sim_time_s"])
    records = first["records"]

    if version == "previous":
        from undulate.pipeline.aggregate import open_point

        tic = _now()
        datasets = [open_point(jobs.point_path(results_dir, p.point_id)) for p in points]
        _put(out, "kinematics", tic)
    else:
        from undulate.pipeline import store

        stored = [store.lookup(results_dir, p.point_id) for p in points]
        by_batch: dict = {}
        for s in stored:
            by_batch.setdefault(s.batch.bid, []).append(s)
        tic = _now()
        datasets = []
        for group in by_batch.values():  # after an edit of the kinematics code: read the fields back
            fields = store.open_fields(group[0].batch)
            datasets += [store.point_fields(s, fields) for s in group]
        _put(out, "kinematics_from_disk", tic)
        # what a simulate job pays: per-point views of the batch's fields Dataset, which it holds
        # in memory already (loaded here untimed: the same Dataset the write produced)
        loaded = {bid: store.open_fields(group[0].batch) for bid, group in by_batch.items()}
        tic = _now()
        datasets = [store.point_fields(s, loaded[bid]) for bid, group in by_batch.items() for s in group]
        _put(out, "kinematics", tic)
        store._VERIFIED.clear()  # the verify pass below starts cold, as a new job would
    point_kinematics(datasets[0])  # untimed: the first call pays one-time imports and builds the κ0 ufunc
    tic = _now()
    kin = [point_kinematics(ds) for ds in datasets[:32]]
    _put(out, "estimator", tic)
    out["estimator"] *= n / 32
    out["estimator_cpu"] *= n / 32
    tic = _now()
    second = jobs.run_points(points, results_dir, sweep.fields, simulate_batch=lookup, batch_size=BATCH)
    _put(out, "verify", tic)
    assert not second["simulated"], "the verify pass simulated points"
    out["U"] = [records[p.point_id]["scalars"].get("U") for p in points]
    out["W"] = [records[p.point_id]["scalars"].get("W") for p in points]
    out["kin"] = [{k: (None if not np.isfinite(v) else float(v)) for k, v in d.items() if k != "notes"} for d in kin]
    out["bytes"] = sum(f.stat().st_size for f in (results_dir / "points").rglob("*") if f.is_file())
    print("RESULT " + json.dumps(out))


def _run(version: str, src: Path, pickle_path: Path) -> dict:
    with tempfile.TemporaryDirectory(prefix=f"data-path-{version}-") as work:
        env = {**os.environ, "PYTHONPATH": f"{src}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
        cp = subprocess.run(
            [sys.executable, __file__, "--child", version, str(pickle_path), work],
            env=env,
            capture_output=True,
            text=True,
            cwd=REPO,
        )
        if cp.returncode != 0:
            raise RuntimeError(f"{version} run failed:\n{cp.stderr[-3000:]}")
        line = [ln for ln in cp.stdout.splitlines() if ln.startswith("RESULT ")][-1]
        return json.loads(line[len("RESULT ") :])


def _agree(a: list, b: list) -> float:
    worst = 0.0
    for x, y in zip(a, b):
        if x is None or y is None:
            if x is not y:
                return float("inf")
            continue
        worst = max(worst, abs(x - y) / max(abs(x), 1e-300))
    return worst


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--previous", default="cb4c10c")
    parser.add_argument("--points", type=int, default=256)
    parser.add_argument(
        "--results",
        type=Path,
        metavar="PICKLE",
        help="simulated results to reuse (written on a first run with this option)",
    )
    parser.add_argument("--child", nargs=3, metavar=("VERSION", "PICKLE", "WORKDIR"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _child(*args.child)
        return 0
    if args.repeats < 3:
        parser.error("--repeats must be at least 3 (median of >= 3)")
    with tempfile.TemporaryDirectory(prefix="data-path-") as tmp:
        tmp = Path(tmp)
        previous = tmp / "previous"
        previous.mkdir()
        archive = subprocess.run(
            ["git", "-C", str(REPO), "archive", args.previous, "src"], capture_output=True, check=True
        )
        subprocess.run(["tar", "-x", "-C", str(previous)], input=archive.stdout, check=True)
        pickle_path = args.results or tmp / "results.pkl"
        if args.results and args.results.exists():
            config, sweep, points = _sweep(args.points)
            info = {
                "numerics": config["numerics"],
                "fields": sweep.fields.to_dict(),
                "n_points": len(points),
                "simulation_ms_per_point": float("nan"),
            }
        else:
            info = _simulate(args.points, pickle_path)
        print(
            f"data path on {info['n_points']} S2 points, numerics {info['numerics']}, fields {info['fields']}; "
            f"simulation {info['simulation_ms_per_point']:.1f} ms per point (batched x{BATCH})"
        )
        runs: dict[str, list[dict]] = {"previous": [], "current": []}
        for i in range(args.repeats):
            for version, src in (("previous", previous / "src"), ("current", REPO / "src")):
                runs[version].append(_run(version, src, pickle_path))
                r = runs[version][-1]
                print(
                    f"  run {i + 1} {version}: write {1e3 * r['write_cpu'] / info['n_points']:.2f}, verify "
                    f"{1e3 * r['verify_cpu'] / info['n_points']:.2f} CPU-ms/point (wall {1e3 * r['write'] / info['n_points']:.1f}, "
                    f"{1e3 * r['verify'] / info['n_points']:.1f})",
                    flush=True,
                )
    n = info["n_points"]

    def med(version: str, key: str) -> float:
        return 1e3 * statistics.median(r[key] for r in runs[version]) / n

    for clock, suffix in (("CPU time of the job process", "_cpu"), ("wall time", "")):
        print(
            f"\n{clock}, ms per point (median of {args.repeats}, alternating)   previous ({args.previous})   "
            f"current   ratio"
        )
        total = {"previous": 0.0, "current": 0.0}
        for key in ("write", "verify", "kinematics"):
            a, b = med("previous", key + suffix), med("current", key + suffix)
            total["previous"] += a
            total["current"] += b
            print(f"  {key:<46} {a:10.2f} {b:14.2f} {a / b:9.1f}x")
        print(
            f"  {'store + verify + kinematics':<46} {total['previous']:10.2f} {total['current']:14.2f} "
            f"{total['previous'] / total['current']:9.1f}x"
        )
        print(
            f"  {'kinematics from stored fields (after an edit)':<46} {'':>10} "
            f"{med('current', 'kinematics_from_disk' + suffix):14.2f}"
        )
        print(
            f"  {'estimators (each its own, not data path)':<46} {med('previous', 'estimator' + suffix):10.2f} "
            f"{med('current', 'estimator' + suffix):14.2f}"
        )
    print(
        f"  bytes per point: previous {runs['previous'][0]['bytes'] / n:.0f}, current {runs['current'][0]['bytes'] / n:.0f}"
    )
    a, b = runs["previous"][0], runs["current"][0]
    print(
        f"agreement previous vs current: U max rel diff {_agree(a['U'], b['U']):.1e}, "
        f"W {_agree(a['W'], b['W']):.1e}, kinematics (32 points) "
        f"{max(_agree([d.get(k) for d in a['kin']], [d.get(k) for d in b['kin']]) for k in a['kin'][0]):.1e}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
