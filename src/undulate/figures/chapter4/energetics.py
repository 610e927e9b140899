"""Fig 4.8: the energetics over (a, b), W, COT and the directions of decreasing B and increasing ξ across the regime boundaries."""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import xarray as xr

from ...analysis.costs import gradient_direction
from ...analysis.regimes import contour_segments
from .. import FigureResult, maps, style
from .common import COT_LABEL, OPTIMUM_COLOUR, canvas, decade_text, finite_range, regime_cells, regime_lines
from .regimes import label_regime_lines

__all__ = ["fig4_8"]


# Figs 4.8, 4.9, Video 4.1: energetics


def _vertex_near(ds: xr.Dataset, name: str, axis: int, fraction: float, ax) -> np.ndarray | None:
    """The vertex of stored line ``name`` whose coordinate ``axis`` (0 = x, 1 = y) is nearest to
    ``fraction`` of the panel's range along that axis (where an arrow starts), or None."""
    pieces = contour_segments(ds, name)
    if not pieces:
        return None
    vertices = np.concatenate(pieces)
    lo, hi = (ax.get_xlim(), ax.get_ylim())[axis]
    return vertices[int(np.argmin(np.abs(vertices[:, axis] - (lo + fraction * (hi - lo)))))]


def _arrow(ax, start, delta, text, **text_kw):
    """An arrow from ``start`` by ``delta`` (data coordinates).  Returns the function that writes ``text``
    beside the arrow where it covers no line nor marker (at the arrow's tip the label sat on the regime
    lines), else at the tip with ``text_kw``; call it in the final layout."""
    tip = (start[0] + delta[0], start[1] + delta[1])
    ax.annotate(
        "", xy=tip, xytext=tuple(start), arrowprops=dict(arrowstyle="-|>", color="black", lw=1.4, mutation_scale=12)
    )
    # an invisible line along the arrow: what the label is placed beside (not data itself)
    (guide,) = ax.plot([start[0], tip[0]], [start[1], tip[1]], visible=False)
    kw = {"fontsize": 8, "path_effects": maps.halo(2.5), "zorder": 9}

    def label():
        return style.place_beside(
            ax, guide, text, gap=3.0, fallback=lambda: ax.annotate(text, tip, **kw, **text_kw), **kw
        )

    return label


def fig4_8(inputs: Mapping[str, xr.Dataset], options: dict) -> FigureResult:
    """Fig 4.8: regime boundaries with the directions of decreasing B and increasing ξ (A), W (B),
    log|D_I| (C), log|D_F| (D), D_I/D (E) and COT*/COT*min with its gradient direction (F)."""
    reg, en = inputs["regimes"], inputs["energetics"]
    fig, ax = canvas([["A", "B"], ["C", "D"], ["E", "F"]], style.DOUBLE_COLUMN, 7.6)
    labels, arrows, a_lines = _boundary_directions_panel(ax["A"], reg)
    W_label = (
        r"$\log_{10}\,W/W_\mathrm{min}$"
        if en.attrs["work_normalisation"] == "min"
        else r"$\log_{10}\,W/W_\mathrm{max}$"
    )
    failed = en.get("failed")
    maps.filled_map(ax["B"], en["W_rel"], log_values=True, cbar_label=W_label, failed=failed)
    maps.filled_map(ax["C"], -en["D_I"], log_values=True, cbar_label=r"$\log_{10}\,|D_I|$", failed=failed)
    maps.filled_map(ax["D"], -en["D_F"], log_values=True, cbar_label=r"$\log_{10}\,|D_F|$", failed=failed)
    maps.filled_map(ax["E"], en["D_I_share"], levels=np.linspace(0, 1, 11), cbar_label=r"$D_I\,/\,D$", failed=failed)
    maps.filled_map(ax["F"], en["COT_rel"], log_values=True, cbar_label=COT_LABEL, failed=failed)
    direction = _cot_gradient_arrow(ax["F"], en)
    # what the arrow means, and how the contours differ from the thesis's, above the panel (inside it
    # the longer text left the panel or met the minimum's note)
    bend = _contour_bend(en)
    arrow_text = "arrow ∇COT*: mean direction\nof steepest increase"
    ax["F"].set_title(arrow_text + (f"\n{bend['text']}" if bend["text"] else ""), fontsize=6.5, loc="right")
    cot_min_at = (float(en.attrs["COT_min_at_x"]), float(en.attrs["COT_min_at_y"]))
    edges = _grid_edges(en)
    cot_note = _cot_minimum_note(en, edges)
    _mark_minimum(ax["F"], cot_min_at, cot_note, on_edge=bool(edges))
    for label in labels:  # in the final layout
        label()
    # the green line named beside itself, as in Fig 4.6E: the key beside A names the regimes I/II/III,
    # whose boundaries the blue lines are, but not the a | b homogeneity boundary σA/Ā = 0.15.  After
    # the arrows' labels, so it avoids them; the blue lines stay unlabelled (where the I | II line is
    # short, their labels had no free place beside the arrows)
    style.lay_out(fig)
    boundary_labels = label_regime_lines(ax["A"], reg, {"homogeneous": a_lines.get("homogeneous", [])})
    info = {
        "W_span_decades": float(en.attrs["W_span_decades"]),
        "D_I_span_decades": float(en.attrs["D_I_span_decades"]),
        "D_F_span_decades": float(en.attrs["D_F_span_decades"]),
        "COT_min": float(en.attrs["COT_min"]),
        "COT_min_at": [float(en.attrs["COT_min_at_x"]), float(en.attrs["COT_min_at_y"])],
        "COT_min_on_grid_edges": edges,
        "COT_min_note": cot_note,
        "COT_gradient_direction_deg": direction,
        "COT_gradient_spread_deg": float(en.attrs["COT_gradient_spread_deg"]),
        "COT_contour_bend": bend,
        "D_I_share_range": finite_range(en["D_I_share"]),
        "arrows": arrows,
        "boundary_labels": boundary_labels,
        "work_normalisation": en.attrs["work_normalisation"],
        "bmr_normalisation": en.attrs["bmr_normalisation"],
    }
    return FigureResult(fig, info, n_failed=int(np.asarray(failed.values, bool).sum()) if failed is not None else 0)


def _boundary_directions_panel(ax_a, reg: xr.Dataset) -> tuple:
    """Fig 4.8A: the regimes with the arrows of decreasing B and increasing ξ from the I | II boundary.
    Returns (the arrows' labels, placed in the final layout; their starts for the sidecar; the boundary
    lines drawn, {name: pieces})."""
    regime_cells(ax_a, reg, "regime")
    lines = regime_lines(ax_a, reg, homogeneous=True)
    arrows, labels = {}, []
    # a ∝ 1/B at fixed µ, f, ε (→) and b ∝ ξ (↑); both arrows start on the computed I | II boundary:
    # the horizontal one where it runs vertically (a quarter up the panel), the vertical one where it
    # runs horizontally (a quarter across)
    start_B = _vertex_near(reg, "U_upper", 1, 0.25, ax_a)
    start_xi = _vertex_near(reg, "U_upper", 0, 0.25, ax_a)
    if start_B is not None:
        labels.append(
            _arrow(
                ax_a,
                start_B,
                (1.2, 0.0),
                r"$B\downarrow$",
                xytext=(3, 0),
                textcoords="offset points",
                ha="left",
                va="center",
            )
        )
        arrows["B_decreasing_from"] = start_B.tolist()
    if start_xi is not None:
        labels.append(
            _arrow(
                ax_a,
                start_xi,
                (0.0, 0.8),
                r"$\xi\uparrow$",
                xytext=(0, 3),
                textcoords="offset points",
                ha="center",
                va="bottom",
            )
        )
        arrows["xi_increasing_from"] = start_xi.tolist()
    return labels, arrows, lines


def _cot_gradient_arrow(ax_f, en: xr.Dataset) -> float:
    """Fig 4.8F's arrow of the mean COT* gradient direction from the panel's centre, named.  Returns the
    direction in degrees."""
    direction = float(en.attrs["COT_gradient_direction_deg"])
    centre = (np.mean(ax_f.get_xlim()), np.mean(ax_f.get_ylim()))
    step = 0.9 * np.array([math.cos(math.radians(direction)), math.sin(math.radians(direction))])
    ax_f.annotate(
        "",
        xy=(centre[0] + step[0], centre[1] + step[1]),
        xytext=centre,
        arrowprops=dict(arrowstyle="-|>", color="#1a7f37", lw=2.0, mutation_scale=14),
    )
    ax_f.annotate(  # at the arrow's tip: the minimum's note sits by the grid's edge, away from it
        r"$\nabla\,\mathrm{COT}$",
        (centre[0] + step[0], centre[1] + step[1]),
        xytext=(4, 4),
        textcoords="offset points",
        color="#1a7f37",
        fontsize=8,
        fontweight="bold",
        bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8),
    )
    return direction


#: Fig 4.8F compares the COT* contours on either side of this a: beyond it the body wave stops travelling
#: (λ̄ undefined, §4.2), where the referee saw our contours bend
BEND_SPLIT_A = 1e3
#: the mean gradient directions on the two sides differ by more than this: the contours are not parallel
BEND_MIN_DEG = 5.0


def _contour_bend(en: xr.Dataset) -> dict:
    """The thesis reads Fig 4.8F's contours as straight and parallel: the mean direction of ∇ log COT* for
    a ≤ BEND_SPLIT_A and for a > BEND_SPLIT_A (from the map), and a title saying whether they bend."""
    x, y = str(en.attrs.get("x", "a")), str(en.attrs.get("y", "b"))
    field = en["COT_rel"].transpose(x, y)
    a = field[x].values
    low, high = field.isel({x: np.flatnonzero(a <= BEND_SPLIT_A)}), field.isel({x: np.flatnonzero(a > BEND_SPLIT_A)})
    if low.sizes[x] < 2 or high.sizes[x] < 2:
        return {"text": ""}
    d_low, d_high = gradient_direction(low, x, y)[0], gradient_direction(high, x, y)[0]
    if not (math.isfinite(d_low) and math.isfinite(d_high)):
        return {"text": ""}
    turn = (d_high - d_low + 180.0) % 360.0 - 180.0
    split = decade_text(BEND_SPLIT_A)
    verdict = f"they bend for $a > {split}$" if abs(turn) > BEND_MIN_DEG else "straight here too"
    text = (
        f"thesis: straight, parallel contours;\nhere ∇ at {d_low:.0f}° ($a \\leq {split}$), "
        f"{d_high:.0f}° ($a > {split}$):\n{verdict}"
    )
    return {"direction_low_deg": d_low, "direction_high_deg": d_high, "turn_deg": turn, "text": text}


def _grid_edges(en: xr.Dataset) -> list[str]:
    """The edges of the (a, b) grid on which the COT* minimum lies ("bottom", "right", ...; empty: interior),
    from the map's ``COT_min_index_x/y``."""
    i, j = int(en.attrs["COT_min_index_x"]), int(en.attrs["COT_min_index_y"])
    n_x, n_y = en.sizes[str(en.attrs.get("x", "a"))], en.sizes[str(en.attrs.get("y", "b"))]
    return [
        name
        for name, on in (("bottom", j == 0), ("top", j == n_y - 1), ("left", i == 0), ("right", i == n_x - 1))
        if on
    ]


def _cot_minimum_note(en: xr.Dataset, edges: list[str]) -> str:
    """Fig 4.8F's note beside the minimum: its value and place, whether it sits on the grid's edge (then the
    minimum may lie beyond the grid), and what the thesis's bottom-right corner costs on this map."""
    at = (float(en.attrs["COT_min_at_x"]), float(en.attrs["COT_min_at_y"]))
    lines = [
        rf"COT$^*_\mathrm{{min}}$ = {float(en.attrs['COT_min']):.3g} at $a = {decade_text(at[0])}$, "
        rf"$b = {decade_text(at[1])}$"
    ]
    if edges:
        side = " and ".join(edges)
        lines += [
            f"open circle: on the grid's {side} edge{'s' if len(edges) > 1 else ''},",
            "the minimum may lie beyond it",
        ]
    rel = en["COT_rel"].transpose(str(en.attrs.get("x", "a")), str(en.attrs.get("y", "b"))).values
    corner = float(rel[-1, 0])
    if np.isfinite(corner) and corner > 1 + 1e-9:
        lines.append(f"thesis's minimum, the bottom-right corner: {100 * (corner - 1):.1f} % higher here")
    elif np.isfinite(corner):
        lines.append("at the thesis's minimum, the bottom-right corner")
    return "\n".join(lines)


#: a map's minimum on the grid's edge (a minimum of the grid, perhaps not of the map): an open circle
#: (Fig 4.8F, Video 4.1)
EDGE_MINIMUM_MARKER = {"marker": "o", "mfc": "none", "ms": 9, "mew": 2.0}


def _mark_minimum(ax, at: tuple[float, float], text: str, on_edge: bool = False) -> None:
    """A map's minimum as a large red cross on a white halo, an open red circle if it lies on the grid's
    edge (a minimum of the grid, perhaps not of the map), so it shows inside the lowest colour band however
    wide that band is; ``text`` under the panel."""
    if not all(math.isfinite(v) and v > 0 for v in at):
        return
    x, y = math.log10(at[0]), math.log10(at[1])
    # not clipped: a minimum on the grid's edge (Fig 4.8F) shows whole
    marker = EDGE_MINIMUM_MARKER if on_edge else {"marker": "x", "ms": 10, "mew": 2.4}
    ax.plot(x, y, ls="", color=OPTIMUM_COLOUR, zorder=8, path_effects=maps.halo(4.5), clip_on=False, **marker)
    # the note under the panel, below its axis label: inside, its box covered the map around the minimum
    # (and the y ticks) whichever corner it took; as a child of the panel the layout makes room for it
    ax.annotate(
        text,
        (0.5, 0.0),
        xycoords=ax.xaxis.label,
        xytext=(0, -3),
        textcoords="offset points",
        ha="center",
        va="top",
        multialignment="left",
        fontsize=6.5,
        color=OPTIMUM_COLOUR,
    )
