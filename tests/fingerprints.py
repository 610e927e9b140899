"""What a job really runs against what its code fingerprint covers (undulate.pipeline.provenance).

The fingerprint is found statically, name by name; :func:`run_outside_fingerprint` runs the job's
work under cProfile and names every ``undulate`` function that ran but whose source the
fingerprint leaves out, so an edit there would not rerun the job.  This is an independent check: the
profile sees calls however they were made (attributes, registries, imports inside functions).
"""

from __future__ import annotations

import ast
import cProfile
from pathlib import Path

from undulate.pipeline.provenance import PACKAGE_DIR, code_sources

#: what the jobs run to find the function a registry entry names, not what the function computes: an
#: edit here cannot change an output without changing the entry (whose hash the rules carry as well)
LOOKUPS = frozenset(
    {
        "pipeline/catalogue/__init__.py:figure",
        "pipeline/catalogue/__init__.py:analysis_product",
        "pipeline/provenance.py:resolve",
        "pipeline/products.py:_open",
    }
)


def _top_level(path: Path) -> list[tuple[int, int, str, bool]]:
    """(first line with decorators, last line, name, is a class) of each top-level definition."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [
        (
            min([node.lineno] + [d.lineno for d in node.decorator_list]),
            node.end_lineno,
            node.name,
            isinstance(node, ast.ClassDef),
        )
        for node in tree.body
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
    ]


def run_outside_fingerprint(run, *targets: str) -> list[str]:
    """Call ``run()`` under cProfile; the ``label:definition`` of every ``undulate`` top-level function
    or class (or ``label:<module>`` for import-time code) that ran outside ``code_sources`` of ``targets``.
    A class body run at import is a definition and is not counted; its methods are."""
    labels = {label for target in targets for label, _ in code_sources(target)}
    profile = cProfile.Profile()
    profile.enable()
    try:
        run()
    finally:
        profile.disable()
    profile.create_stats()
    outline: dict[Path, list] = {}
    outside = set()
    for filename, line, name in profile.stats:
        path = Path(filename)
        if not path.is_relative_to(PACKAGE_DIR):
            continue
        label = str(path.relative_to(PACKAGE_DIR))
        if path not in outline:
            outline[path] = _top_level(path)
        owner = [(n, is_class) for first, last, n, is_class in outline[path] if first <= line <= last]
        definition, is_class = owner[0] if owner else ("<module>", False)
        if is_class and name == definition:
            continue
        key = f"{label}:{definition}"
        if label not in labels and key not in labels and key not in LOOKUPS:
            outside.add(key)
    return sorted(outside)
