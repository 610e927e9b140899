import dataclasses
import math

import pytest

from undulate.model.parameters import (
    PRESETS,
    ParameterError,
    Parameters,
    PhysicalParameters,
    make_parameters,
    parameter_names,
    parameters_from_dict,
)


def test_physical_conversion_matches_thesis_tables():
    """Tab. 6.1/6.2 (docs/CHOICES.md E1): c∥ = 2.05, c⊥ = 3.09, Kc = 1.51, K∥ = 1.229e-3, g = 2.0e-4."""
    phys = PhysicalParameters(E=1.21e5)
    assert phys.drag_parallel == pytest.approx(2.050, abs=1e-3)
    assert phys.drag_perpendicular == pytest.approx(3.092, abs=1e-3)
    dimless = phys.to_dimensionless()
    assert dimless["Kc"] == pytest.approx(1.508, abs=1e-3)
    assert dimless["Kpar"] == pytest.approx(1.229e-3, rel=1e-3)
    assert dimless["g"] == pytest.approx(2.005e-4, rel=1e-3)
    assert dimless["p"] == pytest.approx(1 / 3)
    assert dimless["a"] == pytest.approx(0.0336, abs=2e-4)  # code default E = 1.21e5


def test_showcase_preset_gives_fig35_caption_values():
    p = make_parameters("showcase")
    assert p.a == pytest.approx(0.0338, abs=1e-4)  # E = 1.2e5 (caption of thesis Fig 3.5)
    assert p.b == pytest.approx(0.01)
    assert p.A0 == pytest.approx(2 * math.pi) and p.lam0 == 1.0 and p.c0 == pytest.approx(1.0)
    assert p.physical.E == 1.2e5


def test_default_dimensionless_set_is_fig42_caption():
    p = make_parameters()
    assert (p.g, p.p, p.Kc, p.Kgamma, p.Kpar) == (2.0e-4, 1 / 3, 1.51, 4.0, 1.22e-3)
    assert p.physical is None


def test_c0_sets_amplitude_and_parameters_are_immutable():
    p = make_parameters(c0=1.2, lam0=0.8)
    assert p.A0 == pytest.approx(2 * math.pi * 1.2 / 0.8)
    assert p.c0 == pytest.approx(1.2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.a = 2.0


def test_physical_key_derives_a_and_b():
    p = make_parameters(E=1e5, xi=0.02, f=2.0)
    phys = PhysicalParameters(E=1e5, xi=0.02, f=2.0)
    assert p.a == pytest.approx(phys.tau * 2.0)
    assert p.b == pytest.approx(0.04)


def test_preset_then_dimensionless_override_is_allowed():
    assert make_parameters("showcase", a=2.0).a == 2.0


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"a": 0.0}, "a"),
        ({"a": -1}, "a"),
        ({"N": 2}, "N"),
        ({"dt": 0.0}, "dt"),
        ({"dt": -0.01}, "dt"),
        ({"b": float("nan")}, "b"),
        ({"a": float("inf")}, "a"),
        ({"A0": 1.0, "c0": 1.0}, "c0"),
        ({"bogus": 1}, "bogus"),
        ({"k": 6}, "k"),
        ({"k": 0}, "k"),
        ({"N": 10.5}, "N"),
        ({"N": True}, "N"),
        ({"a": "fast"}, "a"),
        ({"E": 1e5, "a": 1.0}, "a"),
        ({"iterate": "maybe"}, "iterate"),
        ({"phi": "cone"}, "phi"),
        ({"mesh": "random"}, "mesh"),
        ({"dt": 0.003}, "dt"),
        ({"T": 0.5}, "T"),
        ({"dt_report": 0.015}, "dt_report"),
        ({"s_head": 0.99}, "s_head"),
        ({"mu": -1e-3}, "mu"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, name):
    with pytest.raises(ParameterError) as info:
        make_parameters(**kwargs)
    assert info.value.name == name
    assert name in str(info.value)


def test_unknown_preset_and_case_hint():
    with pytest.raises(ParameterError, match="preset"):
        make_parameters("nonsense")
    with pytest.raises(ParameterError, match="did you mean 'N'"):
        make_parameters(n=10)


def test_cli_strings_are_coerced():
    p = make_parameters(N="65", dt="0.02", iterate="false", a="1e-2")
    assert p.N == 65 and p.dt == 0.02 and p.iterate is False and p.a == 0.01


def test_round_trip_through_dict():
    p = make_parameters("c_elegans", N=33)
    assert parameters_from_dict(p.to_dict()) == p


def test_every_cli_key_from_the_issue_is_accepted():
    required = "a b p g Kc Kgamma Kpar A0 c0 lam0 N dt k T E xi mu f L0 R".split()
    assert set(required) <= set(parameter_names())
    assert set(PRESETS) == {"showcase", "c_elegans"}
    assert isinstance(make_parameters("c_elegans"), Parameters)
