"""Chapter 6 and Appendix A figures: the gait colours, markers and labels, the viscosity axis and the helpers that more than one figure uses (the extensions draw in the same colours)."""

from __future__ import annotations

import matplotlib
import matplotlib.ticker
import numpy as np
import xarray as xr

from .. import style

#: Fig 6.1 colours (thesis caption): frequency green, wavelength blue, amplitude red
GAIT_COLOURS = {"frequency": "#1a9850", "wavelength": "#2166ac", "amplitude": "#b2182b"}
GAIT_MARKERS = {"frequency": "s", "wavelength": "D", "amplitude": "^"}
GAIT_LABELS = {"frequency": r"$f$ / Hz", "wavelength": r"$\lambda\,/\,L_0$", "amplitude": r"$A\,L_0$"}
BAND_COLOUR = "#d62728"  # red optimal band (Fig 6.4)
MU_LABEL = r"$\mu$ / Pa s"


def json_value(ds: xr.Dataset, name: str) -> float:
    return float(ds[name].values)


def log_mu_axis(ax, label: str = MU_LABEL) -> None:
    ax.set_xscale("log")
    ax.set_xlabel(label)


def mu_ip_line(ax, mu_ip: float, label: str | None = r"$\bar\mu_\mathrm{ip}$") -> None:
    ax.axvline(mu_ip, color="black", ls="--", lw=1.0, label=label)


def colourbar(fig, ax, values, label: str, cmap: str = style.SEQUENTIAL_CMAP) -> None:
    """A colour bar of the discrete line colours (:func:`style.discrete_colours`), one cell per value."""
    values = np.asarray(values, dtype=float)
    colours = style.discrete_colours(len(values), cmap)
    mids = (values[1:] + values[:-1]) / 2
    first = values[0] - (mids[0] - values[0]) if len(values) > 1 else values[0] - 0.5
    last = values[-1] + (values[-1] - mids[-1]) if len(values) > 1 else values[0] + 0.5
    norm = matplotlib.colors.BoundaryNorm(np.concatenate([[first], mids, [last]]), len(values))
    mappable = matplotlib.cm.ScalarMappable(norm=norm, cmap=matplotlib.colors.ListedColormap(colours))
    step = max(1, int(np.ceil(len(values) / 6)))
    bar = fig.colorbar(mappable, ax=ax, pad=0.02, aspect=22, ticks=values[::step])
    bar.ax.set_yticklabels([f"{v:g}" for v in values[::step]])
    bar.set_label(label)
