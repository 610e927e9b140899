"""The reproduction report: one self-contained HTML page built from the output registry.

:func:`build_report` takes the registered figures (``undulate.pipeline.catalogue.FIGURES``), the
results directory and the page's path, and writes ``results/report/index.html``:

* the headline table (``results/tables/headline.csv``) with its row count per verdict
  (undulate.analysis.headline.VERDICTS), each row shaded and bordered by its verdict and the verdict
  written in words (a grey-scale print keeps the words and the border styles);
* every thesis figure in thesis order (chapter, then number; appendices last), then the extensions
  (``in_thesis=False``) in a separate, clearly marked section, which opens with the uncertainty table
  of the Chapter 6 conclusions (``results/tables/uncertainty.csv``) when it is given;
* for each figure its thesis number, title and caption beside the reproduced image (PNG; GIF for
  videos), a link to its JSON sidecar (and PDF), the provenance of its sidecar (config hash, git
  commit, numerics version) and its failed/missing point counts.

The page is built from the registry, so it cannot silently miss a figure: a registered figure
whose image or sidecar is missing raises :class:`ReportError` naming every missing file.  It
opens from disk without a network: images, sidecars and the table are hard-linked (copied across
file systems) into ``<page dir>/assets/`` and referenced by relative links; the style is inline
and there is no script, font or other external resource.  Why a plain page rather than
Snakemake's ``--report``: docs/CHOICES.md, "Reproduction report".
"""

from __future__ import annotations

import csv
import html
import json
import math
import os
import re
import shutil
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence
from urllib.parse import quote

from .. import __version__
from ..analysis.headline import COLUMNS, VERDICTS

# Importing the registry here (not only receiving it) also puts the chapters' titles and captions
# into the report rule's code fingerprint, so editing a caption rebuilds the page.
from ..pipeline.catalogue import Figure
from ..pipeline.io import atomic_path, logged, read_json, write_text

__all__ = [
    "ReportError",
    "build_report",
    "thesis_order",
    "figure_files",
    "read_headline",
    "read_uncertainty",
    "ASSETS_DIR",
]

#: folder beside the page that holds the linked images, sidecars and the headline table
ASSETS_DIR = "assets"
PAGE_TITLE = "Reproduction report: Deutz (2024), Gait Modulation of Undulatory Microswimmers"
#: (sidecar "provenance" key, label) shown for every figure and summarised in the page header
PROVENANCE_FIELDS = (
    ("config_hash", "config hash"),
    ("git_commit", "git commit"),
    ("numerics_version", "numerics version"),
    ("undulate_version", "undulate version"),
    ("created", "rendered"),
)
#: provenance compared across all figures in the page header (a figure built under another value is flagged)
CONSISTENCY_FIELDS = ("config_hash", "git_commit", "numerics_version")
#: (sidecar key, label) of the point counts shown for every figure
POINT_COUNTS = (
    ("n_failed", "points shown as missing"),
    ("n_failed_points", "failed points in the inputs"),
    ("n_missing_points", "missing points in the inputs"),
)
HEADLINE_COLUMNS = COLUMNS
_TRUE, _FALSE = {"true", "1", "yes"}, {"false", "0", "no"}
_NUMBER_TOKEN = re.compile(r"\d+|[^\W\d_]+")
_PANEL_LETTER = re.compile(r"(?<=\d)[A-Z]$")

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; margin: 0 auto;
       max-width: 1400px; padding: 0 1.5rem 3rem; color: #1b1b1b; line-height: 1.45; }
h1 { font-size: 1.6rem; margin-top: 1.5rem; } h2 { border-bottom: 2px solid #444; padding-bottom: .2rem; }
code { font-family: "DejaVu Sans Mono", monospace; font-size: .9em; }
nav ol { columns: 3; column-gap: 3rem; font-size: .9rem; } nav li { break-inside: avoid; }
table { border-collapse: collapse; width: 100%; font-size: .9rem; }
th, td { border: 1px solid #bbb; padding: .25rem .5rem; text-align: left; vertical-align: top; }
th { background: #e8e8e8; }
tr.v-thesis-inconsistent td { background: #dde8f5; } tr.v-thesis-inconsistent td:first-child { border-left: 5px dotted #1f4e79; }
tr.v-not-comparable td { background: #ececec; } tr.v-not-comparable td:first-child { border-left: 5px double #555; }
tr.v-grid-limited td { background: #fff1c6; } tr.v-grid-limited td:first-child { border-left: 5px dashed #7a5a00; }
tr.v-missed td { background: #f6c9c9; } tr.v-missed td:first-child { border-left: 5px solid #8b0000; }
tr.v-missed td.verdict { font-weight: bold; color: #8b0000; } td.verdict { white-space: nowrap; }
.counts .v-missed, .warn { color: #8b0000; font-weight: bold; }
section.figure { border-top: 1px solid #ccc; padding: 1rem 0; display: grid;
                 grid-template-columns: minmax(0, 3fr) minmax(16rem, 2fr); gap: 1.5rem; }
section.figure img { max-width: 100%; max-height: 44rem; width: auto; height: auto; border: 1px solid #ddd;
                     background: #fff; }
section.figure h3 { grid-column: 1 / -1; margin: 0; }
.meta dl { display: grid; grid-template-columns: max-content 1fr; gap: .1rem .8rem; font-size: .85rem; }
.meta dt { color: #555; } .meta dd { margin: 0; word-break: break-all; }
.caption { margin-top: 0; }
.extensions { border: 3px dashed #8a5a00; padding: 0 1rem; margin-top: 2rem; background: #fffaf0; }
.extensions > p.banner { font-weight: bold; color: #8a5a00; }
@media (max-width: 900px) { section.figure { grid-template-columns: 1fr; } }
"""


class ReportError(RuntimeError):
    """The report cannot be built (missing or malformed registered outputs)."""


@dataclass(frozen=True)
class _Entry:
    """One registered figure with its sidecar and the page-relative links to its files."""

    figure: Figure
    sidecar: Mapping[str, Any]
    links: Mapping[str, str]  # format ("png", "gif", "pdf", "json") -> href relative to the page


# --------------------------------------------------------------------------- order and files


def _number_key(number: str) -> tuple:
    """Natural order of thesis numbers: 3.3 < 3.3B < 3.9 < 3.10; "Video 3.1" after the chapter's figures."""
    return tuple((0, int(t), "") if t.isdigit() else (1, 0, t.lower()) for t in _NUMBER_TOKEN.findall(number))


def _appendix(fig: Figure) -> str:
    """The appendix letter of a number such as "A.1" or "Video B.2", or "" for a chapter's figure."""
    tokens = _NUMBER_TOKEN.findall(fig.number)
    while tokens and len(tokens[0]) > 1 and not tokens[0].isdigit():  # a leading word ("Video", "Extension")
        tokens.pop(0)
    return tokens[0].upper() if tokens and tokens[0].isalpha() else ""


def _order_key(fig: Figure) -> tuple:
    # appendices follow the chapters, as in the thesis, whichever chapter module registers them
    appendix = _appendix(fig)
    return appendix, 0 if appendix else fig.chapter, _number_key(fig.number), fig.id


def thesis_order(figures: Iterable[Figure]) -> tuple[list[Figure], list[Figure]]:
    """(thesis figures, extension figures), each sorted by chapter, then thesis number; appendices last."""
    ordered = sorted(figures, key=_order_key)
    return [f for f in ordered if f.in_thesis], [f for f in ordered if not f.in_thesis]


def figure_files(fig: Figure, results_dir: str | os.PathLike) -> dict[str, Path]:
    """{format: path} of a registered figure's outputs and its ``json`` sidecar (the workflow's layout)."""
    return {fmt: Path(path) for fmt, path in fig.outputs(str(results_dir)).items()}


def _image_format(fig: Figure) -> str:
    for fmt in ("png", "gif"):  # what a browser shows: the PNG of a figure, the GIF of a video
        if fmt in fig.formats:
            return fmt
    raise ReportError(f"figure {fig.id}: none of its formats {fig.formats} can be shown in a browser")


def _label(fig: Figure) -> str:
    """ "Figure 3.5", "Figure A.1"; numbers that carry their own word ("Video 3.1") stay as they are."""
    return fig.number if " " in fig.number.strip() else f"Figure {fig.number}"


def _check_complete(figures: Sequence[Figure], results_dir: Path, headline: Path) -> None:
    missing = [
        f"  {fig.id} ({_label(fig)}): {path}"
        for fig in figures
        for path in figure_files(fig, results_dir).values()
        if not path.is_file() or path.stat().st_size == 0
    ]
    if not headline.is_file():
        missing.append(f"  headline table: {headline}")
    if missing:
        raise ReportError(
            f"the report cannot be built: {len(missing)} registered output(s) missing or empty:\n"
            + "\n".join(missing)
            + "\nbuild them first (snakemake --cores 2 all_figures)"
        )


def _read_sidecar(fig: Figure, path: Path) -> dict[str, Any]:
    try:
        data = read_json(path)
    except (OSError, json.JSONDecodeError) as exc:
        raise ReportError(f"figure {fig.id}: unreadable sidecar {path}: {exc}") from None
    owner = data.get("figure") if isinstance(data, dict) else None
    if owner != fig.id:
        raise ReportError(f"figure {fig.id}: sidecar {path} belongs to {owner!r}, not to this figure")
    return data


def _publish(source: Path, target: Path) -> None:
    """Atomically place ``source`` at ``target``: a hard link (no copy of large GIFs), a copy across devices."""
    with atomic_path(target) as tmp:
        tmp.unlink()  # the placeholder atomic_path created; os.link needs a free name
        try:
            os.link(source, tmp)
        except OSError:
            shutil.copy2(source, tmp)


def _href(*parts: str) -> str:
    return "/".join(quote(p) for p in parts)


# --------------------------------------------------------------------------- headline table


def _parse_passed(value: str, line: int, path: Path) -> bool:
    text = (value or "").strip().lower()
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    raise ReportError(f"{path}, line {line}: 'passed' is {value!r}, expected True or False")


def _read_table(path: Path, columns: Sequence[str], what: str) -> list[dict[str, str]]:
    """The records of a CSV table; a missing column is a :class:`ReportError` naming the file."""
    with open(path, newline="", encoding="utf-8") as handle:
        reader = csv.DictReader(handle)
        absent = [c for c in columns if c not in (reader.fieldnames or [])]
        if absent:
            raise ReportError(f"{path}: {what} table lacks the column(s) {absent}")
        return list(reader)


def read_headline(path: str | os.PathLike) -> list[dict[str, Any]]:
    """Rows of ``headline.csv`` (columns of undulate.analysis.headline.COLUMNS), ``passed`` as bool."""
    path = Path(path)
    rows = []
    for line, record in enumerate(_read_table(path, HEADLINE_COLUMNS, "headline"), start=2):
        row: dict[str, Any] = {c: record[c] or "" for c in HEADLINE_COLUMNS}
        row["passed"] = _parse_passed(record["passed"], line, path)
        if row["verdict"] not in VERDICTS:
            raise ReportError(f"{path}, line {line}: verdict {row['verdict']!r} is not one of {VERDICTS}")
        rows.append(row)
    return rows


def _format_number(text: str) -> str:
    try:
        value = float(text)
    except ValueError:
        return text
    return "NaN" if math.isnan(value) else f"{value:.4g}"


# --------------------------------------------------------------------------- HTML


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _without_panel(number: str) -> str:
    """ "4.8" for "4.8B": headline rows name panels, the registry names figures (sometimes by a panel)."""
    return _PANEL_LETTER.sub("", number.strip())


def _anchors(figures: Sequence[Figure]) -> dict[str, str]:
    """{thesis number: figure id} for the links of the headline table, exact numbers before panel-less ones."""
    anchors = {fig.number: fig.id for fig in figures}
    for fig in figures:
        anchors.setdefault(_without_panel(fig.number), fig.id)
    return anchors


def _headline_html(rows: Sequence[Mapping[str, Any]], csv_href: str, anchors: Mapping[str, str]) -> str:
    counts = {v: sum(r["verdict"] == v for r in rows) for v in VERDICTS}
    shown = ", ".join(f'<span class="v-{v}">{counts[v]} {_e(v)}</span>' for v in VERDICTS)
    out = [
        '<section id="headline">',
        "<h2>Headline numbers</h2>",
        f'<p class="counts">{len(rows)} rows: {shown} (<a href="{_e(csv_href)}">headline.csv</a>).</p>',
        "<p>Verdicts: <em>reproduced</em> within tolerance; <em>thesis-inconsistent</em>: the printed number "
        "contradicts the thesis's own numbers (the note derives it); <em>not-comparable</em>: specific to the "
        "thesis's solver or machine, the note names what is compared instead; <em>grid-limited</em>: the "
        "answer lies beyond a grid edge; <em>missed</em>: not reproduced, the note says what was ruled out.</p>",
    ]
    if not rows:
        out.append("<p>No chapter has registered headline rows yet.</p>")
    out.append(
        '<table class="headline"><thead><tr>'
        + "".join(
            f"<th>{_e(c)}</th>" for c in ("figure", "quantity", "thesis", "reproduced", "tolerance", "verdict", "note")
        )
        + "</tr></thead><tbody>"
    )
    for row in rows:
        anchor = anchors.get(row["figure"]) or anchors.get(_without_panel(row["figure"]))
        figure_cell = f'<a href="#{_e(anchor)}">{_e(row["figure"])}</a>' if anchor else _e(row["figure"])
        before = [
            figure_cell,
            _e(row["quantity"]),
            _e(row["thesis"]),
            _e(_format_number(row["reproduced"])),
            _e(row["tolerance"]),
        ]
        out.append(
            f'<tr class="v-{_e(row["verdict"])}">'
            + "".join(f"<td>{cell}</td>" for cell in before)
            + f'<td class="verdict">{_e(row["verdict"])}</td><td>{_e(row["note"])}</td></tr>'
        )
    out.append("</tbody></table></section>")
    return "\n".join(out)


def _figure_html(entry: _Entry) -> str:
    fig, side = entry.figure, entry.sidecar
    provenance = side.get("provenance") or {}
    image = entry.links[_image_format(fig)]
    meta = [
        f"<dt>{_e(label)}</dt><dd><code>{_e(provenance.get(key, 'unknown'))}</code></dd>"
        for key, label in PROVENANCE_FIELDS
    ]
    for key, label in POINT_COUNTS:
        count = side.get(key)
        shown = "not recorded" if count is None else count
        flag = ' class="warn"' if isinstance(count, int) and count > 0 else ""
        meta.append(f"<dt>{_e(label)}</dt><dd{flag}>{_e(shown)}</dd>")
    files = [f'<a href="{_e(entry.links["json"])}">sidecar (JSON)</a>']
    files += [f'<a href="{_e(entry.links[fmt])}">{fmt.upper()}</a>' for fmt in fig.formats if fmt != _image_format(fig)]
    return "\n".join(
        [
            f'<section class="figure" id="{_e(fig.id)}">',
            f"<h3>{_e(_label(fig))}: {_e(fig.title)} <small>(<code>{_e(fig.id)}</code>)</small></h3>",
            f'<div class="image"><a href="{_e(image)}">'
            f'<img src="{_e(image)}" alt="{_e(_label(fig))}: {_e(fig.title)}"></a></div>',
            '<div class="meta">',
            f'<p class="caption">{_e(fig.caption) if fig.caption else "<em>no caption registered</em>"}</p>',
            f'<p class="caption numerics"><strong>Numerics:</strong> {_e(side.get("numerics_text") or "not recorded")}</p>',
            f'<p class="files">{" · ".join(files)}</p>',
            f"<dl>{''.join(meta)}</dl>",
            "</div></section>",
        ]
    )


def _part_heading(fig: Figure) -> str:
    appendix = _appendix(fig)
    return f"Appendix {appendix}" if appendix else f"Chapter {fig.chapter}"


def _figures_html(entries: Sequence[_Entry]) -> str:
    out, part = [], None
    for entry in entries:
        if _part_heading(entry.figure) != part:
            part = _part_heading(entry.figure)
            out.append(f"<h2>{_e(part)}</h2>")
        out.append(_figure_html(entry))
    return "\n".join(out)


def _provenance_summary(entries: Sequence[_Entry]) -> str:
    """One line per compared provenance field; when figures differ, those off the most common value are named."""
    items = []
    for key in CONSISTENCY_FIELDS:
        groups: dict[str, list[str]] = {}
        for entry in entries:
            value = str((entry.sidecar.get("provenance") or {}).get(key, "unknown"))
            groups.setdefault(value, []).append(entry.figure.id)
        label = dict(PROVENANCE_FIELDS)[key]
        if len(groups) <= 1:
            items.append(f"<li>{_e(label)}: <code>{_e(next(iter(groups), '—'))}</code></li>")
            continue
        common = max(groups, key=lambda v: len(groups[v]))
        values = [f"<code>{_e(common)}</code> ({len(groups[common])} figures)"]
        values += [
            f"<code>{_e(v)}</code> ({', '.join(_e(i) for i in ids)})"
            for v, ids in sorted(groups.items())
            if v != common
        ]
        items.append(
            f'<li class="warn">{_e(label)} differs between figures (built under different '
            f"configurations or commits): {', '.join(values)}</li>"
        )
    return "<ul>" + "".join(items) + "</ul>"


def _toc(thesis: Sequence[_Entry], extensions: Sequence[_Entry]) -> str:
    def items(entries):
        return "".join(
            f'<li><a href="#{_e(x.figure.id)}">{_e(_label(x.figure))}</a>: {_e(x.figure.title)}</li>' for x in entries
        )

    out = ['<nav><p><a href="#headline">Headline numbers</a></p>', f"<ol>{items(thesis)}</ol>"]
    if extensions:
        out.append(f'<p><a href="#extensions">Extensions beyond the thesis</a></p><ol>{items(extensions)}</ol>')
    out.append("</nav>")
    return "\n".join(out)


# --------------------------------------------------------------------------- uncertainty table (beyond the thesis)

#: columns of results/tables/uncertainty.csv (undulate.analysis.uncertainty.render_table)
UNCERTAINTY_COLUMNS = ("quantity", "thesis", "reproduced", "low", "high", "low_68", "high_68", "method", "units")


def read_uncertainty(path: str | os.PathLike) -> list[dict[str, str]]:
    """Rows of ``uncertainty.csv``; a missing column is a :class:`ReportError` naming the file."""
    return _read_table(Path(path), UNCERTAINTY_COLUMNS, "uncertainty")


def _uncertainty_html(rows: Sequence[Mapping[str, str]], csv_href: str) -> str:
    """The uncertainty section: one table row per quantity, with both intervals and the method."""
    from ..analysis.uncertainty import format_interval

    out = [
        '<section id="uncertainty">',
        "<h2>Uncertainty of the Chapter 6 conclusions</h2>",
        "<p>Not in the thesis: intervals for the C. elegans numbers from the eight-point fits, propagated "
        f'through the model (<a href="{_e(csv_href)}">uncertainty.csv</a>; figure <code>ext6_uncertainty</code>). '
        "An interval end written “beyond grid” lies outside the simulated S8 range.</p>",
        '<table class="uncertainty"><thead><tr><th>quantity</th><th>thesis</th><th>reproduced</th>'
        "<th>95 % interval</th><th>68 % interval</th><th>method</th></tr></thead><tbody>",
    ]
    for r in rows:
        cells = [
            r["quantity"],
            _format_number(r["thesis"]),
            _format_number(r["reproduced"]),
            format_interval(float(r["low"]), float(r["high"])),
            format_interval(float(r["low_68"]), float(r["high_68"])),
            r["method"],
        ]
        out.append("<tr>" + "".join(f"<td>{_e(c)}</td>" for c in cells) + "</tr>")
    out.append("</tbody></table></section>")
    return "\n".join(out)


def _page(
    thesis: Sequence[_Entry], extensions: Sequence[_Entry], headline_html: str, uncertainty_html: str = ""
) -> str:
    everything = [*thesis, *extensions]
    with_points = sum(any((x.sidecar.get(k) or 0) > 0 for k, _ in POINT_COUNTS) for x in everything)
    created = datetime.now(timezone.utc).isoformat(timespec="seconds")
    body = [
        f"<h1>{_e(PAGE_TITLE)}</h1>",
        f"<p>{len(thesis)} thesis figure(s) and {len(extensions)} extension(s), from the output registry "
        f"(<code>undulate.pipeline.catalogue</code>); "
        f'<span class="{"warn" if with_points else ""}">{with_points} with failed or missing points</span>. '
        f"Built {_e(created)} by undulate {_e(__version__)}.</p>",
        _provenance_summary(everything),
        _toc(thesis, extensions),
        headline_html,
        '<div id="thesis-figures">',
        _figures_html(thesis),
        "</div>",
    ]
    if extensions:
        body += [
            '<div class="extensions" id="extensions">',
            "<h2>Extensions beyond the thesis</h2>",
            '<p class="banner">These outputs are NOT figures of the thesis: they extend its analysis '
            "and have no thesis caption to compare against.</p>",
            uncertainty_html,
            _figures_html(extensions),
            "</div>",
        ]
    return "\n".join(
        [
            "<!DOCTYPE html>",
            '<html lang="en">',
            "<head>",
            '<meta charset="utf-8">',
            '<meta name="viewport" content="width=device-width, initial-scale=1">',
            f"<title>{_e(PAGE_TITLE)}</title>",
            f"<style>{_CSS}</style>",
            "</head>",
            "<body>",
            *body,
            "</body>",
            "</html>",
            "",
        ]
    )


# --------------------------------------------------------------------------- entry point


def build_report(
    figures: Sequence[Figure],
    results_dir: str | os.PathLike,
    output: str | os.PathLike,
    *,
    headline: str | os.PathLike | None = None,
    uncertainty: str | os.PathLike | None = None,
    log: str | os.PathLike | None = None,
) -> Path:
    """Write the report page ``output`` for the registered ``figures`` found under ``results_dir``.

    ``headline`` defaults to ``results_dir/tables/headline.csv``; ``uncertainty`` (the table of
    ``undulate.analysis.uncertainty``, optional) adds its own section to the extensions.  Raises
    :class:`ReportError` (naming every file) when a registered output is missing, before anything is written.
    """
    with logged(log):
        return _build(
            list(figures),
            Path(results_dir),
            Path(output),
            Path(headline) if headline is not None else Path(results_dir) / "tables" / "headline.csv",
            Path(uncertainty) if uncertainty is not None else None,
        )


def _build(
    figures: list[Figure], results_dir: Path, output: Path, headline: Path, uncertainty: Path | None = None
) -> Path:
    _check_complete(figures, results_dir, headline)
    if uncertainty is not None and not uncertainty.is_file():
        raise ReportError(f"the report cannot be built: uncertainty table {uncertainty} is missing")
    sidecars = {fig.id: _read_sidecar(fig, figure_files(fig, results_dir)["json"]) for fig in figures}
    rows = read_headline(headline)
    assets = output.parent / ASSETS_DIR
    entries = {}
    for fig in figures:
        links = {}
        for fmt, source in figure_files(fig, results_dir).items():
            _publish(source, assets / source.name)
            links[fmt] = _href(ASSETS_DIR, source.name)
        entries[fig.id] = _Entry(fig, sidecars[fig.id], links)
    _publish(headline, assets / headline.name)
    thesis, extensions = thesis_order(figures)
    anchors = _anchors(thesis)
    uncertainty_html = ""
    if uncertainty is not None:
        _publish(uncertainty, assets / uncertainty.name)
        uncertainty_html = _uncertainty_html(read_uncertainty(uncertainty), _href(ASSETS_DIR, uncertainty.name))
    page = _page(
        [entries[f.id] for f in thesis],
        [entries[f.id] for f in extensions],
        _headline_html(rows, _href(ASSETS_DIR, headline.name), anchors),
        uncertainty_html,
    )
    write_text(output, page)
    print(f"report: {len(thesis)} thesis figures, {len(extensions)} extensions, {len(rows)} headline rows -> {output}")
    return output
