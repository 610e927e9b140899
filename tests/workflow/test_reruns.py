"""What reruns after an edit, read off the dry-run job list of a finished Chapter 3 run.

* editing one plotting function reruns that figure's job only;
* editing one analysis function reruns its analysis job and the figures that use it, no simulation;
* bumping NUMERICS_VERSION reruns everything, simulations included.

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
    cp = subprocess.run([SNAKEMAKE, "--cores", "2", *TARGETS, "--configfile", "config/smoke.yaml",
                         "--config", f"results_dir={copy / 'results'}", *args],
                        cwd=copy, capture_output=True, text=True, env=env, timeout=600)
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
