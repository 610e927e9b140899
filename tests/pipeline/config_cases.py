"""Malformed configurations, data files and command lines, each with the culprit its refusal must
name and what the pipeline did with it before these checks (commit cb4c10c, found by running the
same case through that commit's schema, ``check_config``, sweep expansion, ``read_table`` or CLI).

Used by ``test_config_cases.py`` (every case stays refused) and kept as plain data so the table
in the issue note is this file.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, Callable

BASE: dict[str, Any] = {
    "results_dir": "results",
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


@dataclass(frozen=True)
class Case:
    id: str
    what: str
    kind: str  # config | yaml | data | cli
    payload: Any  # config: fn(cfg) mutating a copy of BASE; yaml: text; data: (file, text); cli: argv
    needle: str  # the refusal names this (key path, file:line:column or parameter)
    before: str = ""  # what commit cb4c10c did with it
    notes: dict = field(default_factory=dict)

    def config(self) -> dict[str, Any]:
        cfg = copy.deepcopy(BASE)
        self.payload(cfg)
        return cfg


def _s(cfg):
    return cfg["sweeps"]["s"]


def _set(path: str, value: Any) -> Callable[[dict], None]:
    """A mutation setting ``a.b[0].c`` of the config (creating mappings on the way)."""

    def apply(cfg):
        node = cfg
        parts = path.replace("]", "").replace("[", ".").split(".")
        for part in parts[:-1]:
            key = int(part) if part.isdigit() else part
            if isinstance(node, dict):
                node = node.setdefault(key, {})
            else:
                node = node[key]
        last = parts[-1]
        node[int(last) if last.isdigit() else last] = value

    return apply


def _axes(*axes) -> Callable[[dict], None]:
    def apply(cfg):
        _s(cfg)["axes"] = list(axes)

    return apply


def _both(*fns) -> Callable[[dict], None]:
    def apply(cfg):
        for fn in fns:
            fn(cfg)

    return apply


_S8_AXIS = {"name": "E", "values": ["1.0e5", 2.0e5]}

CONFIG_CASES = [
    # --- YAML 1.1 exponent strings, the same rule everywhere
    Case(
        "exp_axis_values",
        "axis values: [1.0e5] for E (the S8 case)",
        "config",
        _axes(_S8_AXIS),
        "sweeps.s.axes[0][E].values[0]",
        "accepted; E parsed as a float per point, coordinate stored as the string '1.0e5' (wrong data), "
        "inference then dies with a numpy TypeError",
    ),
    Case(
        "exp_fixed",
        "fixed: {E: 1.0e5}",
        "config",
        _set("sweeps.s.fixed.E", "1.0e5"),
        "sweeps.s.fixed.E",
        "schema: \"'1.0e5' is not of type 'number'\" without a hint",
    ),
    Case(
        "exp_numerics",
        "numerics: {dt: 1e-3}",
        "config",
        _set("numerics.dt", "1e-3"),
        "numerics.dt",
        "schema: \"'1e-3' is not of type 'number'\" without a hint",
    ),
    Case(
        "exp_range",
        "logspace start: 1e0",
        "config",
        _set("sweeps.s.axes[0].logspace.start", "1e0"),
        "sweeps.s.axes[0][a].logspace.start",
        "schema: '1e0' is not of type 'number' (no hint why)",
    ),
    Case(
        "exp_paired",
        "paired list value 2e3",
        "config",
        _axes({"name": "x", "param": None, "values": [1, 2], "paired": {"mu": [1.0e-3, "2e-3"]}}),
        "sweeps.s.axes[0][x].paired.mu[1]",
        "accepted; mu parsed from the string per point",
    ),
    Case(
        "exp_analysis_option",
        "analysis.material_inference.slice_E: 1.0e5",
        "config",
        _set("analysis.material_inference", {"slice_E": "1.0e5"}),
        "analysis.material_inference.slice_E",
        "accepted (options free-form); float('1.0e5') inside the analysis",
    ),
    Case(
        "exp_derived_arg",
        "derived frequency_diagonal a_c: 1e0",
        "config",
        _both(
            _axes({"name": "x", "param": None, "values": [1.0, 2.0]}),
            _set("sweeps.s.derived", [{"rule": "frequency_diagonal", "args": {"a_c": "1e0", "b_c": 0.01}}]),
        ),
        "sweeps.s.derived[0].args.a_c",
        "refused at expansion blaming the rule: can't multiply sequence by float",
    ),
    Case(
        "exp_max_points",
        "max_points: 1e5",
        "config",
        _set("max_points", "1e5"),
        "max_points",
        "schema: '1e5' is not of type 'integer' (no hint why)",
    ),
    # --- booleans are booleans
    Case(
        "bool_fixed",
        'fixed: {iterate: "false"}',
        "config",
        _set("sweeps.s.fixed.iterate", "false"),
        "sweeps.s.fixed.iterate",
        "schema: \"'false' is not of type 'boolean'\"",
    ),
    Case(
        "bool_axis",
        'axis iterate values: ["false", "true"]',
        "config",
        _axes({"name": "iterate", "values": ["false", "true"]}),
        "sweeps.s.axes[0][iterate].values[0]",
        "accepted; coordinate holds strings, parameters parsed from them",
    ),
    Case(
        "bool_option",
        'analysis.regime_points.edge_is_boundary: "false"',
        "config",
        _set("analysis.regime_points", {"edge_is_boundary": "false"}),
        "analysis.regime_points.edge_is_boundary",
        "accepted; bool('false') is True: the opposite choice, silently",
    ),
    Case(
        "bool_retry_failed",
        'retry_failed: "false"',
        "config",
        _set("retry_failed", "false"),
        "retry_failed",
        "schema: \"'false' is not of type 'boolean'\"",
    ),
    # --- names that nothing reads
    Case(
        "fields_unknown",
        "fields: [kappa, nonexistent_var]",
        "config",
        _set("sweeps.s.fields", ["kappa", "nonexistent_var"]),
        "sweeps.s.fields[1]",
        "accepted by the dry run; simulated, then every point failed to store (0 of 16 kept)",
    ),
    Case(
        "kinematics_unknown",
        "kinematics: {bogus_option: 3}",
        "config",
        _both(
            _set("sweeps.s.fields", ["kappa", "r2", "r3", "u2", "u3"]), _set("sweeps.s.kinematics", {"bogus_option": 3})
        ),
        "sweeps.s.kinematics.bogus_option",
        "accepted; simulated, then every kinematics job raised TypeError",
    ),
    Case(
        "kinematics_choice",
        "kinematics: {amplitude_estimator: maximum}",
        "config",
        _both(_set("sweeps.s.fields", ["kappa"]), _set("sweeps.s.kinematics", {"amplitude_estimator": "maximum"})),
        "sweeps.s.kinematics.amplitude_estimator",
        "accepted; simulated, then the kinematics job raised ValueError",
    ),
    Case(
        "analysis_option_typo",
        "analysis.regimes: {uper: 0.9}",
        "config",
        _set("analysis.regimes", {"uper": 0.9}),
        "analysis.regimes.uper",
        "accepted and ignored: the default 0.95 used silently",
    ),
    Case(
        "analysis_id_typo",
        "analysis.regime: {upper: 0.9}",
        "config",
        _set("analysis.regime", {"upper": 0.9}),
        "analysis.regime",
        "accepted and ignored",
    ),
    Case(
        "figure_id_typo",
        "figures.fig4_22: {f_max: 3}",
        "config",
        _set("figures.fig4_22", {"f_max": 3.0}),
        "figures.fig4_22",
        "accepted and ignored",
    ),
    Case(
        "figure_option_typo",
        "figures.fig4_2: {t_rang: [1, 3]}",
        "config",
        _set("figures.fig4_2", {"t_rang": [1.0, 3.0]}),
        "figures.fig4_2.t_rang",
        "accepted and ignored",
    ),
    Case(
        "option_type",
        "analysis.bmr_scan.n_bmr: 4.5",
        "config",
        _set("analysis.bmr_scan", {"n_bmr": 4.5}),
        "analysis.bmr_scan.n_bmr",
        "accepted; int(4.5) = 4 used silently",
    ),
    Case(
        "option_range",
        "analysis.regimes.upper: 1.5",
        "config",
        _set("analysis.regimes", {"upper": 1.5}),
        "analysis.regimes.upper",
        "accepted; an empty regime I, figures drawn from it",
    ),
    Case(
        "option_choice",
        "analysis.energetics.work_normalisation: mean",
        "config",
        _set("analysis.energetics", {"work_normalisation": "mean"}),
        "analysis.energetics.work_normalisation",
        "accepted; the analysis job failed after the sweeps",
    ),
    Case(
        "option_list_item",
        "analysis.pareto.targets: [0.5, '0.7']",
        "config",
        _set("analysis.pareto", {"targets": [0.5, "0.7"]}),
        "analysis.pareto.targets[1]",
        "accepted; np.asarray(.., float) parsed the string",
    ),
    # --- one parameter, one axis
    Case(
        "axes_same_param",
        "axes lam0 and {name: wl, param: lam0}",
        "config",
        _axes({"name": "lam0", "values": [1.0, 1.5]}, {"name": "wl", "param": "lam0", "values": [0.5, 2.0]}),
        "sweeps.s.axes[wl]",
        "accepted; the later axis wins, lam0 coordinate differs from the simulated lam0",
    ),
    Case(
        "axes_A0_c0",
        "axes A0 beside c0",
        "config",
        _axes({"name": "A0", "values": [3.0, 6.0]}, {"name": "c0", "values": [0.5, 1.0]}),
        "sweeps.s.axes[c0]",
        "accepted; c0 wins, the A0 coordinate is not what was simulated (wrong data)",
    ),
    Case(
        "axes_paired_overlap",
        "axis a and an axis pairing a",
        "config",
        _axes(
            {"name": "a", "values": [1.0, 2.0]},
            {"name": "x", "param": None, "values": [1.0, 2.0], "paired": {"a": 3.0}},
        ),
        "sweeps.s.axes[x]",
        "accepted; a = 3x overrides the a axis, grid collapses (refused later only if cells collide)",
    ),
    Case(
        "fixed_A0_c0",
        "fixed: {A0: 6.0, c0: 0.8}",
        "config",
        _set("sweeps.s.fixed.A0", 6.0),
        "sweeps.s.fixed.c0",
        "refused at expansion (key sweeps.s.c0)",
    ),
    Case(
        "derived_over_axis",
        "derived frequency_diagonal sets a beside an a axis",
        "config",
        _set("sweeps.s.derived", [{"rule": "frequency_diagonal", "args": {"a_c": 1.0, "b_c": 0.01, "x": "a"}}]),
        "sweeps.s.derived.frequency_diagonal",
        "accepted: the rule overrides the a and b axes (wrong data)",
    ),
    Case(
        "axis_name_param_other",
        "axis named lam0 with param: c0",
        "config",
        _axes({"name": "lam0", "param": "c0", "values": [0.5, 1.0]}),
        "sweeps.s.axes[0][lam0].name",
        "accepted; the lam0 coordinate holds c0 values (wrong data)",
    ),
    Case(
        "axis_name_param_null",
        "axis named mu with param: null",
        "config",
        _axes({"name": "mu", "param": None, "values": [1.0e-3, 1.0e-2]}),
        "sweeps.s.axes[0][mu].name",
        "refused: sets no parameter and no derived rule uses it",
    ),
    # --- config is data
    Case(
        "derived_import",
        "derived rule 'os:system'",
        "config",
        _set("sweeps.s.derived", [{"rule": "os:system"}]),
        "sweeps.s.derived[0].rule",
        "imported os and called os.system(point) while expanding; stopped only by its TypeError",
    ),
    Case(
        "derived_bad_arg",
        "derived frequency_diagonal with an unknown argument",
        "config",
        _both(
            _axes({"name": "x", "param": None, "values": [1.0, 2.0]}),
            _set("sweeps.s.derived", [{"rule": "frequency_diagonal", "args": {"a_c": 1.0, "b_c": 0.01, "bogus": 2}}]),
        ),
        "sweeps.s.derived[0].args.bogus",
        "refused at expansion blaming the rule (TypeError text)",
    ),
    Case(
        "derived_missing_arg",
        "derived frequency_diagonal without a_c",
        "config",
        _both(
            _axes({"name": "x", "param": None, "values": [1.0, 2.0]}),
            _set("sweeps.s.derived", [{"rule": "frequency_diagonal", "args": {"b_c": 0.01}}]),
        ),
        "sweeps.s.derived[0].args",
        "refused at expansion blaming the rule (TypeError text)",
    ),
    # --- sizes against the job's resources
    Case(
        "huge_T",
        "fixed T: 1e9 (1.0e+9)",
        "config",
        _set("sweeps.s.fixed.T", 1.0e9),
        "sweeps.s.resources.mem_mb",
        "accepted; every point ran into MemoryError, cached as a permanent failure",
    ),
    Case(
        "tiny_dt",
        "numerics dt: 1.0e-7",
        "config",
        _both(_set("numerics.dt", 1.0e-7), _set("numerics.dt_report", 0.02)),
        "sweeps.s.resources",
        "accepted",
    ),
    Case("huge_N", "numerics N: 200000", "config", _set("numerics.N", 200000), "sweeps.s.resources.mem_mb", "accepted"),
    # --- types the schema already refused (kept so they stay refused)
    Case(
        "int_float",
        "numerics N: 10.5",
        "config",
        _set("numerics.N", 10.5),
        "numerics.N",
        "schema: 10.5 is not of type 'integer'",
    ),
    Case(
        "chunk_string",
        'chunk_size: "20"',
        "config",
        _set("chunk_size", "20"),
        "chunk_size",
        "schema: '20' is not of type 'integer'",
    ),
    Case(
        "sim_batch_zero",
        "sim_batch: 0",
        "config",
        _set("sim_batch", 0),
        "sim_batch",
        "schema: 0 is less than the minimum of 1",
    ),
    Case(
        "fields_window",
        "fields_window: last",
        "config",
        _both(_set("sweeps.s.fields", ["kappa"]), _set("sweeps.s.fields_window", "last")),
        "sweeps.s.fields_window",
        "schema: 'last' is not one of ['all', 'last_period']",
    ),
]

YAML_CASES = [
    Case(
        "yaml_duplicate_sweep",
        "a sweep block given twice (the first silently dropped)",
        "yaml",
        "sweeps:\n  s:\n    axes:\n      - {name: a, values: [1.0]}\n  s:\n    axes:\n      - {name: b, values: [0.1]}\n",
        "sweeps.s",
        "accepted; the first block silently dropped",
    ),
    Case(
        "yaml_duplicate_fixed",
        "fixed: lam0 given twice",
        "yaml",
        "sweeps:\n  s:\n    fixed:\n      lam0: 1.0\n      lam0: 1.5\n    axes:\n      - {name: a, values: [1.0]}\n",
        "sweeps.s.fixed.lam0",
        "accepted; lam0 = 1.5 silently",
    ),
    Case(
        "yaml_duplicate_top",
        "numerics given twice",
        "yaml",
        "numerics: {N: 20}\nnumerics: {N: 40}\nsweeps:\n  s:\n    axes:\n      - {name: a, values: [1.0]}\n",
        "numerics",
        "accepted; N = 40 silently",
    ),
    Case(
        "yaml_invalid",
        "a tab in the indentation",
        "yaml",
        "sweeps:\n\ts: {}\n",
        ":2:",
        "Snakemake: 'Config file is not valid JSON or YAML' without a line",
    ),
]

DATA_CASES = [
    Case(
        "data_negative_frequency",
        "fang_yen: frequency -1.2 Hz",
        "data",
        ("fang_yen_2010.csv", {"row": 2, "column": "frequency_Hz", "value": "-1.2"}),
        ":3 (column 'frequency_Hz')",
        "accepted (the fits and sweeps S8-S10 ran on it)",
    ),
    Case(
        "data_zero_viscosity",
        "sznitman: viscosity 0 mPa s",
        "data",
        ("sznitman_2010.csv", {"row": 0, "column": "mu_U_mPas", "value": "0"}),
        ":1 (column 'mu_U_mPas')",
        "accepted",
    ),
    Case(
        "data_negative_wavelength",
        "fang_yen: wavelength -1.4",
        "data",
        ("fang_yen_2010.csv", {"row": 1, "column": "wavelength", "value": "-1.4"}),
        ":2 (column 'wavelength')",
        "accepted",
    ),
    Case(
        "data_negative_speed",
        "gagnon: speed -0.3 mm/s",
        "data",
        ("gagnon.csv", {"row": 0, "column": "speed_mm_s", "value": "-0.3"}),
        ":2 (column 'speed_mm_s')",
        "accepted",
    ),
    Case(
        "data_text",
        "fang_yen: 'abc' as a value",
        "data",
        ("fang_yen_2010.csv", {"row": 0, "column": "amplitude", "value": "abc"}),
        ":4 (column 'amplitude')",
        "numpy ValueError 'at row 0, column 4' without the file",
    ),
    Case(
        "data_nan",
        "sznitman: nan as a value",
        "data",
        ("sznitman_2010.csv", {"row": 1, "column": "speed_mm_s", "value": "nan"}),
        ":2 (column 'speed_mm_s')",
        "accepted; NaN in the fit",
    ),
    Case(
        "data_short_row",
        "gagnon: a row with a value missing",
        "data",
        ("gagnon.csv", {"row": 0, "drop_last": True}),
        "gagnon.csv:",
        "numpy ValueError 'at row 2' without the file",
    ),
    Case(
        "data_no_units",
        "fang_yen: a column without its '# column:' line",
        "data",
        ("fang_yen_2010.csv", {"drop_header": "attack_max_deg"}),
        "attack_max_deg",
        "refused, naming the file (no line)",
    ),
]

CLI_CASES = [
    Case(
        "cli_huge_T",
        "simulate --set T=1e9",
        "cli",
        ["simulate", "--set", "T=1e9"],
        "'T'",
        "_ArrayMemoryError traceback, exit 1",
    ),
    Case(
        "cli_tiny_dt",
        "simulate --set dt=1e-9",
        "cli",
        ["simulate", "--set", "dt=1e-9"],
        "'dt'",
        "_ArrayMemoryError traceback, exit 1",
    ),
    Case(
        "cli_huge_N",
        "simulate --set N=1e8",
        "cli",
        ["simulate", "--set", "N=1e8"],
        "'N'",
        "no answer within 40 s (killed)",
    ),
]

ALL_CASES = CONFIG_CASES + YAML_CASES + DATA_CASES + CLI_CASES
