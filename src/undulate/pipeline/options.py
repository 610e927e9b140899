"""Typed option declarations: what an analysis, a figure or the per-point kinematics accepts.

The registry (:mod:`undulate.pipeline.catalogue`) declares, beside each entry, the options its
function reads, as ``{name: Option}``; :func:`check_options` then refuses, at config load and
before any job, an unknown option (naming the key and the allowed names) and a value of the
wrong type or range.  The defaults stay with the function that uses them; a test
(``tests/pipeline/test_config_options.py``) reads each function and checks that the names it
reads are exactly the declared ones and that its defaults satisfy the declaration.

Plain standard library (the workflow imports it while it parses).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Mapping

__all__ = [
    "Option",
    "ConfigError",
    "real",
    "integer",
    "flag",
    "text",
    "choice",
    "reals",
    "integers",
    "mapping",
    "texts",
    "one_of",
    "nothing",
    "check_option",
    "check_options",
    "exponent_fix",
    "YAML11_EXPONENT",
]


class ConfigError(ValueError):
    """A config value is refused; ``key`` is its config path (``analysis.regimes.upper``)."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(f"config key '{key}': {message}")


#: strings that look like a number with an exponent but that YAML 1.1 (PyYAML, hence Snakemake)
#: reads as text: its float needs a decimal point and a signed exponent (``1.0e+5``)
YAML11_EXPONENT = re.compile(r"^[-+]?(\d[\d_]*\.?[\d_]*|\.\d[\d_]*)[eE][-+]?\d+$")


def exponent_fix(value: str) -> str:
    """The spelling of ``value`` that YAML 1.1 reads as a float: ``1e5`` → ``1.0e+5``."""
    mantissa, _, exponent = value.replace("E", "e").partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    elif mantissa.endswith("."):
        mantissa += "0"
    elif mantissa.lstrip("+-").startswith("."):
        mantissa = mantissa.replace(".", "0.", 1)
    if exponent[:1] not in "+-":
        exponent = "+" + exponent
    return f"{mantissa}e{exponent}"


def exponent_message(value: str) -> str:
    return (
        f"{value!r} is a string, not a number: YAML 1.1 (PyYAML, which Snakemake uses) reads a number "
        f"with an exponent only with a decimal point and a signed exponent; write {exponent_fix(value)}"
    )


@dataclass(frozen=True)
class Option:
    """One declared option: its kind and constraints (see the constructors below)."""

    kind: str  # real | integer | flag | text | choice | reals | integers | texts | mapping | one_of | nothing
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    choices: tuple[Any, ...] = ()
    length: int | None = None  # exact length of a list
    min_length: int = 0
    fields: tuple[tuple[str, "Option"], ...] = ()  # of a mapping (None: free keys of `item`)
    item: "Option | None" = None
    alternatives: tuple["Option", ...] = ()
    nullable: bool = False

    def describe(self) -> str:
        if self.kind == "choice":
            return " | ".join(repr(c) for c in self.choices)
        if self.kind == "one_of":
            return " or ".join(a.describe() for a in self.alternatives)
        bounds = ""
        if self.low is not None or self.high is not None:
            lo = "" if self.low is None else f"{'>' if self.open_low else '>='} {self.low:g}"
            hi = "" if self.high is None else f"<= {self.high:g}"
            bounds = " " + ", ".join(b for b in (lo, hi) if b)
        names = {
            "real": "a number",
            "integer": "an integer",
            "flag": "true or false",
            "text": "a string",
            "reals": "a list of numbers",
            "integers": "a list of integers",
            "mapping": "a mapping",
            "texts": "a list of strings",
            "nothing": "nothing (null)",
        }
        out = names[self.kind] + bounds
        if self.length is not None:
            out += f" of length {self.length}"
        return out + (" or null" if self.nullable and self.kind != "nothing" else "")


def real(
    low: float | None = None, high: float | None = None, *, open_low: bool = False, nullable: bool = False
) -> Option:
    return Option("real", low, high, open_low, nullable=nullable)


def integer(low: float | None = None, high: float | None = None, nullable: bool = False) -> Option:
    return Option("integer", low, high, nullable=nullable)


def flag() -> Option:
    return Option("flag")


def text() -> Option:
    return Option("text")


def choice(*choices: Any) -> Option:
    return Option("choice", choices=tuple(choices))


def reals(
    length: int | None = None,
    low: float | None = None,
    high: float | None = None,
    *,
    min_length: int = 1,
    open_low: bool = False,
    nullable: bool = False,
) -> Option:
    return Option("reals", low, high, open_low, length=length, min_length=min_length, nullable=nullable)


def integers(length: int | None = None, low: float | None = None, *, min_length: int = 1) -> Option:
    return Option("integers", low, length=length, min_length=min_length)


def mapping(fields: Mapping[str, Option] | None = None, item: Option | None = None, nullable: bool = False) -> Option:
    """A mapping with the declared ``fields`` (each optional), or free keys whose values are ``item``."""
    return Option("mapping", fields=tuple((fields or {}).items()), item=item, nullable=nullable)


def texts(*choices: str) -> Option:
    """A list of strings (each one of ``choices`` if given)."""
    return Option("texts", choices=tuple(choices), min_length=1)


def one_of(*alternatives: Option) -> Option:
    return Option("one_of", alternatives=tuple(alternatives))


def nothing() -> Option:
    return Option("nothing")


def _is_real(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float))


def _fail(value: Any, key: str, expected: str) -> None:
    if isinstance(value, str) and YAML11_EXPONENT.match(value.strip()):
        raise ConfigError(key, exponent_message(value))
    raise ConfigError(key, f"expected {expected}, got {value!r}")


def _check_number(spec: Option, value: Any, key: str) -> None:
    if not math.isfinite(value):
        raise ConfigError(key, f"must be finite, got {value!r}")
    if spec.low is not None and (value <= spec.low if spec.open_low else value < spec.low):
        raise ConfigError(key, f"must be {'>' if spec.open_low else '>='} {spec.low:g}, got {value!r}")
    if spec.high is not None and value > spec.high:
        raise ConfigError(key, f"must be <= {spec.high:g}, got {value!r}")


def check_option(spec: Option, value: Any, key: str) -> None:
    """Raise :class:`ConfigError` naming ``key`` unless ``value`` satisfies ``spec``."""
    if value is None and (spec.nullable or spec.kind == "nothing"):
        return
    kind = spec.kind
    if kind == "real":
        if not _is_real(value):
            _fail(value, key, spec.describe())
        _check_number(spec, value, key)
    elif kind == "integer":
        if isinstance(value, bool) or not isinstance(value, int):
            _fail(value, key, spec.describe())
        _check_number(spec, value, key)
    elif kind == "flag":
        if not isinstance(value, bool):
            hint = " (write true or false without quotes)" if isinstance(value, str) else ""
            raise ConfigError(key, f"expected true or false, got {value!r}{hint}")
    elif kind == "text":
        if not isinstance(value, str):
            _fail(value, key, "a string")
    elif kind == "choice":
        if isinstance(value, bool) or value not in spec.choices:
            raise ConfigError(key, f"expected one of {', '.join(repr(c) for c in spec.choices)}, got {value!r}")
    elif kind in ("reals", "integers"):
        if not isinstance(value, (list, tuple)):
            _fail(value, key, spec.describe())
        if spec.length is not None and len(value) != spec.length:
            raise ConfigError(key, f"expected {spec.length} values, got {len(value)}: {value!r}")
        if len(value) < spec.min_length:
            raise ConfigError(key, f"expected at least {spec.min_length} value(s), got {value!r}")
        element = Option("real" if kind == "reals" else "integer", spec.low, spec.high, spec.open_low)
        for i, item in enumerate(value):
            check_option(element, item, f"{key}[{i}]")
    elif kind == "texts":
        if not isinstance(value, (list, tuple)) or not value:
            _fail(value, key, "a non-empty list of strings")
        for i, item in enumerate(value):
            check_option(choice(*spec.choices) if spec.choices else text(), item, f"{key}[{i}]")
    elif kind == "mapping":
        if not isinstance(value, Mapping):
            _fail(value, key, "a mapping")
        if spec.fields:
            check_options(dict(spec.fields), value, key)
        elif spec.item is not None:
            for name, item in value.items():
                check_option(spec.item, item, f"{key}.{name}")
    elif kind == "one_of":
        for alternative in spec.alternatives:
            try:
                check_option(alternative, value, key)
                return
            except ConfigError:
                continue
        _fail(value, key, spec.describe())
    elif kind == "nothing":
        raise ConfigError(key, f"expected null, got {value!r}")
    else:  # a declaration error, not a config error
        raise TypeError(f"unknown option kind {kind!r}")


def check_options(declared: Mapping[str, Option], given: Any, key: str) -> None:
    """Every option in ``given`` is declared and valid; errors name ``key.option``."""
    if given is None:
        return
    if not isinstance(given, Mapping):
        raise ConfigError(key, f"expected a mapping of options, got {given!r}")
    for name, value in given.items():
        if name not in declared:
            allowed = ", ".join(sorted(declared)) or "none (this entry takes no options)"
            raise ConfigError(f"{key}.{name}", f"unknown option; allowed: {allowed}")
        check_option(declared[name], value, f"{key}.{name}")
