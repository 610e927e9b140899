"""Chapter 5 figures drawn from the analysis products of synthetic sweeps (shapes of the real aggregates).

The synthetic sweeps have analytic speed and work surfaces with a known interior optimum, so the
products the figures draw (optima, fronts, normalisations) are real outputs of
undulate.analysis.products.chapter5 / pareto, not hand-made numbers.
"""

import json
import math

import matplotlib
import numpy as np
import pytest
import xarray as xr

from figures.overlap import box_of, boxes_inside, covered
from figures.shared import Drawn
from undulate.analysis import pareto as pa
from undulate.analysis.expectations import chapter5 as ex5
from undulate.analysis.products import chapter5 as ch5
from undulate.figures import draw_figure
from undulate.figures.chapter5 import common as chapter5_common
from undulate.figures.chapter5 import frequency, optimal_waveforms, shape_maps, viscosity
from undulate.figures.style import lay_out, save

A_C, B_C = 1.0, 10**-2.5
LAM0 = np.array([0.5, 0.8, 1.1, 1.4, 1.7, 2.0])
C0 = np.array([0.5, 0.8, 1.1, 1.4, 1.6])


def _speed_ab(a, b):
    """A low-pass speed: ≈ 0.1 in regime I, falling with a and b."""
    return 0.1 / (1 + (a / 30.0) ** 1.5) / (1 + (b / 0.3) ** 1.5)


def _work_ab(a, b):
    return 3.0 * (1 + b / 0.01) / np.sqrt(1 + (a / 30.0) ** 1.5)


def _sweep(data: dict, coords: dict, attrs=None, failed=None) -> xr.Dataset:
    ds = xr.Dataset(data, coords=coords, attrs=attrs or {})
    status = np.zeros(ds["U"].shape, np.int8)
    if failed is not None:
        status[failed] = 2
        for name in ("U", "W", "D_I", "D_F"):
            ds[name].values[failed] = np.nan
    ds["status"] = (ds["U"].dims, status)
    return ds


def _energies(U, W, share):
    return {"U": U, "W": W, "D_I": -W * share, "D_F": -W * (1 - share)}


def s2_grid():
    a, b = np.logspace(-2, 4, 13), np.logspace(-3, 0, 7)
    A, B = np.meshgrid(a, b, indexing="ij")
    share = 1 / (1 + A / (100 * B))
    data = {k: (("a", "b"), v) for k, v in _energies(_speed_ab(A, B), _work_ab(A, B), share).items()}
    return _sweep(data, {"a": a, "b": b}, {"lam0": 1.0, "c0": 1.0}, failed=(12, 0))


def s2_diag():
    x = np.logspace(-1, 2, 16)
    a, b = A_C * x, B_C * x
    data = {k: ("x", v) for k, v in _energies(_speed_ab(a, b), _work_ab(a, b), 0.5 + 0 * x).items()}
    return _sweep(data, {"x": x, "a": ("x", a), "b": ("x", b)})


def s2_path():
    mu = np.logspace(0, 4, 5)
    adapted = np.array([False, True])
    f = np.where(adapted[None, :], 0.1 + 0.9 / (1 + np.exp(3 * (np.log10(mu[:, None]) - 2))), 1.0)
    a, b = 0.5 * mu[:, None] * f, 0.02 * f
    share = 1 / (1 + a / (100 * b))
    data = {k: (("mu_rel", "adapted"), v) for k, v in _energies(_speed_ab(a, b), _work_ab(a, b), share).items()}
    return _sweep(
        data, {"mu_rel": mu, "adapted": adapted, "a": (("mu_rel", "adapted"), a), "b": (("mu_rel", "adapted"), b)}
    )


def _shape_factor(lam, c, scale=1.0):
    return np.clip(1 - ((lam - 1.1) / 0.7) ** 2 - ((c - 1.4 * scale) / 0.8) ** 2, 0.02, None)


def _kinematics(lam, c, damping):
    A = 2 * np.pi * c / lam * damping
    return {
        "lam_mean": 0.95 * lam,
        "A_mean": A,
        "c_mean": A * 0.95 * lam / (2 * np.pi),
        "psi_mean": 0.62 * c * damping,
        "uT_max": c * lam * (1 - 0.2 * (lam - 1.3) ** 2),
    }


def shape_sweep(extra: str | None, values=None, amplitude="c0"):
    """A shape sweep (λ0 × c0 or A0) at (a_c, b_c)·x or along a viscosity path; returns (sweep, kinematics)."""
    amp = C0 if amplitude == "c0" else np.array([1.0, 4.0, 7.0, 10.0, 13.0])
    dims = ("lam0", amplitude) if extra is None else (extra, "lam0", amplitude)
    grids = np.meshgrid(*([values] if extra else []), LAM0, amp, indexing="ij")
    lam, amp_grid = grids[-2], grids[-1]
    c = amp_grid if amplitude == "c0" else amp_grid * lam / (2 * np.pi)
    if extra == "x":
        a, b = A_C * grids[0], B_C * grids[0]
    elif extra == "mu_rel":
        f = 0.1 + 0.9 / (1 + np.exp(3 * (np.log10(grids[0]) - 2.5)))
        a, b = 0.1 * grids[0] * f, 0.02 * f
    else:
        a, b = np.full(lam.shape, A_C), np.full(lam.shape, B_C)
    damping = 1 / (1 + (a / 30.0) ** 1.5)
    U = _speed_ab(a, b) * _shape_factor(lam, c, scale=1 + 0.25 * (1 - damping))  # c0,max 1.4 → 1.75
    W = 3.0 * c**2 * (1 + 0.3 * lam) * (1 + b / 0.01)
    share = 1 / (1 + a / (100 * b))
    coords = {"lam0": LAM0, amplitude: amp}
    if extra:
        coords[extra] = values
        coords.update(a=(dims, a), b=(dims, b))
    attrs = {} if extra else {"a": A_C, "b": B_C}
    attrs.update(N=21, dt=0.02, k=1, iterate=0, T=5.0, dt_report=0.02)
    data = {k: (dims, v) for k, v in _energies(U, W, share).items()}
    sweep = _sweep(data, coords, attrs, failed=(0,) * len(dims))
    kin = xr.Dataset({k: (dims, v) for k, v in _kinematics(lam, c, damping).items()}, coords=coords)
    return sweep, kin


@pytest.fixture(scope="module")
def products():
    S2, S2_diag, S2_path = s2_grid(), s2_diag(), s2_path()
    S3, kin3 = shape_sweep(None)
    S4, kin4 = shape_sweep("x", np.logspace(0, 2, 5), amplitude="A0")
    S5, kin5 = shape_sweep("mu_rel", np.logspace(0, 4, 4))
    out = {"frequency_modulation": ch5.frequency_modulation({"S2": S2, "S2_diag": S2_diag}, {})}
    out["waveform_modulation"] = ch5.waveform_modulation({"S3": S3, "kin_S3": kin3}, {"refine": 31})
    out["frequency_waveform"] = ch5.frequency_waveform({"S4": S4, "kin_S4": kin4, **out}, {"refine": 31})
    out["frequency_adaptation"] = ch5.frequency_adaptation({"S2": S2, "S2_path": S2_path}, {})
    out["viscosity_waveform"] = ch5.viscosity_waveform({"S5": S5, "kin_S5": kin5}, {"refine": 31})
    out["s5_optima_points"] = ch5.s5_optima_points(out, {})
    out["pareto"] = pa.pareto(
        {"S4": S4, "frequency_modulation": out["frequency_modulation"]},
        {"simulate": False, "refine": 31, "front_levels": (0.2, 0.4, 0.6, 0.8)},
    )
    out["S5_optima"] = rerun_fields(out["s5_optima_points"])
    return out


INPUTS = {
    "fig5_1": ("frequency_modulation",),
    "fig5_2": ("waveform_modulation",),
    "fig5_3": ("frequency_waveform",),
    "fig5_4": ("frequency_adaptation",),
    "fig5_5": ("viscosity_waveform",),
    "fig5_6": ("S5_optima", "s5_optima_points"),
    "fig5_7": ("viscosity_waveform",),
    "fig5_8": ("viscosity_waveform",),
    "ext5_pareto": ("pareto", "frequency_modulation"),
}


@pytest.fixture(scope="module")
def drawn(products):
    """``drawn(name)``: the FigureResult of figure ``name`` on its products (:data:`INPUTS`), drawn once per
    module and shared by the tests that only inspect it (a test that changes a figure or its inputs draws
    its own)."""
    results = Drawn(lambda name: draw_figure(name, {key: products[key] for key in INPUTS[name]}, {}))
    yield results
    results.close()


def rerun_fields(points: xr.Dataset) -> xr.Dataset:
    """Centrelines of the four reruns over the last period (travelling waves of the points' λ0)."""
    t = np.round(np.arange(4.0, 5.0001, 0.02), 10)
    s = np.linspace(0, 1, 33)
    lam = points["lam0"].values[:, None, None]
    r2 = 0.1 * np.sin(2 * np.pi * (s[None, None, :] / lam - t[None, :, None]))
    r3 = s[None, None, :] - 0.1 * t[None, :, None] + 0 * lam
    ds = xr.Dataset(
        {
            "r2": (("point", "t", "s"), r2),
            "r3": (("point", "t", "s"), r3),
            "status": ("point", np.array([0, 0, 0, 2], np.int8)),
        },
        coords={"point": points["point"].values, "t": t, "s": s, "label": ("point", points["label"].values)},
    )
    return ds


def _check(result, tmp_path, name, min_axes):
    assert isinstance(result.fig, matplotlib.figure.Figure)
    assert len(result.fig.axes) >= min_axes
    out = tmp_path / f"{name}.png"
    save(result.fig, [out])
    assert out.stat().st_size > 10_000


def test_fig5_1(drawn, tmp_path):
    result = drawn("fig5_1")
    _check(result, tmp_path, "fig5_1", 7)
    assert result.info["characteristic"] == "boundary"
    assert 1 < result.info["f_max"] < 100 and result.info["U_max_over_U_c"] > 1
    assert result.n_failed == 1  # the failed S2 point is marked and counted


def test_fig5_2(drawn, tmp_path):
    result = drawn("fig5_2")
    _check(result, tmp_path, "fig5_2", 6)
    assert result.info["lam0_max"] == pytest.approx(1.1, abs=0.05)
    assert set(result.info["COT_opt_rel"]) == {"0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9"}
    assert result.n_failed == 1


@pytest.mark.parametrize("lam0", [0.7, 1.0, 1.25, 1.37, 1.6, 1.85])
def test_fig5_2B_labels_the_angle_lines_clear_of_the_fastest_cross(products, lam0):
    """Issue 18: the "50°" label sat under the fastest waveform's cross (the 50° line runs through it,
    §5.2.2).  With the cross put on the 50° line at several λ0, the 40° and 50° labels are drawn, once
    each, and neither box covers the cross."""
    wm = products["waveform_modulation"].copy()
    psi = wm["psi_deg"].sel(lam0=lam0, method="nearest")
    c0 = float(np.interp(50.0, psi.values, psi["c0"].values))  # ψ rises with c0 in the synthetic map
    wm["fastest_lam0"], wm["fastest_c0"] = float(psi["lam0"]), c0
    fig = shape_maps.fig5_2({"waveform_modulation": wm}, {}).fig
    lay_out(fig)
    ax = fig.axes[1]  # panel B (the colour bars come after the six panels)
    labels = {t.get_text(): t for t in ax.texts if t.get_text() in ("40°", "50°")}
    assert set(labels) == {"40°", "50°"} and len([t for t in ax.texts if t.get_text() == "50°"]) == 1
    for text in labels.values():
        hits = [h for h in covered(ax, box_of(text).padded(2)) if h.startswith("markers")]
        assert hits == [], (lam0, text.get_text(), hits)


def test_fig5_3(products, drawn, tmp_path):
    result = drawn("fig5_3")
    _check(result, tmp_path, "fig5_3", 6)
    assert result.info["x_c"] == pytest.approx(products["frequency_modulation"].attrs["x_c"])
    assert result.n_failed == 1  # the failed grid point of the first frequency


def test_fig5_3A_marks_the_unlimited_amplitude_pinned_to_the_grid_edge(products, drawn):
    """Issue 18: the dotted A0 (no limit) curve ran along the A0 grid edge unannotated.  With the free
    optimum on the A0 = 13 edge at the two highest frequencies, those points carry open rings (the
    optimiser's bound, not a trend) named in the legend; the interior points and the capped curve none."""
    fw = products["frequency_waveform"].copy(deep=True)
    free = list(fw["limit"].values).index("free")
    fw["fastest_A0"].values[free, -2:] = 13.0
    fw["fastest_grid_edge"] = fw["fastest_grid_edge"].astype(object)
    fw["fastest_grid_edge"].values[free, -2:] = "A0 = 13 (max)"
    fw["fastest_on_grid_edge"].values[free, -2:] = 1
    ax = optimal_waveforms.fig5_3({"frequency_waveform": fw}, {}).fig.axes[0]
    rings = [ln for ln in ax.get_lines() if ln.get_marker() == "o" and ln.get_linestyle() == "None"]
    assert len(rings) == 1
    f_rel = fw["f_rel"].values
    np.testing.assert_allclose(rings[0].get_xdata(), f_rel[-2:])
    np.testing.assert_allclose(rings[0].get_ydata(), [13.0, 13.0])
    assert rings[0].get_markerfacecolor() == "none"
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "grid edge $A_0 = 13$" in legend
    # the dotted curve is still drawn through the pinned points (the ring marks them, it does not hide them)
    (dotted,) = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
    assert np.isfinite(np.asarray(dotted.get_ydata(), float)).all()
    plain = drawn("fig5_3").fig.axes[0]
    assert not any(t.get_text().startswith("grid edge") for t in plain.get_legend().get_texts())


def test_fig5_4(drawn, tmp_path):
    result = drawn("fig5_4")
    _check(result, tmp_path, "fig5_4", 7)
    assert result.info["COT_rise_fixed"] > result.info["COT_rise_adapted"] > 1


def test_fig5_5_7_8(drawn, tmp_path):
    r5 = drawn("fig5_5")
    _check(r5, tmp_path, "fig5_5", 6)
    assert set(r5.info) == {"mu_rel=1", "mu_rel=10000"}
    _check(drawn("fig5_7"), tmp_path, "fig5_7", 6)
    r8 = drawn("fig5_8")
    _check(r8, tmp_path, "fig5_8", 1)
    low, high = r8.info["D_I_share_low_mu"]["0.5"], r8.info["D_I_share_high_mu"]["0.5"]
    assert low > high  # internal friction dominates at low viscosity


def test_fig5_7_breaks_the_optimal_line_where_the_optimum_switches_branch(products):
    vw = products["viscosity_waveform"].copy()
    assert "opt_switch" in vw and "opt_unique" in vw  # the analysis tracks the branch
    mu = vw["mu_rel"].values
    vw["opt_switch"] = vw["opt_switch"] & False
    vw["opt_switch"].loc[{"mu_rel": mu[2], "level": 0.5}] = True
    vw["opt_unique"] = vw["opt_unique"] | True
    vw["opt_unique"].loc[{"mu_rel": mu[1], "level": 0.5}] = False
    result = optimal_waveforms.fig5_7({"viscosity_waveform": vw}, {})
    assert result.info["optimum_branch_switches"] == [{"mu_rel": mu[2], "level": 0.5}]
    assert result.info["optimum_not_unique"] == [{"mu_rel": mu[1], "level": 0.5}]
    ax_d = result.fig.axes[3]
    assert "another local minimum" in result.fig.get_supxlabel()
    colour = matplotlib.colors.to_hex(
        chapter5_common.level_colours(vw["level"].values)[list(vw["level"].values).index(0.5)]
    )
    lines = [ln for ln in ax_d.get_lines() if matplotlib.colors.to_hex(ln.get_color()) == colour]
    solid = [ln for ln in lines if ln.get_linestyle() == "-"]
    assert [len(ln.get_xdata()) for ln in solid] == [2, len(mu) - 2]  # broken at the switch
    open_markers = [ln for ln in lines if ln.get_marker() == "o" and ln.get_markerfacecolor() == "white"]
    assert [list(ln.get_xdata()) for ln in open_markers] == [[mu[1]]]


def test_fig5_6_counts_a_failed_rerun(drawn, tmp_path):
    result = drawn("fig5_6")
    _check(result, tmp_path, "fig5_6", 4)
    assert result.n_failed == 1
    assert [p["label"].split(",")[0] for p in result.info["points"]] == [
        "fastest",
        "fastest",
        "most efficient",
        "most efficient",
    ]


def test_ext5_pareto_states_its_answer(products, drawn, tmp_path):
    pa = products["pareto"]
    result = drawn("ext5_pareto")
    _check(result, tmp_path, "ext5_pareto", 1)
    assert result.info["sites"] == ["characteristic"]
    title = result.fig._suptitle.get_text()
    take = result.info["takeaway"]
    assert title.startswith(result.info["question"] + "\n") and take["text"] in title
    # the cheaper single strategy is named per target speed, from the drawn ratios (the grids' fronts)
    speed, targets = pa["speed"].values, pa["target"].values
    for t in targets:
        diffs = []
        for case in pa["case"].values:
            sub = pa["front_COT"].sel(site="characteristic", case=case)
            at = {}
            for s in ("frequency", "waveform"):
                full = sub.sel(strategy=s).values / sub.sel(strategy="joint").values
                ok = np.isfinite(full)
                at[s] = np.interp(t, speed[ok], full[ok], left=np.nan, right=np.nan)
            diffs.append(at["frequency"] - at["waveform"])
        diffs = np.array(diffs)
        expected = "frequency" if (diffs < -0.01).all() else "waveform" if (diffs > 0.01).all() else "tie"
        assert take["cheaper_single"][f"{t:g}"] == {"characteristic": expected}
    assert "BMR = 0.1" in title and r"\lambda_0 = 1" in title and "U_\\mathrm{top}" in title
    ax = result.fig.axes[0]
    assert "Fig 5.1" in ax.get_title(loc="left")  # the characteristic point of Fig 5.1 beside the grid point
    # strategies are ratios to the joint front: ≥ 1 up to the grid interpolation
    for key, values in result.info["ratio_to_joint_at_targets"]["characteristic"].items():
        if key.startswith(("frequency", "waveform")):
            assert all(v is None or v >= 1 - 1e-9 for v in values), key
    # the legend sits outside the data area
    legend = result.fig.legends[0]
    # every saving and ratio says what it is computed from: the title's savings and the lines are the grids'
    # fronts, the stars the refined optima over the joint grid front (drawn at 1 and labelled so: no star is
    # "below the refined front"), and the product's gains are of the refined optima
    assert take["basis"] == "grid fronts" and "Answer on the grids' fronts (lines)" in title
    stars = any(k.startswith("refined_joint/") for k in result.info["ratio_to_joint_at_targets"]["characteristic"])
    assert ("Refined by simulation (stars)" in title) == stars  # the refined gains only where stars are drawn
    labels = [t.get_text() for t in legend.get_texts()]
    assert "joint optimum: grid front (ratio 1)" in labels and not any("refined front" in t for t in labels)
    assert {"refined joint optimum, with BMR", "refined joint optimum, without BMR"} <= set(labels)
    assert "joint" in ax.get_ylabel() and "grid" in ax.get_ylabel()
    assert set(result.info["bases"]) == {
        "ratio_to_joint_at_targets",
        "takeaway",
        "gain_vs_frequency",
        "gain_vs_waveform",
    }
    assert "refined joint optimum" in result.info["bases"]["gain_vs_frequency"]
    # the sidecar's gains are the product's (refined basis), the ratios' stars are refined over the grid front
    for case in pa["case"].values:
        key = f"characteristic/{case}"
        gain = pa["gain_frequency"].sel(site="characteristic", case=case).values
        np.testing.assert_allclose(result.info["gain_vs_frequency"][key], gain)
        joint = pa["front_COT"].sel(site="characteristic", case=case, strategy="joint").values
        star = pa["refined_COT"].sel(site="characteristic", case=case).values / np.interp(targets, speed, joint)
        drawn_star = result.info["ratio_to_joint_at_targets"]["characteristic"].get(f"refined_joint/{case}")
        if drawn_star is not None:
            np.testing.assert_allclose(np.array(drawn_star, float), star)
    lay_out(result.fig)
    box, data = legend.get_window_extent(), ax.get_window_extent()
    assert box.y1 <= data.y0 or box.y0 >= data.y1


def _flat_until(front, speed):
    """The largest required speed at which a front still has its value at the slowest one (None: not flat)."""
    ok = np.flatnonzero(np.isfinite(front))
    last = None
    for i in ok:
        if abs(front[i] - front[ok[0]]) <= 1e-9 * abs(front[ok[0]]):
            last = i
        else:
            break
    return float(speed[last]) if last is not None and last > ok[0] else None


def test_ext5_pareto_fits_a_log_ratio_axis_to_the_target_speeds_and_explains_the_flat_ends(products, drawn):
    """Issue 18: the y range (up to the ratios of the slowest speeds, ~8 in the full configuration) squeezed
    the 3–30 % between the fronts near the targets, and the plateaus at small U/U_top were unexplained.
    The ratio axis is logarithmic and fitted to U/U_top ≥ lowest target − 0.2; the note says so, names what
    leaves the range, and explains the flat ends with the speeds below which the fronts are flat (read here
    from the fronts: frequency only without BMR, every strategy with BMR)."""
    pa = products["pareto"]
    result = drawn("ext5_pareto")
    ax = result.fig.axes[0]
    assert ax.get_yscale() == "log" and result.info["y_scale"] == "log"
    speed, targets = pa["speed"].values, pa["target"].values
    fit_from = targets.min() - 0.2
    top, whole = 1.0, 1.0
    for case in pa["case"].values:
        joint = pa["front_COT"].sel(site="characteristic", case=case, strategy="joint").values
        for strategy in ("frequency", "waveform"):
            ratio = pa["front_COT"].sel(site="characteristic", case=case, strategy=strategy).values / joint
            top = max(top, np.nanmax(np.where((speed >= fit_from - 1e-9) & (speed <= 1 + 1e-9), ratio, np.nan)))
            whole = max(whole, np.nanmax(np.where((speed >= targets.min() - 0.45) & (speed <= 1), ratio, np.nan)))
    assert ax.get_ylim()[1] == pytest.approx(max(1.1, 1.05 * top))
    note = result.fig.legends[0].get_title().get_text()
    assert note == result.info["note"]
    assert rf"y: log scale fitted to $U/U_\mathrm{{top}}$ ≥ {fit_from:g}" in note
    if whole > ax.get_ylim()[1]:
        assert f"(up to {whole:.1f} at" in note  # what leaves the range is named with its largest ratio
    assert "a front is the cheapest gait at least that fast" in note
    flat = {"no BMR": [], "BMR": []}
    for case in flat:
        for strategy in ("frequency",) if case == "no BMR" else ("frequency", "waveform", "joint"):
            end = _flat_until(pa["front_COT"].sel(site="characteristic", case=case, strategy=strategy).values, speed)
            if end is not None:
                flat[case].append(end)
    one_line = " ".join(note.split())
    for case, ends in flat.items():
        if ends:
            expected = f"{min(ends):.2f}" if np.isclose(min(ends), max(ends)) else f"{min(ends):.2f}–{max(ends):.2f}"
            assert rf"$U/U_\mathrm{{top}}$ = {expected}" in one_line, (case, expected)
    assert flat["BMR"], "the synthetic fronts with BMR are flat below their cheapest gait"


def test_catalogue_declares_every_chapter5_output():
    from undulate.pipeline.catalogue import analysis_product, chapter5, figure, resolve

    ids = {f.id for f in chapter5.FIGURES}
    assert ids == {f"fig5_{i}" for i in range(1, 9)} | {"ext5_pareto"}
    assert not figure("ext5_pareto").in_thesis
    for fig in chapter5.FIGURES:
        assert callable(resolve(fig.draw)) and fig.caption
    for product in chapter5.ANALYSES:
        assert callable(resolve(product.compute))
    assert analysis_product("s5_optima_points").inputs["viscosity_waveform"].kind == "analysis"
    assert chapter5.DEPENDENT_SWEEPS[0].source == "s5_optima_points"


def test_products_carry_units_and_long_names(products):
    for name in (
        "frequency_modulation",
        "waveform_modulation",
        "frequency_waveform",
        "frequency_adaptation",
        "viscosity_waveform",
        "s5_optima_points",
        "pareto",
    ):
        ds = products[name]
        for var in ds.data_vars:
            assert "long_name" in ds[var].attrs, (name, var)
            assert "units" in ds[var].attrs, (name, var)
        assert math.isfinite(float(ds[list(ds.data_vars)[0]].astype(float).mean(skipna=True)))


def test_headline_rows_measure_the_synthetic_optima(products):
    rows = ex5.headline(products, {})
    table = {
        str(q): (bool(p), float(r), str(n))
        for q, p, r, n in zip(
            rows["quantity"].values, rows["passed"].values, rows["reproduced"].values, rows["note"].values
        )
    }
    assert rows.sizes["row"] >= 50
    passed, value, _ = table["λ0,max at (a_c, b_c)"]
    assert passed and value == pytest.approx(1.1, abs=0.02)  # the synthetic optimum
    # the synthetic c0,max moves to 1.75 at high viscosity, outside the c0 ≤ 1.6 grid: an honest fail,
    # grid-limited because the product flags the fastest waveform on the c0 = 1.6 edge
    passed, value, note = table["c0,max at 1e4 µ0"]
    assert not passed and value == pytest.approx(1.6) and "E25" in note and "c0 = 1.6 (max)" in note
    verdict = dict(zip(rows["quantity"].values, rows["verdict"].values))
    assert verdict["c0,max at 1e4 µ0"] == "grid-limited"
    assert verdict["c0,max at µ0"] == "reproduced"


def test_fig5_6_names_an_optimum_bounded_by_the_shape_grid(products, tmp_path):
    vw = products["viscosity_waveform"].copy()
    edge = vw["fastest_grid_edge"].values.copy()
    edge[-1] = "c0 = 2.4 (max)"
    vw["fastest_grid_edge"] = (vw["fastest_grid_edge"].dims, edge)
    points = ch5.s5_optima_points({"viscosity_waveform": vw}, {})
    edges = json.loads(points.attrs["grid_edge"])
    labels = [str(v) for v in points["label"].values]
    assert [e for e, lab in zip(edges, labels) if e] == ["c0 = 2.4 (max)"]
    assert labels[edges.index("c0 = 2.4 (max)")].startswith("fastest, mu/mu0 = 10000")
    result = viscosity.fig5_6({"S5_optima": products["S5_optima"], "s5_optima_points": points}, {})
    titles = [ax.get_title() for ax in result.fig.axes if ax.get_title()]
    assert sum("on the grid edge c0 = 2.4 (max)" in t for t in titles) == 1
    assert [p["grid_edge"] for p in result.info["points"]].count("c0 = 2.4 (max)") == 1


def test_the_flatness_row_of_fig5_7f_says_what_it_ruled_out(products):
    vw = products["viscosity_waveform"].copy()
    # lines that rise by 0.18 over µ, as the full S5 run's do: the row misses and lists what was ruled out
    rise = xr.DataArray(np.linspace(0.0, 0.18, vw.sizes["mu_rel"]), dims="mu_rel")
    vw["opt_COT_rel"] = xr.full_like(vw["opt_COT_rel"], 0.5) + rise
    rows = {r.quantity: r for r in ex5.rows_viscosity_waveform(vw)}
    row = rows["largest spread of COT_opt/COT_max over µ (any level)"]
    assert row.reproduced == pytest.approx(0.18) and row.verdict == "missed"
    assert "approximately horizontal" in row.note and "ruled out: branch switches" in row.note
    assert "0.990 U_max" in row.note and "not diagnosed" not in row.note


def test_power_limited_rows_read_rapidly_once_for_a_max_and_lambda_max(products):
    # §5.2.2 "Amax decreases rapidly with f, mirrored by a rapid increase in λmax": one amount, 10 %, for both
    fw = products["frequency_waveform"].copy(deep=True)
    limited = fw["power_limited"].values.astype(bool)
    capped = list(fw["limit"].values).index("capped")
    limited[capped, -2:] = True
    fw["power_limited"] = (fw["power_limited"].dims, limited)
    lam, A = fw["fastest_lam_mean"].values, fw["fastest_A_mean"].values
    onset = fw.sizes[fw["power_limited"].dims[-1]] - 3
    for lam_ratio, A_ratio, verdicts in (
        (1.07, 0.85, ("reproduced", "missed")),
        (1.15, 0.95, ("missed", "reproduced")),
    ):
        lam[capped, -1], A[capped, -1] = lam[capped, onset] * lam_ratio, A[capped, onset] * A_ratio
        fw["fastest_lam_mean"] = (fw["fastest_lam_mean"].dims, lam.copy())
        fw["fastest_A_mean"] = (fw["fastest_A_mean"].dims, A.copy())
        rows = {r.quantity: r for r in ex5.rows_frequency_waveform(fw)}
        a_row = rows["A_max at the highest f over A_max before the power limit"]
        lam_row = rows["λ_max at the highest f over λ_max before the power limit"]
        assert (a_row.verdict, lam_row.verdict) == verdicts
        assert a_row.tolerance == "in [0, 0.9]" and lam_row.tolerance == "in [1.1, inf]"
        assert "mirrored" in lam_row.note


@pytest.mark.parametrize(
    "name, inputs, n_boxes",
    [
        ("fig5_1", "frequency_modulation", 4),
        ("fig5_2", "waveform_modulation", 5),
        ("fig5_3", "frequency_waveform", 2),
        ("fig5_4", "frequency_adaptation", 3),
        ("fig5_5", "viscosity_waveform", 4),
        ("fig5_7", "viscosity_waveform", 2),
    ],
)
def test_legends_and_labels_cover_no_line_or_marker(drawn, name, inputs, n_boxes):
    """Issue 18: legends and notes over data (5.1E's BMR title under the f_min line, 5.2F's legend on the
    U_min line, 5.5F's COT_max label on the red squares, 5.7A's legend on the c lines)."""
    assert INPUTS[name] == (inputs,)
    fig = drawn(name).fig
    checked = 0
    for ax, artist, text in boxes_inside(fig):
        assert covered(ax, box_of(artist)) == [], (name, text, covered(ax, box_of(artist)))
        checked += 1
    assert checked >= n_boxes


def test_fig5_1B_names_f_max_and_does_not_call_a_line_end_a_maximum(products, drawn):
    fm = products["frequency_modulation"]
    legend = drawn("fig5_1").fig.axes[1].get_legend()
    assert any(t.get_text().startswith(r"$f_\mathrm{max}$ =") for t in legend.get_texts())
    at_end = fm.copy()
    at_end["f_max_reason"] = ((), "maximum at the upper end of the frequency line")
    legend = frequency.fig5_1({"frequency_modulation": at_end}, {}).fig.axes[1].get_legend()
    assert any("no maximum" in t.get_text() for t in legend.get_texts())


def test_fig5_1_names_its_characteristic_point_and_compares_f_max_and_U_max_with_the_thesis(products, drawn):
    """Issue 18: the figure did not say which characteristic point it uses (full configuration (8.66, 0.027),
    the U*/U*max = 0.95 crossing of the line) nor compare f_max = 5.6 f_c and U_max = 2.75 U_c with the
    thesis's ≈ 5 and ≈ 2.4 (§5.2.1).  A's title names (a_c, b_c) and how it was chosen, from the analysis;
    B's legend gives both ratios beside the thesis's, and a marker sits at the peak."""
    fm = products["frequency_modulation"]
    fig = drawn("fig5_1").fig
    title = fig.axes[0].get_title(loc="left")
    assert f"= ({fm.attrs['a_c']:.3g}, {fm.attrs['b_c']:.3g})" in title and fm.attrs["x_c_note"] in title
    f_max, U_max = float(fm["f_max"]), float(fm["U_max_rel"])
    texts = [t.get_text() for t in fig.axes[1].get_legend().get_texts()]
    assert rf"$f_\mathrm{{max}}$ = {f_max:.3g} $f_c$ (thesis ≈ 5)" in texts
    assert rf"$U_\mathrm{{max}}$ = {U_max:.3g} $U_c$ (thesis ≈ 2.4)" in texts
    twin = next(ax for ax in fig.axes if ax is not fig.axes[1] and ax.bbox.bounds == fig.axes[1].bbox.bounds)
    peaks = [ln for ln in twin.get_lines() if ln.get_marker() == "D"]
    assert len(peaks) == 1 and (peaks[0].get_xdata()[0], peaks[0].get_ydata()[0]) == (f_max, U_max)
    # the numbers come from the product: another characteristic point is named as such
    moved = fm.copy()
    moved.attrs.update(a_c=2.0, b_c=0.5, x_c_note="a chosen point")
    title = frequency.fig5_1({"frequency_modulation": moved}, {}).fig.axes[0].get_title(loc="left")
    assert "= (2, 0.5)" in title and "a chosen point" in title


@pytest.mark.parametrize(
    "name, inputs, panels", [("fig5_2", "waveform_modulation", [4]), ("fig5_5", "viscosity_waveform", [4, 5])]
)
def test_the_cheapest_cross_and_the_optimal_squares_both_show(drawn, name, inputs, panels):
    """Issue 18: the red cross of the most cost-effective waveform hid under the red squares of the
    speed levels' optima (5.2E, 5.5E/F), and once drawn above them on its halo it hid the square it sits
    on: the cross is drawn on a white halo and the open squares over it (the cross shows through)."""
    assert INPUTS[name] == (inputs,)
    fig = drawn(name).fig
    for k in panels:
        lines = fig.axes[k].get_lines()
        squares = [ln for ln in lines if ln.get_marker() == "s"]
        crosses = [
            ln
            for ln in lines
            if ln.get_marker() == "x" and matplotlib.colors.same_color(ln.get_color(), chapter5_common.RED)
        ]
        assert squares and len(crosses) == 1, (name, k)
        assert all(ln.get_markerfacecolor() == "none" for ln in squares)
        assert crosses[0].get_zorder() < min(ln.get_zorder() for ln in squares)
        assert crosses[0].get_path_effects()  # the halo


@pytest.mark.parametrize(
    "name, inputs",
    [
        ("fig5_1", "frequency_modulation"),
        ("fig5_2", "waveform_modulation"),
        ("fig5_3", "frequency_waveform"),
        ("fig5_4", "frequency_adaptation"),
        ("fig5_5", "viscosity_waveform"),
        ("fig5_7", "viscosity_waveform"),
        ("fig5_8", "viscosity_waveform"),
    ],
)
def test_no_literal_underscore_in_the_figure_texts(drawn, name, inputs):
    """Issue 18: 'literal f_c with an underscore' (5.7's header read A_max, c_max, COT_opt/COT_max)."""
    from figures.texts import plain_underscores

    assert INPUTS[name] == (inputs,)
    assert plain_underscores(drawn(name).fig) == []


def test_fig5_4_maps_name_their_path_markers(drawn):
    """Issue 18 (a reader without the README): the dots, triangles and the ring of the (a, b) paths on
    the maps of 5.4B/D are named in a legend on each map."""
    fig = drawn("fig5_4").fig
    for k in (1, 3):  # B and D
        legend = fig.axes[k].get_legend()
        texts = [t.get_text() for t in legend.get_texts()]
        assert texts[:2] == ["fixed f", "adapted f"] and texts[2].startswith("start")


def test_fig5_5_states_its_c0_range_and_the_fastest_waveforms_beside_the_thesis(products, drawn):
    vw = products["viscosity_waveform"]
    fig = drawn("fig5_5").fig
    note = fig._supxlabel.get_text()
    y = vw.attrs.get("shape_y", "c0")
    assert f"{float(vw[y].min()):g}–{float(vw[y].max()):g}" in note and "docs/CHOICES.md" in note
    for mu in vw["mu_map"].values:
        sub = vw.sel(mu_map=mu).sel(mu_rel=mu)
        assert f"({float(sub['fastest_lam0']):.2f}, {float(sub['fastest_c0']):.2f})" in note
    assert "(thesis (1.13, 1.40))" in note
