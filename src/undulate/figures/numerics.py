"""The numerics behind a figure: discretisation and field storage of every sweep it is drawn from.

A figure's inputs are mostly analysis products, which do not repeat the numerics of the runs they
reduce.  The sweeps behind them are found through the registry (:mod:`undulate.pipeline.catalogue`:
a figure's inputs, an analysis's inputs, recursively) and their aggregates
``results/sweeps/<name>.nc`` carry the run parameters that are constant over the sweep as attributes
(N, dt, k, iterate, T, dt_report, mesh) and the field storage as the JSON attribute ``fields``; a
parameter that varies over the sweep is a coordinate and is reported as its range.  The sidecar of
every figure and the report's captions state them (:func:`figure_numerics`, :func:`numerics_text`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

__all__ = [
    "NUMERIC_KEYS",
    "sweeps_of",
    "sweep_numerics",
    "figure_numerics",
    "numerics_text",
    "footer_text",
    "add_footer",
    "wants_footer",
]

#: run parameters that make up "the numerics" of a sweep (thesis §3.5.2)
NUMERIC_KEYS = ("N", "dt", "k", "iterate", "T", "dt_report", "mesh")


def sweeps_of(inputs: Mapping[str, Any]) -> list[str]:
    """Names of the sweep aggregates behind registry ``inputs`` (sweep and kinematics inputs directly,
    analysis inputs through their own inputs), in order of first appearance."""
    from ..pipeline.catalogue import ANALYSES

    by_id = {a.id: a for a in ANALYSES}
    found: list[str] = []
    seen: set[str] = set()

    def visit(items):
        for item in items.values():
            if item.kind in ("sweep", "kinematics") and item.name not in found:
                found.append(item.name)
            elif item.kind == "analysis" and item.name in by_id and item.name not in seen:
                seen.add(item.name)
                visit(by_id[item.name].inputs)

    visit(inputs)
    return found


def _plain(value: Any) -> Any:
    return value.item() if hasattr(value, "item") else value


def sweep_numerics(path: str | Path) -> dict[str, Any] | None:
    """The numerics of one sweep aggregate (None if the file does not exist)."""
    import numpy as np
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        return None
    with xr.open_dataset(path) as ds:
        out: dict[str, Any] = {}
        for key in NUMERIC_KEYS:
            if key in ds.attrs:
                out[key] = _plain(ds.attrs[key])
            elif key in ds.variables:
                values = np.unique(np.asarray(ds[key].values).ravel())
                out[key] = [_plain(v) for v in values]
        fields = ds.attrs.get("fields")
    if fields:
        spec = json.loads(fields)
        if spec.get("variables"):
            out["fields"] = {
                "window": spec.get("window"),
                "every": spec.get("dt") or out.get("dt_report"),
                "nodes": spec.get("s_report") or out.get("N"),
            }
    return out


def figure_numerics(fig_id: str, input_paths: Mapping[str, str | Path]) -> dict[str, Any]:
    """``{sweep: numerics}`` of every sweep behind figure ``fig_id``; the aggregates are looked up next to
    the figure's own input files (``<results>/sweeps/<name>.nc``)."""
    from ..pipeline.catalogue import figure

    roots = {
        Path(p).parent.parent
        for p in input_paths.values()
        if Path(p).parent.name in ("sweeps", "analysis", "kinematics")
    }
    out: dict[str, Any] = {}
    for name in sweeps_of(figure(fig_id).inputs):
        for root in roots:
            found = sweep_numerics(root / "sweeps" / f"{name}.nc")
            if found is not None:
                out[name] = found
                break
    return out


def _values(value: Any) -> str:
    if isinstance(value, list):
        return (
            f"{value[0]:g}…{value[-1]:g}"
            if len(value) > 1 and all(isinstance(v, (int, float)) for v in value)
            else "/".join(str(v) for v in value)
        )
    return f"{value:g}" if isinstance(value, (int, float)) else str(value)


def numerics_text(numerics: Mapping[str, Mapping[str, Any]]) -> str:
    """One line per sweep: "S2: N = 129, Δt = 0.01, k = 4, iterated; fields every 0.02 T on 65 nodes from t = 1"."""
    lines = []
    for name, n in numerics.items():
        parts = [f"{label} = {_values(n[key])}" for key, label in (("N", "N"), ("dt", "Δt"), ("k", "k")) if key in n]
        if "iterate" in n:
            it = n["iterate"]
            parts.append(
                "iterated"
                if it in (1, True)
                else "one Newton step"
                if it in (0, False)
                else "with and without iteration"
            )
        text = f"{name}: " + ", ".join(parts)
        fields = n.get("fields")
        if fields:
            window = fields.get("window")
            since = {"all": "", "last_period": " over the last period"}.get(window, f" from t = {_values(window)}")
            text += f"; fields every {_values(fields.get('every'))} T on {_values(fields.get('nodes'))} nodes{since}"
        lines.append(text)
    return "; ".join(lines)


#: where the footer sends a reader for why these numerics and not the thesis's
FOOTER_SECTION = '"E20 — Discretisation"'
#: the chapters whose figures carry the numerics footer (their maps all run at the default numerics)
FOOTER_CHAPTERS = (4, 5, 6)


def _solver_text(n: Mapping[str, Any]) -> str:
    return numerics_text({"": {k: v for k, v in n.items() if k in ("N", "dt", "k", "iterate")}})[2:]


def footer_text(numerics: Mapping[str, Mapping[str, Any]]) -> str:
    """One line: the discretisation of the sweeps behind a figure, sweeps with the same one grouped
    ("numerics: N = 129, Δt = 0.01, k = 4, iterated (S4, S5); ..."), "" without sweeps."""
    groups: dict[str, list[str]] = {}
    for name, n in numerics.items():
        solver = _solver_text(n)
        if solver:
            groups.setdefault(solver, []).append(name)
    if not groups:
        return ""
    parts = [f"{solver} ({', '.join(names)})" for solver, names in groups.items()]
    return "numerics: " + "; ".join(parts) + f" (docs/CHOICES.md, {FOOTER_SECTION})"


def wants_footer(fig_id: str) -> bool:
    """Figures of Chapters 4–6 and the extensions carry the numerics footer."""
    from ..pipeline.catalogue import figure

    return fig_id.startswith("ext") or figure(fig_id).chapter in FOOTER_CHAPTERS


def add_footer(fig, text: str, fontsize: float = 6.5, gap_pt: float = 4.0):
    """Put ``text`` below everything the figure already draws (its tight box: panels, outside legends,
    footnotes), left-aligned, so that it covers nothing; the tight saving bbox grows to include it.
    Returns the text artist (None for an empty text)."""
    if not text:
        return None
    from .style import lay_out

    lay_out(fig)
    _pin_figure_legends(fig)
    renderer = fig.canvas.get_renderer()
    box = fig.get_tightbbox(renderer)  # inches
    width, height = fig.get_size_inches()
    y = (box.y0 - gap_pt / 72.0) / height
    x = max(box.x0, 0.0) / width
    return fig.text(x, y, text, ha="left", va="top", fontsize=fontsize, color="0.25")


def _pin_figure_legends(fig) -> None:
    """Keep the figure's own legends where the layout put them once a footer extends the figure.

    A figure legend (``fig.legend``, e.g. ``loc="outside lower center"``) is anchored to the figure's
    box, and the tight saving box replaces that box by the cropped one: with a footer below, the
    cropped box ends below the footer and a lower legend slid onto it. Anchored to the figure's
    coordinates instead (which the crop translates with the panels), it stays put; the layout is
    frozen first, because the constrained layout only makes room for legends anchored to the figure."""
    if not fig.legends:
        return
    from .style import settle_layout

    settle_layout(fig)  # the layout the saving draw would reach, before it is frozen
    fig.set_layout_engine("none")  # keeps the panels where the last layout put them
    for legend in fig.legends:
        if legend._bbox_to_anchor is None:  # anchored to the figure box (the default)
            legend.set_bbox_to_anchor((0.0, 0.0, 1.0, 1.0), transform=fig.transFigure)
