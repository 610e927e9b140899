"""Provenance for pipeline outputs and the code fingerprints that decide figure reruns.

:func:`code_hash` fingerprints the source behind one ``"module:function"`` target without
importing it (``ast`` only, so it is cheap at DAG-build time and independent of file
modification times).  The workflow passes it as a ``params`` entry of every analysis, kinematics
and figure rule: editing the function that draws ``fig3_5`` (or a helper it calls, a module it
imports, or the style) changes only that figure's fingerprint and reruns only that figure;
editing an analysis function reruns its analysis and, through their inputs, the figures that use
it; simulations depend on neither.

The fingerprint covers the function, the top-level functions and classes it refers to
(transitively), every top-level non-function statement of its module (imports, constants), and
the whole source of every ``undulate`` module that module imports, transitively.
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

__all__ = ["git_commit", "config_hash", "provenance_attrs", "code_hash", "code_sources"]

PACKAGE_DIR = Path(__file__).resolve().parents[1]


@functools.lru_cache(maxsize=None)
def git_commit() -> str:
    """HEAD of the repository holding this package (``-dirty`` if tracked files changed), or 'unknown'."""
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
    from .identity import config_hash as _hash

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


def code_sources(target: str) -> list[tuple[str, str]]:
    """(label, source) pairs that determine what ``"module:function"`` computes (see module doc)."""
    module, _, name = target.partition(":")
    files = _module_file(module)
    if not files:
        raise KeyError(f"no source file for module {module!r} of {target!r}")
    path = files[0]
    text = path.read_text(encoding="utf-8")
    tree = ast.parse(text)
    label = str(path.relative_to(PACKAGE_DIR))
    defs = {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))}
    if name and name not in defs:
        raise KeyError(f"{target!r}: module {module} has no top-level function {name!r}")
    out: list[tuple[str, str]] = []
    todo, seen = [name] if name else list(defs), set()
    while todo:  # the function and the top-level functions/classes it refers to, transitively
        current = todo.pop()
        if current in seen or current not in defs:
            continue
        seen.add(current)
        todo.extend(sub.id for sub in ast.walk(defs[current]) if isinstance(sub, ast.Name) and sub.id in defs)
    out.extend((f"{label}:{d}", ast.get_source_segment(text, defs[d]) or "") for d in sorted(seen))
    out.extend((f"{label}:<module>", ast.get_source_segment(text, node) or "")
               for node in tree.body if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)))
    # every undulate module it imports, transitively, as whole files
    done: set[Path] = {path}
    mod_name, is_pkg = _module_name(path)
    pending = sorted(_imports(tree, mod_name, is_pkg))
    while pending:
        for sub_path in _module_file(pending.pop()):
            if sub_path in done:
                continue
            done.add(sub_path)
            sub_text = sub_path.read_text(encoding="utf-8")
            out.append((str(sub_path.relative_to(PACKAGE_DIR)), sub_text))
            sub_mod, sub_pkg = _module_name(sub_path)
            pending.extend(sorted(_imports(ast.parse(sub_text), sub_mod, sub_pkg)))
    return out


def code_hash(*targets: str) -> str:
    """16-hex fingerprint of the code behind one or more ``"module:function"`` targets."""
    digest = hashlib.sha256()
    for target in targets:
        for label, text in code_sources(target):
            digest.update(label.encode())
            digest.update(b"\0")
            digest.update(text.encode())
            digest.update(b"\0")
    return digest.hexdigest()[:16]
