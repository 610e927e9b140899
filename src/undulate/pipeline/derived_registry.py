"""Derived rules of the sweep language: per-point functions, registered by name, that map a point
(its coordinates over the parameters set so far) to parameter overrides.

A config's ``derived: [{rule: name, args: {..}}]`` names a rule of this registry, never an import
path (a config is data: no string of it is ever imported); ``args`` must be parameters of the
function.  Values a rule sets are rounded to the 12 digits of the point identity, except for a
rule registered with ``exact=True``.
"""

from __future__ import annotations

import inspect
from typing import Any, Callable, Mapping

from .axes import SweepError
from .options import YAML11_EXPONENT, exponent_message

__all__ = [
    "DerivedRule",
    "register_derived",
    "derived_rules",
    "is_exact",
    "table_lookup",
    "table_lookup_exact",
    "parse_derived",
]

DerivedRule = Callable[..., Mapping[str, Any]]
_DERIVED: dict[str, DerivedRule] = {}
#: rules whose values are set as returned, not rounded to the identity's digits
_EXACT: set[str] = set()


def register_derived(name: str, *, exact: bool = False) -> Callable[[DerivedRule], DerivedRule]:
    """Register ``fn(point, **args) -> {param: value}`` as derived rule ``name``.

    ``point`` maps the point's coordinates and the parameters set so far (fixed,
    axes, earlier rules; coordinates win on a name clash) to values.  The rule
    returns parameter overrides, rounded to the 12 digits of the point identity
    unless ``exact``.  Other modules (e.g. ``undulate.analysis``) may register
    further rules at import time; a config can only name registered rules.
    """

    def decorator(fn: DerivedRule) -> DerivedRule:
        _DERIVED[name] = fn
        (_EXACT.add if exact else _EXACT.discard)(name)
        return fn

    return decorator


@register_derived("table_lookup")
def table_lookup(point: Mapping[str, Any], key: str, table: Mapping[str, Mapping[str, Any]]) -> Mapping[str, Any]:
    """Parameters listed per value of coordinate ``key`` (the points of a dependent sweep)."""
    value = str(point.get(key))
    if value not in table:
        raise ValueError(f"table_lookup: no entry for {key} = {value!r}; entries: {sorted(table)}")
    return dict(table[value])


@register_derived("table_lookup_exact", exact=True)
def table_lookup_exact(point: Mapping[str, Any], key: str, table: Mapping[str, Mapping[str, Any]]) -> Mapping[str, Any]:
    """:func:`table_lookup` whose values are simulated as given (a dependent sweep with ``exact``)."""
    return table_lookup(point, key, table)


def derived_rules() -> dict[str, DerivedRule]:
    return dict(_DERIVED)


def _lookup_rule(name: Any, key: str) -> DerivedRule:
    # a name of the registry only: a config string is never imported
    if isinstance(name, str) and name in _DERIVED:
        return _DERIVED[name]
    hint = " (a config names registered rules, it cannot import code)" if isinstance(name, str) and ":" in name else ""
    raise SweepError(key, f"unknown derived rule {name!r}{hint}; registered: {', '.join(sorted(_DERIVED))}")


def _check_rule_args(rule: DerivedRule, args: Mapping[str, Any], key: str, name: str) -> None:
    """``args`` are keyword parameters of the rule (after ``point``) and none it needs is missing."""
    params = list(inspect.signature(rule).parameters.values())[1:]
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return
    known = [p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    for arg in args:
        if arg not in known:
            raise SweepError(
                f"{key}.args.{arg}",
                f"derived rule {name!r} takes no argument {arg!r}; it takes {', '.join(known) or 'none'}",
            )
    missing = [p.name for p in params if p.default is p.empty and p.name in known and p.name not in args]
    if missing:
        raise SweepError(f"{key}.args", f"derived rule {name!r} needs {', '.join(missing)}")
    for arg, value in args.items():
        if isinstance(value, str) and YAML11_EXPONENT.match(value.strip()):
            raise SweepError(f"{key}.args.{arg}", exponent_message(value))


def is_exact(name: str) -> bool:
    """Whether rule ``name`` sets its values as returned (not rounded to the identity's digits)."""
    return name in _EXACT


def parse_derived(spec: Any, key: str) -> list[tuple[DerivedRule, dict[str, Any], str]]:
    """A ``derived`` list as (rule, args, name) triples, each rule from the registry and its args checked."""
    if spec is None:
        return []
    if not isinstance(spec, list):
        raise SweepError(key, f"expected a list of {{rule, args}}, got {spec!r}")
    out = []
    for i, item in enumerate(spec):
        ikey = f"{key}[{i}]"
        if not isinstance(item, Mapping) or "rule" not in item:
            raise SweepError(ikey, "each derived entry needs a 'rule'")
        extra = set(item) - {"rule", "args"}
        if extra:
            raise SweepError(f"{ikey}.{sorted(extra)[0]}", "unknown key; allowed: rule, args")
        args = item.get("args") or {}
        if not isinstance(args, Mapping):
            raise SweepError(f"{ikey}.args", f"expected a mapping, got {args!r}")
        rule = _lookup_rule(item["rule"], f"{ikey}.rule")
        _check_rule_args(rule, args, ikey, item["rule"])
        out.append((rule, dict(args), item["rule"]))
    return out
