"""Point identity (undulate.pipeline.identity): what makes two points the same point."""

import hashlib
import json
import math

import numpy as np
import pytest

from undulate.model.parameters import NUMERICS_VERSION, make_parameters
from undulate.pipeline import identity
from undulate.pipeline.identity import (
    FLOAT_DIGITS,
    ID_LENGTH,
    canonical,
    canonical_json,
    config_hash,
    point_id,
    round_float,
)


def test_round_float_keeps_twelve_significant_digits():
    assert FLOAT_DIGITS == 12
    assert round_float(0.1 + 0.2) == 0.3 != 0.1 + 0.2
    assert round_float(1.0 + 4e-13) == 1.0  # the 13th digit goes
    assert round_float(1.0 + 2e-11) == 1.00000000002  # the 11th stays
    assert round_float(123456.7890123456) == 123456.789012
    assert round_float(-2.5e-7 * (1 + 3e-14)) == -2.5e-7


def test_round_float_makes_negative_zero_positive_and_leaves_other_types():
    assert math.copysign(1.0, round_float(-0.0)) == 1.0
    assert math.copysign(1.0, round_float(-1e-300)) == -1.0  # tiny is not zero
    for value in (3, True, None, "0.30000000000000004", [0.1 + 0.2]):
        assert round_float(value) is value or round_float(value) == value
    assert type(round_float(3)) is int and type(round_float(True)) is bool


def test_canonical_plain_values_and_containers():
    assert canonical(True) is True and canonical(False) is False  # not 1 / 0
    assert canonical(None) is None and canonical("x") == "x" and canonical(7) == 7
    assert canonical(0.1 + 0.2) == 0.3
    assert canonical({1: (0.1 + 0.2, [2, {"k": -0.0}])}) == {"1": [0.3, [2, {"k": 0.0}]]}
    assert canonical(np.float64(0.1) + np.float64(0.2)) == 0.3 and type(canonical(np.int64(4))) is int
    assert canonical(np.bool_(True)) is True


def test_subclasses_of_plain_types_and_numpy_scalars_name_the_same_point_as_the_plain_value():
    """A value's class is not part of its identity: an int enum, a str subclass, a read-only or
    ordered mapping and a float32 read from a file hash as the plain values they stand for."""
    import enum
    from collections import OrderedDict
    from types import MappingProxyType

    class Code(enum.IntEnum):
        TWO = 2

    class Name(str):
        pass

    assert canonical_json({"k": Code.TWO, "s": Name("x")}) == canonical_json({"k": 2, "s": "x"}) == '{"k":2,"s":"x"}'
    assert canonical(MappingProxyType({"a": 0.1 + 0.2, 1: [-0.0]})) == {"a": 0.3, "1": [0.0]}
    assert canonical_json(OrderedDict(b=1, a=0.1 + 0.2)) == '{"a":0.3,"b":1}'
    # a float32 is not a float subclass: it is rounded as the float it widens to, and NaN is spelt
    assert canonical(np.float32(0.1)) == 0.10000000149 == round_float(float(np.float32(0.1)))
    assert canonical(np.float32("nan")) == "nan" and canonical(np.float32("-inf")) == "-inf"


def test_canonical_spells_non_finite_floats_and_refuses_unknown_types():
    assert [canonical(v) for v in (math.inf, -math.inf, math.nan)] == ["inf", "-inf", "nan"]
    with pytest.raises(TypeError, match="set"):
        canonical({1, 2})
    with pytest.raises(TypeError, match="object"):
        canonical(object())


def test_canonical_json_is_sorted_compact_and_rounded():
    assert canonical_json({"b": 1, "a": [0.1 + 0.2, None, True]}) == '{"a":[0.3,null,true],"b":1}'
    assert canonical_json({"z": {"y": 1, "x": 2}}) == '{"z":{"x":2,"y":1}}'
    assert canonical_json({"a": 1, "b": 2}) == canonical_json({"b": 2, "a": 1})


def test_point_id_is_the_documented_hash_of_parameters_and_numerics_version():
    p = make_parameters("showcase")
    pid = point_id(p)
    assert len(pid) == ID_LENGTH == 16 and int(pid, 16) >= 0
    payload = json.dumps(
        canonical({"numerics_version": NUMERICS_VERSION, "params": p.to_dict()}), sort_keys=True, separators=(",", ":")
    )
    assert pid == hashlib.sha256(payload.encode()).hexdigest()[:16]
    assert point_id(p, NUMERICS_VERSION) == pid and point_id(p, NUMERICS_VERSION + "-next") != pid


def test_point_ids_stay_those_of_the_release_that_cached_them():
    """A cached point is found again only under the same id: these are the ids the code of commit
    30c1344 gave (NUMERICS_VERSION 1).  Changing how parameters resolve, round or serialise must
    either keep them or bump NUMERICS_VERSION (which this test then shows)."""
    if NUMERICS_VERSION != "1":
        pytest.skip("a numerics bump invalidates every cached point by design")
    assert point_id(make_parameters("showcase")) == "5713235410159670"
    assert point_id(make_parameters(a=10.0**3.5, b=0.01, lam0=1.2, c0=1.1)) == "6e561117b905cc8b"


def test_point_id_names_the_resolved_parameters_only():
    same = [make_parameters(a=0.3, b=0.01), make_parameters(a=0.1 + 0.2, b=0.01), make_parameters(b=0.01, a=0.3)]
    assert len({point_id(p) for p in same}) == 1
    changed = [
        make_parameters(a=0.3, b=0.01, **{key: value})
        for key, value in (("N", 65), ("dt", 0.005), ("k", 3), ("c0", 1.1), ("iterate", False), ("T", 6.0))
    ]
    ids = {point_id(p) for p in changed}
    assert len(ids) == len(changed) and point_id(same[0]) not in ids


def test_config_hash_is_order_free_and_value_sensitive():
    base = {"sweeps": {"s": {"fixed": {"a": 1.0}}}, "chunk_size": 4}
    assert config_hash(base) == config_hash({"chunk_size": 4, "sweeps": {"s": {"fixed": {"a": 1.0}}}})
    assert config_hash(base) == hashlib.sha256(canonical_json(base).encode()).hexdigest()[:ID_LENGTH]
    assert config_hash(base) != config_hash({**base, "chunk_size": 8})
    assert config_hash({"x": 0.1 + 0.2}) == config_hash({"x": 0.3})
    assert set(identity.__all__) >= {"point_id", "config_hash", "canonical_json"}
