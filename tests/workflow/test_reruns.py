"""What reruns after an edit, read off the dry-run job list of a finished Chapter 3 run.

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


def _run(copy, *args):
    env = {**os.environ, "PYTHONPATH": str(copy / "src")}
    cp = subprocess.run(
        [
            SNAKEMAKE,
            "--cores",
            "2",
            *TARGETS,
            "--configfile",
            "config/smoke.yaml",
            "--config",
            f"results_dir={copy / 'results'}",
            *args,
        ],
        cwd=copy,
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert cp.returncode == 0, cp.stderr[-3000:]
    return cp.stdout + cp.stderr


def _planned(copy) -> dict[str, int]:
    """{rule: job count} of a dry run (Snakemake's job-stats table)."""
    out = _run(copy, "--dry-run")
    if "Nothing to be done" in out:
        return {}
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)$", out, re.M) if m.group(1) != "total"}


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
    assert _planned(copy) == {}
    return copy


def test_editing_a_plotting_function_reruns_only_that_figure(finished_copy):
    from undulate.pipeline.catalogue import figure

    module, _, name = figure("fig3_4").draw.partition(":")
    path = finished_copy / "src" / Path(*module.split(".")).with_suffix(".py")
    _edit(path, f"def {name}(", f"def _unused_helper():\n    return 0\n\n\ndef {name}(")  # no effect on others
    text = path.read_text()
    header = re.search(rf"def {name}\(.*?\).*?:\n", text, re.S).group(0)
    _edit(path, header, header + "    _edited = True  # noqa: F841\n")
    assert _planned(finished_copy) == {"fig3_4": 1}
    _run(finished_copy)


def test_editing_an_analysis_function_reruns_it_and_its_figures_only(finished_copy):
    from undulate.pipeline.catalogue import FIGURES, analysis_product

    product = analysis_product("showcase_energy")
    module, _, name = product.compute.partition(":")
    path = finished_copy / "src" / Path(*module.split(".")).with_suffix(".py")
    text = path.read_text()
    match = re.search(rf"def {name}\(.*?\).*?:\n(\s+)", text, re.S)
    _edit(path, match.group(0), match.group(0) + "_edited = True  # noqa: F841\n" + match.group(1))
    users = {f.id for f in FIGURES if any(i.kind == "analysis" and i.name == product.id for i in f.inputs.values())}
    planned = _planned(finished_copy)
    assert set(planned) == {f"analysis_{product.id}"} | (users & set(TARGETS)), planned
    assert "simulate_chunk" not in planned and "aggregate_sweep" not in planned
    _run(finished_copy)


def test_bumping_the_numerics_version_reruns_everything(finished_copy):
    path = finished_copy / "src" / "undulate" / "model" / "parameters.py"
    match = re.search(r'^NUMERICS_VERSION = "([^"]+)"', path.read_text(), re.M)
    _edit(path, match.group(0), f'NUMERICS_VERSION = "{match.group(1)}-next"')
    planned = _planned(finished_copy)
    assert planned.get("simulate_chunk", 0) >= 1 and planned.get("aggregate_sweep", 0) >= 1, planned
    assert {"fig3_5", "fig3_7"} <= set(planned)  # everything that rests on a simulation (fig3_4 is analytic)


# ------------------------------------------------------------------ a dependent sweep's registry entry

DEPENDENT = "S2_regime_points"


def _dependent_target(copy: Path) -> str:
    return str(copy / "results" / "sweeps" / f"{DEPENDENT}.nc")


def _planned_dependent(copy) -> dict[str, int]:
    env = {**os.environ, "PYTHONPATH": str(copy / "src")}
    cp = subprocess.run(
        [
            SNAKEMAKE,
            "--cores",
            "2",
            _dependent_target(copy),
            "--configfile",
            "config/smoke.yaml",
            "--config",
            f"results_dir={copy / 'results'}",
            "--dry-run",
        ],
        cwd=copy,
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert cp.returncode == 0, cp.stderr[-3000:]
    out = cp.stdout + cp.stderr
    if "Nothing to be done" in out:
        return {}
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)$", out, re.M) if m.group(1) != "total"}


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
    env = {**os.environ, "PYTHONPATH": str(copy / "src")}
    cp = subprocess.run(
        [
            SNAKEMAKE,
            "--cores",
            "2",
            _dependent_target(copy),
            "--configfile",
            "config/smoke.yaml",
            "--config",
            f"results_dir={copy / 'results'}",
        ],
        cwd=copy,
        capture_output=True,
        text=True,
        env=env,
        timeout=900,
    )
    assert cp.returncode == 0, cp.stderr[-3000:]
    assert _planned_dependent(copy) == {}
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
            assert _planned_dependent(copy) == {f"dependent_{DEPENDENT}": 1}, field
    finally:
        path.write_text(original)
    assert _planned_dependent(copy) == {}  # the recorded fingerprint is the original one again
