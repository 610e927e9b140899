"""One axis of the sweep language (undulate.pipeline.axes): its values, what it sets, and its errors."""

import math

import pytest

from undulate.pipeline.axes import AXIS_METADATA, DEFAULT_MAX_POINTS, SweepError, check_param, number, parse_axis


def test_values_linspace_logspace_and_step():
    assert parse_axis({"name": "a", "values": [1, 0.1 + 0.2]}, "ax").values == (1, 0.3)
    assert parse_axis({"name": "b", "linspace": {"start": 0, "stop": 1, "num": 5}}, "ax").values == (
        0.0,
        0.25,
        0.5,
        0.75,
        1.0,
    )
    assert parse_axis({"name": "a", "logspace": {"start": -2, "stop": 1, "num": 4}}, "ax").values == (
        0.01,
        0.1,
        1.0,
        10.0,
    )
    assert parse_axis({"name": "k", "step": {"start": 1, "stop": 5, "step": 2}}, "ax").values == (1, 3, 5)
    floats = parse_axis({"name": "c0", "step": {"start": 0.4, "stop": 1.6, "step": 0.4}}, "ax").values
    assert floats == (0.4, 0.8, 1.2, 1.6)  # stop included, rounded to 12 digits
    assert parse_axis({"name": "a", "linspace": {"start": 2, "stop": 2, "num": 1}}, "ax").values == (2.0,)


def test_an_axis_sets_its_parameter_or_what_it_names():
    axis = parse_axis({"name": "a", "values": [1.0, 2.0]}, "ax")
    assert list(axis.assignments(1)) == [("a", 2.0)]
    renamed = parse_axis({"name": "x", "param": "b", "values": [0.1]}, "ax")
    assert list(renamed.assignments(0)) == [("b", 0.1)]
    label = parse_axis({"name": "label", "param": None, "values": ["I", "II"]}, "ax")
    assert list(label.assignments(1)) == [] and label.long_name == "label"
    assert (
        list(parse_axis({"name": "x", "values": [1.0]}, "ax").assignments(0)) == []
    )  # not a parameter: coordinate only


def test_paired_axes_set_several_parameters_by_factor_or_by_list():
    axis = parse_axis({"name": "x", "values": [1.0, 3.0], "paired": {"a": 300.0, "b": [0.01, 0.05]}}, "ax")
    assert dict(axis.assignments(1)) == {"a": 900.0, "b": 0.05}
    bare = parse_axis({"name": "pair", "paired": {"lam0": [0.5, 1.0, 1.5], "c0": [1.0, 1.2, 1.4]}}, "ax")
    assert bare.values == (0, 1, 2) and dict(bare.assignments(2)) == {"lam0": 1.5, "c0": 1.4}
    with pytest.raises(SweepError, match=r"paired value lists differ in length"):
        parse_axis({"name": "pair", "paired": {"lam0": [0.5, 1.0], "c0": [1.0]}}, "ax")
    with pytest.raises(SweepError, match=r"ax\[x\]\.paired\.b.*2 values for an axis of length 1"):
        parse_axis({"name": "x", "values": [1.0], "paired": {"b": [1.0, 2.0]}}, "ax")
    with pytest.raises(SweepError, match="a factor needs numeric axis values"):
        parse_axis({"name": "x", "values": ["I"], "paired": {"a": 2.0}}, "ax")


def test_units_and_long_names_come_from_the_parameter_unless_given():
    mu = parse_axis({"name": "mu", "values": [1e-3]}, "ax")
    assert (mu.units, mu.long_name) == AXIS_METADATA["mu"] == ("Pa s", "fluid viscosity mu")
    mine = parse_axis({"name": "mu", "values": [1e-3], "units": "mPa s", "long_name": "viscosity"}, "ax")
    assert (mine.units, mine.long_name) == ("mPa s", "viscosity")
    x = parse_axis({"name": "x", "param": "a", "values": [1.0]}, "ax")
    assert (x.units, x.long_name) == AXIS_METADATA["a"]


@pytest.mark.parametrize(
    "spec, key, message",
    [
        ({"name": "a"}, "ax[a]", "exactly one of"),
        ({"name": "a", "values": [1], "linspace": {"start": 0, "stop": 1, "num": 2}}, "ax[a]", "exactly one of"),
        ({"name": "a", "values": []}, "ax[a].values", "empty list"),
        ({"name": "a", "values": 3}, "ax[a].values", "expected a list"),
        ({"name": "a", "values": [1.0, 1.0]}, "ax[a].values", "duplicate values"),
        ({"name": "a", "linspace": {"start": 2, "stop": 1, "num": 3}}, "ax[a].linspace", "inverted range"),
        ({"name": "a", "linspace": {"start": 1, "stop": 1, "num": 3}}, "ax[a].linspace", "empty range"),
        ({"name": "a", "linspace": {"start": 0, "stop": 1, "num": 0}}, "ax[a].linspace.num", "num must be >= 1"),
        ({"name": "a", "linspace": {"start": 0, "stop": 1, "num": 2.0}}, "ax[a].linspace.num", "expected an integer"),
        ({"name": "a", "linspace": {"start": 0, "stop": 1}}, "ax[a].linspace.num", "missing"),
        ({"name": "a", "linspace": {"start": 0, "stop": 1, "num": 2, "step": 1}}, "ax[a].linspace.step", "unknown key"),
        ({"name": "a", "step": {"start": 0, "stop": 1, "step": 0}}, "ax[a].step.step", "must be > 0"),
        ({"name": "a", "linspace": [0, 1]}, "ax[a].linspace", "expected a mapping"),
        ({"name": "a", "values": [1], "stride": 2}, "ax.stride", "unknown axis key"),
        ({"values": [1]}, "ax.name", "every axis needs a name"),
        ({"name": "N", "values": [64, 0]}, "ax[N].values", "positive integer"),
        ({"name": "k", "values": [2.5]}, "ax[k].values[0]", "expected an integer"),
        ({"name": "x", "param": "aa", "values": [1]}, "ax[x].param", "unknown parameter 'aa'"),
    ],
)
def test_bad_axes_name_the_key(spec, key, message):
    with pytest.raises(SweepError, match=message) as info:
        parse_axis(spec, "ax")
    assert info.value.key == key and str(info.value).startswith(f"config key '{key}': ")


def test_sizes_are_checked_before_any_value_is_made():
    assert DEFAULT_MAX_POINTS == 50_000
    with pytest.raises(SweepError, match="100,000 values exceed max_points = 50,000"):
        parse_axis({"name": "a", "linspace": {"start": 0, "stop": 1, "num": 100_000}}, "ax")
    with pytest.raises(SweepError, match="exceed max_points = 10"):
        parse_axis({"name": "a", "step": {"start": 0, "stop": 100, "step": 1}}, "ax", limit=10)
    assert len(parse_axis({"name": "a", "linspace": {"start": 0, "stop": 1, "num": 10}}, "ax", limit=10).values) == 10


def test_check_param_suggests_the_right_case_and_number_refuses_non_numbers():
    assert check_param("lam0", "k") == "lam0"
    with pytest.raises(SweepError, match=r"unknown parameter 'KC' \(did you mean 'Kc'\?\)"):
        check_param("KC", "k")
    with pytest.raises(SweepError, match="unknown parameter 3"):
        check_param(3, "k")
    assert number(2, "k") == 2.0 and isinstance(number(2, "k"), float)
    for bad in (True, "1", None, math.inf, math.nan):
        with pytest.raises(SweepError):
            number(bad, "k")
