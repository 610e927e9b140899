"""Defaults in one place: every default of the configuration is written in the schema
(workflow/schemas/config.schema.yaml) and filled in by validation; the code reads it from there
(no literal default for a schema key anywhere in src/ or workflow/), and config/config.yaml
states only values that differ from it (the pattern of the schema-parameters sync test)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import jsonschema
import pytest

from undulate.pipeline import axes, sweeps
from undulate.pipeline.config import fill_defaults, load_yaml, prepare_config, sweep_resources
from undulate.pipeline.schema import schema, schema_default

ROOT = Path(__file__).resolve().parents[2]


def _defaults(node: dict) -> dict:
    return {name: prop["default"] for name, prop in node.get("properties", {}).items() if "default" in prop}


TOP = _defaults(schema())
RESOURCES = _defaults(schema()["properties"]["resources"])
SWEEP_RESOURCES = _defaults(schema()["$defs"]["sweep"]["properties"]["resources"])
DEFAULTED_KEYS = set(TOP) | set(RESOURCES) | set(SWEEP_RESOURCES)


def test_the_schema_declares_the_defaults_the_pipeline_needs():
    assert {"results_dir", "chunk_size", "sim_batch", "max_points", "retry_failed", "simulator"} <= set(TOP)
    assert set(RESOURCES) == set(schema()["properties"]["resources"]["properties"])
    assert set(SWEEP_RESOURCES) == {"minutes_per_point", "mem_mb"}


@pytest.mark.parametrize(
    "node",
    [
        schema()["properties"],
        schema()["properties"]["resources"]["properties"],
        schema()["$defs"]["sweep"]["properties"]["resources"]["properties"],
    ],
)
def test_every_default_satisfies_its_own_declaration(node):
    for _name, prop in node.items():
        if "default" in prop:
            jsonschema.validate(prop["default"], {k: v for k, v in prop.items() if k != "default"})


def test_the_code_constants_are_the_schema_defaults():
    assert sweeps.DEFAULT_CHUNK_SIZE == schema_default("chunk_size")
    assert axes.DEFAULT_MAX_POINTS == schema_default("max_points")
    config = fill_defaults({"sweeps": {"s": {}}})
    assert {k: config[k] for k in TOP} == TOP and config["resources"] == RESOURCES
    assert sweep_resources(config, "s") == SWEEP_RESOURCES
    assert sweep_resources({"sweeps": {"s": {"resources": {"mem_mb": 5}}}}, "s")["mem_mb"] == 5


def test_no_literal_default_for_a_schema_key_in_the_code():
    """`config.get("sim_batch", 64)` would be a second place for a default; constants read from
    the schema (DEFAULT_CHUNK_SIZE) and values already filled in are fine."""
    pattern = re.compile(r"""\.get\(\s*["'](\w+)["']\s*,\s*([^()]+?)\)""")
    offenders = []
    files = [*ROOT.glob("src/**/*.py"), *ROOT.glob("workflow/**/*.smk"), ROOT / "Snakefile"]
    for path in files:
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            for key, default in pattern.findall(line):
                if key not in DEFAULTED_KEYS:
                    continue
                try:
                    ast.literal_eval(default.strip())
                except (ValueError, SyntaxError):
                    continue  # a name: the schema's value, read once
                offenders.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


def test_the_guard_finds_a_literal_default(tmp_path):
    pattern = re.compile(r"""\.get\(\s*["'](\w+)["']\s*,\s*([^()]+?)\)""")
    assert pattern.findall('batch = int(config.get("sim_batch", 64))') == [("sim_batch", "64")]


def _restated(config: dict) -> dict[str, object]:
    """{key path: value} of the keys ``config`` sets to the schema's default."""
    out = {k: v for k, v in TOP.items() if config.get(k, object()) == v}
    out |= {f"resources.{k}": v for k, v in RESOURCES.items() if (config.get("resources") or {}).get(k, object()) == v}
    for sweep, spec in (config.get("sweeps") or {}).items():
        out |= {
            f"sweeps.{sweep}.resources.{k}": v
            for k, v in SWEEP_RESOURCES.items()
            if ((spec or {}).get("resources") or {}).get(k, object()) == v
        }
    return out


def _value(config: dict, path: str) -> object:
    node = config
    for part in path.split("."):
        node = (node or {}).get(part) if isinstance(node, dict) else None
    return node


def test_config_yaml_does_not_restate_a_default():
    restated = _restated(load_yaml(ROOT / "config" / "config.yaml"))
    assert not restated, f"config.yaml restates the schema's defaults {sorted(restated)}: state only what differs"


def test_smoke_yaml_restates_a_default_only_to_undo_config_yaml():
    """smoke.yaml is merged over config.yaml: setting a default there is right only where config.yaml
    sets something else (e.g. the showcase's mem_mb)."""
    base = load_yaml(ROOT / "config" / "config.yaml")
    redundant = [
        path
        for path, value in _restated(load_yaml(ROOT / "config" / "smoke.yaml")).items()
        if _value(base, path) in (None, value)
    ]
    assert not redundant, f"smoke.yaml restates the schema's defaults {redundant}"


def test_validation_fills_what_the_code_reads():
    config = prepare_config({"sweeps": {"s": {"axes": [{"name": "a", "values": [1.0]}]}}})
    assert config["sim_batch"] == schema_default("sim_batch") and config["retry_failed"] is False
    assert config["resources"]["figure_mem_mb"] == schema_default("resources.figure_mem_mb")
