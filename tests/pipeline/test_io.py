"""Atomic writes (undulate.pipeline.io)."""

import json
import os

import pytest
import xarray as xr

from undulate.pipeline import io


def test_json_roundtrip_and_nan(tmp_path):
    target = tmp_path / "a" / "b.json"
    io.write_json(target, {"x": float("nan"), "y": [1, 2]})
    assert json.loads(target.read_text()) == {"x": None, "y": [1, 2]}


def test_failed_write_leaves_target_untouched(tmp_path):
    target = tmp_path / "x.nc"
    io.write_netcdf(target, xr.Dataset({"v": ((), 1.0)}))
    good = target.read_bytes()

    class Broken:
        def to_netcdf(self, path, **kw):
            with open(path, "wb") as fh:
                fh.write(b"half")
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        io.write_netcdf(target, Broken())
    assert target.read_bytes() == good
    assert [p.name for p in tmp_path.iterdir()] == ["x.nc"]  # no temporary left


def test_stale_parts_of_dead_writers_removed(tmp_path):
    dead = tmp_path / f".x.nc.{io._host()}.999999999.abc{io.PART_SUFFIX}"
    alive = tmp_path / f".y.nc.{io._host()}.{os.getpid()}.abc{io.PART_SUFFIX}"
    other = tmp_path / f".z.nc.otherhost.1.abc{io.PART_SUFFIX}"
    for p in (dead, alive, other):
        p.write_text("x")
    assert io.remove_stale_parts(tmp_path) == 1
    assert not dead.exists() and alive.exists() and other.exists()


def test_save_figure(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure()
    io.save_figure(tmp_path / "f.png", fig)
    plt.close(fig)
    assert (tmp_path / "f.png").stat().st_size > 0 and len(list(tmp_path.iterdir())) == 1
