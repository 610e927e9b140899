"""The options declared beside each registry entry (``ANALYSIS_OPTIONS``, ``FIGURE_OPTIONS`` in
``pipeline/catalogue/chapterN.py``, ``KINEMATICS_OPTIONS``) are exactly the options the code reads,
and the code's defaults satisfy them; so the load-time check refuses precisely the options nobody
reads (the pattern of the schema-parameters sync test).

The names a function reads are found in its source: ``options.get("x", default)``,
``options["x"]``, ``"x" in options``, ``helper(options, "x", ...)``, the keys of the defaults dict
of ``with_defaults(DEFAULTS, options, ...)``, and recursively in the module's functions it hands
``options`` (or a dict built from it) to."""

from __future__ import annotations

import ast
import importlib
import inspect
import textwrap

import pytest

from undulate.pipeline import catalogue
from undulate.pipeline.options import ConfigError, check_option, check_options

ENTRIES = [("analysis", a.id, a.compute) for a in catalogue.ANALYSES] + [
    ("figure", f.id, f.draw) for f in catalogue.FIGURES
]


def _literal(node: ast.AST, module) -> tuple[bool, object]:
    """(known, value) of a default expression: a literal or a module-level name."""
    try:
        return True, ast.literal_eval(node)
    except ValueError:
        pass
    text = ast.unparse(node)
    try:
        return True, eval(text, vars(module))  # a name or attribute of the module (constants only)
    except Exception:
        return False, None


def read_options(module, fn_name: str, seen: set | None = None) -> dict[str, list]:
    """{option: [defaults found]} read by ``module.fn_name`` (and the helpers it passes options to)."""
    seen = seen if seen is not None else set()
    seen.add(fn_name)
    tree = ast.parse(textwrap.dedent(inspect.getsource(getattr(module, fn_name))))
    out: dict[str, list] = {}

    def add(name, default=None):
        out.setdefault(name, [])
        if default is not None:
            known, value = _literal(default, module)
            if known:
                out[name].append(value)

    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            func = node.func
            if (
                isinstance(func, ast.Attribute)
                and func.attr == "get"
                and isinstance(func.value, ast.Name)
                and func.value.id == "options"
                and node.args
                and isinstance(node.args[0], ast.Constant)
            ):
                add(node.args[0].value, node.args[1] if len(node.args) > 1 else None)
            if isinstance(func, ast.Name) and func.id == "with_defaults" and node.args:
                known, defaults = _literal(node.args[0], module)
                assert known, f"{fn_name}: cannot read the defaults of with_defaults()"
                for name, value in defaults.items():
                    out.setdefault(name, []).append(value)
            uses_options = any(isinstance(a, ast.Name) and a.id == "options" for a in node.args) or any(
                isinstance(a, ast.Dict) and any(isinstance(v, ast.Name) and v.id == "options" for v in a.values)
                for a in node.args
            )
            if uses_options and isinstance(func, ast.Name):
                if (
                    len(node.args) > 1
                    and isinstance(node.args[0], ast.Name)
                    and node.args[0].id == "options"
                    and isinstance(node.args[1], ast.Constant)
                    and isinstance(node.args[1].value, str)
                ):
                    add(node.args[1].value, node.args[2] if len(node.args) > 2 else None)  # helper(options, "x", d)
                elif (
                    func.id != "with_defaults"
                    and func.id not in seen
                    and inspect.isfunction(getattr(module, func.id, None))
                ):
                    for name, values in read_options(module, func.id, seen).items():
                        out.setdefault(name, []).extend(values)
        elif (
            isinstance(node, ast.Subscript)
            and isinstance(node.value, ast.Name)
            and node.value.id == "options"
            and isinstance(node.slice, ast.Constant)
        ):
            add(node.slice.value)
        elif (
            isinstance(node, ast.Compare)
            and isinstance(node.left, ast.Constant)
            and any(isinstance(c, ast.Name) and c.id == "options" for c in node.comparators)
        ):
            add(node.left.value)
    return out


def _declared(kind: str, entry_id: str) -> dict:
    if kind == "analysis":  # an analysis with options_from reads the options declared for the other entry
        return catalogue.ANALYSIS_OPTIONS[catalogue.analysis_product(entry_id).options_id]
    return catalogue.FIGURE_OPTIONS[entry_id]


@pytest.mark.parametrize("kind, entry_id, target", ENTRIES, ids=[e[1] for e in ENTRIES])
def test_declared_options_are_exactly_the_ones_read(kind, entry_id, target):
    module_name, _, fn = target.partition(":")
    read = read_options(importlib.import_module(module_name), fn)
    declared = _declared(kind, entry_id)
    assert set(read) == set(declared), (
        f"{entry_id}: read but not declared {sorted(set(read) - set(declared))}, "
        f"declared but not read {sorted(set(declared) - set(read))}"
    )
    for name, defaults in read.items():
        for default in defaults:
            value = list(default) if isinstance(default, tuple) else default
            check_option(declared[name], value, f"{kind}.{entry_id}.{name}")  # the code's default is allowed


def test_kinematics_declaration_matches_point_kinematics():
    from undulate.analysis import waves

    assert set(catalogue.KINEMATICS_OPTIONS) == set(waves.DEFAULT_OPTIONS)
    for name, default in waves.DEFAULT_OPTIONS.items():
        check_option(
            catalogue.KINEMATICS_OPTIONS[name],
            list(default) if isinstance(default, tuple) else default,
            f"kinematics.{name}",
        )


def test_the_reader_finds_what_it_should():
    """The reader itself, on a function written for the purpose (so the sync test can fail)."""
    import types

    source = textwrap.dedent("""
        DEFAULTS = {"q": 3}
        def helper(options):
            return options.get("deep", 2.0)
        def _pick(options, key, default):
            return options.get(key, default)
        def with_defaults(defaults, options, what):
            return {**defaults, **options}
        def f(inputs, options):
            a = options.get("a", 0.5)
            b = options["b"]
            c = "c" in options
            d = _pick(options, "d", (1.0, 2.0))
            return helper(options), helper({"x": 1, **options}), with_defaults(DEFAULTS, options, "f")
    """)
    import linecache

    linecache.cache["<synthetic>"] = (len(source), None, source.splitlines(True), "<synthetic>")
    module = types.ModuleType("synthetic_options")
    exec(compile(source, "<synthetic>", "exec"), vars(module))
    found = read_options(module, "f")
    assert set(found) == {"a", "b", "c", "d", "deep", "q"}
    assert found["a"] == [0.5] and found["d"] == [(1.0, 2.0)] and found["q"] == [3]


def test_every_option_of_the_shipped_configs_is_declared():
    from undulate.pipeline.config import load_config

    for extra in ([], ["config/smoke.yaml"]):
        config = load_config(extra)
        for section, declared in (("analysis", catalogue.ANALYSIS_OPTIONS), ("figures", catalogue.FIGURE_OPTIONS)):
            for entry, options in (config.get(section) or {}).items():
                check_options(declared[entry], options, f"{section}.{entry}")


@pytest.mark.parametrize(
    "value, fix",
    [
        ("1.0e5", "1.0e+5"),
        ("1e5", "1.0e+5"),
        ("1e-3", "1.0e-3"),
        ("2.5E3", "2.5e+3"),
        ("-3e2", "-3.0e+2"),
        (".5e3", "0.5e+3"),
        ("5.e3", "5.0e+3"),
    ],
)
def test_the_exponent_fix_is_read_as_the_same_float(value, fix):
    import yaml

    from undulate.pipeline.options import YAML11_EXPONENT, exponent_fix

    assert isinstance(yaml.safe_load(value), str) and YAML11_EXPONENT.match(value)
    assert exponent_fix(value) == fix
    assert yaml.safe_load(fix) == float(value)  # what PyYAML reads from the fix is the number meant
    with pytest.raises(ConfigError, match=f"write {fix.replace('+', '[+]')}"):
        check_option(catalogue.ANALYSIS_OPTIONS["regimes"]["upper"], value, "analysis.regimes.upper")


def test_every_declaration_belongs_to_an_entry_of_its_chapter():
    """A declaration under a misspelt or removed id would silently declare nothing."""
    for chapter in catalogue.CHAPTERS:
        analyses = {a.id for a in getattr(chapter, "ANALYSES", [])}
        figures = {f.id for f in getattr(chapter, "FIGURES", [])}
        assert set(getattr(chapter, "ANALYSIS_OPTIONS", {})) <= analyses, chapter.__name__
        assert set(getattr(chapter, "FIGURE_OPTIONS", {})) <= figures, chapter.__name__
