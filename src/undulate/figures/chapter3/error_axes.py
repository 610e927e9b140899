"""Chapter 3's error axes: labelled ticks at every decade (or every second) of a log error axis."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.ticker import LogLocator

#: an error axis spanning more decades than this labels every second decade (else every decade)
DECADES_LABELLED_EACH = 6


def decade_ticks(ax) -> None:
    """Labelled y ticks at every decade of a log error axis, every second one (down from the highest)
    past :data:`DECADES_LABELLED_EACH` decades (matplotlib labelled every third or fourth), the decades
    between unlabelled; worked out from the axis' limits at every draw (a label placed later may extend
    them).  An axis of fewer than three decades keeps matplotlib's log ticks."""
    from matplotlib.ticker import LogFormatterSciNotation, NullFormatter

    if ax.get_yscale() != "log":
        return
    ax.yaxis.set_major_locator(DecadeLocator(major=True))
    ax.yaxis.set_minor_locator(DecadeLocator(major=False))
    ax.yaxis.set_major_formatter(LogFormatterSciNotation())
    ax.yaxis.set_minor_formatter(NullFormatter())


class DecadeLocator(LogLocator):
    """The ticks of :func:`decade_ticks`: the labelled decades (``major``) or, between them, the others."""

    def __init__(self, major: bool):
        super().__init__(base=10.0, subs=(1.0,) if major else "auto")
        self.major = major

    def tick_values(self, vmin, vmax):
        lo, hi = sorted((vmin, vmax))
        if not (lo > 0 and np.isfinite(hi)):
            return super().tick_values(vmin, vmax)
        exps = np.arange(math.ceil(math.log10(lo) - 1e-9), math.floor(math.log10(hi) + 1e-9) + 1)
        if len(exps) < 3:
            return super().tick_values(vmin, vmax)
        step = 1 if len(exps) <= DECADES_LABELLED_EACH else 2
        labelled = (exps[-1] - exps) % step == 0  # the highest decade drawn labelled (the bounds lie near it)
        if self.major:
            return 10.0 ** exps[labelled]
        if step == 1:  # every decade labelled: matplotlib's minor ticks between them
            return super().tick_values(vmin, vmax)
        return 10.0 ** exps[~labelled]
