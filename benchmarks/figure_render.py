"""What a figure job costs, against a previous commit: imports, drawing and saving, per figure.

A figure job is a fresh process that imports the package, opens its inputs, draws and writes PDF + PNG
(or a GIF) and a sidecar (`undulate.figures.render_figure`).  For each figure of ``--figures`` this
runs that job's work in fresh processes alternating previous (A) and current (B), ``--repeats``
(>= 3) each, on the products of a finished results directory (``--results``, e.g. a smoke run), and
prints the median CPU seconds of the process (which a loaded machine inflates less than wall time)
for the imports and for the render, with the ratio B / A.  It then compares the two versions' outputs:
the sidecars' numbers (everything but the provenance, the paths and the render time) and the images
pixel by pixel (every GIF frame), and prints how many pixels differ.  The previous version's `src` is
extracted with `git archive` (with the config schema it reads) into a temporary directory.

Usage: python benchmarks/figure_render.py --results DIR [--previous COMMIT] [--repeats 3]
                                          [--figures fig3_8 fig5_1 ...]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: a figure of each chapter with placed labels, a map figure, and both animations
DEFAULT_FIGURES = ("fig3_8", "fig4_4", "fig5_1", "fig5_7", "fig6_2", "video3_1", "video4_1")
#: sidecar keys that differ between any two renders (where, when, how long, with which code)
VOLATILE = {"provenance", "outputs", "render_time_s", "code_hash", "created", "git_commit"}
#: sidecar keys one version writes and the other may not (the drawing's reuse key, since 03dd032)
NEW_KEYS = {"drawing"}

_CHILD = r"""
import json, sys, time
from pathlib import Path
cpu0 = time.process_time()
from undulate.figures import render_figure
from undulate.pipeline.catalogue import figure, resolve
fig_id, results, out = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
entry = figure(fig_id)
resolve(entry.draw)
import xarray  # noqa: F401  (every figure job opens its inputs with it)
cpu1 = time.process_time()
inputs = {name: item.path(results) for name, item in entry.inputs.items()}
outputs = {fmt: out / f"{fig_id}.{fmt}" for fmt in entry.formats}
render_figure(fig_id, inputs, outputs, out / f"{fig_id}.json", {})
print(json.dumps({"imports": cpu1 - cpu0, "render": time.process_time() - cpu1}))
"""


def _run(src: Path, fig_id: str, results: Path, out: Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "PYTHONPATH": str(src)}
    cp = subprocess.run(
        [sys.executable, "-c", _CHILD, fig_id, str(results), str(out)],
        env=env,
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    if cp.returncode != 0:
        raise RuntimeError(f"{fig_id} with {src}: {cp.stderr[-2000:]}")
    return json.loads(cp.stdout.strip().splitlines()[-1])


def _numbers(sidecar: Path) -> dict:
    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k not in VOLATILE | NEW_KEYS}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x

    return strip(json.loads(sidecar.read_text()))


def _pixels_differing(a: Path, b: Path) -> tuple[int, int]:
    """(pixels that differ, pixels in all) of two images, every frame of a GIF counted."""
    import numpy as np
    from PIL import Image, ImageSequence

    def frames(path):
        with Image.open(path) as im:
            return [np.asarray(frame.convert("RGBA")) for frame in ImageSequence.Iterator(im)]

    fa, fb = frames(a), frames(b)
    total = sum(f.shape[0] * f.shape[1] for f in fa)
    if len(fa) != len(fb) or any(x.shape != y.shape for x, y in zip(fa, fb)):
        return total, total
    return sum(int((x != y).any(axis=2).sum()) for x, y in zip(fa, fb)), total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, required=True, help="a finished results directory")
    parser.add_argument("--previous", default="5f284a5", help="commit to compare with (default 5f284a5)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--figures", nargs="+", default=list(DEFAULT_FIGURES))
    args = parser.parse_args()
    if args.repeats < 3:
        parser.error("--repeats must be at least 3 (medians of fewer mean little on a shared machine)")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        previous = tmp / "previous"
        previous.mkdir()
        archive = subprocess.run(
            ["git", "-C", str(REPO), "archive", args.previous, "src", "workflow/schemas"],
            capture_output=True,
            check=True,
        )
        subprocess.run(["tar", "-x", "-C", str(previous)], input=archive.stdout, check=True)
        print(f"figure jobs on the products in {args.results}: previous {args.previous} (A) vs this checkout (B)")
        print("CPU seconds of the job's process, median of", args.repeats)
        print(f"{'figure':12s} {'imports A':>9s} {'B':>6s} {'render A':>9s} {'B':>6s} {'B/A':>6s}  outputs")
        totals = {"A": 0.0, "B": 0.0}
        for fig_id in args.figures:
            runs = {"A": [], "B": []}
            for _ in range(args.repeats):
                for version, src in (("A", previous / "src"), ("B", REPO / "src")):
                    runs[version].append(_run(src, fig_id, args.results, tmp / version))
            med = {v: {k: statistics.median(r[k] for r in runs[v]) for k in ("imports", "render")} for v in runs}
            for v in totals:
                totals[v] += med[v]["imports"] + med[v]["render"]
            same_numbers = _numbers(tmp / "A" / f"{fig_id}.json") == _numbers(tmp / "B" / f"{fig_id}.json")
            images = [p for p in sorted((tmp / "B").glob(f"{fig_id}.*")) if p.suffix in (".png", ".gif")]
            diffs = [(p.suffix, *_pixels_differing(tmp / "A" / p.name, p)) for p in images]
            pixels = ", ".join(f"{suffix[1:]} {n} of {total} px differ" for suffix, n, total in diffs)
            ratio = (med["B"]["imports"] + med["B"]["render"]) / (med["A"]["imports"] + med["A"]["render"])
            print(
                f"{fig_id:12s} {med['A']['imports']:9.2f} {med['B']['imports']:6.2f} {med['A']['render']:9.2f} "
                f"{med['B']['render']:6.2f} {ratio:6.2f}  sidecar numbers {'equal' if same_numbers else 'DIFFER'}; "
                f"{pixels}"
            )
        print(f"{'all':12s} {totals['A']:9.2f} -> {totals['B']:.2f} CPU-s ({totals['B'] / totals['A']:.2f})")


if __name__ == "__main__":
    main()
