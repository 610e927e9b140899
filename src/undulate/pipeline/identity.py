"""Point identity: a stable hash of the fully resolved parameters and the numerics version.

A point's id is the first :data:`ID_LENGTH` hex digits of the sha256 of the canonical JSON of
``{"numerics_version": NUMERICS_VERSION, "params": Parameters.to_dict()}`` (floats rounded to
:data:`FLOAT_DIGITS` significant digits, keys sorted).  It depends only on the resolved
parameters, not on the sweep, axis or order that produced them, so refining a grid reuses every
old point, two sweeps that share a point simulate it once, and a numerics bump invalidates all.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from typing import Any, Mapping

from ..model.parameters import NUMERICS_VERSION, Parameters

__all__ = [
    "ID_LENGTH",
    "FLOAT_DIGITS",
    "canonical",
    "canonical_json",
    "point_id",
    "point_id_of",
    "config_hash",
    "round_float",
]

#: hex digits of a point id (64 bits: a collision among 10^5 points has probability ~1e-10)
ID_LENGTH = 16
#: significant digits kept when hashing floats, so 0.1 + 0.2 and 0.3 name the same point
FLOAT_DIGITS = 12


def round_float(value: Any) -> Any:
    """``value`` rounded to :data:`FLOAT_DIGITS` significant digits if it is a float (−0.0 → 0.0)."""
    if isinstance(value, float):
        return _rounded(float(value))
    return value


@functools.lru_cache(maxsize=1 << 16)
def _rounded(value: float) -> float:
    # cached: a sweep rounds the same fixed parameters at every one of its points
    rounded = float(f"{value:.{FLOAT_DIGITS}g}")
    return 0.0 if rounded == 0 else rounded


def canonical(value: Any) -> Any:
    """``value`` with floats rounded (:func:`round_float`), non-finite floats as their repr,
    mappings with string keys and tuples as lists; anything else is refused."""
    kind = type(value)  # the exact built-in types first: a sweep canonicalises ~30 values per point
    if kind is float:
        return round_float(value) if math.isfinite(value) else repr(value)
    if kind is str or kind is int or kind is bool or value is None:
        return value
    if kind is dict:
        return {str(k): canonical(v) for k, v in value.items()}
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        return repr(value) if not math.isfinite(value) else round_float(value)
    if isinstance(value, Mapping):
        return {str(k): canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [canonical(v) for v in value]
    if hasattr(value, "item"):  # numpy scalar
        return canonical(value.item())
    raise TypeError(f"cannot canonicalise {type(value).__name__}")


def canonical_json(value: Any) -> str:
    """Key-sorted, whitespace-free JSON with floats rounded to :data:`FLOAT_DIGITS` digits."""
    return json.dumps(canonical(value), sort_keys=True, separators=(",", ":"))


def point_id(params: Parameters, numerics_version: str | None = None) -> str:
    """Stable identity of a fully resolved parameter set (and the numerics version)."""
    return point_id_of(params.to_dict(), numerics_version)


def point_id_of(resolved: Mapping[str, Any], numerics_version: str | None = None) -> str:
    """:func:`point_id` of ``Parameters.to_dict()`` output (e.g. as a store record keeps it)."""
    version = NUMERICS_VERSION if numerics_version is None else numerics_version
    payload = canonical_json({"numerics_version": version, "params": dict(resolved)})
    return hashlib.sha256(payload.encode()).hexdigest()[:ID_LENGTH]


def config_hash(value: Any) -> str:
    return hashlib.sha256(canonical_json(value).encode()).hexdigest()[:ID_LENGTH]
