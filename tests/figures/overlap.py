"""Geometry checks of drawn figures: does a legend, label or text box cover plotted data?

Independent of the placement code in undulate.figures.style: lines are tested segment by segment with
matplotlib's own path–box intersection, markers by their vertices grown by the marker radius.
"""

import numpy as np
from matplotlib.path import Path

from undulate.figures.style import lay_out


def box_of(artist):
    """Display box of a legend or text, with a text's box patch (draw the figure first: the box is
    measured in the layout of the last draw)."""
    fig = artist.figure
    box = artist.get_window_extent(fig.canvas.get_renderer())
    patch = getattr(artist, "get_bbox_patch", lambda: None)()
    if patch is not None:
        box = patch.get_window_extent(fig.canvas.get_renderer())
    return box


def covered(ax, box, skip=(), twins=True) -> list[str]:
    """Labels (or reprs) of the lines and markers of ``ax`` (and its twin axes) that enter display box ``box``."""
    axes = [ax]
    if twins:
        bounds = ax.get_position().bounds
        axes += [o for o in ax.figure.axes if o is not ax and np.allclose(o.get_position().bounds, bounds)]
    skipped = {id(a) for a in skip}
    hits = []
    for axis in axes:
        for line in axis.get_lines():
            if id(line) in skipped or not line.get_visible():
                continue
            xy = np.asarray(line.get_xydata(), float)
            with np.errstate(invalid="ignore", divide="ignore"):
                pix = line.get_transform().transform(xy) if len(xy) else np.empty((0, 2))
            ok = np.all(np.isfinite(pix), axis=1)
            name = line.get_label() or repr(line)
            if line.get_marker() not in (None, "None", "", " "):
                r = line.get_markersize() * ax.figure.dpi / 72 / 2
                grown = box.padded(r)
                inside = (
                    (pix[ok, 0] > grown.x0)
                    & (pix[ok, 0] < grown.x1)
                    & (pix[ok, 1] > grown.y0)
                    & (pix[ok, 1] < grown.y1)
                )
                if inside.any():
                    hits.append(f"markers of {name}")
                    continue
            if line.get_linestyle() in ("None", "", " "):
                continue
            for a, b, good in zip(pix[:-1], pix[1:], ok[:-1] & ok[1:]):
                if good and Path(np.array([a, b])).intersects_bbox(box, filled=False):
                    hits.append(f"line {name}")
                    break
    return hits


def inside(ax, box, pad: float = 1.0) -> bool:
    """Whether display box ``box`` lies inside the data area of ``ax`` (within ``pad`` pixels)."""
    frame = ax.get_window_extent()
    return (
        frame.x0 - pad <= box.x0 and box.x1 <= frame.x1 + pad and frame.y0 - pad <= box.y0 and box.y1 <= frame.y1 + pad
    )


def annotations(fig, skip=tuple("ABCDEF")):
    """(axes, artist, text) for every legend and text of every panel, the figure laid out first (the
    layout and text extents of a draw, without its pixels); panel letters and arrows' empty texts are
    left out."""
    lay_out(fig)
    for ax in fig.axes:
        artists = list(ax.texts) + ([ax.get_legend()] if ax.get_legend() is not None else [])
        for artist in artists:
            text = artist.get_text() if hasattr(artist, "get_text") else "legend"
            if text in skip or not text:  # an empty text is an arrow's annotation: the arrow is data
                continue
            yield ax, artist, text


def boxes_inside(fig, skip=tuple("ABCDEF")):
    """The :func:`annotations` drawn inside a panel's data area; boxes outside it are left out (lines are
    clipped at the frame, :func:`covered` does not clip)."""
    for ax, artist, text in annotations(fig, skip):
        if inside(ax, box_of(artist)):
            yield ax, artist, text
