"""Every generated rule reruns when what it runs changes: a code fingerprint and a registry-entry hash.

The workflow is parsed once (``snakemake --list-rules``, nothing runs) through a wrapper Snakefile
that includes the repository's and writes the ``params`` of every rule, read through Snakemake's
``rules.<name>`` namespace, to a JSON file.  A rule without ``params.code`` fails the test unless it
is on :data:`EXEMPT` with the reason that something else decides its reruns.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from smk_helpers import REPO, SNAKEMAKE, smk_command, smk_env  # noqa: E402

pytestmark = pytest.mark.skipif(SNAKEMAKE is None, reason="snakemake is not installed")

#: rules without a code fingerprint, and what reruns them instead
EXEMPT = {
    "simulate_chunk": "point ids hash the resolved parameters and NUMERICS_VERSION (the solver's contract)",
    "aggregate_sweep": "params.sweep_hash, the hash of the sweep's resolved configuration",
    "check_cache": "a check that writes a report only, never a product",
    "all_sweeps": "target rule, runs nothing",
    "all_figures": "target rule, runs nothing",
}

WRAPPER = """\
include: {snakefile!r}

import json as _json


def _plain(key, value):
    if isinstance(value, (str, int, float, bool, type(None), list, dict)):
        return value
    if key == "code" and callable(value):  # a fingerprint computed for the jobs a run needs
        return value(None)
    return "<callable>" if callable(value) else repr(value)


with open({dump!r}, "w") as _out:
    _json.dump({{r.name: {{k: _plain(k, v) for k, v in getattr(rules, r.name).params.items()}}
                for r in workflow.rules}}, _out)
"""


@pytest.fixture(scope="module")
def rule_params(tmp_path_factory) -> dict[str, dict]:
    folder = tmp_path_factory.mktemp("fingerprints")
    dump = folder / "params.json"
    wrapper = folder / "wrapper.smk"
    wrapper.write_text(WRAPPER.format(snakefile=str(REPO / "Snakefile"), dump=str(dump)))
    command = smk_command(
        folder / "work",
        "--list-rules",
        "--configfile",
        "config/smoke.yaml",
        "--config",
        f"results_dir={folder / 'results'}",
    )
    command[command.index("-s") + 1] = str(wrapper)
    cp = subprocess.run(command, cwd=REPO, capture_output=True, text=True, env=smk_env(), timeout=300)
    assert cp.returncode == 0, cp.stderr[-3000:]
    return json.loads(dump.read_text())


def test_every_rule_is_fingerprinted_or_exempt_with_a_reason(rule_params):
    bare = sorted(name for name, params in rule_params.items() if "code" not in params and name not in EXEMPT)
    assert not bare, f"rules without params.code (add a fingerprint, or an exemption with its reason): {bare}"
    stale = sorted(set(EXEMPT) - set(rule_params))
    assert not stale, f"exemptions for rules that no longer exist: {stale}"
    fingerprinted_anyway = sorted(name for name in EXEMPT if "code" in rule_params[name])
    assert not fingerprinted_anyway, (
        f"exempt rules that now carry params.code (drop the exemption): {fingerprinted_anyway}"
    )


def test_registry_rules_carry_the_fingerprint_of_their_code_and_the_hash_of_their_entry(rule_params):
    from undulate.pipeline.catalogue import ANALYSES, DEPENDENT_SWEEPS, FIGURES, entry_hash
    from undulate.pipeline.provenance import code_hash

    generated = (
        [(f"analysis_{a.id}", a, a.compute) for a in ANALYSES]
        + [(f.id, f, f.code) for f in FIGURES]
        + [(f"dependent_{d.id}", d, "undulate.pipeline.products:run_dependent_sweep") for d in DEPENDENT_SWEEPS]
    )
    assert len(generated) == len(ANALYSES) + len(FIGURES) + len(DEPENDENT_SWEEPS) > 60
    for name, entry, target in generated:
        params = rule_params[name]
        assert params.get("code") == (code_hash(*target) if isinstance(target, tuple) else code_hash(target)), name
        assert params.get("entry") == entry_hash(entry), name


def test_the_rules_beyond_the_registry_carry_a_fingerprint(rule_params):
    from undulate.pipeline.provenance import code_hash

    assert rule_params["headline"]["code"] == code_hash(
        "undulate.pipeline.products:write_headline", "undulate.analysis.headline"
    )
    assert rule_params["report"]["code"] == code_hash("undulate.figures.report:build_report")
    assert rule_params["uncertainty_table"]["code"] == code_hash("undulate.analysis.uncertainty.table:render_table")
    from undulate.pipeline.kinematics import KINEMATICS_LAYOUT, KINEMATICS_TARGET

    assert rule_params["kinematics_sweep"]["code"] == code_hash(KINEMATICS_TARGET, KINEMATICS_LAYOUT)
    assert "options" in rule_params["kinematics_sweep"]


def test_the_entry_hash_follows_every_field_that_changes_an_output():
    from undulate.pipeline.catalogue import ANALYSES, DEPENDENT_SWEEPS, FIGURES, entry_hash, sweep

    dep = DEPENDENT_SWEEPS[0]
    edits = [
        {"fixed": {**dep.fixed, "lam0": 0.5}},
        {"preset": "c_elegans"},
        {"fields": ["kappa"]},
        {"source": "regimes"},
    ]
    hashes = {entry_hash(dataclasses.replace(dep, **edit)) for edit in edits}
    assert entry_hash(dep) not in hashes and len(hashes) == len(edits)
    product = ANALYSES[0]
    assert entry_hash(dataclasses.replace(product, inputs={**product.inputs, "extra": sweep("S2")})) != entry_hash(
        product
    )
    fig = FIGURES[0]
    assert entry_hash(dataclasses.replace(fig, draw=fig.draw + "_other")) != entry_hash(fig)
    # a figure and an analysis that happen to share every field still differ
    assert len({entry_hash(e) for e in (*ANALYSES, *FIGURES, *DEPENDENT_SWEEPS)}) == len(ANALYSES) + len(FIGURES) + len(
        DEPENDENT_SWEEPS
    )


def test_the_entry_hash_ignores_what_changes_no_output():
    from undulate.pipeline.catalogue import ANALYSES, FIGURES, entry_hash

    fig, product = FIGURES[0], ANALYSES[0]
    assert entry_hash(dataclasses.replace(fig, caption=fig.caption + " Edited.")) == entry_hash(fig)
    assert entry_hash(dataclasses.replace(product, resources={"runtime": 999})) == entry_hash(product)
