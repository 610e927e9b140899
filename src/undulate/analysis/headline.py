"""The headline table: each thesis number or expectation against its reproduction, with a verdict.

Every chapter contributes an analysis product ``headline_<part>`` (a Dataset over dim ``row``,
built from :class:`Row` objects with :func:`rows_dataset`) whose expectations live in
:mod:`undulate.analysis.expectations`; the pipeline concatenates them into
``results/tables/headline.csv`` and ``results/tables/headline.md`` (:func:`render_markdown`).

A row compares one reproduced number with the thesis:

* :func:`compare` — a thesis number with a relative or absolute tolerance;
* :func:`in_band` — a qualitative expectation turned into a measured number that must lie in a
  stated band (e.g. "W spans ~7 decades" → the measured span in decades within [6.5, 7.5]);
* :func:`reference` — a thesis number that is not comparable (a solver-tolerance floor, a machine's
  seconds); the row shows both numbers and names the row that compares the thesis's actual claim.

Every row carries a **verdict** (:data:`VERDICTS`), decided here and nowhere else:

* ``reproduced`` — within tolerance;
* ``thesis-inconsistent`` — outside it, and the expectation declared beforehand (a :class:`Cause`)
  that the printed number contradicts other numbers of the thesis (the note derives it and names the
  docs/CHOICES.md erratum);
* ``not-comparable`` — a :func:`reference` row;
* ``grid-limited`` — outside it, and the declared cause applies: the analysis product flags the
  optimum on an edge of the grid that bounds it (``on_grid_edge``);
* ``missed`` — outside it with no declared cause that applies: the note says what was ruled out.

A cause is declared with the expectation, from the thesis's words and the product's flags, never
from the number compared; a row that passes is ``reproduced`` whatever cause it declares.
A NaN reproduction always fails, with its reason.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import xarray as xr

from .defaults import with_defaults

__all__ = [
    "Row",
    "Cause",
    "compare",
    "in_band",
    "reference",
    "rows_dataset",
    "concat_tables",
    "render_markdown",
    "verdict_counts",
    "counts_line",
    "with_note",
    "grid_note",
    "COLUMNS",
    "VERDICTS",
    "REPRODUCED",
    "THESIS_INCONSISTENT",
    "NOT_COMPARABLE",
    "GRID_LIMITED",
    "MISSED",
    "inconsistent",
    "grid_limited",
]

REPRODUCED = "reproduced"
THESIS_INCONSISTENT = "thesis-inconsistent"
NOT_COMPARABLE = "not-comparable"
GRID_LIMITED = "grid-limited"
MISSED = "missed"
#: the verdicts, in the order the table and the report count them
VERDICTS = (REPRODUCED, THESIS_INCONSISTENT, NOT_COMPARABLE, GRID_LIMITED, MISSED)

COLUMNS = ("figure", "quantity", "thesis", "reproduced", "tolerance", "passed", "verdict", "note")


@dataclass(frozen=True)
class Cause:
    """Why a row may miss, declared with its expectation before the number is compared.

    ``verdict`` is ``thesis-inconsistent`` or ``grid-limited``; ``reason`` is appended to the note of a
    missing row; ``applies`` is the condition (e.g. the product's ``on_grid_edge`` flag): a cause that
    does not apply leaves the miss ``missed``.
    """

    verdict: str
    reason: str
    applies: bool = True

    def __post_init__(self):
        if self.verdict not in (THESIS_INCONSISTENT, GRID_LIMITED):
            raise ValueError(f"a declared cause is {THESIS_INCONSISTENT!r} or {GRID_LIMITED!r}, not {self.verdict!r}")
        if not self.reason.strip():
            raise ValueError("a declared cause needs its reason")


def inconsistent(reason: str) -> Cause:
    """The printed number contradicts the thesis's own numbers (``reason`` derives it, names the erratum)."""
    return Cause(THESIS_INCONSISTENT, reason)


def grid_limited(reason: str, on_edge) -> Cause:
    """The answer lies beyond a grid: applies only when the product flags the optimum on its edge."""
    flag = float(on_edge) if on_edge is not None else math.nan
    return Cause(GRID_LIMITED, reason, applies=math.isfinite(flag) and flag != 0)


@dataclass(frozen=True)
class Row:
    figure: str  # "4.8", "5.2", "6.3", "A.3" …
    quantity: str  # what is compared, with its symbol
    thesis: str  # the thesis value or expectation as text ("10^5.42 Pa", "~7 decades")
    thesis_value: float  # the number compared against (NaN for a pure band)
    reproduced: float  # our number (NaN = not reproduced)
    tolerance: str  # "±5 %", "±0.05", "in [6, 8]", "—" (not comparable)
    passed: bool  # reproduced within tolerance
    note: str = ""  # the choice or erratum involved (docs/CHOICES.md E…), or why it misses
    verdict: str = ""  # one of VERDICTS (set by the builders)


def _finite(x: float) -> bool:
    return x is not None and math.isfinite(float(x))


def _join(*parts: str) -> str:
    return "; ".join(p for p in parts if p)


def _judge(row: Row, cause: Cause | None, ruled_out: str) -> Row:
    """The verdict of a compared row (module docstring)."""
    if row.passed:
        return replace(row, verdict=REPRODUCED)
    if cause is not None and cause.applies:
        return replace(row, verdict=cause.verdict, note=_join(row.note, cause.reason))
    return replace(
        row, verdict=MISSED, note=_join(row.note, f"ruled out: {ruled_out}" if ruled_out else "missed: not diagnosed")
    )


def compare(
    figure: str,
    quantity: str,
    thesis_value: float,
    reproduced: float,
    *,
    rel: float | None = None,
    abs_tol: float | None = None,
    thesis: str | None = None,
    note: str = "",
    cause: Cause | None = None,
    ruled_out: str = "",
) -> Row:
    """Pass when |reproduced − thesis| ≤ rel·|thesis| (or ≤ abs_tol)."""
    if (rel is None) == (abs_tol is None):
        raise ValueError("give exactly one of rel and abs_tol")
    reproduced = float(reproduced) if reproduced is not None else math.nan
    bound = rel * abs(thesis_value) if rel is not None else abs_tol
    passed = _finite(reproduced) and abs(reproduced - thesis_value) <= bound
    tolerance = f"±{rel * 100:g} %" if rel is not None else f"±{abs_tol:g}"
    if not _finite(reproduced) and not note:
        note = "not reproduced (NaN)"
    row = Row(
        figure,
        quantity,
        thesis if thesis is not None else f"{thesis_value:g}",
        float(thesis_value),
        reproduced,
        tolerance,
        bool(passed),
        note,
    )
    return _judge(row, cause, ruled_out)


def in_band(
    figure: str,
    quantity: str,
    reproduced: float,
    low: float,
    high: float,
    *,
    thesis: str,
    thesis_value: float = math.nan,
    note: str = "",
    cause: Cause | None = None,
    ruled_out: str = "",
) -> Row:
    """Pass when low ≤ reproduced ≤ high (a computed test of a qualitative expectation)."""
    if not low <= high:
        raise ValueError(f"{quantity}: band [{low}, {high}] is empty")
    reproduced = float(reproduced) if reproduced is not None else math.nan
    passed = _finite(reproduced) and low <= reproduced <= high
    if not _finite(reproduced) and not note:
        note = "not reproduced (NaN)"
    row = Row(figure, quantity, thesis, float(thesis_value), reproduced, f"in [{low:g}, {high:g}]", bool(passed), note)
    return _judge(row, cause, ruled_out)


def reference(
    figure: str,
    quantity: str,
    thesis_value: float,
    reproduced: float,
    *,
    thesis: str,
    compared_instead: str,
    note: str = "",
) -> Row:
    """A thesis number shown beside ours but not compared: it is specific to the thesis's scheme or machine.

    ``compared_instead`` names what the table compares in its place (another row).
    """
    if not compared_instead.strip():
        raise ValueError(f"{quantity}: a not-comparable row names what is compared instead")
    reproduced = float(reproduced) if reproduced is not None else math.nan
    return Row(
        figure,
        quantity,
        thesis,
        float(thesis_value),
        reproduced,
        "—",
        False,
        _join(note, f"compared instead: {compared_instead}"),
        NOT_COMPARABLE,
    )


def grid_note(rows: Sequence[Row], options: Mapping[str, Any], what: str) -> list[Row]:
    """The headline analyses' one option, ``grid_note``: appended to every row that is not reproduced (e.g.
    that the smoke grid ran), so that a miss is never read without its context.  Other options are errors."""
    note = str(with_defaults({"grid_note": ""}, options, what)["grid_note"])
    return [with_note(r, note, only_if_not_reproduced=True) for r in rows]


def with_note(row: Row, text: str, *, only_if_not_reproduced: bool = False) -> Row:
    """``row`` with ``text`` appended to its note (e.g. the grid it was measured on)."""
    if not text or (only_if_not_reproduced and row.verdict == REPRODUCED):
        return row
    return replace(row, note=_join(row.note, text))


_META = {
    "figure": "thesis figure",
    "quantity": "compared quantity",
    "thesis": "thesis value or expectation",
    "thesis_value": "thesis number compared against",
    "reproduced": "reproduced value",
    "tolerance": "tolerance or band",
    "passed": "reproduced within tolerance",
    "verdict": "reproduced, thesis-inconsistent, not-comparable, grid-limited or missed",
    "note": "choice, erratum or reason",
}


def verdict_counts(verdicts: Iterable[str]) -> dict[str, int]:
    """{verdict: number of rows} over :data:`VERDICTS` (zeros included); an unknown verdict is an error."""
    counts = {v: 0 for v in VERDICTS}
    for v in verdicts:
        v = str(v)
        if v not in counts:
            raise ValueError(f"unknown verdict {v!r}; expected one of {VERDICTS}")
        counts[v] += 1
    return counts


def _count_attrs(verdicts, passed) -> dict:
    counts = verdict_counts(verdicts)
    return {
        "n_rows": int(len(passed)),
        "n_passed": int(np.sum(passed)),
        **{f"n_{v.replace('-', '_')}": n for v, n in counts.items()},
    }


def rows_dataset(rows: Sequence[Row], chapter: str = "") -> xr.Dataset:
    """The rows as a Dataset over dim ``row`` (strings, floats, a boolean ``passed`` and the ``verdict``)."""
    for r in rows:
        if r.verdict not in VERDICTS:
            raise ValueError(f"row {r.figure} {r.quantity!r} has no verdict (built outside compare/in_band/reference)")
        if r.verdict != REPRODUCED and not r.note.strip():
            raise ValueError(f"row {r.figure} {r.quantity!r} is {r.verdict} without a note")
    records = [asdict(r) for r in rows]
    n = len(records)
    data = {}
    for key, long_name in _META.items():
        values = [rec[key] for rec in records]
        if key in ("thesis_value", "reproduced"):
            arr = np.array(values, dtype=float) if n else np.zeros(0)
        elif key == "passed":
            arr = np.array(values, dtype=bool) if n else np.zeros(0, dtype=bool)
        else:
            arr = np.array([str(v) for v in values], dtype=object) if n else np.zeros(0, dtype=object)
        data[key] = xr.Variable("row", arr, attrs={"long_name": long_name, "units": "1"})
    ds = xr.Dataset(data, coords={"row": np.arange(n)})
    ds.attrs.update(chapter=chapter, **_count_attrs([r.verdict for r in rows], [r.passed for r in rows]))
    return ds


def concat_tables(tables: Iterable[xr.Dataset]) -> xr.Dataset:
    parts = [t for t in tables if t.sizes.get("row", 0)]
    if not parts:
        return rows_dataset([])
    ds = xr.concat(parts, dim="row")
    ds = ds.assign_coords(row=np.arange(ds.sizes["row"]))
    ds.attrs = _count_attrs(ds["verdict"].values, ds["passed"].values)
    return ds


def _fmt(x: float) -> str:
    if not _finite(x):
        return "NaN"
    x = float(x)
    if x != 0 and (abs(x) >= 1e4 or abs(x) < 1e-3):
        return f"{x:.3g}"
    return f"{x:.4g}"


def counts_line(counts: dict[str, int]) -> str:
    """ "112 reproduced, 6 thesis-inconsistent, …" in the order of :data:`VERDICTS`."""
    return ", ".join(f"{counts[v]} {v}" for v in VERDICTS)


def render_markdown(ds: xr.Dataset) -> str:
    """A Markdown table of the headline Dataset, with a count line per verdict."""
    n = int(ds.sizes.get("row", 0))
    counts = verdict_counts(ds["verdict"].values if n else [])
    lines = [
        f"# Headline numbers: {n} rows",
        "",
        f"Verdicts: {counts_line(counts)}.",
        "",
        "| figure | quantity | thesis | reproduced | tolerance | verdict | note |",
        "|---|---|---|---|---|---|---|",
    ]
    for i in range(n):
        row = {k: ds[k].values[i] for k in ds.data_vars}
        verdict = str(row["verdict"])
        shown = verdict if verdict == REPRODUCED else f"**{verdict}**"
        cells = [
            str(row["figure"]),
            str(row["quantity"]),
            str(row["thesis"]),
            _fmt(row["reproduced"]),
            str(row["tolerance"]),
            shown,
            str(row["note"]).replace("|", "/"),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
