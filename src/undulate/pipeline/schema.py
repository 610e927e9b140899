"""The config schema (``workflow/schemas/config.schema.yaml``), the one place every default is written,
and the strict YAML reader used for configfiles and the schema alike (a key repeated in one
mapping is refused with its file, line and key path).

Standard library and PyYAML only: the sweep language reads its defaults from here while the
workflow parses.
"""

from __future__ import annotations

import copy
import functools
import os
from pathlib import Path
from typing import Any, Mapping

from .options import ConfigError

__all__ = ["SCHEMA_PATH", "schema", "schema_default", "load_yaml"]

#: the schema of the configuration: types, ranges and every default (workflow/schemas/)
SCHEMA_PATH = Path(__file__).resolve().parents[3] / "workflow" / "schemas" / "config.schema.yaml"


@functools.lru_cache(maxsize=1)
def schema() -> dict[str, Any]:
    """The parsed config schema (read once)."""
    if not SCHEMA_PATH.exists():
        raise FileNotFoundError(f"the config schema {SCHEMA_PATH} is missing (the package runs from its repository)")
    return load_yaml(SCHEMA_PATH)


def _resolve(node: Mapping[str, Any]) -> Mapping[str, Any]:
    ref = node.get("$ref", "")
    if ref.startswith("#/$defs/"):
        return schema()["$defs"][ref[len("#/$defs/") :]]
    return node


def schema_default(path: str) -> Any:
    """The schema's default of a dotted key: ``sim_batch``, ``resources.figure_mem_mb``,
    ``sweep.resources.mem_mb`` (``sweep.`` = any entry of ``sweeps``)."""
    parts = path.split(".")
    node: Mapping[str, Any] = schema()
    if parts[0] == "sweep":
        node, parts = schema()["$defs"]["sweep"], parts[1:]
    for part in parts:
        node = _resolve(node).get("properties", {}).get(part)
        if node is None:
            raise KeyError(f"the config schema declares no key {path!r}")
    if "default" not in node:
        raise KeyError(f"the config schema gives no default for {path!r}")
    return copy.deepcopy(node["default"])


def _object_defaults(node: Mapping[str, Any]) -> dict[str, Any]:
    return {
        name: copy.deepcopy(prop["default"])
        for name, prop in _resolve(node).get("properties", {}).items()
        if "default" in prop
    }


def _yaml():
    import yaml

    return yaml


def _repeated_keys(node: Any, path: str, where: str) -> None:
    yaml = _yaml()
    if isinstance(node, yaml.MappingNode):
        seen: dict[Any, int] = {}
        for key_node, value_node in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) else str(key_node)
            line = key_node.start_mark.line + 1
            child = f"{path}.{key}" if path else str(key)
            if key in seen:
                raise ConfigError(
                    child,
                    f"{where}:{line}: key {key!r} given twice in one mapping (first at line "
                    f"{seen[key]}); YAML keeps only the last, so the first block would be "
                    "dropped silently: merge or rename them",
                )
            seen[key] = line
            _repeated_keys(value_node, child, where)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _repeated_keys(item, f"{path}[{i}]", where)


def load_yaml(path: str | os.PathLike) -> Any:
    """A YAML (or JSON) file, refused with file, line and key path if a mapping repeats a key."""
    yaml = _yaml()
    text = Path(path).read_text(encoding="utf-8")
    # libyaml's parser when PyYAML has it (8x faster on the configs and the schema, paid by every Snakemake
    # invocation); the same nodes, marks and YAML 1.1 resolution (PyYAML's resolver): 1.0e5 stays a string
    loader = (getattr(yaml, "CSafeLoader", None) or yaml.SafeLoader)(text)
    try:
        node = loader.get_single_node()  # parsed once: checked for repeats, then constructed
        if node is None:
            return None
        _repeated_keys(node, "", str(path))
        return loader.construct_document(node)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(path)
        raise ConfigError(where, f"not valid YAML: {getattr(exc, 'problem', None) or exc}") from None
    finally:
        loader.dispose()
