"""What reruns after an edit of a finished Chapter 3 run, judged by the files a real run rewrites
under ``results/`` (not by Snakemake's console text):

* editing one plotting function reruns that figure's job only;
* editing one analysis function reruns its analysis job and the figures that use it, no simulation;
* bumping NUMERICS_VERSION reruns everything, simulations included;
* editing a dependent sweep's registry entry (``fixed``, ``preset``, ``fields``) reruns that sweep only.

The repository's package, workflow and configs are copied to a temporary folder and imported from
there (PYTHONPATH), so the edits never touch the checkout.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = shutil.which("snakemake") or str(Path(sys.executable).with_name("snakemake"))
pytestmark = pytest.mark.skipif(not Path(SNAKEMAKE).exists(), reason="snakemake is not installed")
TARGETS = ["fig3_4", "fig3_5", "fig3_7"]


def _run(copy, *targets):
    env = {**os.environ, "PYTHONPATH": str(copy / "src")}
    cp = subprocess.run(
        [
            SNAKEMAKE,
            "--cores",
            "2",
            *(targets or TARGETS),
            "--configfile",
            "config/smoke.yaml",
            "--config",
            f"results_dir={copy / 'results'}",
        ],
        cwd=copy,
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert cp.returncode == 0, cp.stderr[-3000:]


#: folders under results/ that are bookkeeping, not outputs: job logs, point locks, sweep plans
_BOOKKEEPING = (("logs",), ("locks",), ("sweeps", "plans"))


def _files(copy) -> dict[str, int]:
    """{path under results/: mtime in ns} of every output file (bookkeeping aside)."""
    root = copy / "results"
    out = {}
    for path in root.rglob("*"):
        rel = path.relative_to(root)
        if path.is_file() and not any(rel.parts[: len(b)] == b for b in _BOOKKEEPING):
            out[rel.as_posix()] = path.stat().st_mtime_ns
    return out


def _rewritten(copy, *targets) -> set[str]:
    """The files under results/ that a real run (of ``targets``, default :data:`TARGETS`) writes."""
    before = _files(copy)
    _run(copy, *targets)
    return {path for path, mtime in _files(copy).items() if before.get(path) != mtime}


def _outputs(fig_id: str) -> set[str]:
    from undulate.pipeline.catalogue import figure

    return {p.removeprefix("./") for p in figure(fig_id).outputs(".").values()}


def _drawn(fig_id: str) -> set[str]:
    """The outputs of a figure drawn afresh: its files and the drawing kept for reuse
    (undulate.pipeline.figure_cache), which only that figure's job writes."""
    from undulate.pipeline.catalogue import figure
    from undulate.pipeline.figure_cache import CACHE_FOLDER

    kept = "/".join(CACHE_FOLDER + (fig_id,))
    images = {f"{kept}/{fig_id}.{fmt}" for fmt in figure(fig_id).formats}
    return _outputs(fig_id) | images | {f"{kept}/drawing.json"}


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, 1))


@pytest.fixture(scope="module")
def finished_copy(tmp_path_factory):
    copy = tmp_path_factory.mktemp("repo")
    for item in ("src", "workflow", "config", "data", "Snakefile", "profiles"):
        src = REPO / item
        (shutil.copytree if src.is_dir() else shutil.copy)(src, copy / item)
    _run(copy)
    assert _rewritten(copy) == set()  # a finished run: a second one writes nothing
    return copy


def test_editing_a_plotting_function_reruns_only_that_figure(finished_copy):
    from undulate.pipeline.catalogue import figure

    module, _, name = figure("fig3_4").draw.partition(":")
    path = finished_copy / "src" / Path(*module.split(".")).with_suffix(".py")
    _edit(path, f"def {name}(", f"def _unused_helper():\n    return 0\n\n\ndef {name}(")  # no effect on others
    text = path.read_text()
    header = re.search(rf"def {name}\(.*?\).*?:\n", text, re.S).group(0)
    _edit(path, header, header + "    _edited = True  # noqa: F841\n")
    assert _rewritten(finished_copy) == _drawn("fig3_4")


def test_editing_an_analysis_function_reruns_it_and_its_figures_only(finished_copy):
    from undulate.pipeline.catalogue import FIGURES, analysis_product

    product = analysis_product("showcase_energy")
    module, _, name = product.compute.partition(":")
    path = finished_copy / "src" / Path(*module.split(".")).with_suffix(".py")
    text = path.read_text()
    match = re.search(rf"def {name}\(.*?\).*?:\n(\s+)", text, re.S)
    _edit(path, match.group(0), match.group(0) + "_edited = True  # noqa: F841\n" + match.group(1))
    users = {f.id for f in FIGURES if any(i.kind == "analysis" and i.name == product.id for i in f.inputs.values())}
    product_file = product.output.path(".").removeprefix("./")
    rewritten = _rewritten(finished_copy)
    figures = set().union(*(_outputs(f) for f in users & set(TARGETS)))
    assert figures and product_file in rewritten and figures <= rewritten, rewritten
    # nothing else: no simulation, no aggregate (a csv product writes its table beside the netCDF)
    assert all(p.startswith(f"analysis/{product.id}.") for p in rewritten - figures), rewritten


def test_bumping_the_numerics_version_reruns_everything(finished_copy):
    path = finished_copy / "src" / "undulate" / "model" / "parameters.py"
    match = re.search(r'^NUMERICS_VERSION = "([^"]+)"', path.read_text(), re.M)
    _edit(path, match.group(0), f'NUMERICS_VERSION = "{match.group(1)}-next"')
    rewritten = _rewritten(finished_copy)
    assert any(p.startswith("chunks/") for p in rewritten) and any(p.startswith("sweeps/") for p in rewritten)
    assert any(p.startswith("points/") for p in rewritten)  # the points simulated again under the new version
    # everything that rests on a simulation (fig3_4 is analytic but its code reads the version too)
    assert _outputs("fig3_5") | _outputs("fig3_7") <= rewritten


# ------------------------------------------------------------------ a dependent sweep's registry entry

DEPENDENT = "S2_regime_points"


def _dependent_target(copy: Path) -> str:
    return str(copy / "results" / "sweeps" / f"{DEPENDENT}.nc")


def _declaration(path: Path, sweep_id: str) -> tuple[str, dict[str, str]]:
    """Source of the ``DependentSweep(sweep_id, ...)`` call in ``path`` and of each of its keywords."""
    import ast

    text = path.read_text()
    for node in ast.walk(ast.parse(text)):
        if (
            isinstance(node, ast.Call)
            and getattr(node.func, "id", "") == "DependentSweep"
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and node.args[0].value == sweep_id
        ):
            return ast.get_source_segment(text, node), {k.arg: ast.get_source_segment(text, k) for k in node.keywords}
    raise AssertionError(f"no DependentSweep({sweep_id!r}, ...) in {path}")


@pytest.fixture(scope="module")
def dependent_copy(tmp_path_factory):
    """A copy that has built the dependent sweep (the smoke S2 grid, its regimes and the 4 regime points)."""
    from undulate.pipeline.catalogue import DEPENDENT_SWEEPS

    dep = next(d for d in DEPENDENT_SWEEPS if d.id == DEPENDENT)
    copy = tmp_path_factory.mktemp("dependent")
    for item in ("src", "workflow", "config", "data", "Snakefile", "profiles"):
        src = REPO / item
        (shutil.copytree if src.is_dir() else shutil.copy)(src, copy / item)
    _run(copy, _dependent_target(copy))
    assert _rewritten(copy, _dependent_target(copy)) == set()
    return copy, copy / "src" / "undulate" / "pipeline" / "catalogue" / f"chapter{dep.chapter}.py"


EDITS = {
    "fixed": 'fixed={"lam0": 1.0, "c0": 1.1}',
    "preset": 'preset="showcase"',
    "fields": 'fields=["kappa", "r2", "r3"]',
}


@pytest.mark.slow  # a multi-run workflow test (builds the smoke S2 sweep in a copy, ~3 min): run with -m slow
def test_editing_a_dependent_sweep_entry_reruns_that_sweep_only(dependent_copy):
    copy, path = dependent_copy
    original = path.read_text()
    call, keywords = _declaration(path, DEPENDENT)
    try:
        for field, new in EDITS.items():
            # replace the keyword, or add it before the closing parenthesis
            edited = (
                call.replace(keywords[field], new)
                if field in keywords
                else call[:-1].rstrip().rstrip(",") + f", {new})"
            )
            assert edited != call
            path.write_text(original.replace(call, edited, 1))
            rewritten = _rewritten(copy, _dependent_target(copy))
            # the dependent sweep's aggregate, and the points it simulated anew, nothing else
            assert {p for p in rewritten if not p.startswith("points/")} == {f"sweeps/{DEPENDENT}.nc"}, field
    finally:
        path.write_text(original)
    assert f"sweeps/{DEPENDENT}.nc" in _rewritten(copy, _dependent_target(copy))  # back to the original entry
    assert _rewritten(copy, _dependent_target(copy)) == set()
