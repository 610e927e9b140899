"""Figures: functions that draw what the analysis computed, and the one job that renders them.

A figure is declared once in :mod:`undulate.pipeline.catalogue` with its named inputs and its
draw function ``draw(inputs: Mapping[str, xarray.Dataset], options: dict) -> FigureResult``.
:func:`render_figure` opens the inputs (fully loaded, files closed), calls the draw function,
writes every image (PDF/PNG) or animation (GIF through Pillow) atomically, and writes the JSON
sidecar: inputs with their point counts and provenance, failed points, the numerics of the sweeps
behind the figure (:mod:`undulate.figures.numerics`), the headline numbers the figure shows, the code
fingerprint and the options.
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

__all__ = ["FigureResult", "open_inputs", "render_figure", "draw_figure", "frame_indices", "VIDEO_DPI"]

#: resolution of animation frames (dots per inch of the figure size): 160 gives ≥ 12 px capitals at 8 pt
VIDEO_DPI = 160
_SUMMARY_ATTRS = (
    "sweep",
    "n_points",
    "n_ok",
    "n_failed",
    "n_missing",
    "sweep_config_hash",
    "config_hash",
    "git_commit",
    "numerics_version",
    "undulate_version",
    "created",
)


@dataclass
class FigureResult:
    """What a draw function returns."""

    fig: Any
    info: dict = field(default_factory=dict)
    animation: Any = None
    fps: int = 20
    n_failed: int = 0


def frame_indices(n_samples: int, frames_max: int, stride: int | None = None) -> tuple[list[int], int]:
    """The samples an animation shows, and its stride: every ``stride``-th sample from the first (by
    default the smallest stride that shows at most ``frames_max``), and the last sample always."""
    stride = max(1, int(stride if stride is not None else math.ceil(n_samples / frames_max)))
    frames = list(range(0, n_samples, stride))
    if frames[-1] != n_samples - 1:
        frames.append(n_samples - 1)
    return frames, stride


def open_inputs(paths: Mapping[str, str | Path]) -> dict[str, Any]:
    """``{name: Dataset}``: each netCDF opened fully into memory and closed (no handle stays open)."""
    import xarray as xr

    out = {}
    for name, path in paths.items():
        with xr.open_dataset(path) as ds:
            out[name] = ds.load()
    return out


def draw_figure(fig_id: str, datasets: Mapping[str, Any], options: Mapping | None = None) -> FigureResult:
    """Call the draw function registered for ``fig_id`` on already opened datasets."""
    from ..pipeline.catalogue import figure, resolve

    return resolve(figure(fig_id).draw)(dict(datasets), dict(options or {}))


def _draw_and_save(fig_id, datasets, options, outs, numerics, dpi) -> dict[str, Any]:
    """Draw the figure and write its images; returns what the draw function reported (``info`` and
    ``n_failed``, the sidecar's fields of the drawing)."""
    import matplotlib.pyplot as plt

    from .numerics import add_footer, footer_text, wants_footer
    from .style import save

    result = draw_figure(fig_id, datasets, options)
    try:
        for path in outs.values():
            if path.suffix.lower() == ".gif":
                _save_animation(result, path, dpi)
        if wants_footer(fig_id):  # below everything drawn, once the animation (if any) is written
            add_footer(result.fig, footer_text(numerics))
        save(result.fig, [p for p in outs.values() if p.suffix.lower() != ".gif"], close=False)
    finally:
        plt.close(result.fig)
    return {**result.info, "n_failed": int(result.n_failed)}


def _drawing_key(fig_id, datasets, options, code_hash, numerics, dpi) -> str:
    """What the drawing of ``fig_id`` depends on (:func:`undulate.pipeline.figure_cache.drawing_key`):
    its inputs' content, options, code (the draw function's fingerprint and the render code's), the
    numerics its footer states, the frame dpi and the versions of the packages that draw."""
    from ..pipeline import figure_cache
    from ..pipeline.catalogue import RENDER_CODE
    from ..pipeline.provenance import code_hash as fingerprint
    from ..pipeline.provenance import package_versions

    return figure_cache.drawing_key(
        fig_id,
        datasets,
        options=dict(options or {}),
        code=code_hash,
        render_code=fingerprint(*RENDER_CODE),
        numerics=numerics,
        dpi=dpi,
        versions=package_versions(),
    )


def _save_animation(result: FigureResult, path: Path, dpi: int) -> None:
    from matplotlib.animation import PillowWriter

    from ..pipeline.io import write_with

    if result.animation is None:
        raise ValueError(f"the figure produces no animation but {path} was requested")
    writer = PillowWriter(fps=result.fps)
    with _drawing_frames(result.fig, dpi):
        write_with(path, lambda tmp: result.animation.save(str(tmp), writer=writer, dpi=dpi), suffix=path.suffix)


@contextmanager
def _drawing_frames(fig, dpi: int):
    """Each frame of an animation drawn once, into a layout that holds still.

    Matplotlib's animation draws every frame twice, once on the screen canvas (its idle redraw, at
    the figure's own dpi) and once into the frame at ``dpi``, and with the layout engine on, each draw
    lays the figure out again, measuring every text and tick label of every panel.  The two dpis also
    keep twice the texts in play, more than the mathtext parse cache holds, so every label was
    parsed again for every draw (Video 3.1: 26 parses and 300 text layouts per frame; its job
    took 83 CPU-s for 101 frames, 20 since, benchmarks/figure_render.py).  Worse, a constrained layout with an equal-aspect panel converges over several
    draws, so the panels wobbled (Video 3.1's moved 7 px over its first frames).  Here the layout is
    run until no panel moves and then held (:func:`undulate.figures.style.held_layout`; an animation
    never crops its frames), and the screen redraw is skipped while the frames are written (nothing
    is on a screen).  A frame changes only what is inside the panels (and a title of fixed size).
    Everything is back afterwards, for the still images drawn from the same figure.
    """
    from .style import LAYOUT_PASSES, held_layout

    canvas = fig.canvas
    canvas.draw_idle = _no_screen_redraw
    try:
        with held_layout(fig, dpi, passes=LAYOUT_PASSES, crop=False):
            yield
    finally:
        del canvas.draw_idle  # the class's own again


def _no_screen_redraw(*args, **kwargs) -> None:
    """Stands in for a canvas's idle redraw while an animation's frames are written."""


def _summary(ds: Any, path: Path) -> dict[str, Any]:
    info: dict[str, Any] = {"path": str(path)}
    for key in _SUMMARY_ATTRS:
        if key in ds.attrs:
            value = ds.attrs[key]
            info[key] = value.item() if hasattr(value, "item") else value
    return info


def render_figure(
    fig_id: str,
    inputs: Mapping[str, str | Path],
    outputs: Mapping[str, str | Path],
    sidecar: str | Path,
    options: Mapping | None = None,
    *,
    config: Mapping | None = None,
    code_hash: str = "",
    dpi: int = VIDEO_DPI,
    log: str | Path | None = None,
) -> dict[str, Any]:
    """Draw ``fig_id`` from named input files into ``outputs`` ({format: path}) and write its sidecar."""
    from ..pipeline.io import logged

    with logged(log):
        return _render(fig_id, inputs, outputs, sidecar, options, config, code_hash, dpi)


def _render(fig_id, inputs, outputs, sidecar, options, config, code_hash, dpi) -> dict[str, Any]:
    from ..pipeline import figure_cache
    from ..pipeline.io import write_json
    from ..pipeline.provenance import provenance_attrs
    from .numerics import figure_numerics, numerics_text

    tic = time.perf_counter()
    paths = {name: Path(p) for name, p in inputs.items()}
    outs = {fmt: Path(p) for fmt, p in outputs.items()}
    for path in outs.values():
        path.parent.mkdir(parents=True, exist_ok=True)
    datasets = open_inputs({k: p for k, p in paths.items() if p.suffix == ".nc"})
    numerics = figure_numerics(fig_id, paths)
    results_dir = (config or {}).get("results_dir")
    key = _drawing_key(fig_id, datasets, options, code_hash, numerics, dpi) if results_dir else None
    info = figure_cache.reuse(results_dir, fig_id, key, outs) if key else None
    reused = info is not None
    if not reused:
        info = _draw_and_save(fig_id, datasets, options, outs, numerics, dpi)
        if key:
            figure_cache.keep(results_dir, fig_id, key, outs, info)
    missing = [str(p) for p in outs.values() if not p.is_file() or p.stat().st_size == 0]
    if missing:
        raise RuntimeError(f"figure {fig_id}: nothing was written to {missing}")
    summaries = {name: _summary(ds, paths[name]) for name, ds in datasets.items()}
    sidecar_data: dict[str, Any] = dict(info)
    sidecar_data.update(
        {
            "figure": fig_id,
            "numerics": numerics,
            "numerics_text": numerics_text(numerics),
            "outputs": {fmt: {"path": str(p), "bytes": p.stat().st_size} for fmt, p in outs.items()},
            "inputs": summaries,
            "drawing": {"key": key, "reused": reused},
            "n_failed_points": int(sum(int(s.get("n_failed", 0) or 0) for s in summaries.values())),
            "n_missing_points": int(sum(int(s.get("n_missing", 0) or 0) for s in summaries.values())),
            "code_hash": code_hash,
            "options": dict(options or {}),
            "provenance": provenance_attrs(config),
            "render_time_s": round(time.perf_counter() - tic, 3),
        }
    )
    write_json(sidecar, sidecar_data)
    return sidecar_data
