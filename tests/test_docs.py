"""Text that names a file or a function stays true.

Every repository path and every ``undulate.…`` dotted name mentioned in the documentation
(README.md, docs/*.md), in the comments and docstrings of src/ and workflow/ (and anywhere in the
Snakemake rule files), in config/*.yaml, the cluster profiles and the config schema must resolve: a
path must exist (a glob must match something), a dotted name must import, or import up to a module
and then ``getattr`` the rest (``module:function`` targets likewise).
"""

from __future__ import annotations

import ast
import importlib
import re
from functools import lru_cache
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "src" / "undulate"

#: top-level folders of the repository; a path is a token starting with one of them
TOP = ("src", "workflow", "docs", "tests", "config", "benchmarks", "data", "profiles", ".ci")
#: package subfolders, which the docs name without the src/undulate/ prefix
SUB = ("model", "analysis", "pipeline", "figures")

PATH = re.compile(rf"(?<![\w./-])((?:{'|'.join(re.escape(t) for t in TOP + SUB)})/[\w./*<>{{}}-]*[\w*>}}/])")
DOTTED = re.compile(r"(?<![\w./])(undulate(?:\.[A-Za-z_]\w*)+(?::[A-Za-z_]\w*)?)")
#: a part of a path that is a placeholder, not a name: <sweep>, {sweep}, chapterN
PLACEHOLDER = re.compile(r"[<{]|chapterN")


COMMENT = re.compile(r"(?:^|\s)#(.*)$", re.M)


def _python_text(path: Path) -> str:
    """Comments and docstrings of a Python file (what describes the code, not the code).

    A ``#`` after white space starts a comment; the odd string holding one only adds text to check.
    """
    text = path.read_text(encoding="utf-8")
    parts = COMMENT.findall(text)
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node, clean=False)
            if doc:
                parts.append(doc)
    return "\n".join(parts)


def _documents() -> dict[str, str]:
    files = [
        REPO / "README.md",
        *sorted((REPO / "docs").glob("*.md")),
        *sorted((REPO / "config").glob("*.yaml")),
        *sorted((REPO / "workflow" / "schemas").glob("*.yaml")),
        *sorted((REPO / "profiles").rglob("*.yaml")),
        *sorted((REPO / "workflow").rglob("*.smk")),
        REPO / "Snakefile",
        REPO / ".ci" / "run",
    ]
    out = {str(f.relative_to(REPO)): f.read_text(encoding="utf-8") for f in files}
    for folder in (REPO / "src", REPO / "workflow"):
        for f in sorted(folder.rglob("*.py")):
            out[str(f.relative_to(REPO))] = _python_text(f)
    return out


def _path_exists(token: str) -> bool:
    token = token.rstrip("/.")
    for base in (REPO, PACKAGE):
        if any(ch in token for ch in "*?["):
            if any(base.glob(token)):
                return True
        elif (base / token).exists():
            return True
    return False


@lru_cache(maxsize=None)
def _top_level(path: Path) -> dict[str, set[str] | None]:
    """Names bound at the top level of a module: {name: method names for a class, else None}."""
    names: dict[str, set[str] | None] = {}
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.ClassDef):
            names[node.name] = {n.name for n in node.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))} | {
                t.id
                for n in node.body
                if isinstance(n, (ast.Assign, ast.AnnAssign))
                for t in (n.targets if isinstance(n, ast.Assign) else [n.target])
                if isinstance(t, ast.Name)
            }
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            names[node.name] = None
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for target in node.targets if isinstance(node, ast.Assign) else [node.target]:
                for sub in ast.walk(target):
                    if isinstance(sub, ast.Name):
                        names[sub.id] = None
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            for alias in node.names:
                names[(alias.asname or alias.name).split(".")[0]] = None
    return names


def _module_path(parts: list[str]) -> Path | None:
    base = PACKAGE.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _resolves_statically(parts: list[str]) -> bool:
    """The name read off the source: a module file, then a top-level name (and a class member) in it."""
    for cut in range(len(parts), 0, -1):
        path = _module_path(parts[:cut])
        if path is None:
            continue
        rest = parts[cut:]
        if not rest:
            return True
        names = _top_level(path)
        if rest[0] not in names:
            return False
        members = names[rest[0]]
        return len(rest) == 1 or (members is not None and len(rest) == 2 and rest[1] in members)
    return False


@lru_cache(maxsize=None)
def _resolves(name: str) -> bool:
    """Whether ``name`` names something: read off the source, else imported and looked up."""
    dotted, _, attr = name.partition(":")
    parts = dotted.split(".") + ([attr] if attr else [])
    if _resolves_statically(parts):
        return True
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for part in [*parts[cut:], *([attr] if attr else [])]:
                obj = getattr(obj, part)
        except AttributeError:
            return False
        return True
    return False


def stale_references() -> list[str]:
    stale = []
    for label, text in _documents().items():
        for match in PATH.finditer(text):
            token = match.group(1)
            if PLACEHOLDER.search(token) or token.startswith(("results/", "pipeline/results")):
                continue
            if not _path_exists(token):
                stale.append(f"{label}: path {token}")
        for match in DOTTED.finditer(text):
            if not _resolves(match.group(1)):
                stale.append(f"{label}: name {match.group(1)}")
    return sorted(set(stale))


def test_every_path_and_dotted_name_in_the_docs_resolves():
    stale = stale_references()
    assert not stale, f"{len(stale)} stale references:\n" + "\n".join(stale)


def test_the_check_sees_a_stale_path_and_a_stale_name():
    assert not _path_exists("src/undulate/sweeps.py") and _path_exists("src/undulate/pipeline/sweeps.py")
    assert _path_exists("workflow/rules/*.smk") and _path_exists("pipeline/provenance.py")
    assert not _resolves("undulate.figures.make_figure") and not _resolves("undulate.jobs.SCALAR_KEYS")
    assert _resolves("undulate.pipeline.jobs.SCALAR_KEYS") and _resolves(
        "undulate.analysis.waves.point:point_kinematics"
    )
    assert [m.group(1) for m in PATH.finditer("see `docs/CLUSTER.md`, src/undulate/pipeline/io.py.")] == [
        "docs/CLUSTER.md",
        "src/undulate/pipeline/io.py",
    ]
    assert [m.group(1) for m in DOTTED.finditer("(undulate.pipeline.io.atomic_path).")] == [
        "undulate.pipeline.io.atomic_path"
    ]


# ------------------------------------------------------------------------ sections of docs/CHOICES.md by title

#: a section cited by its title, as code and figures cite it: docs/CHOICES.md, "E15 — wavelength cutoff";
#: or a title held in a constant beside the citation ('"E20 — Discretisation"')
CITED_SECTION = re.compile(r'CHOICES\.md,?\s*\\?"(\w[^"\\]*)\\?"|\'"((?:E\d+ — )?\w[^"\']*)"')
#: an erratum's code: a citation "E45 — <title>" may typeset the title (mathtext) where the heading does not
ERRATUM = re.compile(r"^(E\d+(?:, E\d+)*) — ")


#: a paragraph that opens with a bold title is a section too ("**Phase lag** (`phase_start`, ...")
BOLD_TITLE = re.compile(r"^\*\*([^*]+)\*\*")


def _choices_headings() -> list[str]:
    text = (REPO / "docs" / "CHOICES.md").read_text(encoding="utf-8")
    headings = [line.lstrip("#").strip() for line in text.splitlines() if line.startswith("#")]
    return headings + [m.group(1) for line in text.splitlines() if (m := BOLD_TITLE.match(line))]


def _cites(title: str, headings: list[str]) -> bool:
    """A cited title names a heading: the heading starts with it, or both start with the same erratum code."""
    code = ERRATUM.match(title)
    if code:
        return any(h.startswith(code.group(0)) for h in headings)
    return any(h.startswith(title) for h in headings)


def cited_sections() -> dict[str, list[str]]:
    """Every section of docs/CHOICES.md cited by title in the source (figure texts included): {title: files}."""
    cited: dict[str, list[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        for match in CITED_SECTION.finditer(path.read_text(encoding="utf-8")):
            title = " ".join((match.group(1) or match.group(2)).split())  # a title wrapped in a docstring
            if match.group(2) and not ERRATUM.match(title) and "CHOICES" not in path.read_text(encoding="utf-8"):
                continue  # a quoted string that is not a citation
            cited.setdefault(title, []).append(str(path.relative_to(REPO)))
    return cited


def test_every_section_cited_by_title_exists():
    headings = _choices_headings()
    cited = cited_sections()
    missing = {title: files for title, files in cited.items() if not _cites(title, headings)}
    assert len(cited) >= 15  # the check reads the citations it is meant to (figure texts included)
    assert not missing, f"cited sections without a heading in docs/CHOICES.md: {missing}"


def test_the_section_check_sees_a_wrong_title():
    headings = _choices_headings()
    assert _cites("E15 — wavelength cutoff", headings) and _cites("Compiled time step", headings)
    assert _cites(r"E43 — $\beta_\mathrm{max}$ = 1.44", headings)  # typeset title, same erratum
    assert not _cites("E99 — no such erratum", headings) and not _cites("Compiled time steps", headings)
