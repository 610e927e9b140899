import json

import numpy as np
import pytest

from undulate.figures import FIGURES, make_figure

from synthetic_data import synthetic_convergence, synthetic_showcase


def _outputs(tmp_path, name, exts=("pdf", "png", "json")):
    return [tmp_path / f"{name}.{e}" for e in exts]


def _check(outputs):
    for p in outputs:
        assert p.exists() and p.stat().st_size > 0, p
    leftovers = [p for p in outputs[0].parent.iterdir() if p.name.startswith(".")]
    assert not leftovers, leftovers  # atomic writes leave no temp files


def test_registry_has_all_chapter3_figures():
    assert {"fig3_3", "fig3_4", "fig3_5", "fig3_6", "fig3_7", "video3_1", "fig3_8", "fig3_9", "fig3_10"} <= set(FIGURES)
    with pytest.raises(KeyError):
        make_figure("fig9_9", [], [], {})


@pytest.mark.parametrize("name", ["fig3_3", "fig3_4"])
def test_analytic_figures(tmp_path, name):
    outs = _outputs(tmp_path, name)
    info = make_figure(name, [], outs, {})
    _check(outs)
    assert json.loads(outs[-1].read_text())["figure"] == name
    if name == "fig3_4":
        assert info["mask"]["0.01"]["s=0"] == pytest.approx(0.00669, abs=1e-4)
        assert info["mask"]["0.1"]["s=0"] == pytest.approx(0.3775, abs=1e-3)


@pytest.mark.parametrize("name", ["fig3_5", "fig3_6", "fig3_7"])
def test_showcase_figures(tmp_path, showcase_nc, name):
    outs = _outputs(tmp_path, name)
    info = make_figure(name, [showcase_nc], outs, {})
    _check(outs)
    side = json.loads(outs[-1].read_text())
    assert side["inputs"] == [str(showcase_nc)] and side["n_failed"] == 0
    if name == "fig3_5":
        assert info["U"] == pytest.approx(0.1, rel=1e-6)
        assert abs(info["transverse_centroid_velocity"]["mean"]) < 1e-4
    if name == "fig3_7":
        assert info["energy_residual_max_abs"] < 1e-3
        assert info["D_monotone_decreasing"]


def test_showcase_nonfinite_samples_counted(tmp_path):
    path = tmp_path / "bad.nc"
    synthetic_showcase(nan_tail=3).to_netcdf(path)
    outs = _outputs(tmp_path, "fig3_6", ("png", "json"))
    info = make_figure("fig3_6", [path], outs, {})
    assert info["n_failed"] == 3 and info["n_dropped_samples"] == 3


def test_video(tmp_path, showcase_nc):
    outs = [tmp_path / "video3_1.gif", tmp_path / "video3_1.json"]
    info = make_figure("video3_1", [showcase_nc], outs, {"frames": 12, "fps": 5})
    _check(outs)
    from PIL import Image

    with Image.open(outs[0]) as im:
        assert im.n_frames == info["frames"] >= 12


@pytest.mark.parametrize("name,iterate", [("fig3_8", True), ("fig3_10", False)])
def test_convergence_figures_count_failures(tmp_path, convergence_nc, name, iterate):
    import xarray as xr

    outs = _outputs(tmp_path, name)
    info = make_figure(name, [convergence_nc], outs, {})
    _check(outs)
    ds = xr.open_dataset(convergence_nc)
    expected = int(((ds["status"] != "ok") & (ds["iterate"] == int(iterate))).sum())
    ds.close()
    assert info["n_failed"] == expected
    assert json.loads(outs[-1].read_text())["n_failed"] == expected
    assert info["reference"]["iterate"] is iterate
    # k = 1 temporal slope recovered from the synthetic ε = C Δt^k + D/N² + floor
    assert info["mean_time_slope"]["1"] == pytest.approx(1.0, abs=0.05)
    assert 1.5 < info["mean_space_slope"] < 2.2


def test_convergence_single_reference_used_for_both(tmp_path):
    path = tmp_path / "conv.nc"
    synthetic_convergence(single_reference=True).to_netcdf(path)
    info = make_figure("fig3_10", [path], _outputs(tmp_path, "fig3_10", ("json",)), {})
    assert info["reference"]["iterate"] is True
    assert any("E42" in n for n in info["notes"])


def test_convergence_int_status_and_bool_iterate(tmp_path):
    ds = synthetic_convergence(n_failed=2)
    ds["status"] = ("point", np.where(ds["status"].values == "ok", 0, 2))
    ds["iterate"] = ds["iterate"].astype(bool)
    path = tmp_path / "conv.nc"
    ds.to_netcdf(path)
    a = make_figure("fig3_8", [path], _outputs(tmp_path, "fig3_8", ("json",)), {})
    b = make_figure("fig3_10", [path], _outputs(tmp_path, "fig3_10", ("json",)), {})
    assert a["n_failed"] + b["n_failed"] == 2


def test_runtime_figure(tmp_path, convergence_nc):
    outs = _outputs(tmp_path, "fig3_9")
    info = make_figure("fig3_9", [convergence_nc], outs, {})
    _check(outs)
    assert info["n_failed"] == 3
    assert info["runtime_exponent_gamma"]["iterate"] == pytest.approx(-1.0, abs=1e-6)
    assert info["runtime_ratio_iterate_over_no_iterate_median"] == pytest.approx(1.6)


def test_whole_pipeline_config_selects_figure_options(tmp_path):
    from undulate.figures import figure_options

    cfg = {"sweeps": {}, "numerics": {"iterate": False}, "figures": {"fig3_3": {"c0": [0.5, 1.0]}}}
    assert figure_options("fig3_3", cfg) == {"c0": [0.5, 1.0]}
    assert figure_options("fig3_4", cfg) == {}
    assert figure_options("fig3_4", {"widths": [0.01]}) == {"widths": [0.01]}
    info = make_figure("fig3_3", [], [tmp_path / "f.png"], cfg)
    assert info["c0"] == [0.5, 1.0] and info["options"] == {"c0": [0.5, 1.0]}
