"""The output registry is consistent: every input exists, every function resolves, ids are unique,
and the README's output table is the registry's."""

from pathlib import Path

import pytest
import yaml

from undulate.pipeline import catalogue
from undulate.pipeline.provenance import code_hash

REPO = Path(__file__).resolve().parents[2]
CONFIGS = {name: yaml.safe_load((REPO / "config" / f"{name}.yaml").read_text()) for name in ("config", "smoke")}
ANALYSIS_IDS = {a.id for a in catalogue.ANALYSES}
DEPENDENT_IDS = {d.id for d in catalogue.DEPENDENT_SWEEPS}


def _inputs():
    for item in [*catalogue.FIGURES, *catalogue.ANALYSES]:
        for name, inp in item.inputs.items():
            yield item.id, name, inp


@pytest.mark.parametrize("owner,name,inp", list(_inputs()), ids=lambda v: getattr(v, "name", str(v)))
def test_every_input_is_declared_somewhere(owner, name, inp):
    assert inp.kind in catalogue.INPUT_KINDS
    if inp.kind in ("sweep", "kinematics"):
        for cfg_name, cfg in CONFIGS.items():
            assert inp.name in cfg["sweeps"] or inp.name in DEPENDENT_IDS, (
                f"{owner}.{name}: no sweep {inp.name} in {cfg_name}"
            )
            if inp.kind == "kinematics":
                assert (CONFIGS["config"]["sweeps"][inp.name] or {}).get("kinematics"), f"{inp.name} has no kinematics"
    elif inp.kind == "analysis":
        assert inp.name in ANALYSIS_IDS, f"{owner}.{name}: no analysis {inp.name!r}"
    else:
        assert (REPO / "data" / inp.name).is_file(), f"{owner}.{name}: no data file {inp.name}"


def test_every_function_resolves_and_has_a_fingerprint():
    for fig in catalogue.FIGURES:
        assert callable(catalogue.resolve(fig.draw)) and len(code_hash(fig.draw)) == 16
        assert fig.caption and fig.title and fig.number, fig.id
    for product in catalogue.ANALYSES:
        assert callable(catalogue.resolve(product.compute)) and len(code_hash(product.compute)) == 16
    for dep in catalogue.DEPENDENT_SWEEPS:
        assert dep.source in ANALYSIS_IDS


def test_every_chapter_has_a_headline_table():
    assert {"headline_ch3", "headline_ch4", "headline_ch5", "headline_ch6", "headline_appendix"} <= ANALYSIS_IDS


def test_readme_table_is_the_registry():
    assert catalogue.markdown_table() in (REPO / "README.md").read_text()


def test_output_files_cover_every_figure():
    files = catalogue.output_files("R")
    for fig in catalogue.FIGURES:
        assert f"R/figures/{fig.id}.json" in files
        assert all(f"R/figures/{fig.id}.{fmt}" in files for fmt in fig.formats)
