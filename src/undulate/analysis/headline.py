"""The headline table: each thesis number or expectation against its reproduction.

Every chapter contributes an analysis product ``headline_ch<N>`` (a Dataset over dim ``row``,
built from :class:`Row` objects with :func:`rows_dataset`); the pipeline concatenates them into
``results/tables/headline.csv`` and ``results/tables/headline.md`` (:func:`render_markdown`).

A row compares one reproduced number with the thesis:

* :func:`compare` — a thesis number with a relative or absolute tolerance;
* :func:`in_band` — a qualitative expectation turned into a measured number that must lie in a
  stated band (e.g. "W spans ~7 decades" → the measured span in decades within [6, 8]).

Pass/fail is computed here and nowhere else; a NaN reproduction always fails, with its reason.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Iterable, Sequence

import numpy as np
import xarray as xr

__all__ = ["Row", "compare", "in_band", "rows_dataset", "concat_tables", "render_markdown", "COLUMNS"]

COLUMNS = ("figure", "quantity", "thesis", "reproduced", "tolerance", "passed", "note")


@dataclass(frozen=True)
class Row:
    figure: str          # "4.8", "5.2", "6.3", "A.3" …
    quantity: str        # what is compared, with its symbol
    thesis: str          # the thesis value or expectation as text ("10^5.42 Pa", "~7 decades")
    thesis_value: float  # the number compared against (NaN for a pure band)
    reproduced: float    # our number (NaN = not reproduced)
    tolerance: str       # "±5 %", "±0.05", "in [6, 8]" …
    passed: bool
    note: str = ""       # the choice or erratum involved (docs/CHOICES.md E…), or why it fails


def _finite(x: float) -> bool:
    return x is not None and math.isfinite(float(x))


def compare(figure: str, quantity: str, thesis_value: float, reproduced: float, *, rel: float | None = None,
            abs_tol: float | None = None, thesis: str | None = None, note: str = "") -> Row:
    """Pass when |reproduced − thesis| ≤ rel·|thesis| (or ≤ abs_tol)."""
    if (rel is None) == (abs_tol is None):
        raise ValueError("give exactly one of rel and abs_tol")
    reproduced = float(reproduced) if reproduced is not None else math.nan
    bound = rel * abs(thesis_value) if rel is not None else abs_tol
    passed = _finite(reproduced) and abs(reproduced - thesis_value) <= bound
    tolerance = f"±{rel * 100:g} %" if rel is not None else f"±{abs_tol:g}"
    if not _finite(reproduced) and not note:
        note = "not reproduced (NaN)"
    return Row(figure, quantity, thesis if thesis is not None else f"{thesis_value:g}", float(thesis_value),
               reproduced, tolerance, bool(passed), note)


def in_band(figure: str, quantity: str, reproduced: float, low: float, high: float, *, thesis: str,
            thesis_value: float = math.nan, note: str = "") -> Row:
    """Pass when low ≤ reproduced ≤ high (a computed test of a qualitative expectation)."""
    reproduced = float(reproduced) if reproduced is not None else math.nan
    passed = _finite(reproduced) and low <= reproduced <= high
    if not _finite(reproduced) and not note:
        note = "not reproduced (NaN)"
    return Row(figure, quantity, thesis, float(thesis_value), reproduced, f"in [{low:g}, {high:g}]", bool(passed), note)


def rows_dataset(rows: Sequence[Row], chapter: str = "") -> xr.Dataset:
    """The rows as a Dataset over dim ``row`` (strings, floats and a boolean ``passed``)."""
    records = [asdict(r) for r in rows]
    n = len(records)
    data = {}
    meta = {
        "figure": "thesis figure", "quantity": "compared quantity", "thesis": "thesis value or expectation",
        "thesis_value": "thesis number compared against", "reproduced": "reproduced value",
        "tolerance": "tolerance or band", "passed": "reproduced within tolerance", "note": "choice, erratum or reason",
    }
    for key, long_name in meta.items():
        values = [rec[key] for rec in records]
        if key in ("thesis_value", "reproduced"):
            arr = np.array(values, dtype=float) if n else np.zeros(0)
        elif key == "passed":
            arr = np.array(values, dtype=bool) if n else np.zeros(0, dtype=bool)
        else:
            arr = np.array([str(v) for v in values], dtype=object) if n else np.zeros(0, dtype=object)
        data[key] = xr.Variable("row", arr, attrs={"long_name": long_name, "units": "1"})
    ds = xr.Dataset(data, coords={"row": np.arange(n)})
    ds.attrs.update(chapter=chapter, n_rows=n, n_passed=int(sum(r.passed for r in rows)))
    return ds


def concat_tables(tables: Iterable[xr.Dataset]) -> xr.Dataset:
    parts = [t for t in tables if t.sizes.get("row", 0)]
    if not parts:
        return rows_dataset([])
    ds = xr.concat(parts, dim="row")
    ds = ds.assign_coords(row=np.arange(ds.sizes["row"]))
    ds.attrs = {"n_rows": int(ds.sizes["row"]), "n_passed": int(ds["passed"].values.sum())}
    return ds


def _fmt(x: float) -> str:
    if not _finite(x):
        return "NaN"
    x = float(x)
    if x != 0 and (abs(x) >= 1e4 or abs(x) < 1e-3):
        return f"{x:.3g}"
    return f"{x:.4g}"


def render_markdown(ds: xr.Dataset) -> str:
    """A Markdown table of the headline Dataset, with a pass count line."""
    n = int(ds.sizes.get("row", 0))
    passed = int(np.asarray(ds["passed"].values, dtype=bool).sum()) if n else 0
    lines = [f"# Headline numbers: {passed} of {n} pass", "",
             "| figure | quantity | thesis | reproduced | tolerance | result | note |",
             "|---|---|---|---|---|---|---|"]
    for i in range(n):
        row = {k: ds[k].values[i] for k in ds.data_vars}
        verdict = "pass" if bool(row["passed"]) else "**FAIL**"
        cells = [str(row["figure"]), str(row["quantity"]), str(row["thesis"]), _fmt(row["reproduced"]),
                 str(row["tolerance"]), verdict, str(row["note"]).replace("|", "/")]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
