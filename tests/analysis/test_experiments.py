import numpy as np
import pytest

from undulate.analysis.experiments import (
    DATA_DIR,
    load_fang_yen,
    load_gagnon,
    load_speed_data,
    load_sznitman,
    read_table,
)

PROVENANCE = ("title", "source", "figure", "digitised")


def _numbers(path):
    """The data rows of a file, parsed independently of the loader."""
    rows = [line for line in path.read_text().splitlines() if line and not line.startswith("#")]
    return np.array([[float(v) for v in row.split(",")] for row in rows[1:]])


def test_fang_yen_has_units_provenance_and_the_numbers_of_the_file():
    ds = load_fang_yen()
    raw = _numbers(DATA_DIR / "fang_yen_2010.csv")
    assert ds.sizes["point"] == 8
    np.testing.assert_array_equal(ds["wavelength"].values, raw[:, 1])
    np.testing.assert_array_equal(ds["attack_max"].values, raw[:, 4])
    # mu in Pa s from log10(mu / mPa s): the thesis code's digitised row 1.00e-3 ... 28.05
    np.testing.assert_allclose(ds["mu"].values[[0, -1]], [1.0e-3, 28.05], rtol=1e-3)
    assert ds["frequency"].attrs["units"] == "Hz" and ds["mu"].attrs["units"] == "Pa s"
    assert ds["attack_max"].attrs["units"] == "deg"
    for var in ds.variables.values():
        assert "long_name" in var.attrs or var.dims == ("point",) and var.name == "point"
    for key in PROVENANCE:
        assert ds.attrs[key]
    assert "10.1073/pnas.1003016107" in ds.attrs["source"]


def test_speed_data_sit_at_the_mean_of_their_viscosity_abscissae():
    sz = load_sznitman()
    np.testing.assert_allclose(sz["mu"].values[0], (0.95 + 0.99) / 2 * 1e-3)
    assert sz["speed"].attrs["units"] == "mm/s"
    ga = load_gagnon()
    np.testing.assert_allclose(ga["mu"].values[-1], np.mean([645.85, 643.76, 643.76, 642.42]) * 1e-3)
    pooled = load_speed_data()
    assert pooled.sizes["point"] == sz.sizes["point"] + ga.sizes["point"] == 16
    assert list(pooled["study"].values[:7]) == ["Sznitman"] * 7
    np.testing.assert_array_equal(pooled["speed"].values[7:], ga["speed"].values)


def test_explicit_paths_are_read_and_a_column_without_units_is_rejected(tmp_path):
    good = tmp_path / "table.csv"
    good.write_text("# source: test\n# column: x | m | length\n# column: y | s | time\nx,y\n1,2\n3,4\n")
    table = read_table(good)
    assert table["x"].attrs["units"] == "m" and table.attrs["source"] == "test"
    np.testing.assert_array_equal(table["y"].values, [2.0, 4.0])
    bad = tmp_path / "bad.csv"
    bad.write_text("# column: x | m | length\nx,y\n1,2\n")
    with pytest.raises(ValueError, match="units unknown"):
        read_table(bad)
    with pytest.raises(FileNotFoundError):
        load_sznitman(tmp_path / "absent.csv")
    copy = tmp_path / "fy.csv"
    copy.write_text((DATA_DIR / "fang_yen_2010.csv").read_text())
    assert load_fang_yen(copy)["frequency"].values[0] == pytest.approx(1.761)
