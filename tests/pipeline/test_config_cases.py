"""Every malformed configuration, configfile, data file and command line of ``config_cases.py`` is
refused before any work, by the door it comes through, with a message naming the culprit, and
never with another exception: 0 accepted, 0 crashes.  The table (case, before, now) is printed
with ``pytest -s``."""

from __future__ import annotations

import io
import sys
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path
from unittest import mock

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from config_cases import ALL_CASES, CLI_CASES, CONFIG_CASES, DATA_CASES, YAML_CASES, Case  # noqa: E402

from undulate import cli  # noqa: E402
from undulate.analysis.experiments import DATA_DIR, DataError, read_table  # noqa: E402
from undulate.pipeline.config import ConfigError, check_sweep_resources, load_config, prepare_config  # noqa: E402
from undulate.pipeline.sweeps import SweepIndex  # noqa: E402


def config_door(config: dict) -> None:
    """What `snakemake -n` does with a config: the Snakefile's check, then every sweep expanded
    and its points held against their job's resources."""
    prepare_config(config)
    index = SweepIndex(config)
    for name in index.names:
        check_sweep_resources(index[name], config)


def mutated_data(case: Case, folder: Path) -> Path:
    name, change = case.payload
    lines = (DATA_DIR / name).read_text(encoding="utf-8").splitlines()
    if "drop_header" in change:
        lines = [line for line in lines if not line.startswith(f"# column: {change['drop_header']} |")]
    else:
        header = next(i for i, line in enumerate(lines) if line.strip() and not line.startswith("#"))
        names = lines[header].split(",")
        i = header + 1 + change["row"]
        cells = lines[i].split(",")
        if change.get("drop_last"):
            cells = cells[:-1]
        else:
            cells[names.index(change["column"])] = change["value"]
        lines[i] = ",".join(cells)
    path = folder / name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def refusal(case: Case, tmp_path: Path) -> str:
    """The refusal message of ``case`` (fails the test if it is accepted or crashes otherwise)."""
    if case.kind == "config":
        with pytest.raises(ConfigError) as info:
            config_door(case.config())
        return str(info.value)
    if case.kind == "yaml":
        path = tmp_path / "config.yaml"
        path.write_text(case.payload, encoding="utf-8")
        with pytest.raises(ConfigError) as info:
            load_config([path], default_configfile=None)
        return str(info.value)
    if case.kind == "data":
        with pytest.raises(DataError) as info:
            read_table(mutated_data(case, tmp_path))
        return str(info.value)
    out, err = io.StringIO(), io.StringIO()
    with (
        mock.patch("undulate.model.solver.simulate_batch", side_effect=AssertionError("a run started")),
        redirect_stdout(out),
        redirect_stderr(err),
    ):
        status = cli.main(case.payload)
    assert status == cli.EXIT_BAD_INPUT, err.getvalue()
    message = err.getvalue().strip()
    assert len(message.splitlines()) == 1 and "Traceback" not in message
    return message


_table: list[tuple[str, str, str]] = []


@pytest.mark.parametrize("case", ALL_CASES, ids=[c.id for c in ALL_CASES])
def test_case_is_refused_naming_the_culprit(case, tmp_path):
    message = refusal(case, tmp_path)
    assert case.needle in message, f"{message!r} does not name {case.needle!r}"
    _table.append((case.what, case.before, message))


def test_the_table_is_large_and_distinct():
    assert len(ALL_CASES) >= 40
    assert len({c.id for c in ALL_CASES}) == len(ALL_CASES)
    assert len({c.what for c in ALL_CASES}) == len(ALL_CASES)
    assert all(c.before for c in ALL_CASES)
    assert {len(CONFIG_CASES), len(YAML_CASES), len(DATA_CASES), len(CLI_CASES)} and min(
        len(CONFIG_CASES), len(YAML_CASES), len(DATA_CASES), len(CLI_CASES)
    ) >= 3
    for what, before, now in _table:
        print(f"| {what} | {before} | {now} |")


def test_the_untouched_data_and_configs_pass():
    for name in ("fang_yen_2010.csv", "sznitman_2010.csv", "gagnon.csv"):
        assert read_table(DATA_DIR / name).sizes["point"] > 0
    for extra in ([], ["config/smoke.yaml"]):
        config = load_config([Path(__file__).resolve().parents[2] / p for p in extra])
        assert config["sim_batch"] >= 1 and config["sweeps"]
