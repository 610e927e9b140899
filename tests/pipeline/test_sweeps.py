"""Sweep expansion, point identity and chunking (undulate.pipeline.sweeps)."""

import math

import pytest

from undulate.model import parameters as parameters_module
from undulate.model.parameters import make_parameters
from undulate.pipeline.sweeps import (
    SweepError,
    check_config,
    chunk_buckets,
    expand_sweep,
    point_id,
    register_derived,
)

NUMERICS = {"N": 20, "dt": 0.01, "k": 2, "iterate": False, "T": 2.0, "dt_report": 0.02}


def cfg(**sweeps):
    return {"numerics": dict(NUMERICS), "sweeps": sweeps}


def test_cartesian_product_in_declared_order():
    c = cfg(s={"axes": [{"name": "a", "values": [1.0, 2.0, 3.0]}, {"name": "b", "values": [0.1, 0.2]}]})
    sweep = expand_sweep(c, "s")
    assert sweep.dims == ("a", "b")
    assert [(p.coords["a"], p.coords["b"]) for p in sweep.points] == [
        (1.0, 0.1),
        (1.0, 0.2),
        (2.0, 0.1),
        (2.0, 0.2),
        (3.0, 0.1),
        (3.0, 0.2),
    ]
    assert [(p.params.a, p.params.b) for p in sweep.points][1] == (1.0, 0.2)
    assert sweep.coords == {"a": (1.0, 2.0, 3.0), "b": (0.1, 0.2)}
    assert sweep.dim_meta["a"][0] == "1" and "a" in sweep.dim_meta["a"][1]


def test_range_kinds():
    c = cfg(
        s={
            "axes": [
                {"name": "a", "logspace": {"start": -1, "stop": 1, "num": 3}},
                {"name": "b", "linspace": {"start": 0.0, "stop": 0.1, "num": 3}},
                {"name": "k", "step": {"start": 1, "stop": 5, "step": 2}},
                {"name": "lam0", "step": {"start": 0.5, "stop": 0.8, "step": 0.1}},
            ]
        }
    )
    sweep = expand_sweep(c, "s")
    assert sweep.coords["a"] == (0.1, 1.0, 10.0)
    assert sweep.coords["b"] == (0.0, 0.05, 0.1)
    assert sweep.coords["k"] == (1, 3, 5)
    assert sweep.coords["lam0"] == (0.5, 0.6, 0.7, 0.8)  # inclusive stop, no float noise
    assert len(sweep.points) == 3 * 3 * 3 * 4


def test_single_point_sweep():
    sweep = expand_sweep(cfg(show={"preset": "showcase", "fields": "all"}), "show")
    assert sweep.is_single and len(sweep.points) == 1 and sweep.dims == ()
    assert sweep.fields.variables == "all" and sweep.fields.window == "all"
    assert sweep.points[0].params.physical is not None  # physical preset


def test_paired_axis_factor_and_list():
    c = cfg(
        diag={"axes": [{"name": "x", "values": [0.1, 1.0, 10.0], "paired": {"a": 2.0, "b": 0.003}}]},
        zipped={"axes": [{"name": "shape", "values": [0, 1], "paired": {"lam0": [0.5, 1.5], "c0": [0.4, 1.2]}}]},
    )
    diag = expand_sweep(c, "diag")
    assert [(p.params.a, p.params.b) for p in diag.points] == [(0.2, 0.0003), (2.0, 0.003), (20.0, 0.03)]
    assert diag.dim_meta["x"][1] == "x"
    zipped = expand_sweep(c, "zipped")
    assert [(p.params.lam0, round(p.params.c0, 12)) for p in zipped.points] == [(0.5, 0.4), (1.5, 1.2)]


def test_derived_frequency_diagonal_equals_paired():
    axis = {"name": "x", "logspace": {"start": -1, "stop": 1, "num": 5}}
    c = cfg(
        paired={"axes": [dict(axis, paired={"a": 1.0, "b": 0.00316})]},
        derived={"axes": [axis], "derived": [{"rule": "frequency_diagonal", "args": {"a_c": 1.0, "b_c": 0.00316}}]},
    )
    assert expand_sweep(c, "paired").point_ids == expand_sweep(c, "derived").point_ids


def test_registered_derived_rule_is_pluggable():
    @register_derived("test_double_lam")
    def _double(point, factor=2.0):
        return {"lam0": factor * point["q"]}

    c = cfg(
        s={
            "axes": [{"name": "q", "param": None, "values": [0.5, 1.0]}],
            "derived": [{"rule": "test_double_lam", "args": {"factor": 3.0}}],
        }
    )
    assert [p.params.lam0 for p in expand_sweep(c, "s").points] == [1.5, 3.0]


def test_gait_rules_are_registered_from_analysis():
    from undulate.analysis.fang_yen import gait_at_viscosity
    from undulate.analysis.gaits import GAIT_RULES
    from undulate.pipeline.sweeps import derived_rules

    assert set(GAIT_RULES) <= set(derived_rules())
    c = cfg(
        s={
            "preset": "c_elegans",
            "axes": [{"name": "mu", "logspace": {"start": -3, "stop": -1, "num": 3}}],
            "derived": [{"rule": "fang_yen_gait"}],
        }
    )
    sweep = expand_sweep(c, "s")
    for point in sweep.points:
        gait = gait_at_viscosity(point.coords["mu"])
        assert point.params.lam0 == pytest.approx(gait["lam0"], rel=1e-10)
        assert point.params.physical.f == pytest.approx(gait["f"], rel=1e-10)
    assert sweep.dim_meta["mu"] == ("Pa s", "fluid viscosity mu")


def test_physical_axes_derive_dimensionless():
    c = cfg(
        s={"preset": "showcase", "axes": [{"name": "mu", "values": [1e-3, 1e-2]}, {"name": "f", "values": [1.0, 2.0]}]}
    )
    sweep = expand_sweep(c, "s")
    a = [p.params.a for p in sweep.points]
    assert a[1] == pytest.approx(2 * a[0]) and a[2] == pytest.approx(10 * a[0])
    assert sweep.points[1].params.b == pytest.approx(2 * sweep.points[0].params.b)  # b = xi f


def test_union_of_subgrids_dedups_and_sorts_coords():
    c = cfg(
        conv={
            "grids": [
                {
                    "name": "vs_dt",
                    "fixed": {"N": 40},
                    "axes": [{"name": "dt", "values": [0.02, 0.01]}, {"name": "k", "values": [1, 2]}],
                },
                {
                    "name": "vs_N",
                    "fixed": {"dt": 0.01},
                    "axes": [{"name": "N", "values": [20, 40]}, {"name": "k", "values": [1, 2]}],
                },
                {"name": "reference", "fixed": {"dt": 0.01, "N": 40, "k": 2}},
            ],
            "dims": ["dt", "N", "k"],
            "layout": "points",
        }
    )
    sweep = expand_sweep(c, "conv")
    assert len(sweep.points) == 4 + 4 - 2  # (0.01, 40, k) lies on both lines; reference on both too
    assert sweep.coords == {"dt": (0.01, 0.02), "N": (20, 40), "k": (1, 2)}
    ref = [p for p in sweep.points if "reference" in p.grids]
    assert len(ref) == 1 and set(ref[0].grids) == {"vs_dt", "vs_N", "reference"}
    assert sweep.layout == "points" and sweep.grid_names == ("vs_dt", "vs_N", "reference")


# ----------------------------------------------------------------------------- identity


def test_point_id_stable_and_short():
    p = make_parameters("showcase", N=50, dt=0.01)
    assert point_id(p) == point_id(make_parameters("showcase", N=50, dt=0.01))
    assert len(point_id(p)) == 16 and int(point_id(p), 16) >= 0


@pytest.mark.parametrize(
    "change",
    [
        {"N": 51},
        {"dt": 0.005},
        {"k": 3},
        {"iterate": True},
        {"A0": 6.0},
        {"mu": 2e-3},
        {"T": 3.0},
        {"mask_width": 0.02},
    ],
)
def test_point_id_changes_with_any_parameter(change):
    base = dict(N=50, dt=0.01, k=2, iterate=False, T=2.0)
    assert point_id(make_parameters("showcase", **base)) != point_id(make_parameters("showcase", **{**base, **change}))


def test_point_id_changes_with_numerics_version(monkeypatch):
    c = cfg(s={"axes": [{"name": "a", "values": [1.0, 2.0]}]})
    before = expand_sweep(c, "s").point_ids
    import undulate.pipeline.identity as identity_module

    monkeypatch.setattr(identity_module, "NUMERICS_VERSION", parameters_module.NUMERICS_VERSION + "-next")
    assert set(expand_sweep(c, "s").point_ids).isdisjoint(before)


def test_point_id_independent_of_sweep_and_spelling():
    a = expand_sweep(cfg(s={"axes": [{"name": "a", "values": [1.0, 2.0]}]}), "s").points[1]
    b = expand_sweep(cfg(t={"fixed": {"a": 2.0}, "axes": [{"name": "b", "values": [0.01]}]}), "t").points[0]
    assert a.point_id == b.point_id  # same resolved parameters, different sweep and axes


def test_refined_grid_reuses_ids():
    coarse = expand_sweep(cfg(s={"axes": [{"name": "a", "logspace": {"start": -2, "stop": 2, "num": 5}}]}), "s")
    fine = expand_sweep(cfg(s={"axes": [{"name": "a", "logspace": {"start": -2, "stop": 2, "num": 9}}]}), "s")
    stepped = expand_sweep(cfg(s={"axes": [{"name": "a", "values": [0.01, 0.1, 1.0, 10.0, 100.0]}]}), "s")
    assert set(coarse.point_ids) <= set(fine.point_ids)
    assert coarse.point_ids == stepped.point_ids


def test_chunks_stable_under_extension():
    base = expand_sweep(
        cfg(s={"axes": [{"name": "a", "linspace": {"start": 1, "stop": 2, "num": 40}}], "chunk_size": 8}), "s"
    )
    more = expand_sweep(
        cfg(
            s={
                "axes": [
                    {"name": "a", "linspace": {"start": 1, "stop": 2, "num": 40}},
                ],
                "chunk_size": 8,
                "n_chunks": base.n_chunks,
            }
        ),
        "s",
    )
    assert base.chunks() == more.chunks()
    assert base.n_chunks & (base.n_chunks - 1) == 0  # a power of two
    assert sum(len(v) for v in base.chunks().values()) == 40
    # adding points keeps every old point in its bucket as long as n_chunks stays the same
    ids = base.point_ids
    extra = [f"{i:016x}" for i in range(5)]
    old = chunk_buckets(ids, base.n_chunks)
    new = chunk_buckets(ids + extra, base.n_chunks)
    for name, members in old.items():
        assert set(members) <= set(new[name])


# ----------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "axis, key",
    [
        ({"name": "a", "linspace": {"start": 2, "stop": 1, "num": 3}}, "linspace"),
        ({"name": "a", "logspace": {"start": 1, "stop": 1, "num": 3}}, "logspace"),
        ({"name": "a", "linspace": {"start": 1, "stop": 2, "num": 0}}, "num"),
        ({"name": "a", "values": []}, "values"),
        ({"name": "a", "step": {"start": 1, "stop": 2, "step": 0}}, "step"),
        ({"name": "a", "step": {"start": 3, "stop": 2, "step": 0.5}}, "step"),
        ({"name": "a", "values": [1, 2], "linspace": {"start": 1, "stop": 2, "num": 2}}, "a"),
        ({"name": "N", "values": [0, 10]}, "N"),
        ({"name": "nonsense", "values": [1]}, "nonsense"),
        ({"name": "x", "values": [1, 2], "paired": {"a": [1.0]}}, "paired.a"),
    ],
)
def test_bad_axes_name_the_key(axis, key):
    with pytest.raises(SweepError) as err:
        check_config(cfg(bad={"axes": [axis]}))
    assert key in err.value.key and "sweeps.bad" in err.value.key


def test_unknown_parameter_and_rule_and_bad_values():
    with pytest.raises(SweepError, match="did you mean 'Kc'"):
        check_config(cfg(s={"fixed": {"kc": 1.0}}))
    with pytest.raises(SweepError, match="unknown derived rule"):
        check_config(cfg(s={"derived": [{"rule": "nope"}]}))
    with pytest.raises(SweepError) as err:
        expand_sweep(cfg(s={"axes": [{"name": "a", "values": [1.0, -1.0]}]}), "s")
    assert err.value.key == "sweeps.s.axes[0][a]" and "-1.0" in str(err.value)  # the axis that set it
    with pytest.raises(SweepError, match="must be a positive integer") as err:
        check_config(cfg(s={"fixed": {"N": -3}}))
    assert err.value.key == "sweeps.s.fixed.N"


def test_ambiguous_cells_and_varying_N_fields_rejected():
    c = cfg(
        s={
            "grids": [
                {"name": "one", "fixed": {"b": 0.1}, "axes": [{"name": "a", "values": [1.0]}]},
                {"name": "two", "fixed": {"b": 0.2}, "axes": [{"name": "a", "values": [1.0]}]},
            ]
        }
    )
    with pytest.raises(SweepError, match="share the coordinates"):
        expand_sweep(c, "s")
    with pytest.raises(SweepError, match="s_report"):
        expand_sweep(cfg(s={"axes": [{"name": "N", "values": [20, 30]}], "fields": ["kappa"]}), "s")


def test_frequency_adaptation_path_of_fig_5_4():
    """§5.3.1: without adaptation a ∝ µ, b fixed; with it f/f0 falls from 1 to f_min through µ/µ0 = 10^θ."""
    axis = {"name": "mu_rel", "param": None, "values": [1.0, 100.0, 1e4]}
    args = {"a0": 0.5, "b0": 0.02, "theta": 2.0, "alpha": 3.0}
    c = cfg(
        fixed={"axes": [axis], "derived": [{"rule": "frequency_adaptation", "args": dict(args, adapt=False)}]},
        adapted={"axes": [axis], "derived": [{"rule": "frequency_adaptation", "args": args}]},
    )
    fixed = [(p.params.a, p.params.b) for p in expand_sweep(c, "fixed").points]
    adapted = [(p.params.a, p.params.b) for p in expand_sweep(c, "adapted").points]
    assert fixed == [pytest.approx((0.5, 0.02)), pytest.approx((50.0, 0.02)), pytest.approx((5000.0, 0.02))]
    f_rel = [b / 0.02 for _, b in adapted]
    assert f_rel[0] == pytest.approx(0.1 + 0.9 / (1 + math.exp(-6.0)))  # α(log10 1 − θ) = −6
    assert f_rel[1] == pytest.approx(0.55)  # the inflection point µ/µ0 = 10^θ
    assert f_rel[2] == pytest.approx(0.1, abs=3e-3)
    assert [a for a, _ in adapted] == pytest.approx([0.5 * r * f for r, f in zip([1.0, 100.0, 1e4], f_rel)])
