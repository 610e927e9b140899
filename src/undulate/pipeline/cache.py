"""Check a whole ``results/`` point store without simulating anything.

``python -m undulate cache verify RESULTS_DIR [--configfile FILE ...] [--dry-run]``
(or ``snakemake --cores 1 check_cache``) verifies every batch of ``results/points/batches/``
with :func:`undulate.pipeline.store.read_batch` (checksums first: no damaged file is ever
parsed by the netCDF library) and every link of ``results/points/index/``, and sorts what it
finds into

good
    points whose index link leads to a verified batch that holds them;
corrupt
    batches that fail verification (damaged, truncated, edited, foreign, stale numerics,
    physically implausible).  Unless ``--dry-run``, each is moved to ``results/quarantine/``;
missing
    points whose link leads nowhere (their batch was moved aside or lost).  Unless ``--dry-run``,
    every chunk manifest that lists a corrupt or missing point and the aggregates
    ``results/sweeps/<sweep>.nc`` holding it are removed, so the next ``snakemake`` run simulates
    exactly those points again (Snakemake reruns a job whose output is missing, not one whose
    intermediate input vanished behind its back);
orphaned
    good points that no sweep of the given config references (points of a grid since changed, or
    of another config sharing this ``results/``).  Only reported: a shared cache may still need them.

The config is read the way Snakemake reads it: ``config/config.yaml`` (the Snakefile's
``configfile:``) first, then each ``--configfile`` merged over it.  The exit status is 0 when
everything is good, :data:`EXIT_FOUND` when anything was corrupt or missing (moved aside or not),
2 on a usage error.

``python -m undulate cache forget RESULTS_DIR POINT_ID ...`` drops those points and prints the
Snakemake call that simulates them again, :func:`rebuild_command` (the replacement of a per-point
Snakemake target: points are not rule outputs).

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

from . import store

__all__ = [
    "CacheReport",
    "verify_cache",
    "forget",
    "referenced_points",
    "load_config",
    "check_cache_job",
    "main",
    "EXIT_FOUND",
    "DEFAULT_CONFIG",
]

#: exit status when the check found corrupt or missing points
EXIT_FOUND = 1
#: the Snakefile's ``configfile:``, relative to the workflow directory
DEFAULT_CONFIG = Path("config") / "config.yaml"


@dataclass
class CacheReport:
    """The outcome of :func:`verify_cache` (paths are absolute)."""

    results_dir: Path
    #: point ids served by a verified batch
    good: list[str] = field(default_factory=list)
    #: (batch record, reason, files it was moved to (None in a dry run), point ids the index sends there)
    corrupt: list[tuple[Path, str, list[Path] | None, list[str]]] = field(default_factory=list)
    #: point ids whose index link leads to no batch
    missing: list[str] = field(default_factory=list)
    orphaned: list[str] = field(default_factory=list)
    #: fields files without a record (a writer killed between the two), moved aside unless a dry run
    unrecorded: list[Path] = field(default_factory=list)
    #: chunk manifests and sweep aggregates removed because they hold a corrupt or missing point
    invalidated: list[Path] = field(default_factory=list)
    n_batches: int = 0
    dry_run: bool = False
    checked_references: bool = False

    @property
    def found(self) -> bool:
        return bool(self.corrupt or self.missing)

    def summary(self) -> str:
        lines = [
            f"point store {self.results_dir}: {self.n_batches} batches; {len(self.good)} good, "
            f"{len(self.corrupt)} corrupt batches, {len(self.missing)} missing points, "
            + (f"{len(self.orphaned)} orphaned" if self.checked_references else "orphans not checked (no config given)")
        ]
        for path, reason, moved, pids in self.corrupt:
            action = "would be moved aside (dry run)" if moved is None else f"moved to {', '.join(map(str, moved))}"
            lines.append(f"  corrupt {path.name} ({len(pids)} indexed points): {reason}; {action}")
        if self.missing:
            lines.append(
                f"  missing {len(self.missing)} points (their batch is gone): "
                + ", ".join(self.missing[:10])
                + (" ..." if len(self.missing) > 10 else "")
            )
        for path in self.unrecorded:
            lines.append(f"  unrecorded fields file {path.name} (an interrupted write; its points were never indexed)")
        for path in self.invalidated:
            lines.append(f"  removed {path} (it holds a corrupt or missing point)")
        if self.orphaned:
            lines.append(f"  {len(self.orphaned)} orphaned points: no sweep of this config uses them (kept)")
        if self.found:
            lines.append(
                f"  next: {rebuild_command(self.invalidated)}; only the affected points are simulated again"
                if not self.dry_run
                else f"  next: `python -m undulate cache verify {self.results_dir}` (without --dry-run), "
                "then rerun snakemake"
            )
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return {
            "results_dir": str(self.results_dir),
            "n_batches": self.n_batches,
            "n_good": len(self.good),
            "corrupt": [
                {
                    "file": str(p),
                    "reason": r,
                    "moved_to": [str(m) for m in moved] if moved is not None else None,
                    "points": pids,
                }
                for p, r, moved, pids in self.corrupt
            ],
            "missing": self.missing,
            "orphaned": self.orphaned,
            "unrecorded": [str(p) for p in self.unrecorded],
            "invalidated": [str(p) for p in self.invalidated],
            "dry_run": self.dry_run,
            "checked_references": self.checked_references,
        }


def referenced_points(config: Mapping[str, Any], results_dir: str | os.PathLike) -> set[str]:
    """Point ids of every config sweep, plus those of dependent-sweep aggregates already written."""
    from .sweeps import SweepIndex

    index = SweepIndex(config)
    ids: set[str] = set()
    for name in index.names:
        ids.update(index[name].point_ids)
    sweeps_dir = Path(results_dir) / "sweeps"
    for dep_id in _dependent_ids():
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


def _index(results_dir: Path) -> dict[str, str]:
    """{point id: batch id} of every index link."""
    directory = store.index_dir(results_dir)
    links: dict[str, str] = {}
    if directory.is_dir():
        for entry in os.scandir(directory):
            if entry.name.startswith("."):
                continue
            try:
                links[entry.name] = os.path.basename(os.readlink(entry.path))
            except OSError:
                links[entry.name] = ""  # not a link: leads nowhere
    return links


def verify_cache(
    results_dir: str | os.PathLike, config: Mapping[str, Any] | None = None, *, dry_run: bool = False
) -> CacheReport:
    """Verify every batch and index link under ``results_dir/points``; move bad batches aside unless ``dry_run``."""
    from .jobs import point_lock

    results_dir = Path(results_dir).resolve()
    if not results_dir.is_dir():
        raise FileNotFoundError(f"no results directory {str(results_dir)!r}")
    report = CacheReport(results_dir=results_dir, dry_run=dry_run, checked_references=config is not None)
    links = _index(results_dir)
    by_batch: dict[str, list[str]] = {}
    for pid, bid in links.items():
        by_batch.setdefault(bid, []).append(pid)
    batches = store.batches_dir(results_dir)
    records = sorted(batches.glob("*.json")) if batches.is_dir() else []
    report.n_batches = len(records)
    good_batches: dict[str, store.Batch] = {}
    store._VERIFIED.clear()  # a check re-reads everything
    for record in records:
        bid = record.stem
        try:
            good_batches[bid] = store.read_batch(record, results_dir)
        except (store.CorruptBatch, OSError) as exc:
            reason = exc.reason if isinstance(exc, store.CorruptBatch) else f"unreadable ({exc})"
            moved = None
            if not dry_run:
                pids = sorted(by_batch.get(bid, []))
                with _locks(point_lock, results_dir, pids):  # no job is rewriting these points meanwhile
                    moved = store.quarantine_batch(results_dir, record)
            report.corrupt.append((record, reason, moved, sorted(by_batch.get(bid, []))))
    recorded = {r.stem for r in records}
    for nc in sorted(batches.glob("*.nc")) if batches.is_dir() else []:
        if nc.stem not in recorded:
            report.unrecorded.append(nc)
            if not dry_run:
                store.quarantine_batch(results_dir, nc.with_suffix(".json"))
    corrupt_ids = {p.stem for p, _, _, _ in report.corrupt}
    for pid, bid in sorted(links.items()):
        batch = good_batches.get(bid)
        if batch is not None and pid in batch.points:
            report.good.append(pid)
        elif bid not in corrupt_ids:
            report.missing.append(pid)
    lost = set(report.missing) | {pid for _, _, _, pids in report.corrupt for pid in pids}
    if lost and not dry_run:
        for path in _holders(results_dir, lost):
            path.unlink(missing_ok=True)
            report.invalidated.append(path)
    if config is not None:
        known = referenced_points(config, results_dir)
        report.orphaned = [pid for pid in report.good if pid not in known]
    return report


class _locks:
    """Hold the point locks of ``pids`` (sorted, so two holders never deadlock)."""

    def __init__(self, lock, results_dir, pids):
        import contextlib

        self.stack = contextlib.ExitStack()
        self.args = (lock, results_dir, pids)

    def __enter__(self):
        lock, results_dir, pids = self.args
        for pid in sorted(pids):
            self.stack.enter_context(lock(results_dir, pid))
        return self

    def __exit__(self, *exc):
        return self.stack.__exit__(*exc)


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """Snakemake's config merge: mappings merge recursively, everything else replaces."""
    out = dict(base)
    for key, value in over.items():
        out[key] = (
            _merge(out[key], value) if isinstance(value, Mapping) and isinstance(out.get(key), Mapping) else value
        )
    return out


def load_config(paths: Sequence[str | os.PathLike], base: str | os.PathLike | None = DEFAULT_CONFIG) -> dict[str, Any]:
    """The config of ``snakemake --configfile A B ...``: the Snakefile's ``base`` (if it exists)
    first, then each file merged over the previous ones."""
    import yaml

    files = [Path(p) for p in paths]
    if base is not None and Path(base).exists() and not any(_same(Path(base), p) for p in files):
        files.insert(0, Path(base))
    config: dict[str, Any] = {}
    for path in files:
        with open(path, encoding="utf-8") as fh:
            config = _merge(config, yaml.safe_load(fh) or {})
    return config


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def check_cache_job(config: Mapping[str, Any], log: str, report_path: str | None = None) -> CacheReport:
    """The ``check_cache`` workflow job: verify ``config['results_dir']``; the summary goes to the
    console and the log, and the job fails when anything was corrupt or missing."""
    from .io import logged, write_json

    with logged(log):
        report = verify_cache(config["results_dir"], config)
        print(report.summary())
        if report_path:
            write_json(report_path, report.to_dict())
    print(report.summary(), file=sys.stderr, flush=True)
    if report.found:
        raise SystemExit(
            f"check_cache: {len(report.corrupt)} corrupt batches and {len(report.missing)} missing "
            "points were moved aside; rerun snakemake to simulate them again"
        )
    return report


def rebuild_command(removed: Sequence[Path]) -> str:
    """The Snakemake call that rebuilds what :func:`forget` or a verification removed: the removed sweep
    aggregates among the targets, since Snakemake does not rebuild a missing intermediate file whose
    consumers are up to date (with only ``all_figures`` it reports nothing to be done)."""
    aggregates = sorted({str(path) for path in removed if path.parent.name == "sweeps"})
    return " ".join(["snakemake --cores 2", *aggregates, "all_figures report"])


def forget(results_dir: str | os.PathLike, pids: Sequence[str]) -> list[Path]:
    """Drop points from the store's index (their batches stay) and remove the chunk manifests and
    aggregates holding them, so the next run simulates exactly these points again."""
    from .jobs import point_lock

    results_dir = Path(results_dir).resolve()
    with _locks(point_lock, results_dir, pids):
        for pid in pids:
            store.unlink_index(results_dir, pid)
    removed = _holders(results_dir, set(pids))
    for path in removed:
        path.unlink(missing_ok=True)
    return removed


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m undulate cache", description="Check the stored points of a results directory."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    verify = sub.add_parser("verify", help="report good, corrupt, missing and orphaned points")
    verify.add_argument("results_dir", type=Path)
    verify.add_argument(
        "--configfile",
        nargs="+",
        default=[],
        metavar="FILE",
        help="config file(s), merged in order over config/config.yaml like snakemake's "
        "--configfile (enables the orphan check)",
    )
    verify.add_argument("--dry-run", action="store_true", help="only report; move nothing")
    verify.add_argument("--json", type=Path, metavar="FILE", help="also write the report as JSON")
    drop = sub.add_parser("forget", help="simulate points again on the next run (drops them from the index)")
    drop.add_argument("results_dir", type=Path)
    drop.add_argument(
        "point_ids", nargs="+", metavar="POINT_ID", help="ids from the point_id variable of results/sweeps/<sweep>.nc"
    )
    args = parser.parse_args(argv)
    if args.command == "forget":
        if not args.results_dir.is_dir():
            print(f"error: no results directory {str(args.results_dir)!r}", file=sys.stderr)
            return 2
        removed = forget(args.results_dir, args.point_ids)
        for path in removed:
            print(f"removed {path} (it holds a forgotten point)")
        print(f"forgot {len(args.point_ids)} points; simulate them again with: {rebuild_command(removed)}")
        return 0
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
    return EXIT_FOUND if report.found else 0


if __name__ == "__main__":
    sys.exit(main())
