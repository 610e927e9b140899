"""Provenance for pipeline outputs and the code fingerprints that decide figure reruns.

:func:`code_hash` fingerprints the source behind one ``"module:function"`` target without
importing it (``ast`` only, so it is cheap at DAG-build time and independent of file
modification times).  The workflow passes it as a ``params`` entry of every analysis, kinematics
and figure rule: editing the function that draws ``fig3_5`` (or a helper or style function it
calls) changes only the fingerprints of the figures that call it and reruns only those;
editing an analysis function reruns its analysis and, through their inputs, the figures that use
it; simulations depend on neither.

The fingerprint covers the function and, transitively, the top-level functions and classes it
names, in its own module and in every ``undulate`` module it imports them from, plus the top-level
statements (imports, constants) of every module that runs when it is imported (:class:`_Closure`).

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
    "deferred_code_hash",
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


def _import_base(node: ast.ImportFrom, package: str) -> str:
    """The module a ``from … import`` statement imports from, absolute."""
    if not node.level:
        return node.module or ""
    parts = package.split(".")
    parts = parts[: len(parts) - (node.level - 1)]
    return ".".join(parts + ([node.module] if node.module else []))


def _imports(tree: ast.Module, module: str, is_package: bool) -> tuple[set[str], dict[str, list], list[str]]:
    """What the top-level ``undulate`` imports of ``module`` give, read in one pass:

    * the names that may be modules (``from . import x`` may import a module or a name of the package;
      :func:`_module_file` tells which);
    * the names they bind: alias -> [module, name or None] (None: the module itself);
    * the modules to take whole wherever the module runs: those imported with ``*`` (whatever they
      define may be used unnamed) and those of a plain dotted ``import`` (used in attribute chains).
    """
    package = module if is_package else module.rpartition(".")[0]
    found: set[str] = set()
    bound: dict[str, list] = {}
    starred: list[str] = []
    for node in tree.body:
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] != "undulate":
                    continue
                found.add(a.name)
                if a.asname:
                    bound[a.asname] = [a.name, None]
                else:  # a plain dotted import binds the top package: the module is taken whole
                    bound["undulate"] = ["undulate", None]
                    starred.append(a.name)
        elif isinstance(node, ast.ImportFrom):
            base = _import_base(node, package)
            if base.split(".")[0] != "undulate":
                continue
            found.add(base)
            for a in node.names:
                found.add(f"{base}.{a.name}")
                if a.name == "*":
                    starred.append(base)
                else:
                    bound[a.asname or a.name] = [base, a.name]
    return found, bound, starred


def _uses(node: ast.AST, bound: Mapping[str, list]) -> list[list]:
    """The imported names ``node`` mentions: [alias, attribute] for ``alias.attribute``, [alias, None]
    for any other use of the alias (passed on, called, subscripted: then nothing narrower is known)."""
    found: set[tuple] = set()
    as_value: set[int] = set()
    for sub in ast.walk(node):
        if isinstance(sub, ast.Attribute) and isinstance(sub.value, ast.Name) and sub.value.id in bound:
            found.add((sub.value.id, sub.attr))
            as_value.add(id(sub.value))
    for sub in ast.walk(node):
        if isinstance(sub, ast.Name) and sub.id in bound and id(sub) not in as_value:
            found.add((sub.id, None))
    return [list(u) for u in sorted(found, key=lambda u: (u[0], u[1] or ""))]


def _module_name(path: Path) -> tuple[str, bool]:
    rel = path.relative_to(PACKAGE_DIR).with_suffix("")
    parts = ["undulate", *rel.parts]
    if parts[-1] == "__init__":
        return ".".join(parts[:-1]), True
    return ".".join(parts), False


@dataclass(frozen=True)
class _ModuleInfo:
    """What fingerprinting needs of one source file, parsed once per file version."""

    label: str
    text: str
    segments: dict  # top-level function/class name -> its source
    references: dict  # top-level function/class name -> top-level definitions it mentions
    uses: dict  # top-level function/class name -> imported names it mentions (:func:`_uses`)
    statements: tuple  # sources of the top-level non-definition statements
    statement_references: frozenset  # top-level definitions those statements (not the imports) mention
    statement_uses: tuple  # imported names those statements (not the imports) mention
    bindings: dict  # what the top-level undulate imports bind (:func:`_imports`)
    starred: tuple  # modules imported with ``*``
    imports: frozenset  # undulate modules imported at the top level


_MODULE_CACHE: dict[Path, tuple[tuple, _ModuleInfo]] = {}

#: bumped when what an outline holds changes (the cache file is also named for this module's own source)
_OUTLINE_FORMAT = 2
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
    statement, the top-level definitions and imported names each definition and the statements mention,
    what the top-level imports bind, and the ``undulate`` names they could import as modules (which of
    them are is asked of the file system each time)."""
    tree = ast.parse(text)
    defs = {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))}
    others = [n for n in tree.body if not isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))]
    imported, bound, starred = _imports(tree, module, is_package)

    def mentioned(node):
        return sorted({sub.id for sub in ast.walk(node) if isinstance(sub, ast.Name) and sub.id in defs})

    executable = [n for n in others if not isinstance(n, (ast.Import, ast.ImportFrom))]
    return {
        "segments": {name: [node.lineno - 1, node.end_lineno] for name, node in defs.items()},
        "references": {name: mentioned(node) for name, node in defs.items()},
        "uses": {name: _uses(node, bound) for name, node in defs.items()},
        "statements": [[n.lineno - 1, n.end_lineno] for n in others],
        "statement_references": sorted({r for n in executable for r in mentioned(n)}),
        "statement_uses": sorted(
            {tuple(u) for n in executable for u in _uses(n, bound)}, key=lambda u: (u[0], u[1] or "")
        ),
        "bindings": bound,
        "starred": starred,
        "imports": sorted(imported),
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
        uses={name: tuple(tuple(u) for u in uses) for name, uses in outline["uses"].items()},
        statements=tuple("".join(lines[start:end]) for start, end in outline["statements"]),
        statement_references=frozenset(outline["statement_references"]),
        statement_uses=tuple(tuple(u) for u in outline["statement_uses"]),
        bindings={alias: tuple(b) for alias, b in outline["bindings"].items()},
        starred=tuple(outline["starred"]),
        imports=frozenset(m for m in outline["imports"] if _module_file(m)),
    )
    _MODULE_CACHE[path] = (signature, info)
    return info


class _Closure:
    """The source a target's result can depend on, followed name by name across modules.

    From a top-level function it takes that function, the top-level functions and classes it mentions,
    and for every name it imports from another ``undulate`` module that name's definition there, each
    transitively.  Every module that runs on the way (the modules reached, the packages above them and
    everything they import at the top level, transitively) contributes its top-level statements
    (imports, constants, settings made at import) and the definitions those mention.  Where a use of an
    imported module is not ``module.name`` (the module passed on, or a ``*`` import), the whole module
    is taken, with every module it imports, as whole files.  So an edit inside a function reruns only
    what can call it.
    """

    def __init__(self) -> None:
        self.names: dict[Path, set[str]] = {}
        self.touched: set[Path] = set()
        self.whole: set[Path] = set()
        self._todo: list[tuple[str, Path, str | None]] = []
        self._seen: set[tuple[Path, str]] = set()
        # asked of the file system once per fingerprint, not once per name (a stat each)
        self._files: dict[str, list[Path]] = {}
        self._infos: dict[Path, _ModuleInfo] = {}

    def _file(self, module: str) -> list[Path]:
        if module not in self._files:
            self._files[module] = _module_file(module)
        return self._files[module]

    def _info(self, path: Path) -> _ModuleInfo:
        if path not in self._infos:
            self._infos[path] = _module_info(path)
        return self._infos[path]

    # -- what to visit ----------------------------------------------------------------------------
    def module(self, module: str, name: str | None) -> None:
        """Visit ``name`` of the module named ``module`` (the whole module if None)."""
        if name is not None and self._file(f"{module}.{name}"):  # ``from . import style``: a submodule
            module, name = f"{module}.{name}", None
        for path in self._file(module)[:1]:
            self._todo.append(("whole" if name is None else "name", path, name))

    def use(self, info: _ModuleInfo, alias: str, attr: str | None) -> None:
        """Visit what ``alias.attr`` (or the bare alias) of a module with ``info`` refers to."""
        module, name = info.bindings[alias]
        if name is not None and self._file(f"{module}.{name}"):
            module, name = f"{module}.{name}", None
        if name is None and attr is not None:  # ``style.save``: the name save of the module style
            self.module(module, attr)
        else:  # a name imported from a module (its attributes are its own), or a module used whole
            self.module(module, name)

    def run(self) -> None:
        while self._todo:
            kind, path, name = self._todo.pop()
            if kind == "whole":
                self._visit_whole(path)
            else:
                self._visit_name(path, name)

    # -- visiting ---------------------------------------------------------------------------------
    def _touch(self, path: Path) -> _ModuleInfo:
        info = self._info(path)
        if path in self.touched:
            return info
        self.touched.add(path)
        for name in info.statement_references:
            self._todo.append(("name", path, name))
        for alias, attr in info.statement_uses:
            self.use(info, alias, attr)
        for base in info.starred:
            self.module(base, None)
        # what runs when it is imported: the packages above it (their __init__) and every module it
        # imports, transitively, each with its top-level statements (a setting made at import counts)
        module, is_pkg = _module_name(path)
        parent = module if not is_pkg else module.rpartition(".")[0]
        while parent:
            for init in self._file(parent)[:1]:
                self._touch(init)
            parent = parent.rpartition(".")[0]
        for imported in sorted(info.imports):
            for sub in self._file(imported)[:1]:
                self._touch(sub)
        return info

    def _visit_name(self, path: Path, name: str) -> None:
        if path in self.whole or (path, name) in self._seen:
            return
        self._seen.add((path, name))  # also for the names it only follows on (a re-export that loops stops)
        info = self._touch(path)
        if name in info.segments:
            self.names.setdefault(path, set()).add(name)
            for ref in info.references[name]:
                self._todo.append(("name", path, ref))
            for alias, attr in info.uses[name]:
                self.use(info, alias, attr)
        elif name in info.bindings:  # re-exported: follow it to where it is defined
            self.use(info, name, None)
        # otherwise a name the statements bind (a constant): the statements are in already

    def _visit_whole(self, path: Path) -> None:
        if path in self.whole:
            return
        self.whole.add(path)
        self._touch(path)
        for module in sorted(self._info(path).imports):
            for sub in self._file(module):
                self._todo.append(("whole", sub, None))

    # -- the result -------------------------------------------------------------------------------
    def sources(self) -> list[tuple[str, str]]:
        out = []
        for path in sorted(self.touched | self.whole, key=lambda p: self._info(p).label):
            info = self._info(path)
            if path in self.whole:
                out.append((info.label, info.text))
                continue
            out.extend((f"{info.label}:{d}", info.segments[d]) for d in sorted(self.names.get(path, ())))
            out.extend((f"{info.label}:<module>", text) for text in info.statements)
        return out


def code_sources(target: str) -> list[tuple[str, str]]:
    """(label, source) pairs that determine what ``"module:function"`` computes (see module doc and
    :class:`_Closure`); a target without a function is its whole module."""
    module, _, name = target.partition(":")
    files = _module_file(module)
    if not files:
        raise KeyError(f"no source file for module {module!r} of {target!r}")
    info = _module_info(files[0])
    if name and name not in info.segments:
        raise KeyError(f"{target!r}: module {module} has no top-level function {name!r}")
    closure = _Closure()
    closure.module(module, name or None)
    closure.run()
    return closure.sources()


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
    files = [PACKAGE_DIR / name for name in sorted({label.partition(":")[0] for label, _ in sources})]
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


def deferred_code_hash(*targets: str) -> Callable[[Any], str]:
    """:func:`code_hash` of ``targets`` as a rule's ``params`` function: Snakemake calls it (with the job's
    wildcards, unused) for the jobs a run needs, so a run of a few targets does not fingerprint every
    rule of the workflow while it is parsed."""

    def fingerprint(wildcards) -> str:
        return code_hash(*targets)

    return fingerprint
