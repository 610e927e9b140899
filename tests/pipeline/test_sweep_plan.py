"""Sweep plans kept between workflow invocations (undulate.pipeline.sweep_plan)."""

import json

import pytest

from undulate.pipeline import sweep_plan
from undulate.pipeline.sweep_plan import SweepPlan, SweepPlans, plan_key
from undulate.pipeline.sweeps import SweepError, SweepIndex, expand_sweep

NUMERICS = {"N": 20, "dt": 0.01, "k": 2, "iterate": False, "T": 2.0, "dt_report": 0.02}


def cfg(b_values=(0.1, 0.2, 0.3)):
    axes = [{"name": "a", "values": [1.0, 2.0, 3.0]}, {"name": "b", "values": list(b_values)}]
    return {
        "numerics": dict(NUMERICS),
        "sweeps": {
            "s": {"axes": axes, "n_chunks": 4},
            "t": {"axes": [{"name": "a", "values": [5.0]}], "fields": ["kappa"]},
        },
    }


class Checks(list):
    """Records the sweeps the check ran on."""

    def __call__(self, sweep):
        self.append(sweep.name)


def test_a_plan_holds_what_the_expanded_sweep_gives(tmp_path):
    config = cfg()
    plan = SweepPlans(config, tmp_path, Checks())["s"]
    sweep = expand_sweep(config, "s")
    assert plan.chunk_names == sweep.chunk_names
    assert {c: plan.chunk_ids(c) for c in plan.chunk_names} == sweep.chunks()
    assert sorted(i for c in plan.chunk_names for i in plan.chunk_ids(c)) == sorted(sweep.point_ids)
    assert plan.config_hash == sweep.config_hash
    assert plan.n_points == len(sweep.point_ids) == 9
    assert plan.fields == sweep.fields.to_dict() and plan.kinematics == sweep.kinematics
    assert SweepPlans(config, tmp_path, Checks())["t"].fields == expand_sweep(config, "t").fields.to_dict()


def test_a_second_invocation_reads_the_plan_and_expands_nothing(tmp_path, monkeypatch):
    config = cfg()
    first_checks = Checks()
    first = SweepPlans(config, tmp_path, first_checks)["s"]
    assert first_checks == ["s"]

    def refuse(self, name):
        raise AssertionError(f"sweep {name} expanded although its plan is on disk")

    monkeypatch.setattr(SweepIndex, "__getitem__", refuse)
    second_checks = Checks()
    second = SweepPlans(config, tmp_path, second_checks)["s"]
    assert second == first
    assert second_checks == []  # the plan stands for a sweep that passed the check


def test_a_changed_config_expands_afresh_and_replaces_the_old_plan(tmp_path):
    old = SweepPlans(cfg(), tmp_path, Checks())
    old["s"]
    new_config = cfg(b_values=(0.1, 0.2, 0.4))
    checks = Checks()
    new = SweepPlans(new_config, tmp_path, checks)
    plan = new["s"]
    assert checks == ["s"]
    assert plan_key(new_config) != plan_key(cfg())
    assert sorted(i for c in plan.chunk_names for i in plan.chunk_ids(c)) == sorted(
        expand_sweep(new_config, "s").point_ids
    )
    assert sorted(p.name for p in tmp_path.glob("s-*.json")) == [new.path("s").name]


def test_the_key_follows_the_expansion_code(monkeypatch):
    config = cfg()
    before = plan_key(config)
    monkeypatch.setattr(sweep_plan, "code_hash", lambda *targets: "0" * 16)
    assert plan_key(config) != before


@pytest.mark.parametrize(
    "spoil",
    [
        lambda data: "{not json",
        lambda data: json.dumps({**data, "key": "0" * len(data["key"])}),
        lambda data: json.dumps({**data, "name": "t"}),
        lambda data: json.dumps({**data, "version": sweep_plan.PLAN_VERSION + 1}),
        lambda data: json.dumps({k: v for k, v in data.items() if k != "chunks"}),
    ],
    ids=["unreadable", "other key", "other sweep", "other layout", "no chunks"],
)
def test_a_plan_file_that_does_not_match_is_ignored_and_rewritten(tmp_path, spoil):
    config = cfg()
    plans = SweepPlans(config, tmp_path, Checks())
    good = plans["s"]
    path = plans.path("s")
    path.write_text(spoil(json.loads(path.read_text())))
    checks = Checks()
    again = SweepPlans(config, tmp_path, checks)["s"]
    assert checks == ["s"] and again == good
    assert SweepPlan.from_json(json.loads(path.read_text())) == good


def test_a_refused_sweep_leaves_no_plan(tmp_path):
    def refuse(sweep):
        raise SweepError(f"sweeps.{sweep.name}.resources.mem_mb", "too big")

    with pytest.raises(SweepError, match="sweeps.s.resources.mem_mb"):
        SweepPlans(cfg(), tmp_path, refuse)["s"]
    assert list(tmp_path.glob("*.json")) == []


def test_a_plan_that_would_not_read_back_exactly_is_not_written(tmp_path, monkeypatch):
    # options holding a tuple come back from JSON as a list; the rule parameter would change type
    original = SweepPlan.of

    def with_tuple(sweep):
        plan = original(sweep)
        return SweepPlan(plan.name, plan.config_hash, {"s_cut": (0.5, 0.7)}, plan.fields, plan.chunks)

    monkeypatch.setattr(SweepPlan, "of", staticmethod(with_tuple))
    plan = SweepPlans(cfg(), tmp_path, Checks())["s"]
    assert plan.kinematics == {"s_cut": (0.5, 0.7)}
    assert list(tmp_path.glob("*.json")) == []


def test_an_unknown_chunk_names_the_sweep(tmp_path):
    plan = SweepPlans(cfg(), tmp_path, Checks())["s"]
    with pytest.raises(KeyError, match="sweep 's' has no chunk 'nope'"):
        plan.chunk_ids("nope")


def test_the_plan_key_holds_every_function_expanding_and_checking_the_shipped_sweeps_runs(tmp_path):
    """The key's code part follows PLAN_TARGETS name by name (provenance code fingerprints); a profile of
    expanding, checking and planning every sweep of the smoke configuration finds nothing it ran outside,
    so no edit of what a plan records can leave an old plan in use.  (It found the Fang-Yen gait, which
    the sweeps of Chapter 6 place their points on and which the key had left out before.)"""
    from fingerprints import run_outside_fingerprint
    from undulate.pipeline.config import check_sweep_resources, load_config

    config = load_config(["config/smoke.yaml"], {"results_dir": str(tmp_path / "results")})

    def plan_every_sweep():
        for name in config["sweeps"]:
            sweep = expand_sweep(config, name)
            check_sweep_resources(sweep, config)
            SweepPlan.of(sweep)

    assert run_outside_fingerprint(plan_every_sweep, *sweep_plan.PLAN_TARGETS) == []
