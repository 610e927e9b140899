"""The package's layers, enforced on the import statements of every module (ast, no imports run).

* ``undulate.model`` imports numpy, scipy, xarray, numba (the compiled time step) and the standard library only;
* ``undulate.analysis`` imports the model and other analysis modules (plus contourpy);
* ``undulate.pipeline`` imports the model and analysis, never the figures;
* ``undulate.figures`` imports analysis, the model's results/kinematics/actuation and the
  pipeline's io, provenance, catalogue and figure cache, never the solver;
* nothing in the package imports snakemake (only workflow/ touches it);
* inside ``undulate.analysis``, by role: the concept modules (``analysis/*.py``) import neither the
  registry adapters (``analysis/products/``) nor the headline expectations (``analysis/expectations/``),
  and the expectations read the products' datasets, not the adapters' code.
"""

import ast
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "undulate"
STDLIB = set(sys.stdlib_module_names)
SCIENTIFIC = {"numpy", "scipy", "xarray"}
PACKAGE_METADATA = {"undulate.__version__"}

ALLOWED = {
    "model": {"external": SCIENTIFIC | {"numba"}, "internal": ("undulate.model",)},
    "analysis": {"external": SCIENTIFIC | {"contourpy"}, "internal": ("undulate.model", "undulate.analysis")},
    "pipeline": {
        "external": SCIENTIFIC | {"pandas", "yaml", "jsonschema", "netCDF4"},
        "internal": ("undulate.model", "undulate.analysis", "undulate.pipeline"),
    },
    "figures": {
        "external": SCIENTIFIC | {"matplotlib", "seaborn", "contourpy", "PIL"},
        "internal": (
            "undulate.analysis",
            "undulate.figures",
            "undulate.model.results",
            "undulate.model.kinematics",
            "undulate.model.actuation",
            "undulate.model.parameters",
            "undulate.pipeline.io",
            "undulate.pipeline.provenance",
            "undulate.pipeline.catalogue",
            "undulate.pipeline.figure_cache",
        ),
    },
}


def _imports(path: Path):
    """(module name, line) of every import in ``path``, relative imports resolved."""
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    package = parts[:-1] if parts[-1] != "__init__" else parts[:-1]
    if parts[-1] == "__init__":
        parts = parts[:-1]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            for alias in node.names:  # `from a.b import c` is judged as a.b.c (c may be a module)
                yield f"{name}.{alias.name}", node.lineno


def _layer_files():
    for layer in ALLOWED:
        for path in sorted((PACKAGE / layer).rglob("*.py")):
            yield layer, path


@pytest.mark.parametrize("layer,path", list(_layer_files()), ids=lambda v: str(v).split("undulate/")[-1])
def test_imports_respect_the_layers(layer, path):
    rules = ALLOWED[layer]
    bad = []
    for name, line in _imports(path):
        top = name.split(".")[0]
        if top == "undulate":
            if name in PACKAGE_METADATA or any(name == p or name.startswith(p + ".") for p in rules["internal"]):
                continue
            bad.append(f"line {line}: {name}")
        elif top not in STDLIB and top not in rules["external"]:
            bad.append(f"line {line}: {name}")
    assert not bad, f"{path.relative_to(PACKAGE)} ({layer}) imports across its layer: {bad}"


def test_figures_never_import_the_solver():
    for path in sorted((PACKAGE / "figures").rglob("*.py")):
        names = [n for n, _ in _imports(path)]
        assert not any(n.startswith("undulate.model.solver") for n in names), path


def test_nothing_in_the_package_imports_snakemake():
    for path in sorted(PACKAGE.rglob("*.py")):
        assert not any(n.split(".")[0] == "snakemake" for n, _ in _imports(path)), path


ANALYSIS = PACKAGE / "analysis"
ADAPTERS, EXPECTATIONS = "undulate.analysis.products", "undulate.analysis.expectations"


def _reaches(path: Path, prefix: str) -> list[str]:
    return [f"line {line}: {n}" for n, line in _imports(path) if n == prefix or n.startswith(prefix + ".")]


def _role(path: Path) -> str:
    """``products`` or ``expectations`` for a module anywhere under those folders, else ``concept``."""
    folders = path.relative_to(ANALYSIS).parts[:-1]
    return folders[0] if folders and folders[0] in ("products", "expectations") else "concept"


CONCEPT_MODULES = sorted(p for p in ANALYSIS.rglob("*.py") if _role(p) == "concept")


@pytest.mark.parametrize("path", CONCEPT_MODULES, ids=lambda p: str(p.relative_to(ANALYSIS)))
def test_concept_modules_import_neither_adapters_nor_expectations(path):
    bad = _reaches(path, ADAPTERS) + _reaches(path, EXPECTATIONS)
    assert not bad, f"analysis/{path.relative_to(ANALYSIS)} is a concept module and imports by role upwards: {bad}"


@pytest.mark.parametrize(
    "path", sorted((ANALYSIS / "expectations").rglob("*.py")), ids=lambda p: str(p.relative_to(ANALYSIS))
)
def test_expectations_do_not_import_the_adapters(path):
    assert not _reaches(path, ADAPTERS), f"analysis/{path.relative_to(ANALYSIS)} imports a registry adapter"


def test_every_registered_analysis_computes_in_an_adapter_module():
    """Where a newcomer puts a sweep-level product: its ``compute`` lives in analysis/products/
    (the headline rows in analysis/expectations/; the two extensions' products are the last
    functions of their concept modules, pareto and uncertainty.product, listed here)."""
    from undulate.pipeline import catalogue

    in_concept_modules = {
        "undulate.analysis.pareto:pareto",
        "undulate.analysis.uncertainty.product:uncertainty",
        "undulate.analysis.uncertainty.product:resimulation_points",  # the uncertainty's runs, a dependent sweep's source
    }
    targets = {entry.compute for entry in catalogue.ANALYSES}
    strays = sorted(t for t in targets - in_concept_modules if not t.startswith((ADAPTERS + ".", EXPECTATIONS + ".")))
    assert not strays, strays
    assert in_concept_modules <= targets  # the exemptions stay true
