"""Options of an analysis merged over its defaults: the one place an unknown option is refused."""

from __future__ import annotations

from typing import Any, Mapping


def with_defaults(defaults: Mapping[str, Any], options: Mapping[str, Any] | None, what: str) -> dict[str, Any]:
    """``{**defaults, **options}``; a ValueError naming ``what``, the unknown keys and the known ones otherwise.

    The configuration check refuses unknown options before any job runs (pipeline.options); this keeps a
    direct caller of an analysis (a test, a notebook) to the same rule.
    """
    options = dict(options or {})
    unknown = set(options) - set(defaults)
    if unknown:
        raise ValueError(f"{what}: unknown option(s) {sorted(unknown)}; known: {sorted(defaults)}")
    return {**defaults, **options}
