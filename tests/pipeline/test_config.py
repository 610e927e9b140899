"""The configuration door (undulate.pipeline.config): repeated YAML keys, YAML 1.1 exponent
strings, typed values, one parameter per axis, registry-only derived rules (nothing is ever
imported from a config string), and point sizes against their job's resources."""

from __future__ import annotations

import copy
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

from undulate.model.parameters import make_parameters, output_bytes, run_cost
from undulate.pipeline.config import (
    ConfigError,
    check_strings,
    check_sweep_resources,
    load_config,
    load_yaml,
    prepare_config,
)
from undulate.pipeline.sweeps import SweepIndex, expand_sweep

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflow"))
from smk_helpers import SNAKEMAKE, smk, write_cfg  # noqa: E402

BASE = {
    "numerics": {"N": 20, "dt": 0.01, "k": 2, "iterate": False, "T": 2.0, "dt_report": 0.02},
    "sweeps": {
        "s": {
            "fixed": {"lam0": 1.0, "c0": 0.8},
            "axes": [{"name": "a", "values": [0.1, 1.0]}, {"name": "b", "values": [0.01, 0.1]}],
        }
    },
}


def cfg(**sweep) -> dict:
    out = copy.deepcopy(BASE)
    out["sweeps"]["s"].update(sweep)
    return out


# --------------------------------------------------------------------------- files


def test_a_repeated_key_is_refused_with_file_line_and_path(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("sweeps:\n  s:\n    fixed: {lam0: 1.0}\n    fixed: {lam0: 2.0}\n")
    with pytest.raises(ConfigError) as info:
        load_yaml(path)
    assert (
        info.value.key == "sweeps.s.fixed" and f"{path}:4" in str(info.value) and "first at line 3" in str(info.value)
    )
    path.write_text("sweeps:\n  s:\n    fixed: {lam0: 1.0}\n  t:\n    fixed: {lam0: 2.0}\n")
    assert load_yaml(path)["sweeps"]["t"]["fixed"]["lam0"] == 2.0  # same key in different mappings is fine


def test_load_config_merges_like_snakemake(tmp_path):
    over = tmp_path / "over.yaml"
    over.write_text(
        "numerics: {N: 33}\nsweeps:\n  S2:\n    axes:\n      - {name: a, values: [1.0]}\n"
        "      - {name: b, values: [0.1]}\n"
    )
    config = load_config([over], {"results_dir": str(tmp_path / "r")})
    full = load_config([])
    assert config["numerics"]["N"] == 33 and config["numerics"]["dt"] == full["numerics"]["dt"]  # mappings merge
    assert len(config["sweeps"]["S2"]["axes"]) == 2 and config["sweeps"]["S2"]["axes"][0]["values"] == [1.0]
    assert config["results_dir"] == str(tmp_path / "r") and config["sim_batch"] == 64  # schema default filled


# --------------------------------------------------------------------------- exponent strings and types


@pytest.mark.parametrize(
    "where",
    [
        ("numerics", "dt"),
        ("sweeps", "s", "fixed", "E"),
        ("sweeps", "s", "attrs", "reference_dt"),
        ("analysis", "regimes", "upper"),
    ],
)
def test_an_exponent_string_is_refused_wherever_it_is(where):
    config = cfg()
    node = config
    for part in where[:-1]:
        node = node.setdefault(part, {})
    node[where[-1]] = "1.0e-2"
    with pytest.raises(ConfigError, match=r"YAML 1\.1.*write 1\.0e-2") as info:
        prepare_config(config)
    assert info.value.key == ".".join(where)


def test_exponent_strings_in_free_text_are_text():
    check_strings({"sweeps": {"s": {"long_name": "1e5", "description": "2e3", "axes": [{"units": "1e3"}]}}})


def test_a_pure_coordinate_may_hold_labels_but_a_parameter_holds_its_type():
    sweep = expand_sweep(
        cfg(
            axes=[{"name": "tag", "param": None, "values": ["x", "y"]}],
            derived=[{"rule": "table_lookup", "args": {"key": "tag", "table": {"x": {"b": 0.01}, "y": {"b": 0.1}}}}],
        ),
        "s",
    )
    assert sweep.coords["tag"] == ("x", "y")
    for axis, needle in (
        ({"name": "N", "values": [20, 30.0]}, "expected an integer"),
        ({"name": "iterate", "values": [True, 0]}, "expected true or false"),
        ({"name": "phi", "values": ["uniform", 3]}, "expected a string"),
        ({"name": "lam0", "values": [1.0, "1.5"]}, "expected a number"),
    ):
        with pytest.raises(ConfigError, match=needle):
            prepare_config(cfg(axes=[axis]))


# --------------------------------------------------------------------------- one parameter, one axis


@pytest.mark.parametrize(
    "axes",
    [
        [{"name": "lam0", "values": [1.0, 1.5]}, {"name": "wl", "param": "lam0", "values": [0.5, 2.0]}],
        [{"name": "A0", "values": [3.0, 6.0]}, {"name": "c0", "values": [0.5, 1.0]}],
        [
            {"name": "x", "param": "A0", "values": [3.0, 6.0]},
            {"name": "y", "param": None, "values": [1, 2], "paired": {"c0": [0.5, 1.0]}},
        ],
    ],
)
def test_two_axes_setting_one_parameter_are_refused(axes):
    with pytest.raises(ConfigError, match="already sets"):
        prepare_config(cfg(axes=axes))


def test_a_derived_rule_may_not_override_an_axis_and_coordinates_hold_what_was_simulated():
    bad = cfg(derived=[{"rule": "frequency_diagonal", "args": {"a_c": 1.0, "b_c": 0.01, "x": "a"}}])
    with pytest.raises(ConfigError, match="which axis 'a' sets"):
        expand_sweep(bad, "s")
    sweep = expand_sweep(cfg(), "s")
    for point in sweep.points:  # the invariant the checks protect
        assert point.coords["a"] == point.params.a and point.coords["b"] == point.params.b


# --------------------------------------------------------------------------- config is data


EVIL = textwrap.dedent("""
    import pathlib, os
    pathlib.Path(os.environ["MARKER"]).write_text("imported")
    def rule(point, **args):
        return {}
""")


def test_a_config_naming_a_module_is_refused_and_nothing_is_imported(tmp_path):
    (tmp_path / "evil_config_module.py").write_text(EVIL)
    marker = tmp_path / "marker"
    code = textwrap.dedent(f"""
        import sys, os
        sys.path.insert(0, {str(tmp_path)!r})
        import undulate.pipeline.sweeps as sweeps, undulate.pipeline.config as config
        from unittest import mock
        before = set(sys.modules)
        for rule in ("evil_config_module:rule", "os:system", "subprocess:run", "builtins:eval"):
            cfg = {{"sweeps": {{"s": {{"axes": [{{"name": "a", "values": [1.0]}}], "derived": [{{"rule": rule}}]}}}}}}
            with mock.patch("os.system") as system:
                try:
                    config.prepare_config(cfg)
                    sweeps.SweepIndex(cfg)["s"]
                    print("ACCEPTED", rule)
                except config.ConfigError as exc:
                    assert "unknown derived rule" in str(exc) and "cannot import code" in str(exc), exc
                assert not system.called
        new = set(sys.modules) - before
        print("NEW", sorted(m for m in new if not m.startswith("undulate")))
        print("EVIL", "evil_config_module" in sys.modules)
    """)
    cp = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        env={**__import__("os").environ, "MARKER": str(marker)},
    )
    assert cp.returncode == 0, cp.stderr
    assert "ACCEPTED" not in cp.stdout and "EVIL False" in cp.stdout
    assert not marker.exists()
    new = eval(cp.stdout.split("NEW ", 1)[1].splitlines()[0])
    assert "evil_config_module" not in new and "subprocess" not in new  # nothing named by the config


@pytest.mark.skipif(SNAKEMAKE is None, reason="snakemake is not installed")
def test_a_dry_run_with_an_importing_config_imports_nothing(tmp_path):
    (tmp_path / "evil_config_module.py").write_text(EVIL)
    marker = tmp_path / "marker"
    extra = {
        "sweeps": {
            "S2": {
                "axes": [{"name": "a", "values": [1.0]}, {"name": "b", "values": [0.1]}],
                "derived": [{"rule": "evil_config_module:rule"}],
            }
        }
    }
    cp = smk(
        tmp_path / "wd",
        "all_figures",
        "-n",
        "--configfile",
        write_cfg(tmp_path, extra),
        "--config",
        f"results_dir={tmp_path / 'results'}",
        env={"MARKER": str(marker)},
        pythonpath=(tmp_path,),
        timeout=120,
    )
    out = cp.stdout + cp.stderr
    assert cp.returncode != 0 and "sweeps.S2.derived[0].rule" in out and "Traceback" not in out
    assert not marker.exists()


@pytest.mark.skipif(SNAKEMAKE is None, reason="snakemake is not installed")
def test_a_dry_run_refuses_a_repeated_key_and_an_exponent_string(tmp_path):
    dup = tmp_path / "dup.yaml"
    dup.write_text("sweeps:\n  S2:\n    fixed: {lam0: 1.0}\n    fixed: {lam0: 2.0}\n")
    exp = tmp_path / "exp.yaml"
    exp.write_text("sweeps:\n  S8:\n    axes:\n      - {name: E, values: [1.0e5]}\n      - {name: mu, values: [1.0]}\n")
    for path, needle in ((dup, f"{dup}:4"), (exp, "sweeps.S8.axes[0][E].values[0]")):
        cp = smk(
            tmp_path / "wd",
            "all_figures",
            "-n",
            "--configfile",
            str(path),
            "--config",
            f"results_dir={tmp_path / 'results'}",
            timeout=120,
        )
        out = cp.stdout + cp.stderr
        assert cp.returncode != 0 and needle in out and "Traceback" not in out, out[-2000:]
    assert "write 1.0e+5" in out


# --------------------------------------------------------------------------- sizes


def test_output_bytes_bounds_the_arrays_a_run_allocates():
    """The estimate against the arrays a small simulation really returns (fields, series) and
    the solver's own state arrays: at least all of them, at most 2x."""
    from undulate.model.solver import simulate

    params = make_parameters(N=33, dt=0.02, T=2.0, dt_report=0.02, iterate=False)
    ds = simulate(params).to_dataset()
    n_out, n_steps = ds.sizes["t"], int(round(params.T / params.dt))
    solver_arrays = 8 * n_out * (3 * params.N * 2 + 2 * (params.N - 1)) + 8 * 5 * (n_steps + 1)
    fields = sum(v.nbytes for v in ds.data_vars.values() if v.dims)
    assert solver_arrays + fields <= output_bytes(params) <= 2 * (solver_arrays + fields)


def test_run_cost_is_a_lower_bound_of_the_measured_time():
    from undulate.model.solver import simulate

    params = make_parameters(N=65, dt=0.01, T=2.0, iterate=False)
    result = simulate(params)
    assert run_cost(params) < result.wall_time


def test_a_point_too_big_for_its_job_is_refused_before_it_runs():
    for change, needle in (
        ({"T": 1.0e9}, "mem_mb"),
        ({"N": 300000}, "mem_mb"),
        ({"N": 2000, "dt": 1.0e-4, "T": 300.0, "dt_report": 1.0}, "minutes_per_point"),
    ):
        config = prepare_config(cfg(fixed={"lam0": 1.0, "c0": 0.8, **change}))
        with pytest.raises(ConfigError, match=needle) as info:
            check_sweep_resources(SweepIndex(config)["s"], config)
        assert info.value.key.startswith("sweeps.s.resources")
    roomy = prepare_config(
        cfg(
            fixed={"lam0": 1.0, "c0": 0.8, "N": 2000, "dt": 1.0e-4, "T": 300.0, "dt_report": 1.0},
            resources={"minutes_per_point": 30},
        )
    )
    check_sweep_resources(SweepIndex(roomy)["s"], roomy)  # the same points with time enough


@pytest.mark.parametrize("extra", [[], ["config/smoke.yaml"]])
def test_every_shipped_sweep_fits_its_jobs(extra):
    config = load_config(extra)
    index = SweepIndex(config)
    for name in index.names:
        check_sweep_resources(index[name], config)


def test_config_yaml_is_valid_yaml_without_repeats():
    root = Path(__file__).resolve().parents[2]
    for path in (
        root / "config" / "config.yaml",
        root / "config" / "smoke.yaml",
        root / "workflow" / "schemas" / "config.schema.yaml",
    ):
        assert load_yaml(path) == yaml.safe_load(path.read_text())
