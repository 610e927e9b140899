"""Chapter 5 figures: the thesis colours, axis labels, panel grids, speed-level colours and sidecar helpers that more than one figure group uses."""

from __future__ import annotations

import math
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.cm import ScalarMappable
from matplotlib.colors import BoundaryNorm, ListedColormap

from .. import style

#: thesis colours (Figs 5.1B/E/F, 5.3, 5.7): speed red, f_min/BMR yellow (dark goldenrod, visible
#: in grey), MET green, amplitude/angle blue
RED, YELLOW, GREEN, BLUE = "#d62728", "#b8860b", "#1a7f37", "#1f4e9c"
F_LABEL = r"$f\,/\,f_c$"
#: the plotted frequency window of Fig 5.1 (§5.2.1: f/f_c ∈ [0.1, 10])
F_RANGE = (0.1, 10.0)
MU_LABEL = r"$\mu\,/\,\mu_0$"
LEVEL_LABEL = r"$U\,/\,U_\mathrm{max}$"


def six_panels(stacked: str = "", height: float = 9.0):
    """The 3 × 2 layout of the Chapter 5 figures; the panel named ``stacked`` is two axes sharing x.

    Returns ``(fig, {letter: axis})``; a stacked panel is a list ``[top, bottom]``.
    """
    style.apply()
    fig = plt.figure(figsize=(style.DOUBLE_COLUMN, height), layout="constrained")
    grid = fig.add_gridspec(3, 2)
    panels: dict[str, Any] = {}
    for k, letter in enumerate("ABCDEF"):
        slot = grid[k // 2, k % 2]
        if letter == stacked:
            inner = slot.subgridspec(2, 1, hspace=0.0)
            top = fig.add_subplot(inner[0])
            panels[letter] = [top, fig.add_subplot(inner[1], sharex=top)]
        else:
            panels[letter] = fig.add_subplot(slot)
    style.label_panels([p[0] if isinstance(p, list) else p for p in panels.values()], list(panels))
    return fig, panels


def level_colours(levels) -> list:
    return style.discrete_colours(len(levels))


def level_colourbar(fig, ax, levels, location: str = "right"):
    """One colour bar of the speed levels U/Umax (discrete, one colour per level)."""
    levels = np.asarray(levels, float)
    step = np.diff(levels).min() if len(levels) > 1 else 0.1
    bounds = np.concatenate([levels - step / 2, [levels[-1] + step / 2]])
    norm = BoundaryNorm(bounds, len(levels))
    sm = ScalarMappable(norm=norm, cmap=ListedColormap(level_colours(levels)))
    bar = fig.colorbar(sm, ax=ax, location=location, ticks=levels, pad=0.02, aspect=22)
    bar.set_label(LEVEL_LABEL)
    return bar


def log_x(ax, label: str, limits=None) -> None:
    """A log frequency or viscosity axis with decade ticks (the data rarely start on a decade)."""
    from matplotlib.ticker import NullFormatter

    ax.set_xscale("log")
    ax.set_xlabel(label)
    ax.xaxis.set_minor_formatter(NullFormatter())  # labelled minor ticks collide on short ranges
    if limits is not None:
        ax.set_xlim(*limits)


def n_failed_of(ds: xr.Dataset, key: str = "n_failed") -> int:
    return int(ds.attrs.get(key, 0))


def decade_number(value: float) -> str:
    exponent = math.log10(value)
    return rf"10^{{{exponent:.0f}}}" if abs(exponent - round(exponent)) < 1e-6 and exponent >= 2 else f"{value:.3g}"
