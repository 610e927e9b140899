"""Cost of expanding every sweep of config/config.yaml (`pipeline.sweeps.expand_sweep`) against a previous commit.

Every Snakemake invocation expands every sweep to build its DAG, and every job expands the sweep it
belongs to, so this cost is paid once per DAG build and once per job.  In fresh processes, alternating
previous (A) and current (B), median of ``--repeats`` (>= 3) each, the child loads the configuration
(untimed), then times the expansion of every sweep (points, chunk names).  It prints CPU and wall
seconds per version, the ratio, the number of points, and whether both versions give the same point
ids and chunk names (a sha256 over all of them: point identity must not move).  The previous version's
`src`, config schema and data are extracted with `git archive` into a temporary directory.

Usage: python benchmarks/sweep_expansion.py [--previous COMMIT] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _child(config_path: str) -> dict:
    import hashlib

    import yaml

    import undulate.pipeline  # noqa: F401  (registers the derived rules)
    from undulate.pipeline.sweeps import expand_sweep

    config = yaml.safe_load(Path(config_path).read_text())
    cpu, wall = time.process_time(), time.perf_counter()
    ids = []
    for name in config["sweeps"]:
        sweep = expand_sweep(config, name)
        ids.append(name + ":" + ",".join(sweep.point_ids) + "|" + ",".join(sweep.chunk_names))
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    digest = hashlib.sha256("\n".join(ids).encode()).hexdigest()
    return {"cpu": cpu, "wall": wall, "points": sum(s.count(",") + 1 for s in ids), "ids": digest}


def _run(src: Path, config: Path) -> dict:
    code = f"import sys, json; sys.path.insert(0, {str(REPO / 'benchmarks')!r}); import sweep_expansion as b; "
    code += f"print(json.dumps(b._child({str(config)!r})))"
    out = subprocess.run(
        [sys.executable, "-c", code],
        env={**os.environ, "PYTHONPATH": str(src)},
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--previous", default="HEAD~1")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    if args.repeats < 3:
        parser.error("--repeats must be >= 3 (medians)")
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "previous"
        old.mkdir()
        archive = subprocess.run(
            ["git", "archive", args.previous, "src", "workflow/schemas", "data"],
            cwd=REPO,
            capture_output=True,
            check=True,
        )
        subprocess.run(["tar", "-x", "-C", str(old)], input=archive.stdout, check=True)
        config = REPO / "config" / "config.yaml"
        runs: dict[str, list[dict]] = {"A": [], "B": []}
        for _ in range(args.repeats):
            runs["A"].append(_run(old / "src", config))
            runs["B"].append(_run(REPO / "src", config))
    med = {k: {m: statistics.median(r[m] for r in v) for m in ("cpu", "wall")} for k, v in runs.items()}
    points = runs["B"][0]["points"]
    print(f"expansion of every sweep of config/config.yaml ({points} points), median of {args.repeats}")
    print(f"A previous ({args.previous}): {med['A']['cpu']:.2f} s CPU, {med['A']['wall']:.2f} s wall")
    print(f"B current:             {med['B']['cpu']:.2f} s CPU, {med['B']['wall']:.2f} s wall")
    print(f"ratio A/B: {med['A']['cpu'] / med['B']['cpu']:.2f} (CPU), {med['A']['wall'] / med['B']['wall']:.2f} (wall)")
    same = {r["ids"] for r in runs["A"] + runs["B"]}
    print(f"point ids and chunk names identical: {len(same) == 1}")


if __name__ == "__main__":
    main()
