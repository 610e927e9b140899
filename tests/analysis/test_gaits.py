"""Gait rules (undulate.analysis.gaits): parameters of a point from its sweep coordinates."""

import math

import pytest

from undulate.analysis.fang_yen import gait_at_viscosity
from undulate.analysis.gaits import GAIT_RULES, fang_yen_gait, frequency_adaptation, frequency_diagonal


def test_the_registry_names_every_rule():
    assert GAIT_RULES == {
        "frequency_diagonal": frequency_diagonal,
        "frequency_adaptation": frequency_adaptation,
        "fang_yen_gait": fang_yen_gait,
    }


def test_frequency_diagonal_scales_a_and_b_together():
    assert frequency_diagonal({"x": 2.0}, a_c=300.0, b_c=0.01) == {"a": 600.0, "b": 0.02}
    out = frequency_diagonal({"f_rel": 0.5, "x": 9}, a_c=10.0, b_c=1e-3, x="f_rel")
    assert out == {"a": 5.0, "b": 5e-4}
    assert out["a"] / out["b"] == pytest.approx(10.0 / 1e-3)  # a/b stays on the diagonal


def test_a_missing_coordinate_names_the_rule_and_what_is_there():
    with pytest.raises(ValueError, match=r"frequency_diagonal.*'x'.*\['y'\]"):
        frequency_diagonal({"y": 1.0}, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"frequency_adaptation.*'mu_rel'"):
        frequency_adaptation({}, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"fang_yen_gait.*'mu'"):
        fang_yen_gait({"f": 1.0})


def test_frequency_adaptation_follows_the_sigmoid_in_log_viscosity():
    a0, b0, theta, alpha, f_min = 100.0, 0.1, 2.0, 3.0, 0.1
    mid = frequency_adaptation({"mu_rel": 10**theta}, a0, b0, theta=theta, alpha=alpha, f_min=f_min)
    f_mid = f_min + (1 - f_min) / 2  # at log10(µ/µ0) = θ the sigmoid is half way
    assert mid["b"] == pytest.approx(b0 * f_mid) and mid["a"] == pytest.approx(a0 * 10**theta * f_mid)
    low = frequency_adaptation({"mu_rel": 1e-6}, a0, b0)
    high = frequency_adaptation({"mu_rel": 1e12}, a0, b0)
    assert low["b"] == pytest.approx(b0, rel=1e-6) and high["b"] == pytest.approx(b0 * f_min, rel=1e-6)
    one = frequency_adaptation({"mu_rel": 1.0}, a0, b0, theta=theta, alpha=alpha, f_min=f_min)
    f_one = f_min + (1 - f_min) / (1 + math.exp(alpha * (0.0 - theta)))
    assert one == pytest.approx({"a": a0 * f_one, "b": b0 * f_one})
    steeper = frequency_adaptation({"mu_rel": 10.0}, a0, b0, alpha=6.0)["b"]
    assert (
        steeper > frequency_adaptation({"mu_rel": 10.0}, a0, b0, alpha=3.0)["b"]
    )  # below θ a steeper step adapts less


def test_fixed_frequency_path_and_the_named_viscosity_coordinate():
    assert frequency_adaptation({"m": 50.0}, 2.0, 0.5, adapt=False, mu_rel="m") == {"a": 100.0, "b": 0.5}


@pytest.mark.parametrize("ratio", [0.0, -1.0, math.nan])
def test_frequency_adaptation_refuses_a_non_positive_viscosity(ratio):
    with pytest.raises(ValueError, match="mu_rel must be > 0"):
        frequency_adaptation({"mu_rel": ratio}, 1.0, 1.0)


def test_fang_yen_gait_sets_the_fitted_gait_or_the_chosen_part_of_it():
    gait = gait_at_viscosity(1e-3)
    assert fang_yen_gait({"mu": 1e-3}) == pytest.approx(gait)
    assert fang_yen_gait({"visc": 1e-3}, mu="visc", set=("f",)) == {"f": pytest.approx(gait["f"])}
    assert fang_yen_gait({"mu": 1.0})["f"] < gait["f"]  # C. elegans slows down in viscous fluid (Fig 6.1)
