"""The seaborn theme of every figure, as the rcParams it sets (:data:`THEME`; the project's own
settings over it are :data:`undulate.figures.style._RC`)."""

from __future__ import annotations

from typing import Any

import matplotlib
from matplotlib import cycler

__all__ = ["THEME"]

#: The seaborn theme the figures are drawn in (``seaborn.set_theme(context="paper", style="ticks",
#: palette="colorblind")``, seaborn 0.13) written out as the rcParams it sets: importing seaborn (and
#: with it pandas and scipy.stats) is 3.6 CPU-s on its own, part of which a figure job pays for nothing
#: else (with the lazy imports of 2026-12-22, a job's imports fell by about 1.7 CPU-s).
#: tests/figures/test_style.py checks that these are still exactly what seaborn sets.
THEME: dict[str, Any] = {
    # style "ticks"
    "axes.axisbelow": True,
    "axes.edgecolor": ".15",
    "axes.facecolor": "white",
    "axes.grid": False,
    "axes.labelcolor": ".15",
    "axes.spines.bottom": True,
    "axes.spines.left": True,
    "axes.spines.right": True,
    "axes.spines.top": True,
    "figure.facecolor": "white",
    "font.family": ["sans-serif"],
    "font.sans-serif": ["Arial", "DejaVu Sans", "Liberation Sans", "Bitstream Vera Sans", "sans-serif"],
    "grid.color": ".8",
    "grid.linestyle": "-",
    "image.cmap": "viridis",  # seaborn's own "rocket" is a colour map of seaborn's; _RC sets it anyway
    "lines.solid_capstyle": "round",
    "patch.edgecolor": "w",
    "patch.force_edgecolor": True,
    "text.color": ".15",
    "xtick.bottom": True,
    "xtick.color": ".15",
    "xtick.direction": "out",
    "xtick.top": False,
    "ytick.color": ".15",
    "ytick.direction": "out",
    "ytick.left": True,
    "ytick.right": False,
    # context "paper" (matplotlib's sizes scaled by 0.8)
    "axes.labelsize": 9.600000000000001,
    "axes.linewidth": 1.0,
    "axes.titlesize": 9.600000000000001,
    "font.size": 9.600000000000001,
    "grid.linewidth": 0.8,
    "legend.fontsize": 8.8,
    "legend.title_fontsize": 9.600000000000001,
    "lines.linewidth": 1.2000000000000002,
    "lines.markersize": 4.800000000000001,
    "patch.linewidth": 0.8,
    "xtick.labelsize": 8.8,
    "xtick.major.size": 4.800000000000001,
    "xtick.major.width": 1.0,
    "xtick.minor.size": 3.2,
    "xtick.minor.width": 0.8,
    "ytick.labelsize": 8.8,
    "ytick.major.size": 4.800000000000001,
    "ytick.major.width": 1.0,
    "ytick.minor.size": 3.2,
    "ytick.minor.width": 0.8,
    # palette "colorblind"
    "axes.prop_cycle": cycler(
        color=[
            matplotlib.colors.to_rgb(hex_colour)  # as seaborn gives them: RGB tuples
            for hex_colour in (
                "#0173b2",
                "#de8f05",
                "#029e73",
                "#d55e00",
                "#cc78bc",
                "#ca9161",
                "#fbafe4",
                "#949494",
                "#ece133",
                "#56b4e9",
            )
        ]
    ),
}
