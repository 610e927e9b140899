"""The one plotting style of the project (seaborn theme + matplotlib rc settings).

Every figure function goes through :func:`figure` to create its canvas and
:func:`save` to write it, so that fonts, sizes, colour maps and file handling are
the same everywhere.

Choices
-------
* seaborn ``ticks`` theme, ``paper`` context scaled up slightly so that labels stay
  readable when a double-column figure is shrunk to a page width.
* Colour maps with monotone luminance, which survive grey-scale printing:
  :data:`SEQUENTIAL_CMAP` (viridis) for ordered parameters such as N, and
  :data:`SIGNED_CMAP` (cividis) for signed fields (kymograms).  Line colours come from
  seaborn's ``colorblind`` palette; where a figure specifies colours (powers: green,
  red, black) line styles differ as well, so the curves stay distinguishable in grey.
* PDF/PS fonts are embedded as TrueType (``fonttype 42``) so text stays editable.
* Writes are atomic: each file goes to a temporary file in the destination
  directory first and is moved into place with :func:`os.replace`, so an interrupted
  run never leaves a truncated figure behind.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator, Sequence

import matplotlib

if not os.environ.get("MPLBACKEND") and not os.environ.get("DISPLAY"):
    matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import seaborn as sns  # noqa: E402

from ..pipeline.io import save_figure  # noqa: E402

__all__ = [
    "SEQUENTIAL_CMAP",
    "SIGNED_CMAP",
    "PALETTE",
    "POWER_COLOURS",
    "MARKERS",
    "SINGLE_COLUMN",
    "DOUBLE_COLUMN",
    "apply",
    "figure",
    "label_panels",
    "sci_axis",
    "annotate_dropped",
    "log_ticks",
    "save",
    "discrete_colours",
]

#: Sequential colour map for ordered parameters (e.g. mesh size N).
SEQUENTIAL_CMAP = "viridis"
#: Colour map for signed fields (kymograms); monotone luminance, so sign reads in grey too.
SIGNED_CMAP = "cividis"
#: Line colours.
PALETTE = "colorblind"
#: Powers as specified for Fig 3.7 (W green, D red, V black).
POWER_COLOURS = {"W": "#1a9850", "D": "#d73027", "V": "black"}
#: Marker cycle, one per BDF order k = 1..5 (and beyond).
MARKERS = ("o", "s", "^", "D", "v", "P", "X")
#: Figure widths in inches.
SINGLE_COLUMN = 3.4
DOUBLE_COLUMN = 6.9

_RC: dict[str, Any] = {
    "font.size": 9,
    "axes.labelsize": 9,
    "axes.titlesize": 9,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "legend.fontsize": 7.5,
    "legend.frameon": False,
    "lines.linewidth": 1.3,
    "lines.markersize": 4.5,
    "axes.linewidth": 0.8,
    "image.cmap": SEQUENTIAL_CMAP,
    "savefig.dpi": 200,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.03,
    "figure.dpi": 100,
    "pdf.fonttype": 42,
    "ps.fonttype": 42,
    "axes.formatter.use_mathtext": True,
    "axes.formatter.limits": (-3, 4),
    "mathtext.default": "regular",
}


def apply() -> None:
    """Activate the project style (idempotent)."""
    sns.set_theme(context="paper", style="ticks", palette=PALETTE, rc=_RC)
    matplotlib.rcParams.update(_RC)


@contextmanager
def _styled() -> Iterator[None]:
    with matplotlib.rc_context():
        apply()
        yield


def figure(
    nrows: int = 1,
    ncols: int = 1,
    width: float | str = "double",
    height: float | None = None,
    aspect: float = 0.75,
    panel_labels: bool | Sequence[str] = True,
    **subplot_kw: Any,
):
    """A styled figure and a flat array of axes.

    ``width`` is ``"single"``, ``"double"`` or inches; ``height`` defaults to
    ``width / ncols * aspect * nrows``.  ``panel_labels`` adds bold A, B, C, ... (or the
    given labels) to the top-left corner of each axis.  Extra keywords go to
    :func:`matplotlib.pyplot.subplots` (``sharex``, ``gridspec_kw`` ...).
    Returns ``(fig, axes)`` with ``axes`` a 1-D numpy array.
    """
    apply()
    w = {"single": SINGLE_COLUMN, "double": DOUBLE_COLUMN}.get(width, width) if isinstance(width, str) else width
    if height is None:
        height = w / ncols * aspect * nrows
    subplot_kw.setdefault("layout", "constrained")
    fig, axes = plt.subplots(nrows, ncols, figsize=(w, height), squeeze=False, **subplot_kw)
    axes = axes.ravel()
    if panel_labels:
        labels = panel_labels if not isinstance(panel_labels, bool) else None
        label_panels(axes, labels)
    return fig, axes


def label_panels(axes: Iterable, labels: Sequence[str] | None = None) -> None:
    """Bold panel letters just outside the top-left corner of each axis."""
    axes = list(axes)
    labels = labels or [chr(ord("A") + i) for i in range(len(axes))]
    for ax, lab in zip(axes, labels):
        ax.text(-0.02, 1.02, lab, transform=ax.transAxes, fontweight="bold", fontsize=10, ha="right", va="bottom")


def sci_axis(ax, axis: str = "y") -> None:
    """Force a common ×10^n factor on an axis (as the thesis's panels show)."""
    ax.ticklabel_format(style="sci", scilimits=(0, 0), axis=axis, useMathText=True, useOffset=False)


def annotate_dropped(ax, n_dropped: int, what: str = "failed point", where: str = "lower right") -> None:
    """Visible note on a panel that data were dropped (never drop silently).

    ``where`` is ``"lower right"``, ``"upper right"`` or ``"title"`` (right-aligned title slot).
    """
    if not n_dropped:
        return
    text = f"{n_dropped} {what}{'' if n_dropped == 1 else 's'} dropped"
    if where == "title":
        text = f"{n_dropped} failed (dropped)"
    colour = "#b2182b"
    if where == "title":
        ax.set_title(text, loc="right", fontsize=6.5, color=colour)
        return
    y, va = (0.98, "top") if where == "upper right" else (0.02, "bottom")
    ax.text(
        0.98,
        y,
        text,
        transform=ax.transAxes,
        ha="right",
        va=va,
        fontsize=6.5,
        color=colour,
        zorder=10,
        bbox=dict(boxstyle="round,pad=0.2", fc="white", ec=colour, lw=0.6, alpha=0.9),
    )


#: Minimum spacing (in decades) between two labelled ticks of :func:`log_ticks`.
MIN_TICK_DECADES = 0.2


def log_ticks(ax, axis: str, values, integer: bool = False) -> None:
    """Readable ticks on a log axis: decades if the data span one, else ticks at the data values."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter, NullLocator

    values = np.unique(np.asarray([v for v in np.ravel(values) if np.isfinite(v) and v > 0], dtype=float))
    target = ax.xaxis if axis == "x" else ax.yaxis
    target.set_minor_formatter(NullFormatter())
    if len(values) == 0:
        return
    n_decades = int(np.floor(np.log10(values.max()) + 1e-9) - np.ceil(np.log10(values.min()) - 1e-9)) + 1
    if n_decades >= 2 and not integer:
        return
    # label only values at least MIN_TICK_DECADES apart (750 next to 1000 would collide),
    # always keeping the largest; the dropped ones become unlabelled minor ticks
    labelled = [values[-1]]
    for v in values[-2::-1]:
        if np.log10(labelled[-1] / v) >= MIN_TICK_DECADES:
            labelled.append(v)
    labelled = np.array(sorted(labelled))
    target.set_major_locator(FixedLocator(labelled))
    skipped = np.setdiff1d(values, labelled)
    target.set_minor_locator(FixedLocator(skipped) if len(skipped) else NullLocator())

    def fmt(v, _pos=None):
        if integer:
            return f"{int(round(v))}"
        return f"{v:g}"

    target.set_major_formatter(FuncFormatter(fmt))


def discrete_colours(n: int, cmap: str = SEQUENTIAL_CMAP) -> list:
    """``n`` colours sampled from a sequential map (avoiding its lightest end)."""
    cm = matplotlib.colormaps[cmap]
    return [cm(x) for x in np.linspace(0.0, 0.85, max(n, 1))]


_IMAGE_SUFFIXES = {".pdf", ".png", ".svg", ".eps", ".jpg", ".jpeg", ".tif", ".tiff"}


def save(fig, outputs: Iterable[str | os.PathLike], close: bool = True) -> list[Path]:
    """Write ``fig`` to every image path in ``outputs`` (PDF, PNG, ...), atomically.

    Paths with other suffixes (``.json`` sidecars, ``.gif`` ...) are ignored here.
    Returns the paths written.
    """
    written = []
    for out in outputs:
        out = Path(out)
        suffix = out.suffix.lower()
        if suffix not in _IMAGE_SUFFIXES:
            continue
        save_figure(out, fig, format=suffix[1:])
        written.append(out)
    if close:
        plt.close(fig)
    return written
