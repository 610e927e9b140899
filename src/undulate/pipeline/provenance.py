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

What a module's parse gives (line ranges, names, imports) is kept between processes in
``undulate/__pycache__/code_outlines.*.json``, keyed by the file's path and content digest, so an
edited file is always parsed again; the fingerprint itself is computed from the file's text each time.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib
import importlib.metadata
import json
import platform
import subprocess
import sys
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Mapping

from .. import __version__
from ..model.parameters import NUMERICS_VERSION

__all__ = [
    "git_commit",
    "config_hash",
    "provenance_attrs",
    "package_versions",
    "code_hash",
    "code_sources",
    "resolve",
    "VERSIONED_PACKAGES",
]

PACKAGE_DIR = Path(__file__).resolve().parents[1]

#: the distributions whose versions can change a product's numbers or files: the numerical stack, the
#: JIT compiler of the solver kernels (numba and its LLVM binding), netCDF, plotting and the workflow
#: engine (requirements.lock pins these and everything they need)
VERSIONED_PACKAGES = (
    "numpy",
    "scipy",
    "xarray",
    "netCDF4",
    "contourpy",
    "numba",
    "llvmlite",
    "matplotlib",
    "seaborn",
    "snakemake",
)


@functools.lru_cache(maxsize=None)
def git_commit() -> str:
    """HEAD of the repository holding this package (``-dirty`` if tracked files changed), or 'unknown'."""
    try:
        head = subprocess.run(
            ["git", "-C", str(PACKAGE_DIR), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(PACKAGE_DIR), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return f"{head}-dirty" if dirty else head


@functools.lru_cache(maxsize=None)
def package_versions() -> str:
    """``"python==3.11.2, numpy==2.4.6, …"``: the interpreter and each installed :data:`VERSIONED_PACKAGES`.

    One string (netCDF attributes hold no mappings), in the lock file's ``name==version`` form;
    a package that is not installed is left out.
    """
    found = [f"python=={platform.python_version()}"]
    for name in VERSIONED_PACKAGES:
        try:
            found.append(f"{name}=={importlib.metadata.version(name)}")
        except importlib.metadata.PackageNotFoundError:
            continue
    return ", ".join(found)


def config_hash(config: Mapping[str, Any]) -> str:
    """Hash of the configuration without where results go (``results_dir``)."""
    from .identity import config_hash as _hash

    return _hash({k: v for k, v in config.items() if k != "results_dir"})


#: what :func:`provenance_attrs` writes that says when and with which code and packages a product was made
#: (``numerics_version`` is not among them: it says which numbers the product holds)
RUN_ATTRS = ("undulate_version", "git_commit", "versions", "created", "config_hash")
#: what a job records of its own cost beside a product (pipeline.products, pipeline.kinematics, and the
#: analyses that time their own work: the uncertainty and Pareto products' CPU time)
COST_ATTRS = ("compute_time_s", "cpu_time_s", "wall_time_s", "points_reused", "points_computed")
#: what the jobs that write products record of how they ran: the function, its code fingerprint, the cost
JOB_ATTRS = ("compute", "code_hash", *COST_ATTRS)
#: the attributes of a product that say how it was made, not what it holds: a consumer that compares
#: products by content (the figure cache) ignores them
BOOKKEEPING_ATTRS = frozenset(RUN_ATTRS + JOB_ATTRS)


def provenance_attrs(config: Mapping[str, Any] | None = None) -> dict[str, str]:
    """When and with which code, packages and config a product was made (:data:`RUN_ATTRS`), and the
    numerics version of its numbers."""
    attrs = {
        "undulate_version": __version__,
        "numerics_version": NUMERICS_VERSION,
        "git_commit": git_commit(),
        "versions": package_versions(),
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


def _imported_names(tree: ast.Module, module: str, is_package: bool) -> set[str]:
    """``undulate`` names imported at the top level of ``module`` that may be modules (``from . import x``
    may import a module or a name of the package; :func:`_module_file` tells which)."""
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
    return found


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
                    isinstance(a, ast.Constant) and a.value == name
                    for a in [*deco.args, *[k.value for k in deco.keywords]]
                ):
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


@dataclass(frozen=True)
class _ModuleInfo:
    """What fingerprinting needs of one source file, parsed once per file version."""

    label: str
    text: str
    segments: dict  # top-level function/class name -> its source
    references: dict  # top-level function/class name -> top-level names it mentions
    statements: tuple  # sources of the top-level non-definition statements
    imports: frozenset  # undulate modules imported at the top level


_MODULE_CACHE: dict[Path, tuple[tuple, _ModuleInfo]] = {}

#: bumped when what an outline holds changes (the cache file is also named for this module's own source)
_OUTLINE_FORMAT = 1
#: a cache file holding more outlines than this keeps only those of the process that writes it
_OUTLINES_KEPT = 2000
#: outlines read from and to be added to the cache file: path label and content digest -> outline
_OUTLINES: dict[str, dict] | None = None
_OUTLINES_ADDED: set[str] = set()


def _outline_cache_path() -> Path:
    """Where parsed outlines are kept between processes (every Snakemake invocation fingerprints ~75
    targets over ~140 modules, and parsing them was 40 % of a dry run).  Named for the interpreter (its
    ``ast``) and for this module's source (the code that outlines), beside the package's bytecode."""
    own = hashlib.blake2b(Path(__file__).read_bytes(), digest_size=8).hexdigest()
    name = f"code_outlines.{sys.implementation.cache_tag}.{_OUTLINE_FORMAT}.{own}.json"
    return PACKAGE_DIR / "__pycache__" / name


def _outlines() -> dict[str, dict]:
    global _OUTLINES
    if _OUTLINES is None:
        try:
            _OUTLINES = json.loads(_outline_cache_path().read_text(encoding="utf-8"))
        except (OSError, ValueError):  # none yet, or unreadable: parse again
            _OUTLINES = {}
    return _OUTLINES


def _save_outlines() -> None:
    """Add this process's new outlines to the cache file, atomically; another process writing at the same
    time can only lose outlines (parsed again later), never mix one file's outline with another's."""
    if not _OUTLINES_ADDED:
        return
    from .io import write_text

    path = _outline_cache_path()
    ours = {key: _outlines()[key] for key in _OUTLINES_ADDED}
    try:
        on_disk = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        on_disk = {}
    merged = {**on_disk, **ours} if len(on_disk) + len(ours) <= _OUTLINES_KEPT else ours
    try:
        write_text(path, json.dumps(merged, separators=(",", ":")))
    except OSError:  # a read-only install: every process parses
        return
    _OUTLINES_ADDED.clear()


def _outline(text: str, module: str, is_package: bool) -> dict:
    """What fingerprinting needs of a module's text: the line range of each top-level definition and
    statement, the top-level definitions each definition names, and the ``undulate`` names its top-level
    imports could be modules (which of them are is asked of the file system each time)."""
    tree = ast.parse(text)
    defs = {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))}
    return {
        "segments": {name: [node.lineno - 1, node.end_lineno] for name, node in defs.items()},
        "references": {
            name: sorted({sub.id for sub in ast.walk(node) if isinstance(sub, ast.Name) and sub.id in defs})
            for name, node in defs.items()
        },
        "statements": [
            [n.lineno - 1, n.end_lineno]
            for n in tree.body
            if not isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
        ],
        "imports": sorted(_imported_names(tree, module, is_package)),
    }


def _module_info(path: Path) -> _ModuleInfo:
    signature = _signature([path])
    cached = _MODULE_CACHE.get(path)
    if cached is not None and cached[0] == signature:
        return cached[1]
    text = path.read_text(encoding="utf-8")
    module, is_pkg = _module_name(path)
    label = str(path.relative_to(PACKAGE_DIR))
    key = f"{label}:{hashlib.blake2b(text.encode(), digest_size=16).hexdigest()}"
    outline = _outlines().get(key)
    if outline is None:
        outline = _outlines()[key] = _outline(text, module, is_pkg)
        _OUTLINES_ADDED.add(key)
    # the source of a line range as ast.get_source_segment would give it, without re-splitting the file
    lines = text.splitlines(keepends=True)
    info = _ModuleInfo(
        label=label,
        text=text,
        segments={name: "".join(lines[start:end]) for name, (start, end) in outline["segments"].items()},
        references={name: frozenset(names) for name, names in outline["references"].items()},
        statements=tuple("".join(lines[start:end]) for start, end in outline["statements"]),
        imports=frozenset(m for m in outline["imports"] if _module_file(m)),
    )
    _MODULE_CACHE[path] = (signature, info)
    return info


def code_sources(target: str) -> list[tuple[str, str]]:
    """(label, source) pairs that determine what ``"module:function"`` computes (see module doc)."""
    module, _, name = target.partition(":")
    files = _module_file(module)
    if not files:
        raise KeyError(f"no source file for module {module!r} of {target!r}")
    info = _module_info(files[0])
    if name and name not in info.segments:
        raise KeyError(f"{target!r}: module {module} has no top-level function {name!r}")
    todo, seen = [name] if name else list(info.segments), set()
    while todo:  # the function and the top-level functions/classes it refers to, transitively
        current = todo.pop()
        if current not in seen:
            seen.add(current)
            todo.extend(info.references[current] - seen)
    out = [(f"{info.label}:{d}", info.segments[d]) for d in sorted(seen)]
    out.extend((f"{info.label}:<module>", text) for text in info.statements)
    # every undulate module it imports, transitively, as whole files
    done: set[Path] = {files[0]}
    pending = sorted(info.imports)
    while pending:
        for sub_path in _module_file(pending.pop()):
            if sub_path in done:
                continue
            done.add(sub_path)
            sub = _module_info(sub_path)
            out.append((sub.label, sub.text))
            pending.extend(sorted(sub.imports))
    return out


_HASH_CACHE: dict[str, tuple[tuple, str]] = {}


def _signature(paths) -> tuple:
    out = []
    for path in paths:
        try:
            st = path.stat()
            out.append((str(path), st.st_mtime_ns, st.st_size))
        except OSError:
            out.append((str(path), None, None))
    return tuple(out)


def _target_hash(target: str) -> str:
    """Fingerprint of one target, recomputed only when one of the files it read changed."""
    cached = _HASH_CACHE.get(target)
    if cached is not None:
        signature, digest = cached
        if _signature(Path(p) for p, _, _ in signature) == signature:
            return digest
    sources = code_sources(target)
    files = sorted({PACKAGE_DIR / label.partition(":")[0] for label, _ in sources})
    hasher = hashlib.sha256()
    for label, text in sources:
        hasher.update(label.encode())
        hasher.update(b"\0")
        hasher.update(text.encode())
        hasher.update(b"\0")
    digest = hasher.hexdigest()[:16]
    _HASH_CACHE[target] = (_signature(files), digest)
    _save_outlines()
    return digest


def resolve(target: str) -> Callable[..., Any]:
    """Import the function of a ``"module:function"`` target (the form :func:`code_hash` fingerprints)."""
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


def code_hash(*targets: str) -> str:
    """16-hex fingerprint of the code behind one or more ``"module:function"`` targets.

    Workflow parsing asks for the same targets many times (one per job); the result is cached per
    target and reused while none of the files it was computed from has changed.
    """
    if len(targets) == 1:
        return _target_hash(targets[0])
    return hashlib.sha256("".join(_target_hash(t) for t in targets).encode()).hexdigest()[:16]
