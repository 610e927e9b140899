"""Figure functions and their dispatcher.

:func:`make_figure` is the single entry point the pipeline calls::

    make_figure("fig3_5", inputs=["results/sweeps/showcase.nc"],
                outputs=["results/figures/fig3_5.pdf", "results/figures/fig3_5.png",
                         "results/figures/fig3_5.json"], config={})

``config`` may be the figure's own options or the whole pipeline configuration (then
``config["figures"][name]`` is used, see :func:`figure_options`).  It opens every input netCDF (fully loaded, file closed), calls the figure's function
``fn(datasets, config) -> FigureResult``, writes the figure to every image output
(PDF/PNG/SVG), any animation to ``.gif`` (Pillow, shipped with matplotlib) or ``.mp4``
(needs ffmpeg), and a JSON sidecar to every ``.json`` output — all atomically.  The
sidecar lists the inputs, the number of failed/missing points and the headline numbers.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

__all__ = ["FigureResult", "FIGURES", "make_figure", "figure_options", "open_inputs"]

_PROVENANCE_ATTRS = ("config_hash", "git_commit", "undulate_version", "numerics_version", "sweep", "status")


@dataclass
class FigureResult:
    """What a figure function returns."""

    fig: Any
    info: dict = field(default_factory=dict)
    animation: Any = None
    fps: int = 20
    n_failed: int = 0


def open_inputs(inputs: Iterable[str | os.PathLike]) -> list:
    """Open each netCDF fully into memory and close the file (no handle stays open)."""
    import xarray as xr

    out = []
    for path in inputs:
        with xr.open_dataset(path) as ds:
            out.append(ds.load())
    return out


def _save_animation(result: FigureResult, path: Path) -> None:
    from matplotlib.animation import FFMpegWriter, PillowWriter

    from ..pipeline.io import write_with

    writer = PillowWriter(fps=result.fps) if path.suffix.lower() == ".gif" else FFMpegWriter(fps=result.fps)
    dpi = int(os.environ.get("UNDULATE_VIDEO_DPI", 100))
    write_with(path, lambda tmp: result.animation.save(str(tmp), writer=writer, dpi=dpi), suffix=path.suffix)


def figure_options(name: str, config: Mapping | None) -> dict:
    """The options of figure ``name``.

    ``config`` is either the figure's own option dict or the whole pipeline
    configuration, in which case the options are ``config["figures"][name]`` (empty if
    absent); a whole configuration is recognised by its ``figures`` or ``sweeps`` key.
    """
    config = dict(config or {})
    if "figures" in config or "sweeps" in config:
        return dict((config.get("figures") or {}).get(name) or {})
    return config


def make_figure(name: str, inputs: Iterable = (), outputs: Iterable = (), config: dict | None = None) -> dict:
    """Render figure ``name`` from ``inputs`` into ``outputs``; returns the sidecar dict."""
    import matplotlib.pyplot as plt

    from .. import __version__
    from ..pipeline.io import write_json
    from .style import save

    if name not in FIGURES:
        raise KeyError(f"unknown figure {name!r}; known: {sorted(FIGURES)}")
    inputs = [Path(p) for p in inputs]
    outputs = [Path(p) for p in outputs]
    options = figure_options(name, config)
    datasets = open_inputs(inputs)
    result = FIGURES[name](datasets, options)
    try:
        for out in outputs:
            if out.suffix.lower() in (".gif", ".mp4"):
                if result.animation is None:
                    raise ValueError(f"{name} produces no animation but {out} was requested")
                _save_animation(result, out)
        save(result.fig, outputs, close=False)
    finally:
        plt.close(result.fig)
    sidecar = {
        "figure": name,
        "inputs": [str(p) for p in inputs],
        "outputs": [str(p) for p in outputs],
        "options": options,
        "undulate_version": __version__,
        "input_provenance": [{k: ds.attrs[k] for k in _PROVENANCE_ATTRS if k in ds.attrs} for ds in datasets],
        "n_failed": int(result.n_failed),
        **{k: v for k, v in result.info.items() if k != "n_failed"},
    }
    for out in outputs:
        if out.suffix.lower() == ".json":
            write_json(out, sidecar)
    return sidecar


from . import chapter3  # noqa: E402  (needs FigureResult defined above)

#: figure name → function, e.g. ``FIGURES["fig3_5"]``
FIGURES: dict[str, Callable] = {name: getattr(chapter3, name) for name in chapter3.__all__}
