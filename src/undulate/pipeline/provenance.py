"""Provenance for pipeline outputs and the code fingerprints that decide figure reruns.

:func:`figure_code_hash` fingerprints the source that draws one figure without
importing it (``ast`` only, so it is cheap at DAG-build time and independent of
file modification times).  The figure rules pass it as a Snakemake ``params``
entry: editing the function that draws ``fig3_5`` (or a helper it calls, a
module it imports, or ``style.py``) changes only that figure's fingerprint and
reruns only that figure; simulations never depend on it.

How a figure's code is found in ``undulate/figures/*.py`` (first match wins per file):
a top-level function named ``<name>``, ``plot_<name>`` or ``make_<name>``; a
function decorated with a call that has the string ``"<name>"`` as an argument;
or a module-level dict literal mapping ``"<name>"`` to a function name.  The
fingerprint covers those functions, the top-level functions and classes they
reference (transitively), every top-level non-function statement of their module
(imports, constants), the whole source of the ``undulate`` modules that module
imports (transitively) and ``style.py``.  If no file names the figure, every file
of ``undulate/figures`` is included (conservative).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import os
import subprocess
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Mapping

from .. import __version__
from ..model.parameters import NUMERICS_VERSION

__all__ = ["git_commit", "config_hash", "provenance_attrs", "figure_code_hash", "figure_sources"]

PACKAGE_DIR = Path(__file__).resolve().parents[1]


@functools.lru_cache(maxsize=None)
def git_commit() -> str:
    """HEAD of the repository holding this package (``-dirty`` if tracked files changed), or 'unknown'."""
    env = os.environ.get("UNDULATE_GIT_COMMIT")
    if env:
        return env
    try:
        head = subprocess.run(["git", "-C", str(PACKAGE_DIR), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(PACKAGE_DIR), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return f"{head}-dirty" if dirty else head


def config_hash(config: Mapping[str, Any]) -> str:
    """Hash of the configuration without where results go (``results_dir``)."""
    from .sweeps import config_hash as _hash

    return _hash({k: v for k, v in config.items() if k != "results_dir"})


def provenance_attrs(config: Mapping[str, Any] | None = None) -> dict[str, str]:
    attrs = {
        "undulate_version": __version__,
        "numerics_version": NUMERICS_VERSION,
        "git_commit": git_commit(),
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }
    if config is not None:
        attrs["config_hash"] = config_hash(config)
    return attrs


# --------------------------------------------------------------------------- code fingerprints


def _module_file(module: str) -> list[Path]:
    """Files of an ``undulate`` module name (package ``__init__`` or module file)."""
    parts = module.split(".")
    if parts[0] != "undulate":
        return []
    base = PACKAGE_DIR.joinpath(*parts[1:])
    out = [p for p in (base.with_suffix(".py"), base / "__init__.py") if p.is_file()]
    return out


def _imports(tree: ast.Module, module: str, is_package: bool) -> set[str]:
    """``undulate`` modules imported at the top level of ``module``."""
    found: set[str] = set()
    package = module if is_package else module.rpartition(".")[0]
    for node in tree.body:
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.split(".")[0] == "undulate")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base_parts = package.split(".")
                base_parts = base_parts[: len(base_parts) - (node.level - 1)]
                base = ".".join(base_parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            if base.split(".")[0] != "undulate":
                continue
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)
    return {m for m in found if _module_file(m)}


def _module_name(path: Path) -> tuple[str, bool]:
    rel = path.relative_to(PACKAGE_DIR).with_suffix("")
    parts = ["undulate", *rel.parts]
    if parts[-1] == "__init__":
        return ".".join(parts[:-1]), True
    return ".".join(parts), False


def _roots(tree: ast.Module, name: str) -> set[str]:
    defs = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))}
    roots = {c for c in (name, f"plot_{name}", f"make_{name}") if c in defs}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for deco in node.decorator_list:
                if isinstance(deco, ast.Call) and any(
                        isinstance(a, ast.Constant) and a.value == name for a in [*deco.args, *[k.value for k in deco.keywords]]):
                    roots.add(node.name)
        values = []
        if isinstance(node, (ast.Assign, ast.AnnAssign)) and isinstance(node.value, ast.Dict):
            values = list(zip(node.value.keys, node.value.values))
        for key, value in values:
            if isinstance(key, ast.Constant) and key.value == name:
                for sub in ast.walk(value):
                    if isinstance(sub, ast.Name) and sub.id in defs:
                        roots.add(sub.id)
    return roots


def figure_sources(name: str) -> list[tuple[str, str]]:
    """(label, source text) pairs that determine figure ``name`` (see module doc)."""
    out: list[tuple[str, str]] = []
    style = PACKAGE_DIR / "figures" / "style.py"
    if style.is_file():
        out.append(("style.py", style.read_text(encoding="utf-8")))
    fig_dir = PACKAGE_DIR / "figures"
    files = sorted(fig_dir.glob("*.py")) if fig_dir.is_dir() else []
    matched = False
    matched_files: set[Path] = set()
    modules: set[str] = set()
    for path in files:
        text = path.read_text(encoding="utf-8")
        try:
            tree = ast.parse(text)
        except SyntaxError:
            out.append((str(path.relative_to(PACKAGE_DIR)), text))
            continue
        roots = _roots(tree, name)
        if not roots:
            continue
        matched = True
        matched_files.add(path)
        defs = {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))}
        todo, seen = list(roots), set()
        while todo:
            current = todo.pop()
            if current in seen or current not in defs:
                continue
            seen.add(current)
            for sub in ast.walk(defs[current]):
                if isinstance(sub, ast.Name) and sub.id in defs and sub.id not in seen:
                    todo.append(sub.id)
        label = str(path.relative_to(PACKAGE_DIR))
        for def_name in sorted(seen):
            out.append((f"{label}:{def_name}", ast.get_source_segment(text, defs[def_name]) or ""))
        for node in tree.body:
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                out.append((f"{label}:<module>", ast.get_source_segment(text, node) or ""))
        module, is_pkg = _module_name(path)
        modules |= _imports(tree, module, is_pkg)
    if not matched:
        out.extend((str(p.relative_to(PACKAGE_DIR)), p.read_text(encoding="utf-8")) for p in files)
        for path in files:
            try:
                module, is_pkg = _module_name(path)
                modules |= _imports(ast.parse(path.read_text(encoding="utf-8")), module, is_pkg)
            except SyntaxError:
                pass
    # transitive closure over imported undulate modules, whole files.  Other figure modules are
    # followed only if a matched module imports them itself: figures/__init__.py imports every
    # figure module (its registry), and following that would make every figure depend on all.
    def _is_figure_module(path: Path) -> bool:
        return path.parent == fig_dir and path.name != "__init__.py"

    direct = {p for m in modules for p in _module_file(m) if _is_figure_module(p) and p not in matched_files}
    done: set[Path] = set()
    pending = sorted(modules)
    while pending:
        module = pending.pop()
        for path in _module_file(module):
            if path in done or (_is_figure_module(path) and (path not in direct or not matched)):
                continue
            done.add(path)
            text = path.read_text(encoding="utf-8")
            try:
                sub_mod, is_pkg = _module_name(path)
                pending.extend(sorted(_imports(ast.parse(text), sub_mod, is_pkg) - set(pending)))
            except SyntaxError:
                pass
    for path in sorted(done):
        out.append((str(path.relative_to(PACKAGE_DIR)), path.read_text(encoding="utf-8")))
    return out


def figure_code_hash(name: str) -> str:
    """16-hex fingerprint of the code that draws figure ``name``."""
    digest = hashlib.sha256()
    for label, text in figure_sources(name):
        digest.update(label.encode())
        digest.update(b"\0")
        digest.update(text.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:16]
