"""Bad input, many times (issue 10, item 3; issue 15, item 1): generated malformed sweep
configurations, typed-config defects (YAML 1.1 exponent strings, quoted booleans, two axes on one
parameter, undeclared options and ids, unknown fields, import strings as derived rules, points too
big for their job) and ``python -m undulate simulate --set`` arguments are each rejected with a
message naming the culprit key, never another exception, and none reaches the solver.  The number
of generated cases is printed (``pytest -s``) and asserted.  The 6.1-million-point typo is refused
by ``snakemake -n`` in under 5 s."""

from __future__ import annotations

import copy
import io
import string
import subprocess
import sys
import time
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path
from unittest import mock

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from undulate import cli
from undulate.model.parameters import parameter_kind, parameter_names
from undulate.pipeline import catalogue
from undulate.pipeline.axes import AXIS_KEYS
from undulate.pipeline.config import check_sweep_resources, field_variables, prepare_config
from undulate.pipeline.options import YAML11_EXPONENT, exponent_fix
from undulate.pipeline.sweeps import SWEEP_KEYS, SweepError, SweepIndex, check_config, derived_rules

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflow"))
from smk_helpers import SNAKEMAKE, smk, write_cfg  # noqa: E402

N_CONFIG_CASES = 400
N_TYPED_CASES = 400
N_CLI_CASES = 300
PARAMS = frozenset(parameter_names())

BASE = {
    "numerics": {"N": 20, "dt": 0.01, "k": 2, "iterate": False, "T": 2.0, "dt_report": 0.02},
    "sweeps": {
        "s": {
            "fixed": {"lam0": 1.0, "c0": 0.8},
            "axes": [
                {"name": "a", "logspace": {"start": -1, "stop": 1, "num": 3}},
                {"name": "b", "values": [0.01, 0.1]},
            ],
        }
    },
}

# --------------------------------------------------------------------------- generators

identifiers = st.text(string.ascii_letters + "_", min_size=1, max_size=12)
not_a_number = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=8),
    st.lists(st.integers(), max_size=2),
    st.dictionaries(identifiers, st.integers(), max_size=1),
    st.sampled_from([float("nan"), float("inf"), -float("inf")]),
)
not_a_count = st.one_of(
    not_a_number,
    st.integers(max_value=0),
    st.floats(allow_nan=False).filter(lambda x: x != int(x) if abs(x) < 1e15 else True),
)
non_positive = st.one_of(st.integers(max_value=0), st.floats(max_value=0.0, allow_nan=False, allow_infinity=False))


def _spec(cfg):
    return cfg["sweeps"]["s"]


def _axis(cfg, i=0):
    return _spec(cfg)["axes"][i]


@st.composite
def malformed_configs(draw):
    """(config, needle): one defect of one kind, and the key the error message must name."""
    cfg = copy.deepcopy(BASE)
    kind = draw(
        st.sampled_from(
            [
                "sweep_key",
                "axis_key",
                "num",
                "start_stop",
                "inverted",
                "values",
                "value_range",
                "fixed_name",
                "fixed_value",
                "numerics",
                "chunk_size",
                "preset",
                "derived",
                "fields",
                "layout",
                "too_big",
                "axis_name",
                "axes_type",
                "sweep_type",
                "step",
                "paired",
                "max_points",
                "kinematics",
                "s_report",
            ]
        )
    )
    if kind == "sweep_key":
        key = draw(identifiers.filter(lambda k: k not in SWEEP_KEYS))
        _spec(cfg)[key] = draw(st.integers())
        return cfg, key
    if kind == "axis_key":
        key = draw(identifiers.filter(lambda k: k not in AXIS_KEYS))
        _axis(cfg)[key] = 1
        return cfg, key
    if kind == "num":
        _axis(cfg)["logspace"]["num"] = draw(not_a_count)
        return cfg, "num"
    if kind == "start_stop":
        field = draw(st.sampled_from(["start", "stop"]))
        _axis(cfg)["logspace"][field] = draw(not_a_number)
        return cfg, field
    if kind == "inverted":
        start = draw(st.floats(-3, 3))
        _axis(cfg)["logspace"].update(start=start, stop=start - draw(st.floats(0.01, 3)))
        return cfg, "logspace"
    if kind == "values":
        _axis(cfg, 1)["values"] = draw(
            st.one_of(st.just([]), st.just([0.1, 0.1]), not_a_number.filter(lambda v: not isinstance(v, list) or not v))
        )
        return cfg, "values"
    if kind == "value_range":  # b must be >= 0: caught when the point is made
        _axis(cfg, 1)["values"] = [0.01, draw(st.floats(max_value=-1e-9, allow_nan=False, allow_infinity=False))]
        return cfg, "'sweeps.s.axes[1][b]"
    if kind == "fixed_name":
        name = draw(identifiers.filter(lambda k: k not in PARAMS))
        _spec(cfg)["fixed"][name] = 1.0
        return cfg, name
    if kind == "fixed_value":
        name = draw(st.sampled_from(["lam0", "N", "T", "dt"]))
        _spec(cfg)["fixed"][name] = draw(st.one_of(non_positive, not_a_number))
        return cfg, f"sweeps.s.fixed.{name}"
    if kind == "numerics":
        name = draw(st.sampled_from(["N", "k", "dt", "T"]))
        cfg["numerics"][name] = draw(st.one_of(st.integers(max_value=0), not_a_number))
        return cfg, name
    if kind == "chunk_size":
        where = draw(st.sampled_from(["top", "sweep"]))
        (cfg if where == "top" else _spec(cfg))["chunk_size"] = draw(st.one_of(st.integers(max_value=0), not_a_number))
        return cfg, "chunk_size"
    if kind == "preset":
        _spec(cfg)["preset"] = draw(identifiers.filter(lambda p: p not in {"showcase", "c_elegans"}))
        return cfg, "preset"
    if kind == "derived":
        _spec(cfg)["derived"] = [
            {
                "rule": draw(
                    identifiers.filter(
                        lambda r: (
                            r not in {"frequency_diagonal", "frequency_adaptation", "fang_yen_gait", "table_lookup"}
                        )
                    )
                )
            }
        ]
        return cfg, "derived"
    if kind == "fields":
        _spec(cfg)["fields"] = draw(
            st.one_of(
                st.integers(),
                st.text(max_size=5).filter(lambda t: t not in ("none", "all")),
                st.lists(st.integers(), min_size=1, max_size=2),
            )
        )
        return cfg, "fields"
    if kind == "layout":
        _spec(cfg)["layout"] = draw(st.text(max_size=6).filter(lambda t: t not in ("grid", "points")))
        return cfg, "layout"
    if kind == "too_big":  # the typo of issue 10: a huge num on one axis (see test_huge_num_is_refused_at_once)
        _axis(cfg)["logspace"]["num"] = draw(st.integers(25_001, 200_000))
        return cfg, "max_points"
    if kind == "axis_name":
        _axis(cfg)["name"] = draw(st.one_of(st.none(), st.just(""), st.integers()))
        return cfg, "name"
    if kind == "axes_type":
        _spec(cfg)["axes"] = draw(
            st.one_of(st.integers(), st.text(max_size=4), st.dictionaries(identifiers, st.integers(), max_size=1))
        )
        return cfg, "axes"
    if kind == "sweep_type":
        cfg["sweeps"]["s"] = draw(st.one_of(st.integers(), st.text(max_size=4), st.lists(st.integers(), max_size=2)))
        return cfg, "sweeps.s"
    if kind == "step":
        _axis(cfg, 1).pop("values")
        _axis(cfg, 1)["step"] = {"start": 0.1, "stop": 0.5, "step": draw(st.one_of(non_positive, not_a_number))}
        return cfg, "step"
    if kind == "paired":
        _axis(cfg, 1)["paired"] = {draw(identifiers.filter(lambda k: k not in PARAMS)): 2.0}
        return cfg, "paired"
    if kind == "max_points":
        cfg["max_points"] = draw(st.one_of(st.integers(max_value=0), not_a_number))
        return cfg, "max_points"
    if kind == "kinematics":
        _spec(cfg)["kinematics"] = draw(st.one_of(st.integers(min_value=2), st.text(min_size=1, max_size=4)))
        return cfg, "kinematics"
    _spec(cfg)["s_report"] = draw(st.one_of(st.integers(max_value=1), st.floats(allow_nan=False), st.text(max_size=3)))
    return cfg, "s_report"


# ---- typed-config defects (issue 15): every one refused by the config door (what the Snakefile
# runs) or, for sizes, when the sweep is expanded for the dry run

FLOAT_PARAMS = sorted(p for p in PARAMS if parameter_kind(p) == "float" and p not in ("A0", "c0", "a", "b"))
BOOL_PARAMS = sorted(p for p in PARAMS if parameter_kind(p) == "bool")
exponent_strings = st.builds(
    lambda m, frac, e, sign: f"{m}{frac}e{sign}{e}",
    st.integers(1, 99),
    st.sampled_from(["", ".", ".0", ".25"]),
    st.integers(0, 12),
    st.sampled_from(["", "-"]),
).filter(lambda t: YAML11_EXPONENT.match(t) is not None)
quoted_bools = st.sampled_from(["false", "true", "False", "True", "yes", "no", "on", "off", "0", "1"])
DECLARED = [
    (section, entry, name, spec)
    for section, table in (("analysis", catalogue.ANALYSIS_OPTIONS), ("figures", catalogue.FIGURE_OPTIONS))
    for entry, options in table.items()
    for name, spec in options.items()
]


def _wrong_value(spec):
    """A value of the wrong type or outside the choices for option ``spec``."""
    if spec.kind == "flag":
        return st.one_of(quoted_bools, st.integers(0, 1))
    if spec.kind in ("real", "integer"):
        return st.one_of(
            st.text(string.ascii_letters, min_size=1, max_size=4),
            st.booleans(),
            st.lists(st.integers(), min_size=1, max_size=2),
            exponent_strings,
        )
    if spec.kind == "choice":
        return st.text(string.ascii_letters, min_size=1, max_size=8).filter(lambda t: t not in spec.choices)
    if spec.kind in ("reals", "integers"):
        return st.one_of(
            st.text(string.ascii_letters, min_size=1, max_size=3),
            st.lists(st.sampled_from(["x", None, True]), min_size=1, max_size=3),
        )
    if spec.kind == "text":  # any string is a valid text: only other types are wrong
        return st.sampled_from([3, True, [1]])
    return st.sampled_from([3, "x", True])


@st.composite
def typed_defects(draw):
    """(config, needle): one typed-config defect, and what the message must name."""
    cfg = copy.deepcopy(BASE)
    kind = draw(
        st.sampled_from(
            [
                "exp_numerics",
                "exp_fixed",
                "exp_values",
                "exp_range",
                "exp_option",
                "bool_fixed",
                "bool_option",
                "two_axes",
                "amplitude",
                "unknown_option",
                "unknown_id",
                "field",
                "import",
                "wrong_option",
                "kinematics",
                "size",
            ]
        )
    )
    if kind.startswith("exp_"):
        text = draw(exponent_strings)
        if kind == "exp_numerics":
            name = draw(st.sampled_from(["dt", "T", "dt_report"]))
            cfg["numerics"][name] = text
            return cfg, f"numerics.{name}"
        if kind == "exp_fixed":
            name = draw(st.sampled_from(FLOAT_PARAMS))
            _spec(cfg)["fixed"][name] = text
            return cfg, f"sweeps.s.fixed.{name}"
        if kind == "exp_values":
            _axis(cfg, 1)["values"] = [0.01, text]
            return cfg, "sweeps.s.axes[1][b].values[1]"
        if kind == "exp_range":
            bound = draw(st.sampled_from(["start", "stop"]))
            _axis(cfg)["logspace"][bound] = text
            return cfg, f"sweeps.s.axes[0][a].logspace.{bound}"
        section, entry, name, _ = draw(st.sampled_from([d for d in DECLARED if d[3].kind == "real"]))
        cfg[section] = {entry: {name: text}}
        return cfg, exponent_fix(text)
    if kind == "bool_fixed":
        name = draw(st.sampled_from(BOOL_PARAMS))
        _spec(cfg)["fixed"][name] = draw(quoted_bools)
        return cfg, f"sweeps.s.fixed.{name}"
    if kind == "bool_option":
        section, entry, name, _ = draw(st.sampled_from([d for d in DECLARED if d[3].kind == "flag"]))
        cfg[section] = {entry: {name: draw(quoted_bools)}}
        return cfg, f"{section}.{entry}.{name}"
    if kind == "two_axes":
        param = draw(st.sampled_from(["lam0", "a", "b", "mask_width"]))
        other = draw(identifiers.filter(lambda n: n not in PARAMS and n != param))
        axes = [{"name": param, "values": [0.5, 1.0]}, {"name": other, "param": param, "values": [2.0, 3.0]}]
        _spec(cfg)["axes"] = draw(st.permutations(axes))
        return cfg, "already sets"
    if kind == "amplitude":
        _spec(cfg)["fixed"] = {"lam0": 1.0}
        _spec(cfg)["axes"] = draw(
            st.permutations([{"name": "A0", "values": [3.0, 6.0]}, {"name": "c0", "values": [0.5, 1.0]}])
        )
        return cfg, "already sets"
    if kind == "unknown_option":
        section, table = draw(
            st.sampled_from([("analysis", catalogue.ANALYSIS_OPTIONS), ("figures", catalogue.FIGURE_OPTIONS)])
        )
        entry = draw(st.sampled_from(sorted(table)))
        name = draw(identifiers.filter(lambda n: n not in table[entry]))
        cfg[section] = {entry: {name: 1.0}}
        return cfg, f"{section}.{entry}.{name}"
    if kind == "unknown_id":
        section, table = draw(
            st.sampled_from([("analysis", catalogue.ANALYSIS_OPTIONS), ("figures", catalogue.FIGURE_OPTIONS)])
        )
        entry = draw(identifiers.filter(lambda n: n not in table))
        cfg[section] = {entry: {}}
        return cfg, f"{section}.{entry}"
    if kind == "field":
        name = draw(identifiers.filter(lambda n: n not in field_variables()))
        _spec(cfg)["fields"] = ["kappa", name]
        return cfg, "sweeps.s.fields[1]"
    if kind == "import":
        module = draw(st.sampled_from(["os", "subprocess", "shutil", "builtins", "importlib", "socket"]))
        function = draw(identifiers)
        rule = f"{module}:{function}"
        _spec(cfg)["derived"] = [{"rule": rule}]
        return cfg, "cannot import code"
    if kind == "wrong_option":
        section, entry, name, spec = draw(st.sampled_from([d for d in DECLARED if d[3].kind != "one_of"]))
        cfg[section] = {entry: {name: draw(_wrong_value(spec))}}
        return cfg, f"{section}.{entry}.{name}"
    if kind == "kinematics":
        _spec(cfg)["fields"] = ["kappa", "r2", "r3", "u2", "u3"]
        name = draw(identifiers.filter(lambda n: n not in catalogue.KINEMATICS_OPTIONS))
        _spec(cfg)["kinematics"] = {name: draw(st.integers())}
        return cfg, f"sweeps.s.kinematics.{name}"
    cfg["numerics"]["T"] = float(draw(st.integers(10**7, 10**12)))  # T/dt_report x N beyond any job's memory
    return cfg, "sweeps.s.resources.mem_mb"


@settings(max_examples=N_TYPED_CASES, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(typed_defects())
def test_typed_config_defects_are_refused_naming_the_culprit(case):
    cfg, needle = case
    _counts["typed"] += 1
    modules = set(sys.modules)
    with pytest.raises(SweepError) as info:  # ConfigError; any other exception fails the test
        prepare_config(cfg)
        index = SweepIndex(cfg)
        check_sweep_resources(index["s"], cfg)
    assert needle in str(info.value), f"{info.value} does not name {needle!r}"
    assert str(info.value).startswith("config key '")
    assert not {m for m in set(sys.modules) - modules if not m.startswith("undulate")} & {
        "subprocess",
        "shutil",
        "socket",
    }  # nothing a config names is imported
    assert set(derived_rules()) >= {"frequency_diagonal", "frequency_adaptation", "fang_yen_gait", "table_lookup"}


def test_typed_cases_ran():
    print(f"\n{_counts['typed']} generated typed-config defects, all refused naming the culprit")
    assert _counts["typed"] >= N_TYPED_CASES // 2 or _counts["typed"] == 0


def _bad_value(name):
    """A command-line value that ``name`` must refuse."""
    if name in ("N", "k"):
        return st.one_of(st.sampled_from(["2.5", "x", "nan", "", "1e400"]), st.integers(max_value=0).map(str))
    return st.one_of(
        st.sampled_from(["nan", "inf", "-inf", "abc", "", "1,5", "0x"]),
        non_positive.map(repr),
        st.text(string.ascii_letters, min_size=1, max_size=5),
    )


@st.composite
def malformed_cli_args(draw):
    """(argv, needle): `simulate` with one unknown key or one out-of-range value among valid ones."""
    valid = draw(st.lists(st.sampled_from(["N=33", "b=0.1", "lam0=1.5", "ramp=true"]), unique=True, max_size=3))
    if draw(st.booleans()):
        key = draw(identifiers.filter(lambda k: k not in PARAMS))
        bad = f"{key}={draw(st.text(string.digits + '.', max_size=4))}"
    else:
        key = draw(st.sampled_from(["a", "dt", "T", "lam0", "N", "k", "g", "Kc"]))
        bad = f"{key}={draw(_bad_value(key))}"
        valid = [v for v in valid if not v.startswith(f"{key}=")]
    args = [*valid, bad]
    order = draw(st.permutations(args))
    argv = ["simulate"] + [part for a in order for part in ("--set", a)]
    return argv, key


# --------------------------------------------------------------------------- tests

_counts = {"config": 0, "typed": 0, "cli": 0}


@settings(max_examples=N_CONFIG_CASES, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(malformed_configs())
def test_malformed_sweep_configs_are_rejected_naming_the_key(case):
    cfg, needle = case
    _counts["config"] += 1
    with pytest.raises(SweepError) as info:  # any other exception type fails the test
        check_config(cfg)
        SweepIndex(cfg)["s"]  # expansion (what a workflow job does): values checked point by point
    assert needle in str(info.value), f"{info.value} does not name {needle!r}"
    assert str(info.value).startswith("config key '")


def test_config_cases_ran():
    print(f"\n{_counts['config']} generated malformed sweep configs, all rejected naming the key")
    assert _counts["config"] >= N_CONFIG_CASES // 2 or _counts["config"] == 0  # 0 when run alone with -k


@pytest.mark.parametrize("axes", [0, "", {}])
def test_falsy_axes_are_rejected(axes):
    cfg = copy.deepcopy(BASE)
    _spec(cfg)["axes"] = axes
    with pytest.raises(SweepError, match="axes"):
        check_config(cfg)


@settings(max_examples=N_CLI_CASES, deadline=None, database=None)
@given(malformed_cli_args())
def test_malformed_cli_arguments_are_rejected_naming_the_key(case):
    argv, key = case
    _counts["cli"] += 1
    out, err = io.StringIO(), io.StringIO()
    with (
        mock.patch("undulate.model.solver.simulate_batch", side_effect=AssertionError("a job started")) as solver,
        redirect_stdout(out),
        redirect_stderr(err),
    ):
        status = cli.main(argv)
    assert status == cli.EXIT_BAD_INPUT and not solver.called
    message = err.getvalue().strip()
    assert len(message.splitlines()) == 1 and f"'{key}'" in message and "Traceback" not in message
    assert out.getvalue() == ""


def test_cli_cases_ran():
    print(f"\n{_counts['cli']} generated malformed `simulate --set` argument lists, all rejected naming the key")
    assert _counts["cli"] >= N_CLI_CASES // 2 or _counts["cli"] == 0


def test_size_typo_is_refused_before_expansion():
    """61 a values x a long b axis: refused from the axis lengths alone, in milliseconds, naming the
    sweep, the axes and the count (an axis alone above max_points is refused while it is parsed)."""
    cfg = copy.deepcopy(BASE)
    _spec(cfg)["axes"] = [
        {"name": "a", "step": {"start": -2, "stop": 4, "step": 0.1}, "param": None, "paired": {"a": 1.0}},
        {"name": "b", "logspace": {"start": -3, "stop": 0, "num": 40000}},
    ]
    # CPU time of this process, so a loaded machine does not fail it; expanding 2.44 million points
    # would take tens of seconds, so the bound tells "refused from the lengths" from "expanded first"
    tic = time.process_time()
    with pytest.raises(SweepError, match=r"'sweeps.s'.*2,440,000 points \(a \(61\) x b \(40000\)\) exceed max_points"):
        check_config(cfg)
    _axis(cfg, 1)["logspace"]["num"] = 100000
    with pytest.raises(SweepError, match=r"'sweeps.s.axes\[1\]\[b\].logspace.num': 100,000 values exceed max_points"):
        check_config(cfg)
    assert time.process_time() - tic < 2.0


def test_huge_num_is_refused_at_once():
    """An axis length is checked before its values are made (10^9 values would exhaust memory).
    Timed inside the subprocess, so a loaded machine's import time does not count."""
    code = (
        "import time\nfrom undulate.pipeline.sweeps import check_config, SweepError\n"
        "cfg = {'sweeps': {'s': {'axes': [{'name': 'a', 'logspace': {'start': -1, 'stop': 1, 'num': 10**9}}]}}}\n"
        "tic = time.perf_counter()\n"
        "try:\n    check_config(cfg)\nexcept SweepError as exc:\n    print(exc)\n"
        "print(time.perf_counter() - tic)\n"
    )
    try:
        cp = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("a 10^9-point axis was not refused within 60 s")
    message, elapsed = cp.stdout.strip().splitlines()
    assert "max_points" in message and float(elapsed) < 1.0


@pytest.mark.skipif(SNAKEMAKE is None, reason="snakemake is not installed")
def test_size_typo_is_refused_by_a_dry_run_in_under_5_s(tmp_path):
    """Measured as the CPU time of the snakemake process (user + system), which a loaded machine
    does not inflate the way it inflates wall time."""
    import resource

    typo = {
        "sweeps": {
            "typo": {
                "axes": [
                    {"name": "a", "linspace": {"start": 0.01, "stop": 100.0, "num": 61}},
                    {"name": "b", "logspace": {"start": -3, "stop": 0, "num": 100000}},
                ]
            }
        }
    }
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    cp = smk(
        tmp_path / "wd",
        "all_figures",
        "-n",
        "--configfile",
        write_cfg(tmp_path, typo),
        "--config",
        f"results_dir={tmp_path / 'results'}",
        timeout=120,
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    out = cp.stdout + cp.stderr
    assert cp.returncode != 0 and "sweeps.typo" in out and "100,000 values exceed max_points" in out
    assert "Traceback" not in out
    assert cpu < 5.0, f"the typo took {cpu:.1f} s of CPU to refuse"
    assert not (tmp_path / "results").exists()
