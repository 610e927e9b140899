"""Per-point cost of the wave kinematics (`analysis.waves.point_kinematics`) against a previous commit.

Simulates ``--points`` points of a sweep (default S2: every 7th point of its grid, config/config.yaml,
default numerics) once, then, in fresh processes alternating previous (A) and current (B), median of
``--repeats`` (>= 3) each, times per point:

estimator   `point_kinematics` on the per-point Datasets of a batch (built untimed beforehand);
in memory   what a simulate job pays for the kinematics of a stored batch (`batch_simulation._batch_kinematics`,
            `jobs._batch_kinematics` before the split:
            the per-point views of the batch's fields, `store.point_fields`, then
            `kinematics.kinematics_record`).

Each child first makes one untimed pass (imports, compiled κ0), then times one pass over all points.
It prints the per-point milliseconds (CPU time of the measuring process, which a loaded machine
inflates less, and wall time) with the ratios, and whether the two versions agree: every key of every
`point_kinematics` dict and every note string equal, floats bit for bit (NaN where NaN).  The previous
version (its `src` and the config schema it reads) is extracted with `git archive` into a temporary
directory; it must have the point store (`store.point_fields`).

Usage: python benchmarks/kinematics_speed.py [--previous COMMIT] [--repeats 3] [--points 64] [--sweep S2]
"""

from __future__ import annotations

import argparse
import json
import math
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


def _sweep(name: str, n_points: int):
    import yaml

    import undulate.pipeline  # noqa: F401  (registers the derived rules)
    from undulate.pipeline.sweeps import expand_sweep

    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    sweep = expand_sweep(config, name)
    return config, sweep, list(sweep.points)[::7][:n_points]


def _simulate(name: str, n_points: int, path: Path) -> dict:
    """Simulate the points and pickle what the store keeps of them (`jobs.point_data`, made once here,
    so that both versions start from the same arrays)."""
    from undulate.model.solver import simulate_batch
    from undulate.pipeline import jobs

    config, sweep, points = _sweep(name, n_points)
    data = []
    for i in range(0, len(points), BATCH):
        chunk = points[i : i + BATCH]
        results = simulate_batch([p.params for p in chunk])
        data += [jobs.point_data(p, r, sweep.fields, None) for p, r in zip(chunk, results)]
    with open(path, "wb") as fh:
        pickle.dump(data, fh, protocol=pickle.HIGHEST_PROTOCOL)
    return {"numerics": config["numerics"], "fields": sweep.fields.to_dict(), "n_points": len(points)}


def _exact(value) -> object:
    """A float as its hex digits (bit for bit; NaN as "nan"), anything else as it is."""
    if isinstance(value, float):
        return "nan" if math.isnan(value) else value.hex()
    if isinstance(value, dict):
        return {k: _exact(v) for k, v in value.items()}
    return value


def _child(name: str, n_points: int, pickle_path: str, workdir: str) -> None:
    """One measurement in this process (whichever ``undulate`` is first on the path)."""
    from undulate.analysis.waves import point_kinematics
    from undulate.pipeline import store

    try:
        from undulate.pipeline.batch_simulation import _batch_kinematics
    except ImportError:  # a commit from before the simulation job was split into modules
        from undulate.pipeline.jobs import _batch_kinematics

    _, sweep, _ = _sweep(name, n_points)
    with open(pickle_path, "rb") as fh:
        data = pickle.load(fh)
    options = dict(sweep.kinematics or {})
    batches = []
    for group in store.group_points(data):
        fields = store.fields_dataset([p for p in group if p.arrays])
        batches.append((store.write_batch(workdir, group, sweep.fields.to_dict(), fields), fields))
    datasets = [store.point_fields(s, fields) for batch, fields in batches for s in batch.points.values()]

    def clocked(fn):
        fn()  # untimed: imports, compiled κ0, caches
        wall, cpu = time.perf_counter(), time.process_time()
        value = fn()
        return value, time.perf_counter() - wall, time.process_time() - cpu

    kin, est_wall, est_cpu = clocked(lambda: [point_kinematics(ds, **options) for ds in datasets])
    records, mem_wall, mem_cpu = clocked(
        lambda: {pid: r for batch, fields in batches for pid, r in _batch_kinematics(batch, fields, options).items()}
    )
    out = {
        "n": len(datasets),
        "estimator": est_wall,
        "estimator_cpu": est_cpu,
        "in_memory": mem_wall,
        "in_memory_cpu": mem_cpu,
        "kinematics": [_exact(k) for k in kin],
        "records": records,
    }
    print("RESULT " + json.dumps(out))


def _run(src: Path, args, pickle_path: Path) -> dict:
    with tempfile.TemporaryDirectory(prefix="kinematics-speed-") as work:
        env = {**os.environ, "PYTHONPATH": f"{src}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
        cp = subprocess.run(
            [sys.executable, __file__, "--child", args.sweep, str(args.points), str(pickle_path), work],
            env=env,
            capture_output=True,
            text=True,
            cwd=REPO,
        )
        if cp.returncode != 0:
            raise RuntimeError(f"run with {src} failed:\n{cp.stderr[-3000:]}")
        line = [ln for ln in cp.stdout.splitlines() if ln.startswith("RESULT ")][-1]
        return json.loads(line[len("RESULT ") :])


def _differences(a: dict, b: dict) -> tuple[int, int]:
    """(values compared, values that differ) over the kinematics dicts (keys and notes) and records."""
    compared = differ = 0
    for x, y in zip(a["kinematics"], b["kinematics"]):
        keys = set(x) | set(y)
        for key in keys - {"notes"}:
            compared += 1
            differ += x.get(key) != y.get(key)
        notes = set(x.get("notes", {})) | set(y.get("notes", {}))
        for key in notes:
            compared += 1
            differ += x.get("notes", {}).get(key) != y.get("notes", {}).get(key)
    for pid in set(a["records"]) | set(b["records"]):
        compared += 1
        differ += a["records"].get(pid) != b["records"].get(pid)
    return compared, differ + abs(len(a["kinematics"]) - len(b["kinematics"]))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--previous", default="main", help="commit (or branch, tag) to compare with")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--points", type=int, default=64)
    parser.add_argument("--sweep", default="S2")
    parser.add_argument("--child", nargs=4, metavar=("SWEEP", "POINTS", "PICKLE", "WORKDIR"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _child(args.child[0], int(args.child[1]), *args.child[2:])
        return 0
    if args.repeats < 3:
        parser.error("--repeats must be at least 3 (median of >= 3)")
    previous_commit = subprocess.run(
        ["git", "-C", str(REPO), "rev-parse", "--short", args.previous], capture_output=True, text=True, check=True
    ).stdout.strip()
    with tempfile.TemporaryDirectory(prefix="kinematics-speed-") as tmp:
        tmp = Path(tmp)
        previous = tmp / "previous"
        previous.mkdir()
        archive = subprocess.run(
            ["git", "-C", str(REPO), "archive", previous_commit, "src", "workflow/schemas"],
            capture_output=True,
            check=True,
        )
        subprocess.run(["tar", "-x", "-C", str(previous)], input=archive.stdout, check=True)
        pickle_path = tmp / "results.pkl"
        info = _simulate(args.sweep, args.points, pickle_path)
        print(
            f"wave kinematics of {info['n_points']} {args.sweep} points, numerics {info['numerics']}, "
            f"fields {info['fields']}"
        )
        runs: dict[str, list[dict]] = {"previous": [], "current": []}
        for i in range(args.repeats):
            for version, src in (("previous", previous / "src"), ("current", REPO / "src")):
                r = _run(src, args, pickle_path)
                runs[version].append(r)
                print(
                    f"  run {i + 1} {version}: estimator {1e3 * r['estimator_cpu'] / r['n']:.2f}, in memory "
                    f"{1e3 * r['in_memory_cpu'] / r['n']:.2f} CPU-ms/point (wall {1e3 * r['estimator'] / r['n']:.2f}, "
                    f"{1e3 * r['in_memory'] / r['n']:.2f})",
                    flush=True,
                )
    n = runs["current"][0]["n"]

    def med(version: str, key: str) -> float:
        return 1e3 * statistics.median(r[key] for r in runs[version]) / n

    for clock, suffix in (("CPU time of the measuring process", "_cpu"), ("wall time", "")):
        print(
            f"\n{clock}, ms per point (median of {args.repeats}, alternating)   previous ({previous_commit})"
            f"   current   ratio"
        )
        for key, label in (("estimator", "point_kinematics"), ("in_memory", "point_fields + kinematics_record")):
            a, b = med("previous", key + suffix), med("current", key + suffix)
            print(f"  {label:<34} {a:10.2f} {b:14.2f} {a / b:9.1f}x")
    compared, differ = 0, 0
    for a in runs["previous"]:
        for b in runs["current"]:
            c, d = _differences(a, b)
            compared, differ = compared + c, differ + d
    print(
        f"agreement previous vs current: {differ} of {compared} values differ (keys and notes of "
        f"point_kinematics, kinematics records; floats compared bit for bit, every run against every run)"
    )
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
