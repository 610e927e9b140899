"""Check a whole ``results/`` point cache without simulating anything.

``python -m undulate.pipeline.cache verify RESULTS_DIR [--configfile FILE ...] [--dry-run]``
(or ``snakemake --cores 1 check_cache``) opens every ``results/points/<id>.nc`` with
:func:`undulate.pipeline.jobs.verify_point_file` and sorts it into

good
    opens, names its own id, current numerics version, parameters hash to the id;
corrupt
    anything else (truncated, empty, foreign, stale numerics).  Unless ``--dry-run``, each
    is moved to ``results/quarantine/``; every chunk manifest that lists the point and the
    aggregates ``results/sweeps/<sweep>.nc`` holding it are removed, so the next
    ``snakemake`` run re-simulates exactly those points (Snakemake reruns a job whose output
    is missing, but not one whose intermediate input vanished behind its back);
orphaned
    good files that no sweep of the given config references (points of a grid since
    changed, or of another config sharing this ``results/``).  They are only reported: a
    shared cache may still need them.  Without a config nothing is called orphaned.

Points of dependent sweeps (chosen by an analysis) are known from their aggregates
``results/sweeps/<id>.nc``; they count as referenced once those exist.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from .jobs import point_lock, quarantine, verify_point_file

__all__ = ["CacheReport", "verify_cache", "referenced_points", "load_config", "check_cache_job", "main"]

EXIT_CORRUPT_FOUND = 1  # --dry-run found corrupt files (nothing was moved)


@dataclass
class CacheReport:
    """The outcome of :func:`verify_cache` (paths are absolute)."""

    results_dir: Path
    good: list[Path] = field(default_factory=list)
    #: (file, reason, where it was moved or None in a dry run)
    corrupt: list[tuple[Path, str, Path | None]] = field(default_factory=list)
    orphaned: list[Path] = field(default_factory=list)
    #: chunk manifests and sweep aggregates removed because they hold a quarantined point
    invalidated: list[Path] = field(default_factory=list)
    dry_run: bool = False
    checked_references: bool = False

    def summary(self) -> str:
        lines = [f"point cache {self.results_dir}: {len(self.good)} good, {len(self.corrupt)} corrupt, "
                 + (f"{len(self.orphaned)} orphaned" if self.checked_references
                    else "orphans not checked (no config given)")]
        for path, reason, moved in self.corrupt:
            action = "would be moved aside (dry run)" if moved is None else f"moved to {moved}"
            lines.append(f"  corrupt {path.name}: {reason}; {action}")
        for path in self.invalidated:
            lines.append(f"  removed {path} (it holds a moved-aside point; the next run rebuilds it)")
        for path in self.orphaned:
            lines.append(f"  orphaned {path.name}: no sweep of this config uses it (kept)")
        if self.corrupt and not self.dry_run:
            lines.append("  next: rerun snakemake; only the moved-aside points are simulated again")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return {"results_dir": str(self.results_dir), "n_good": len(self.good),
                "corrupt": [{"file": str(p), "reason": r, "moved_to": str(m) if m else None} for p, r, m in self.corrupt],
                "orphaned": [str(p) for p in self.orphaned],
                "invalidated": [str(p) for p in self.invalidated],
                "dry_run": self.dry_run, "checked_references": self.checked_references}


def referenced_points(config: Mapping[str, Any], results_dir: str | os.PathLike) -> set[str]:
    """Point ids of every config sweep, plus those of dependent-sweep aggregates already written."""
    from .sweeps import SweepIndex

    index = SweepIndex(config)
    ids: set[str] = set()
    for name in index.names:
        ids.update(index[name].point_ids)
    sweeps_dir = Path(results_dir) / "sweeps"
    dependent = _dependent_ids()
    for dep_id in dependent:
        path = sweeps_dir / f"{dep_id}.nc"
        if path.exists():
            ids.update(_aggregate_ids(path))
    return ids


def _dependent_ids() -> list[str]:
    try:
        from .catalogue import DEPENDENT_SWEEPS
    except Exception:  # noqa: BLE001 - a broken chapter module must not stop a cache check
        return []
    return [dep.id for dep in DEPENDENT_SWEEPS]


def _aggregate_ids(path: Path) -> set[str]:
    import xarray as xr

    try:
        with xr.open_dataset(path) as ds:
            return {str(v) for v in ds["point_id"].values.ravel() if str(v)} if "point_id" in ds else set()
    except Exception:  # noqa: BLE001 - an unreadable aggregate is rebuilt by the workflow; it names no points
        return set()


def _holders(results_dir: Path, pids: set[str]) -> list[Path]:
    """Chunk manifests listing any of ``pids`` and the sweep aggregates built from them or holding them."""
    out: list[Path] = []
    sweeps: set[str] = set()
    for manifest in sorted((results_dir / "chunks").glob("*/*.json")):
        try:
            listed = json.loads(manifest.read_text(encoding="utf-8")).get("points", {})
        except (OSError, ValueError):
            listed = pids  # an unreadable manifest is as bad as a wrong one
        if pids & set(listed):
            out.append(manifest)
            sweeps.add(manifest.parent.name)
    for name in sorted(sweeps):
        out.append(results_dir / "sweeps" / f"{name}.nc")
    for dep_id in _dependent_ids():
        path = results_dir / "sweeps" / f"{dep_id}.nc"
        if path.exists() and pids & _aggregate_ids(path):
            out.append(path)
    return [path for path in out if path.exists()]


def verify_cache(results_dir: str | os.PathLike, config: Mapping[str, Any] | None = None, *,
                 dry_run: bool = False) -> CacheReport:
    """Verify every point file under ``results_dir/points``; quarantine corrupt ones unless ``dry_run``."""
    results_dir = Path(results_dir).resolve()
    report = CacheReport(results_dir=results_dir, dry_run=dry_run, checked_references=config is not None)
    points_dir = results_dir / "points"
    if not results_dir.is_dir():
        raise FileNotFoundError(f"no results directory {str(results_dir)!r}")
    files = sorted(points_dir.glob("*.nc")) if points_dir.is_dir() else []
    for path in files:
        good, reason, _ = verify_point_file(path)
        if not good and not dry_run:
            with point_lock(results_dir, path.stem):  # a running job may be rewriting this point
                good, reason, _ = verify_point_file(path)
                if not good and path.exists():
                    report.corrupt.append((path, reason, quarantine(results_dir, path)))
        elif not good:
            report.corrupt.append((path, reason, None))
        if good:
            report.good.append(path)
    if report.corrupt and not dry_run:
        for path in _holders(results_dir, {p.stem for p, _, _ in report.corrupt}):
            path.unlink(missing_ok=True)
            report.invalidated.append(path)
    if config is not None:
        known = referenced_points(config, results_dir)
        report.orphaned = [path for path in report.good if path.stem not in known]
    return report


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """Snakemake's config merge: mappings merge recursively, everything else replaces."""
    out = dict(base)
    for key, value in over.items():
        out[key] = _merge(out[key], value) if isinstance(value, Mapping) and isinstance(out.get(key), Mapping) else value
    return out


def load_config(paths: Sequence[str | os.PathLike]) -> dict[str, Any]:
    """The config of ``snakemake --configfile A B ...``: each file merged over the previous ones."""
    import yaml

    config: dict[str, Any] = {}
    for path in paths:
        with open(path, encoding="utf-8") as fh:
            config = _merge(config, yaml.safe_load(fh) or {})
    return config


def check_cache_job(config: Mapping[str, Any], log: str, report_path: str | None = None) -> CacheReport:
    """The ``check_cache`` workflow job: verify ``config['results_dir']``, summary to the log."""
    from .io import logged, write_json

    with logged(log):
        report = verify_cache(config["results_dir"], config)
        print(report.summary())
        if report_path:
            write_json(report_path, report.to_dict())
    return report


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m undulate.pipeline.cache",
                                     description="Check the cached point files of a results directory.")
    sub = parser.add_subparsers(dest="command", required=True)
    verify = sub.add_parser("verify", help="report good, corrupt and orphaned point files")
    verify.add_argument("results_dir", type=Path)
    verify.add_argument("--configfile", nargs="+", default=[], metavar="FILE",
                        help="config file(s), merged in order like snakemake's --configfile (enables the orphan check)")
    verify.add_argument("--dry-run", action="store_true", help="only report; move nothing")
    verify.add_argument("--json", type=Path, metavar="FILE", help="also write the report as JSON")
    args = parser.parse_args(argv)
    try:
        config = load_config(args.configfile) if args.configfile else None
        report = verify_cache(args.results_dir, config, dry_run=args.dry_run)
    except (OSError, ValueError) as exc:  # SweepError is a ValueError naming the config key
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(report.summary())
    if args.json:
        from .io import write_json

        write_json(args.json, report.to_dict())
    return EXIT_CORRUPT_FOUND if (args.dry_run and report.corrupt) else 0


if __name__ == "__main__":
    sys.exit(main())
