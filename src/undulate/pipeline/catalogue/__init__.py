"""The output registry: every analysis product and every figure of the pipeline, declared once.

Each chapter module (``chapter3.py`` … ``chapter6.py``) declares two lists, ``ANALYSES`` and
``FIGURES``.  The workflow generates one rule per entry from these lists (``workflow/rules``),
and ``all_figures``, the CI check, the figure tests, the README table and the reproduction
report are all built from them, so an output added here appears everywhere.

This module is plain data (no numpy, no matplotlib): the workflow imports it while it parses.

Inputs are named: a figure or analysis function receives ``{name: xarray.Dataset}`` (``data``
inputs arrive as :class:`pathlib.Path`), never a positional list.

Where the files live (``results/`` is ``config["results_dir"]``):

===============  ===================================  =================================================
kind             path                                 content
===============  ===================================  =================================================
``sweep``        results/sweeps/<name>.nc             scalars (U, W, D_I, D_F, status, …) over the
                                                      sweep dims; fields only for small sweeps that
                                                      set ``aggregate_fields: true``
``kinematics``   results/kinematics/<name>.nc         per-point wave kinematics (f, A, φ, λ, ψ, u_T)
                                                      over the sweep dims (undulate.analysis.waves)
``analysis``     results/analysis/<name>.nc (.csv)    a sweep-level analysis product (this registry)
``data``         data/<file>                          experimental data with a provenance header
===============  ===================================  =================================================
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from typing import Any, Mapping

from ..options import Option, choice, real, reals
from ..provenance import resolve

__all__ = [
    "RENDER_CODE",
    "Input",
    "Analysis",
    "Figure",
    "DependentSweep",
    "sweep",
    "kinematics",
    "analysis",
    "data",
    "ANALYSES",
    "FIGURES",
    "DEPENDENT_SWEEPS",
    "figure",
    "analysis_product",
    "resolve",
    "CHAPTERS",
    "entry_hash",
    "ANALYSIS_OPTIONS",
    "FIGURE_OPTIONS",
    "KINEMATICS_OPTIONS",
]

INPUT_KINDS = ("sweep", "kinematics", "analysis", "data")


@dataclass(frozen=True)
class Input:
    """One named input of an analysis or a figure."""

    kind: str
    name: str
    format: str = "nc"

    def path(self, results_dir: str, data_dir: str = "data") -> str:
        if self.kind == "data":
            return f"{data_dir}/{self.name}"
        folder = {"sweep": "sweeps", "kinematics": "kinematics", "analysis": "analysis"}[self.kind]
        return f"{results_dir}/{folder}/{self.name}.{self.format}"


def sweep(name: str) -> Input:
    """The aggregate ``results/sweeps/<name>.nc`` of config sweep ``name``."""
    return Input("sweep", name)


def kinematics(name: str) -> Input:
    """The per-point wave kinematics ``results/kinematics/<name>.nc`` of sweep ``name``."""
    return Input("kinematics", name)


def analysis(name: str, format: str = "nc") -> Input:
    """The analysis product ``results/analysis/<name>.<format>``."""
    return Input("analysis", name, format)


def data(filename: str) -> Input:
    """A file of the repository's ``data/`` folder."""
    return Input("data", filename)


@dataclass(frozen=True)
class Analysis:
    """A sweep-level analysis: ``compute(inputs, options) -> xarray.Dataset``.

    ``compute`` is ``"module:function"``; ``options`` is ``config["analysis"][id]`` (may be
    empty), or ``config["analysis"][options_from]`` for an analysis that computes part of another
    one's work with the other's options (its random stream, its sample counts).  The returned Dataset carries ``units``/``long_name`` on every variable; the
    pipeline adds the provenance attributes and writes ``results/analysis/<id>.nc`` (and, for
    ``format="csv"``, a table ``results/analysis/<id>.csv`` of the Dataset's 1-d variables).
    """

    id: str
    title: str
    compute: str
    inputs: Mapping[str, Input] = field(default_factory=dict)
    format: str = "nc"
    chapter: int = 0
    resources: Mapping[str, Any] = field(default_factory=dict)
    options_from: str | None = None

    @property
    def output(self) -> Input:
        return analysis(self.id, self.format)

    @property
    def options_id(self) -> str:
        """The id under ``config["analysis"]`` whose options ``compute`` receives."""
        return self.options_from or self.id


@dataclass(frozen=True)
class DependentSweep:
    """Points chosen by an analysis, then simulated (e.g. reruns at off-grid optima).

    The analysis ``source`` returns a Dataset with one dim ``point`` whose data variables are
    parameter overrides (``a``, ``b``, ``lam0``, ``c0`` or ``A0`` …) and an optional string
    variable ``label``.  The pipeline resolves each point over ``preset``/``fixed`` and the
    config's numerics, simulates the points that are not cached yet, and writes
    ``results/sweeps/<id>.nc`` (layout ``point``, fields included, as ``fields`` asks).

    ``base`` names a config sweep whose ``preset`` and ``fixed`` the points take (``fixed`` here
    is applied over them), so they resolve as that sweep's own points do.  ``exact`` simulates the
    overrides as given (float64) instead of rounded to the 12 digits of the point identity, for
    points that must reproduce a computation made outside the sweep language bit for bit (their
    ids hash the resolved parameters to 12 digits, as every point's do).
    """

    id: str
    title: str
    source: str  # analysis id
    preset: str | None = None
    fixed: Mapping[str, Any] = field(default_factory=dict)
    fields: Any = "all"
    chapter: int = 0
    base: str | None = None
    exact: bool = False
    #: storage precision of the 2-d fields (the sweep option ``fields_dtype``; None: the default float32)
    fields_dtype: str | None = None
    #: threads of its job, each a worker process (:mod:`undulate.pipeline.parallel_points`): more than one
    #: for a sweep that runs alone at the end of a whole run because its source is one of the last products
    threads: int = 1


#: the code every figure job runs besides its draw function: the render job, the footer and the saves
#: (:attr:`Figure.code`; their fingerprint is also part of a drawing's key in the figure cache)
RENDER_CODE = ("undulate.figures:render_figure", "undulate.figures.numerics:add_footer", "undulate.figures.style:save")


@dataclass(frozen=True)
class Figure:
    """A thesis output: ``draw(inputs, options) -> undulate.figures.FigureResult``.

    ``id`` is the rule name and file stem (``fig4_2``, ``video4_1``, ``figA_1``, ``ext5_pareto``);
    ``number`` the thesis number ("4.2", "Video 4.1", "A.1"); ``caption`` the thesis caption
    paraphrased with its headline numbers (used by the reproduction report).
    """

    id: str
    number: str
    title: str
    draw: str
    inputs: Mapping[str, Input] = field(default_factory=dict)
    caption: str = ""
    kind: str = "figure"  # "figure" (pdf + png) or "video" (gif)
    in_thesis: bool = True
    chapter: int = 0

    @property
    def formats(self) -> tuple[str, ...]:
        return ("gif",) if self.kind == "video" else ("pdf", "png")

    @property
    def code(self) -> tuple[str, ...]:
        """The code its job runs, as :func:`~undulate.pipeline.provenance.code_hash` targets: the draw
        function and :data:`RENDER_CODE`."""
        return (self.draw, *RENDER_CODE)

    def outputs(self, results_dir: str) -> dict[str, str]:
        """{format: path} of the files its rule writes: the images (or GIF) and the ``json`` sidecar."""
        return {fmt: f"{results_dir}/figures/{self.id}.{fmt}" for fmt in (*self.formats, "json")}


#: entry fields that do not change what a rule writes: the scheduler's requests and the report's caption
_NOT_CONTENT = ("resources", "caption")
#: fields added after outputs existed, hashed only when set: at their default an entry keeps the hash
#: (and so the outputs) it had before they existed
_HASHED_WHEN_SET = {"options_from": None, "base": None, "exact": False, "fields_dtype": None}


def entry_hash(entry: Analysis | Figure | DependentSweep) -> str:
    """16-hex hash of what a registry entry declares about its output (inputs included).

    The workflow passes it as ``params.entry`` of the rule generated from ``entry``, so editing an
    entry (a dependent sweep's ``fixed``, ``preset`` or ``fields``, an analysis's inputs, a figure's
    draw target) reruns that rule, as the code fingerprint does for edits of the code it runs.
    Resources and captions are left out: they change no byte of the rule's outputs.
    """
    fields = {
        k: v
        for k, v in asdict(entry).items()
        if k not in _NOT_CONTENT and not (k in _HASHED_WHEN_SET and v == _HASHED_WHEN_SET[k])
    }
    payload = json.dumps({"type": type(entry).__name__, **fields}, sort_keys=True, default=repr, separators=(",", ":"))
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


from . import chapter3, chapter4, chapter5, chapter6  # noqa: E402  (the declarations)

CHAPTERS = (chapter3, chapter4, chapter5, chapter6)
ANALYSES: list[Analysis] = [a for ch in CHAPTERS for a in getattr(ch, "ANALYSES", [])]
FIGURES: list[Figure] = [f for ch in CHAPTERS for f in getattr(ch, "FIGURES", [])]
DEPENDENT_SWEEPS: list[DependentSweep] = [d for ch in CHAPTERS for d in getattr(ch, "DEPENDENT_SWEEPS", [])]

#: {id: {option: Option}}: the options each analysis / figure function reads, declared beside its
#: entry in the chapter module; an entry without a declaration takes no options
ANALYSIS_OPTIONS: dict[str, dict[str, Option]] = {
    a.id: dict(getattr(ch, "ANALYSIS_OPTIONS", {}).get(a.id, {}))
    for ch in CHAPTERS
    for a in getattr(ch, "ANALYSES", [])
}
FIGURE_OPTIONS: dict[str, dict[str, Option]] = {
    f.id: dict(getattr(ch, "FIGURE_OPTIONS", {}).get(f.id, {})) for ch in CHAPTERS for f in getattr(ch, "FIGURES", [])
}

#: options of the per-point wave kinematics (a sweep's ``kinematics:`` mapping), read by
#: undulate.analysis.waves.point_kinematics (its defaults are there, in ``waves.DEFAULT_OPTIONS``)
_WINDOW = reals(2, low=0, high=1)
KINEMATICS_OPTIONS: dict[str, Option] = {
    "window": _WINDOW,
    "weighting": choice("trapezoid", "nodes"),
    "frequency_start": real(0),
    "amplitude_estimator": choice("max", "max_signed", "fft"),
    "phase_start": real(0),
    "phase_method": choice("auto", "linear", "circular"),
    "s_cut": real(0, 1),
    "spline_rms": real(0, open_low=True),
    "psi_window": _WINDOW,
    "uT_statistic": choice("time_mean", "global"),
}


def _unique(items, what):
    seen = set()
    for item in items:
        if item.id in seen:
            raise ValueError(f"duplicate {what} id {item.id!r} in the catalogue")
        seen.add(item.id)
    return {item.id: item for item in items}


_FIGURES_BY_ID = _unique(FIGURES, "figure")
_ANALYSES_BY_ID = _unique(ANALYSES, "analysis")
_unique(DEPENDENT_SWEEPS, "dependent sweep")


def figure(fig_id: str) -> Figure:
    try:
        return _FIGURES_BY_ID[fig_id]
    except KeyError:
        raise KeyError(f"unknown figure {fig_id!r}; known: {sorted(_FIGURES_BY_ID)}") from None


def analysis_product(analysis_id: str) -> Analysis:
    try:
        return _ANALYSES_BY_ID[analysis_id]
    except KeyError:
        raise KeyError(f"unknown analysis {analysis_id!r}; known: {sorted(_ANALYSES_BY_ID)}") from None


def output_files(results_dir: str) -> list[str]:
    """Every file ``all_figures`` must produce: each figure's images and sidecar, the headline and uncertainty
    tables."""
    files = [path for fig in FIGURES for path in fig.outputs(results_dir).values()]
    tables = [f"{results_dir}/tables/{name}.{fmt}" for name in ("headline", "uncertainty") for fmt in ("csv", "md")]
    return files + tables


def markdown_table() -> str:
    """The README's table of outputs, straight from the registry."""
    lines = ["| target | thesis | title | inputs |", "|---|---|---|---|"]
    for fig in FIGURES:
        number = fig.number if fig.in_thesis else f"{fig.number} (beyond the thesis)"
        inputs = ", ".join(f"{i.kind}:{i.name}" for i in fig.inputs.values()) or "analytic"
        lines.append(f"| `{fig.id}` | {number} | {fig.title} | {inputs} |")
    return "\n".join(lines) + "\n"
