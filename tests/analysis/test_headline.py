"""The headline table's verdicts (undulate.analysis.headline): every path of the decision, and the table."""

import math

import numpy as np
import pytest

from undulate.analysis import headline as H


def test_a_row_within_tolerance_is_reproduced_whatever_cause_it_declares():
    row = H.compare("5.5", "c0,max", 1.75, 1.78, abs_tol=0.1, cause=H.grid_limited("on the c0 = 1.6 edge", 1))
    assert row.passed and row.verdict == H.REPRODUCED and "edge" not in row.note
    row = H.in_band("4.9E", "MET drop", 2.7, 2.5, 3.5, thesis="~3", cause=H.inconsistent("E46: derived"))
    assert row.verdict == H.REPRODUCED and "E46" not in row.note


def test_a_miss_without_an_applying_cause_is_missed_with_what_was_ruled_out():
    row = H.compare("6.2", "f_max", 11.0, 16.9, rel=0.1, ruled_out="numerics; the ξ of §6.1")
    assert not row.passed and row.verdict == H.MISSED and "ruled out: numerics" in row.note
    bare = H.compare("6.2", "f_max", 11.0, 16.9, rel=0.1)
    assert bare.verdict == H.MISSED and "not diagnosed" in bare.note
    # a grid-limited cause applies only when the product flags the edge (0 or NaN: it does not)
    for flag in (0, 0.0, math.nan, None, False):
        row = H.compare("5.5", "c0,max", 1.75, 1.6, abs_tol=0.1, cause=H.grid_limited("edge", flag))
        assert row.verdict == H.MISSED, flag


def test_a_miss_with_an_applying_cause_takes_its_verdict_and_reason():
    row = H.compare("5.5", "c0,max", 1.75, 1.6, abs_tol=0.1, note="§5.3.2", cause=H.grid_limited("c0 = 1.6 (max)", 1))
    assert row.verdict == H.GRID_LIMITED and row.note == "§5.3.2; c0 = 1.6 (max)"
    row = H.compare("6.2", "β_max", 1.44, 1.02, abs_tol=0.05, cause=H.inconsistent("E43: 0.5 (1.71/1.20)² = 1.02"))
    assert row.verdict == H.THESIS_INCONSISTENT and "E43" in row.note
    nan = H.compare("6.2", "β_max", 1.44, math.nan, abs_tol=0.05, cause=H.inconsistent("E43"))
    assert not nan.passed and nan.verdict == H.THESIS_INCONSISTENT


def test_causes_and_bands_are_checked():
    with pytest.raises(ValueError, match="cause"):
        H.Cause(H.MISSED, "why")
    with pytest.raises(ValueError, match="reason"):
        H.inconsistent("  ")
    with pytest.raises(ValueError, match="empty"):
        H.in_band("4.8", "span", 7.0, 7.5, 6.5, thesis="~7")
    with pytest.raises(ValueError, match="exactly one"):
        H.compare("4.8", "span", 7.0, 7.0)


def test_a_reference_row_is_not_comparable_and_names_what_is_compared_instead():
    row = H.reference("3.8", "saturation of ε_U", 1.71e-5, 3e-9, thesis="1.71e-5", compared_instead="the bound row")
    assert row.verdict == H.NOT_COMPARABLE and not row.passed and row.tolerance == "—"
    assert "compared instead: the bound row" in row.note
    with pytest.raises(ValueError, match="compared instead"):
        H.reference("3.8", "saturation", 1.0, 1.0, thesis="1", compared_instead="")


def _rows():
    return [
        H.compare("4.2", "f", 1.0, 1.01, abs_tol=0.05),
        H.compare("5.5", "c0,max", 1.75, 1.6, abs_tol=0.1, cause=H.grid_limited("edge", 1)),
        H.compare("6.2", "β_max", 1.44, 1.02, abs_tol=0.05, cause=H.inconsistent("E43")),
        H.reference("3.8", "floor", 1e-5, 1e-9, thesis="1e-5", compared_instead="bounds"),
        H.compare("6.2", "f_max", 11.0, 17.0, rel=0.1, ruled_out="ξ"),
    ]


def test_the_table_counts_every_verdict_and_renders_the_column():
    ds = H.rows_dataset(_rows(), chapter="x")
    assert list(ds["verdict"].values) == [
        H.REPRODUCED,
        H.GRID_LIMITED,
        H.THESIS_INCONSISTENT,
        H.NOT_COMPARABLE,
        H.MISSED,
    ]
    assert ds.attrs["n_rows"] == 5 and ds.attrs["n_passed"] == 1
    assert (
        ds.attrs["n_reproduced"],
        ds.attrs["n_thesis_inconsistent"],
        ds.attrs["n_not_comparable"],
        ds.attrs["n_grid_limited"],
        ds.attrs["n_missed"],
    ) == (1, 1, 1, 1, 1)
    both = H.concat_tables([ds, H.rows_dataset(_rows()[:1])])
    assert both.attrs["n_reproduced"] == 2 and both.attrs["n_rows"] == 6
    md = H.render_markdown(both)
    assert "Verdicts: 2 reproduced, 1 thesis-inconsistent, 1 not-comparable, 1 grid-limited, 1 missed." in md
    assert "| **grid-limited** |" in md and "| reproduced |" in md
    assert set(H.COLUMNS) <= set(both.data_vars)


def test_the_table_refuses_a_row_without_verdict_or_an_unexplained_one():
    from dataclasses import replace

    good = _rows()[0]
    with pytest.raises(ValueError, match="no verdict"):
        H.rows_dataset([replace(good, verdict="")])
    with pytest.raises(ValueError, match="without a note"):
        H.rows_dataset([replace(good, passed=False, verdict=H.MISSED, note="")])
    with pytest.raises(ValueError, match="unknown verdict"):
        H.verdict_counts(["FAIL"])
    assert H.verdict_counts([]) == {v: 0 for v in H.VERDICTS}
    assert np.isnan(H.compare("4.2", "f", 1.0, None, abs_tol=0.1).reproduced)
