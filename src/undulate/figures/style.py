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

from ..pipeline.io import save_figure  # noqa: E402
from .theme import THEME  # noqa: E402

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
    "data_points",
    "n_covered",
    "place_clear",
    "place_beside",
    "note_beside_vline",
    "vline_note",
    "inside_frame",
    "clear_text",
    "extent",
    "CLEAR_LOCATIONS",
    "save",
    "discrete_colours",
    "LINE_HANDLE_LENGTH",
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
#: Legend handle length (in font sizes) that shows a dashed line as two dashes beside a solid one
#: (matplotlib's default 2.0 shows one dash, which reads as solid at small font sizes).
LINE_HANDLE_LENGTH = 3.0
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
    matplotlib.rcParams.update(THEME)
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


def log_ticks(ax, axis: str, values, integer: bool = False, keep=(), min_decades: float | None = None) -> None:
    """Readable ticks on a log axis: decades if the data span one, else ticks at the data values.

    Values at least ``min_decades`` (default :data:`MIN_TICK_DECADES`) apart are labelled: first every
    value of ``keep`` found among ``values`` (e.g. the thesis's own N = 750), then from the largest down;
    the others become unlabelled minor ticks.
    """
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter, NullLocator

    values = np.unique(np.asarray([v for v in np.ravel(values) if np.isfinite(v) and v > 0], dtype=float))
    target = ax.xaxis if axis == "x" else ax.yaxis
    target.set_minor_formatter(NullFormatter())
    if len(values) == 0:
        return
    n_decades = int(np.floor(np.log10(values.max()) + 1e-9) - np.ceil(np.log10(values.min()) - 1e-9)) + 1
    if n_decades >= 2 and not integer:
        return
    # label only values at least min_decades apart (750 next to 1000 would collide), always keeping
    # the largest and the ``keep`` values; the dropped ones become unlabelled minor ticks
    spacing = MIN_TICK_DECADES if min_decades is None else float(min_decades)
    kept = [v for v in values if np.any(np.isclose(v, np.asarray(keep, dtype=float), rtol=1e-9))]
    labelled = [float(v) for v in kept]
    for v in values[::-1]:
        if not labelled or min(abs(np.log10(v / w)) for w in labelled) >= spacing:
            labelled.append(float(v))
    labelled = np.array(sorted(labelled))
    target.set_major_locator(FixedLocator(labelled))
    skipped = np.setdiff1d(values, labelled)
    target.set_minor_locator(FixedLocator(skipped) if len(skipped) else NullLocator())

    def fmt(v, _pos=None):
        if integer:
            return f"{int(round(v))}"
        return f"{v:g}"

    target.set_major_formatter(FuncFormatter(fmt))


def _overlaid_axes(ax) -> list:
    """``ax`` and the axes drawn on the same area (twin axes)."""
    bounds = ax.get_position().bounds
    return [ax] + [o for o in ax.figure.axes if o is not ax and np.allclose(o.get_position().bounds, bounds)]


def extent(artist):
    """Display box of a legend or text (a text's box patch included)."""
    renderer = artist.figure.canvas.get_renderer()
    box = artist.get_window_extent(renderer)
    patch = getattr(artist, "get_bbox_patch", lambda: None)()
    if patch is not None:
        pad = patch.get_boxstyle().pad * artist.get_fontsize() * artist.figure.dpi / 72.0
        box = box.expanded(1.0, 1.0).padded(pad)
    return box


def data_points(ax, step: float = 2.0, exclude: Iterable = (), movable: bool = False) -> np.ndarray:
    """Display coordinates (pixels) of what an axes shows as data: its lines sampled every ``step`` pixels
    along their segments (straight in display space, so log axes are sampled right), the extent of their
    markers, the offsets of scatter collections and the boxes of its texts and legend, for the axes and its
    twins.  ``movable``: only what moves with the y limits (no texts, no legend, no line spanning the
    panel's height such as ``axvline``).

    Filled areas (maps, bands) are not data points: a legend over a filled map always covers it.
    """
    excluded = {id(a) for a in exclude}
    chunks = [np.empty((0, 2))]
    px_per_pt = ax.figure.dpi / 72.0
    for axis in _overlaid_axes(ax):
        for line in axis.get_lines():
            if id(line) in excluded or not line.get_visible():
                continue
            if movable and line.get_transform() == axis.get_xaxis_transform():
                continue
            xy = np.asarray(line.get_xydata(), dtype=float)
            if len(xy) == 0:
                continue
            with np.errstate(invalid="ignore", divide="ignore"):
                pix = line.get_transform().transform(xy)
            ok = np.all(np.isfinite(pix), axis=1)
            if line.get_marker() not in (None, "None", "", " "):
                r = line.get_markersize() * px_per_pt / 2
                for dx, dy in ((0, 0), (r, 0), (-r, 0), (0, r), (0, -r)):
                    chunks.append(pix[ok] + (dx, dy))
            if line.get_linestyle() in ("None", "", " "):
                continue
            for a, b, good in zip(pix[:-1], pix[1:], ok[:-1] & ok[1:]):
                if good:
                    n = int(np.hypot(*(b - a)) // step) + 2
                    chunks.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
        for coll in axis.collections:
            if id(coll) in excluded or not coll.get_visible() or type(coll).__name__ != "PathCollection":
                continue
            offsets = np.asarray(coll.get_offsets(), dtype=float)
            if len(offsets):
                chunks.append(coll.get_offset_transform().transform(offsets))
        boxes = [t for t in axis.texts if t.get_visible() and t.get_text() and not movable]
        if axis.get_legend() is not None and not movable:
            boxes.append(axis.get_legend())
        for text in boxes:
            if id(text) in excluded:
                continue
            box = extent(text)
            xs, ys = np.linspace(box.x0, box.x1, 9), np.linspace(box.y0, box.y1, 3)
            chunks.append(np.array([(x, y) for x in xs for y in ys]))
    return np.concatenate(chunks)


def n_covered(box, points: np.ndarray, pad: float = 1.0) -> int:
    """How many of ``points`` (display coordinates) fall inside the display box ``box`` grown by ``pad``."""
    if len(points) == 0:
        return 0
    x, y = points[:, 0], points[:, 1]
    inside = (x > box.x0 - pad) & (x < box.x1 + pad) & (y > box.y0 - pad) & (y < box.y1 + pad)
    return int(inside.sum())


#: where :func:`place_clear` tries a legend or text box, in this order (ties go to the first)
CLEAR_LOCATIONS = (
    "upper left",
    "upper right",
    "lower left",
    "lower right",
    "upper center",
    "lower center",
    "center left",
    "center right",
)
_LOC_ANCHOR = {
    "upper left": (0.02, 0.98, "left", "top"),
    "upper right": (0.98, 0.98, "right", "top"),
    "lower left": (0.02, 0.02, "left", "bottom"),
    "lower right": (0.98, 0.02, "right", "bottom"),
    "upper center": (0.5, 0.98, "center", "top"),
    "lower center": (0.5, 0.02, "center", "bottom"),
    "center left": (0.02, 0.5, "left", "center"),
    "center right": (0.98, 0.5, "right", "center"),
}


def lay_out(fig) -> None:
    """Run the figure's layout and measure every text, without rasterising anything.

    What the placement helpers need before they measure boxes: the constrained layout and the text
    extents of a draw, not its pixels (``canvas.draw()`` also paints every panel, about half the cost).
    ``fig`` may be a subfigure; the whole figure is laid out.
    """
    fig.get_figure(root=True).draw_without_rendering()


#: most layout passes :func:`settle_layout` runs, and the largest panel move (figure fraction; 1e-4
#: is 0.1 px of a 4 in figure at 160 dpi) that counts as settled
LAYOUT_PASSES = 8
LAYOUT_SETTLED = 1e-4


def settle_layout(fig, dpi: float | None = None, passes: int = LAYOUT_PASSES) -> None:
    """Lay ``fig`` out (at ``dpi``, default its own; without rasterising) until no panel moves by more
    than :data:`LAYOUT_SETTLED`, at most ``passes`` times.

    The constrained layout converges over several passes when a panel has a fixed aspect or the figure
    has legends or colour bars outside its panels: a layout frozen after one pass (an animation's) would
    differ from the one the next passes reach (Video 3.1's panel crept 7 px over its first frames)."""
    root = fig.get_figure(root=True)

    def positions():
        return np.array([ax.get_position().bounds for ax in root.axes])

    with _at_dpi(root, dpi):
        before = positions()
        for _ in range(passes):
            root.draw_without_rendering()
            after = positions()
            if after.shape == before.shape and np.all(np.abs(after - before) < LAYOUT_SETTLED):
                return
            before = after


@contextmanager
def _at_dpi(fig, dpi: float | None) -> Iterator[None]:
    """``fig`` at ``dpi`` (its own where ``None``) for the body, its own dpi again afterwards."""
    screen_dpi = fig.dpi
    if dpi is not None:
        fig.set_dpi(dpi)
    try:
        yield
    finally:
        fig.set_dpi(screen_dpi)


#: what keeps a laid-out figure still while it is written: no layout engine at all (one set to "none"
#: still makes every savefig lay the figure out first) and no tight box (its own extra layout draw)
_HELD_RC = {"figure.autolayout": False, "figure.constrained_layout.use": False, "savefig.bbox": None}


@contextmanager
def held_layout(fig, dpi: float, passes: int = 1, crop: bool = True) -> Iterator[Any]:
    """Lay ``fig`` out once at ``dpi`` (or until it settles, up to ``passes`` passes) and keep that
    layout while the body writes it; yields the crop box measured in it (inches,
    :func:`matplotlib.figure.Figure.get_tightbbox` padded by ``savefig.pad_inches``), or ``None``
    where ``crop`` is off or ``savefig.bbox`` is not ``"tight"`` (the whole figure is written).

    A savefig lays the figure out and measures its tight box once more for every file: a PDF and a PNG
    of one figure cost two layouts and two measurements of every text and tick label.  Held, they cost
    one, and both files show the same layout (the PDF's was its own, at 72 dpi, before)."""
    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    engine = fig.get_layout_engine()
    laid_out = engine is not None and not isinstance(engine, PlaceHolderLayoutEngine)
    if laid_out or crop:  # a drawn figure, at dpi, for the crop: legends and annotations are placed by a draw
        settle_layout(fig, dpi, passes if laid_out else 1)
    box = _tight_box(fig, dpi) if crop and matplotlib.rcParams["savefig.bbox"] == "tight" else None
    try:
        with matplotlib.rc_context(_HELD_RC):
            fig.set_layout_engine(None)
            yield box
    finally:
        if engine is not None:
            fig.set_layout_engine(engine)


def _tight_box(fig, dpi: float):
    """The figure's tight box in inches measured at ``dpi``, padded as savefig pads it."""
    with _at_dpi(fig, dpi):
        box = fig.get_tightbbox()
    return box.padded(matplotlib.rcParams["savefig.pad_inches"])


def place_clear(ax, make, locations: Sequence[str] = CLEAR_LOCATIONS, make_room: bool = False, outside=None):
    """Put a legend or text box where it covers no data of ``ax`` (nor of its twins).

    ``make(loc)`` creates the artist at a location named as in :data:`CLEAR_LOCATIONS` (a legend:
    ``lambda loc: ax.legend(loc=loc, ...)``; a text box: :func:`clear_text`) and returns it.  Every
    location in ``locations`` is tried and the one covering the fewest data points (:func:`data_points`)
    is kept.  If each covers some and ``make_room`` is set, the y axis is extended at the top until the
    box at the first upper location sits above the data and the upper locations are tried again (lines
    across the whole height, e.g. ``axvline``, still count).  If the box still covers data and ``outside``
    is given, ``outside()`` creates the artist outside the data area instead (the fallback: a legend
    above the panel).  Returns the artist.
    """
    lay_out(ax.figure)  # the layout, so that the boxes are measured where they will be drawn
    points = data_points(ax)
    best = _least_covered(ax, make, locations, points)
    if best[0] and make_room and any(loc.startswith("upper") for loc in locations):
        # room above the data: measure the upper locations again once the axis is extended
        uppers = [loc for loc in locations if loc.startswith("upper")]
        artist = make(uppers[0])
        _make_room(ax, artist)
        artist.remove()
        lay_out(ax.figure)
        best = _least_covered(ax, make, uppers, data_points(ax))
    if best[0] and outside is not None:
        return outside()
    return make(best[1])


def _least_covered(ax, make, locations, points) -> tuple[int, str]:
    """(points covered, location) of the location where ``make`` covers the fewest ``points`` (the first
    of equals).  Each trial artist is removed right after it is measured (a new legend replaces the axes'
    legend, so an older one must not be removed later)."""
    best = None
    for loc in locations:
        artist = make(loc)
        covered = n_covered(extent(artist), points)
        artist.remove()
        if best is None or covered < best[0]:
            best = (covered, loc)
        if covered == 0:
            break
    return best


def _make_room(ax, artist) -> None:
    """Extend the y axes (``ax`` and its twins, by the same share) at the top so that ``artist`` (a box at
    the top of ``ax``) sits above their data; at most by a factor 1/0.3 of the span."""
    points = data_points(ax, movable=True)
    box, frame = extent(artist), ax.get_window_extent()
    inside = (points[:, 0] >= frame.x0) & (points[:, 0] <= frame.x1)
    inside &= (points[:, 1] >= frame.y0) & (points[:, 1] <= frame.y1)
    if not inside.any():
        return
    # the data's highest point must come down below the box (and a gap): shrink the data's share of the axis
    top = points[inside, 1].max()
    share = (box.y0 - 4.0 - frame.y0) / max(top - frame.y0, 1.0)
    if share >= 1.0:
        return
    for axis in _overlaid_axes(ax):  # a display height scales by ``share`` on every axis alike
        lo, hi = axis.get_ylim()
        log = axis.get_yscale() == "log"
        a, b = (np.log10(lo), np.log10(hi)) if log else (lo, hi)
        b = a + (b - a) / max(share, 0.3)
        axis.set_ylim(*((10**a, 10**b) if log else (a, b)))


def place_beside(ax, line, text: str, gap: float = 4.0, fallback=None, draw: bool = True, **kw):
    """Write ``text`` next to ``line`` (a Line2D of ``ax``, e.g. a fitted slope): at the first of a few
    points along the line, on either side of it and ``gap`` points off it, where the text covers no data
    (:func:`data_points`, the line included) and stays inside the panel.  If every place covers some,
    ``fallback()`` is returned if given (e.g. a :func:`place_clear` box), else the least-covering place.
    ``kw`` go to ``ax.annotate``.  Returns the artist.

    The figure is drawn first so that the layout is final; with ``draw=False`` the caller has drawn it
    (a text inside a panel does not move the panels, so several labels need one draw, not one each).
    """
    if draw:
        lay_out(ax.figure)
    points = data_points(ax)
    frame = ax.get_window_extent()
    with np.errstate(invalid="ignore", divide="ignore"):
        pix = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
    pix = pix[np.all(np.isfinite(pix), axis=1)]
    if len(pix) < 2:
        return fallback() if fallback is not None else None

    def make(frac, side):
        # the point at this fraction of the line's length (in display space) and the line's direction there
        along = np.r_[0.0, np.cumsum(np.hypot(*np.diff(pix, axis=0).T))]
        i = int(np.clip(np.searchsorted(along, frac * along[-1]), 1, len(pix) - 1))
        step = pix[i] - pix[i - 1]
        at = pix[i - 1] + (frac * along[-1] - along[i - 1]) / max(along[i] - along[i - 1], 1e-9) * step
        d = step / max(np.hypot(*step), 1e-9)
        nx, ny = side * -d[1], side * d[0]  # the normal on this side: the text grows away from the line
        return ax.annotate(
            text,
            ax.transData.inverted().transform(at),
            xytext=(gap * nx, gap * ny),
            textcoords="offset points",
            ha="left" if nx > 0.3 else "right" if nx < -0.3 else "center",
            va="bottom" if ny > 0 else "top",
            **kw,
        )

    best = None
    for frac in (0.5, 0.4, 0.6, 0.3, 0.7, 0.2, 0.8):
        for side in (1.0, -1.0):
            artist = make(frac, side)
            box = extent(artist)
            covered = n_covered(box, points) + (0 if inside_frame(box, frame) else len(points) + 1)
            if covered == 0:
                return artist
            artist.remove()
            if best is None or covered < best[0]:
                best = (covered, frac, side)
    return fallback() if fallback is not None else make(best[1], best[2])


def vline_note(ax, x: float, y: float, side: int, text: str, gap: float = 3.0, fontsize: float = 6.5, **kw):
    """A vertical note ``gap`` points left (``side`` −1) or right (+1) of the vertical line at data ``x``,
    centred at axes fraction ``y``.  ``kw`` go to ``ax.annotate``."""
    return ax.annotate(
        text,
        xy=(x, y),
        xycoords=("data", "axes fraction"),
        xytext=(gap * side, 0),
        textcoords="offset points",
        rotation=90,
        ha="left" if side > 0 else "right",
        va="center",
        fontsize=fontsize,
        **kw,
    )


def inside_frame(box, frame) -> bool:
    """Whether the display box ``box`` lies within the display box ``frame`` (an axes' window extent)."""
    return frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1


def note_beside_vline(ax, x: float, text: str, gap: float = 3.0, fontsize: float = 6.5, **kw):
    """A vertical note beside the vertical line at data ``x`` (left of it, else right; ``gap`` points
    off it, never on it), inside the panel at the height where it covers the fewest data points
    (:func:`data_points`) of the panel and its twins.  ``kw`` go to ``ax.annotate``.  Returns the artist.
    Draws the figure first (the layout must be final)."""
    lay_out(ax.figure)
    points = data_points(ax)
    frame = ax.get_window_extent()

    def make(y, side):
        return vline_note(ax, x, y, side, text, gap=gap, fontsize=fontsize, **kw)

    best = None
    # centres from the middle outwards, every 5 % of the height, on the left side first
    for side in (-1, 1):
        for y in 0.5 + np.array([0.0, *np.repeat(np.arange(0.05, 0.5, 0.05), 2) * np.tile([-1, 1], 9)]):
            note = make(y, side)
            box = extent(note)
            note.remove()
            covered = n_covered(box, points) + (0 if inside_frame(box, frame) else len(points) + 1)
            if best is None or covered < best[0]:
                best = (covered, y, side)
            if covered == 0:
                return make(y, side)
    return make(best[1], best[2])


def clear_text(ax, text: str, **kw):
    """``make`` function for :func:`place_clear`: a boxed text at a location of the axes."""

    def make(loc):
        x, y, ha, va = _LOC_ANCHOR[loc]
        box = dict(boxstyle="round,pad=0.25", fc="white", ec="none", alpha=0.9)
        return ax.text(x, y, text, transform=ax.transAxes, ha=ha, va=va, bbox=box, zorder=11, **kw)

    return make


def discrete_colours(n: int, cmap: str = SEQUENTIAL_CMAP) -> list:
    """``n`` colours sampled from a sequential map (avoiding its lightest end)."""
    cm = matplotlib.colormaps[cmap]
    return [cm(x) for x in np.linspace(0.0, 0.85, max(n, 1))]


_IMAGE_SUFFIXES = {".pdf", ".png", ".svg", ".eps", ".jpg", ".jpeg", ".tif", ".tiff"}


def save(fig, outputs: Iterable[str | os.PathLike], close: bool = True) -> list[Path]:
    """Write ``fig`` to every image path in ``outputs`` (PDF, PNG, ...), atomically, all from one
    layout at ``savefig.dpi`` (:func:`held_layout`).

    Paths with other suffixes (``.json`` sidecars, ``.gif`` ...) are ignored here.
    Returns the paths written.
    """
    images = [Path(out) for out in outputs if Path(out).suffix.lower() in _IMAGE_SUFFIXES]
    if images:
        with held_layout(fig, matplotlib.rcParams["savefig.dpi"]) as crop:
            for out in images:
                save_figure(out, fig, format=out.suffix.lower()[1:], bbox_inches=crop)
    if close:
        plt.close(fig)
    return images
