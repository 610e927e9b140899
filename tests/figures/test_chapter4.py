"""Chapter 4 figures drawn from synthetic inputs built through the Chapter 4 analysis functions.

The synthetic plane has every regime (I, IIa, IIb, III), a region without wavelength (a > 10^3) and
one failed point; the example and regime-point sweeps carry travelling curvature waves whose
amplitude, phase and wavelength are set per point.  Each test checks the panels, the headline
numbers in ``info`` (against the inputs) and writes a PNG.
"""

import math

import numpy as np
import pytest
import xarray as xr

from figures.overlap import box_of, boxes_inside, covered
from figures.shared import Drawn, on_declared_inputs, outside_fingerprint
from undulate.analysis.expectations import chapter4 as expectations
from undulate.analysis.products import chapter4 as analysis
from undulate.figures.chapter4 import basal_metabolism, energetics, kinematics
from undulate.figures.chapter4 import common as chapter4_common
from undulate.pipeline import catalogue

A0 = 2 * math.pi
FAILED = (2, 3)


def synthetic_plane():
    a = np.logspace(-2, 4, 13)
    b = np.logspace(-3, 0, 7)
    A, B = np.meshgrid(a, b, indexing="ij")
    damping = 1 / ((1 + A / 30) * (1 + 3 * B))
    U = 0.1 * damping
    W = (1 + B) / np.sqrt(A)
    share = B / (B + 1e-3 * A)
    status = np.zeros(A.shape, dtype=np.int8)
    status[FAILED] = 2
    nan_if_failed = np.where(status == 0, 1.0, np.nan)
    sweep = xr.Dataset(
        {
            "U": (("a", "b"), U * nan_if_failed),
            "W": (("a", "b"), W * nan_if_failed),
            "D_I": (("a", "b"), -share * W * nan_if_failed),
            "D_F": (("a", "b"), -(1 - share) * W * nan_if_failed),
            "status": (("a", "b"), status),
        },
        coords={"a": a, "b": b},
        attrs={"A0": A0, "lam0": 1.0, "c0": 1.0},
    )
    A_mean = A0 * np.sqrt(damping)
    lam = np.where(A > 1e3, np.nan, 1 - 0.2 * A / (A + 100))
    kin = xr.Dataset(
        {
            "f": (("a", "b"), np.ones_like(A)),
            "A_mean": (("a", "b"), A_mean),
            "A_std": (("a", "b"), A_mean * 0.4 * A / (A + 30)),
            "phase_lag_mean": (("a", "b"), 1.5 * (1 - damping)),
            "phase_lag_std": (("a", "b"), 1e-4 + 0.5 * A / (A + 100)),
            "lam_mean": (("a", "b"), lam),
            "lam_std": (("a", "b"), 0.1 * lam * A / (A + 100)),
            "status": (("a", "b"), status),
        },
        coords={"a": a, "b": b},
    )
    return sweep, kin


def wave_run(t, s, amplitude, phase, lam, transverse):
    """Fields of a steadily travelling wave (dims t, s)."""
    arg = 2 * np.pi * (s[None, :] / lam - t[:, None])
    kappa = amplitude * np.sin(arg - phase)
    kappa0 = A0 * np.sin(2 * np.pi * (s[None, :] - t[:, None]))
    r2 = transverse * np.sin(arg - phase)
    r3 = s[None, :] - 0.05 * t[:, None]
    return {"kappa": kappa, "kappa0": kappa0, "r2": r2, "r3": r3}


def point_sweep(points, labels=None, t_end=5.0, dt=0.01, n_s=41):
    t = np.round(np.arange(0, t_end + dt / 2, dt), 10)
    s = np.linspace(0, 1, n_s)
    fields = [wave_run(t, s, **p["wave"]) for p in points]
    data = {name: (("point", "t", "s"), np.stack([f[name] for f in fields])) for name in fields[0]}
    ds = xr.Dataset(
        data,
        coords={"t": t, "s": s, "a": ("point", [p["a"] for p in points]), "b": ("point", [p["b"] for p in points])},
        attrs={"A0": A0, "lam0": 1.0},
    )
    ds["status"] = ("point", np.zeros(len(points), dtype=np.int8))
    if labels is not None:
        ds["label"] = ("point", np.array(labels, dtype=object))
    return ds


@pytest.fixture(scope="module")
def inputs():
    sweep, kin = synthetic_plane()
    reg = analysis.regimes({"sweep": sweep, "kinematics": kin}, {})
    examples = point_sweep(
        [
            {"a": 1.0, "b": 0.01, "wave": dict(amplitude=A0, phase=0.05, lam=1.0, transverse=0.1)},
            {"a": 300.0, "b": 0.01, "wave": dict(amplitude=0.6 * A0, phase=0.65, lam=0.8, transverse=0.06)},
        ]
    )
    points = analysis.regime_points({"regimes": reg}, {})
    amplitudes = {"I": 0.12, "IIa": 0.09, "IIb": 0.05, "III": 0.005}
    snapshots_in = point_sweep(
        [
            {
                "a": float(a),
                "b": float(b),
                "wave": dict(amplitude=A0 * amplitudes[lab] / 0.12, phase=0.1, lam=1.0, transverse=amplitudes[lab]),
            }
            for a, b, lab in zip(points["a"].values, points["b"].values, points["label"].values)
        ],
        labels=list(points["label"].values),
    )
    return {
        "regimes": reg,
        "energetics": analysis.energetics({"sweep": sweep}, {}),
        "bmr_scan": analysis.bmr_scan({"sweep": sweep, "regimes": reg}, {"n_bmr": 3}),
        "example_profiles": analysis.example_profiles({"examples": examples}, {}),
        "regime_snapshots": analysis.regime_snapshots({"points": snapshots_in}, {}),
    }


@pytest.fixture(scope="module")
def drawn(inputs):
    """``drawn(name)``: the FigureResult of figure ``name`` on the inputs its catalogue entry declares,
    drawn once per module and shared by the tests that only inspect it (a test that changes a figure or
    its inputs draws its own)."""
    results = Drawn(on_declared_inputs(inputs))
    yield results
    results.close()


def panel_letters(fig):
    """The bold letters style.label_panels puts just outside the top-left corner of each panel."""
    return sorted(
        t.get_text()
        for ax in fig.axes
        for t in ax.texts
        if t.get_fontweight() == "bold" and np.allclose(t.get_position(), (-0.02, 1.02))
    )


def save(result, tmp_path, name):
    """Write the PNG at a low resolution (the test checks that it renders, not how sharply)."""
    import matplotlib.pyplot as plt

    path = tmp_path / f"{name}.png"
    result.fig.savefig(path, dpi=50)
    plt.close(result.fig)
    assert path.stat().st_size > 5_000
    return path


def test_fig4_2_phase_lag(drawn, tmp_path):
    result = drawn("fig4_2")
    assert panel_letters(result.fig) == list("ABCDEF")
    example = result.info["example"]
    assert (example["a"], example["b"]) == (300.0, 0.01)
    # κ = A sin(2π(s/λ − t) − ϑ) lags κ0 = A0 sin(2π(s − t)) by 2π s (1/λ − 1) − ϑ at s (λ = 0.8, ϑ = 0.65)
    assert example["phase_lag_mid_rad"] == pytest.approx(2 * np.pi * 0.5 * (1 / 0.8 - 1) - 0.65, abs=0.01)
    assert example["spectrum_peak_f_at_mid"] == pytest.approx(1.0)
    assert result.n_failed == 1
    save(result, tmp_path, "fig4_2")


def test_fig4_3_amplitude(drawn, tmp_path):
    result = drawn("fig4_3")
    assert panel_letters(result.fig) == list("ABCDEF")
    assert result.info["cross"]["A_mean_over_A0"] == pytest.approx(1.0, abs=0.01)
    assert result.info["star"]["A_mean_over_A0"] == pytest.approx(0.6, abs=0.01)
    assert result.info["spread_normalisation"] == "mean"
    save(result, tmp_path, "fig4_3")


def test_fig4_4_wavelength(drawn, tmp_path):
    result = drawn("fig4_4")
    assert panel_letters(result.fig) == list("ABCDEF")
    assert result.info["cross"]["lam_mean"] == pytest.approx(1.0, abs=0.01)
    assert result.info["star"]["lam_mean"] == pytest.approx(0.8, abs=0.01)
    # one cutoff in the figure: the examples' λ̄ band is that of the maps (the per-point kinematics' default)
    from undulate.analysis import waves

    assert result.info["s_cut"] == waves.DEFAULT_OPTIONS["s_cut"]
    assert result.info["cross"]["s_cut"] == result.info["star"]["s_cut"] == result.info["s_cut"]
    labels = [ax.get_ylabel() for ax in result.fig.axes]
    assert sum(rf"$s \leq {result.info['s_cut']:g}$" in lab for lab in labels) == 2  # both map colour bars
    assert result.info["n_without_wavelength"] >= 2 * 7  # a = 10^3.5, 10^4 columns
    save(result, tmp_path, "fig4_4")


def test_fig4_4_spline_stops_at_the_data_and_outliers_do_not_set_the_colours(inputs):
    ex = inputs["example_profiles"].copy(deep=True)
    on_line = ex["zero_isoline"].values[0] >= 0
    ex["zero_isoline"].values[0][on_line & (ex["zero_s"].values[0] > 0.8)] = -1  # no isoline points past 0.8
    reg = inputs["regimes"].copy(deep=True)
    lam = reg["lam_rel"].values
    lam[np.unravel_index(np.nanargmax(lam), lam.shape)] = 1.77  # one isolated outlier (as near 10^3.9)
    result = kinematics.fig4_4({**inputs, "example_profiles": ex, "regimes": reg}, {})
    lo, hi = result.info["cross"]["spline_drawn_over_s"]
    assert hi <= 0.8 + 1e-9
    fit = [ln for ln in result.fig.axes[2].get_lines() if ln.get_label() == "B-spline fit"][0]
    drawn = np.asarray(fit.get_xdata())[np.isfinite(np.asarray(fit.get_ydata(), float))]
    assert drawn.max() <= 0.8 + 1e-9
    limits = result.info["colour_limits"]["E"]
    assert limits["clipped"] and limits["levels"][1] < 1.77
    assert "percentile" in limits["rule"]


def test_fig4_4_needs_the_example_runs(inputs):
    with pytest.raises(ValueError, match="no example run"):
        kinematics.fig4_4(inputs, {"star": [1000.0, 0.1]})


def test_fig4_5_and_4_6_regimes(drawn, tmp_path):
    r5 = drawn("fig4_5")
    assert panel_letters(r5.fig) == list("ABCD")
    assert set(r5.info["regime_counts"]) == {"I", "II", "III"}
    assert sum(r5.info["regime_counts"].values()) == 13 * 7 - 1  # the failed point is not classified
    r6 = drawn("fig4_6")
    assert panel_letters(r6.fig) == list("ABCDE")
    assert {"Ia", "IIa", "IIb", "III"} <= set(r6.info["regime_counts"])
    save(r5, tmp_path, "fig4_5")
    save(r6, tmp_path, "fig4_6")


def test_fig4_7_snapshots(drawn, tmp_path):
    result = drawn("fig4_7")
    assert panel_letters(result.fig) == list("ABCDE")
    widths = {k: v["half_width"] for k, v in result.info["points"].items()}
    assert widths["I"] == pytest.approx(0.12, rel=0.02) and widths["III"] == pytest.approx(0.005, rel=0.05)
    ylims = {tuple(np.round(ax.get_ylim(), 9)) for ax in result.fig.axes if ax.get_xlabel().startswith("$r_3")}
    assert len({round(hi - lo, 9) for lo, hi in ylims}) == 1  # the same vertical range in B–E
    save(result, tmp_path, "fig4_7")


def _drawn_class(ax, point):
    """Label of the regime cell drawn under ``point`` (plotting coordinates) in a categorical map panel."""
    from matplotlib.collections import QuadMesh

    (mesh,) = [c for c in ax.collections if isinstance(c, QuadMesh)]
    corners = mesh.get_coordinates()  # (ny + 1, nx + 1, 2) cell corners
    ix = int(np.searchsorted(corners[0, :, 0], point[0])) - 1
    iy = int(np.searchsorted(corners[:, 0, 1], point[1])) - 1
    value = np.ma.getdata(mesh.get_array()).reshape(corners.shape[0] - 1, corners.shape[1] - 1)[iy, ix]
    return [t.get_text() for t in mesh.colorbar.ax.get_yticklabels()][int(round(value))]


@pytest.mark.parametrize("figure", ["fig4_5", "fig4_6", "fig4_7", "fig4_8"])
def test_regime_cells_end_at_the_boundary_lines(inputs, drawn, figure):
    """Issue 18 (Fig 4.7A): the regime cells poked up to half a grid step past the U/Umax lines drawn over
    them.  A fifth of a grid step either side of the middle of every line segment (away from the failed
    point and the panel's edge), the cell drawn has the speed regime of its side of the line (the side
    where U/Umax, interpolated as the line is, lies above or below the line's level)."""
    from scipy.interpolate import RegularGridInterpolator

    from undulate.analysis.regimes import contour_segments

    result = drawn(figure)
    reg = inputs["regimes"]
    ax = {"fig4_5": 3, "fig4_6": 4, "fig4_7": 0, "fig4_8": 0}[figure]
    ax = [a for a in result.fig.axes if a.get_label() != "<colorbar>"][ax]
    log_a, log_b = np.log10(reg["a"].values), np.log10(reg["b"].values)
    u_rel = RegularGridInterpolator((log_a, log_b), reg["U_rel"].transpose("a", "b").values)
    step = 0.5  # decades between the synthetic plane's points in both a and b
    failed = np.array([log_a[FAILED[0]], log_b[FAILED[1]]])
    speed = {"I": "I", "Ia": "I", "Ib": "I", "II": "II", "IIa": "II", "IIb": "II", "III": "III"}
    checked = 0
    for name, level, (above, below) in (
        ("U_upper", reg.attrs["upper"], ("I", "II")),
        ("U_lower", reg.attrs["lower"], ("II", "III")),
    ):
        for piece in contour_segments(reg, name):
            for v0, v1 in zip(piece[:-1], piece[1:]):
                middle, d = (v0 + v1) / 2, v1 - v0
                if np.hypot(*(middle - failed)) < 1.5 * step or not (
                    -1.8 < middle[0] < 3.8 and -2.8 < middle[1] < -0.2
                ):
                    continue
                normal = np.array([-d[1], d[0]]) / np.hypot(*d)
                for end in (middle + 0.2 * step * normal, middle - 0.2 * step * normal):
                    expected = above if float(u_rel(end)[0]) > level else below
                    assert speed[_drawn_class(ax, end)] == expected, (figure, name, middle, end)
                checked += 1
    assert checked >= 10


def test_fig4_8_energies(inputs, drawn, tmp_path):
    result = drawn("fig4_8")
    assert panel_letters(result.fig) == list("ABCDEF")
    en = inputs["energetics"]
    assert result.info["W_span_decades"] == pytest.approx(en.attrs["W_span_decades"])
    assert set(result.info["arrows"]) == {"B_decreasing_from", "xi_increasing_from"}
    assert result.n_failed == 1
    save(result, tmp_path, "fig4_8")


def test_fig4_9_bmr(drawn, tmp_path):
    result = drawn("fig4_9")
    assert panel_letters(result.fig) == list("ABCDE")
    assert set(result.info["panels"]) == {"0.1", "10"}
    assert result.info["b_line"] == pytest.approx(10**-2.5)
    assert "absolute" in result.info["bmr_normalisation"]
    save(result, tmp_path, "fig4_9")


def test_video4_1_frames(inputs, tmp_path):
    from matplotlib.animation import PillowWriter

    result = basal_metabolism.video4_1(inputs, {"fps": 2})
    assert result.animation is not None and result.info["n_frames"] == 3
    path = tmp_path / "video4_1.gif"
    result.animation.save(str(path), writer=PillowWriter(fps=result.fps), dpi=40)
    assert path.stat().st_size > 5_000


def test_video4_1_shows_every_few_bmr_when_asked_for_fewer_frames_the_first_and_last_always(inputs):
    full = basal_metabolism.video4_1(inputs, {"fps": 2})
    n = full.info["n_frames"]
    assert n == 3 and list(full.animation.new_frame_seq()) == [0, 1, 2]  # by default one frame per BMR*
    fewer = basal_metabolism.video4_1(inputs, {"fps": 2, "frames": 1})
    assert list(fewer.animation.new_frame_seq()) == [0, n - 1] and fewer.info["n_frames"] == 2
    # the sidecar's minima are those of the frames shown
    for key in ("COT_min_at", "COT_min_on_grid_edge"):
        np.testing.assert_array_equal(fewer.info[key], [full.info[key][k] for k in (0, n - 1)])


def test_video4_1_rescales_the_met_map_per_frame_and_labels_a_dashed_b_line(inputs):
    result = basal_metabolism.video4_1(inputs, {"fps": 2})
    fig = result.fig
    met_axis = [ax for ax in fig.axes if "MET" in ax.get_ylabel() and "frame" in ax.get_ylabel()]
    assert len(met_axis) == 1
    limits = []
    for k in range(result.info["n_frames"]):
        result.animation._func(k)
        limits.append(tuple(np.round(met_axis[0].get_ylim(), 6)))
        map_b = [ax for ax in fig.axes if ax.get_title(loc="right").startswith("$a_")][0]
        b_lines = [
            ln
            for ln in map_b.get_lines()
            if len(ln.get_ydata()) == 2
            and ln.get_ydata()[0] == ln.get_ydata()[1]
            and ln.get_color() == chapter4_common.OPTIMUM_COLOUR
        ]
        assert b_lines and all(ln.get_linestyle() == "--" for ln in b_lines)
        assert any(t.get_text().startswith("$b =") for t in map_b.texts)
    assert len(set(limits)) > 1  # the scale follows the frame (a fixed one left late frames uniform)


def test_fig4_8_marks_the_cot_minimum_and_fig4_9_names_both_normalisations(drawn):
    r8 = drawn("fig4_8")
    ax_f = [ax for ax in r8.fig.axes if any("COT" in t.get_text() and "min" in t.get_text() for t in ax.texts)]
    assert ax_f, "the COT minimum is annotated on panel F"
    r9 = drawn("fig4_9")
    labels = [ax.get_ylabel() for ax in r9.fig.axes]
    assert any("min,line" in lab for lab in labels) and any("min,map" in lab for lab in labels)
    assert "MET_opt_decades" in r9.info["narrative"]


def _cot_minimum_marks(fig):
    """(markers, notes) drawn at Fig 4.8F's COT* minimum: its red single-point lines and the notes naming it."""
    panel = [ax for ax in fig.axes if any("min" in t.get_text() and "COT" in t.get_text() for t in ax.texts)][0]
    marks = [
        ln for ln in panel.get_lines() if len(ln.get_xdata()) == 1 and ln.get_color() == chapter4_common.OPTIMUM_COLOUR
    ]
    notes = [t.get_text() for t in panel.texts if "min" in t.get_text() and "COT" in t.get_text()]
    return marks, notes


def test_fig4_8F_says_where_the_cot_minimum_is_and_that_it_sits_on_the_grid_edge(inputs, drawn):
    """Issue 18: the COT* minimum sits on the bottom edge of the b range (full configuration: a = 10^3.3,
    b = 10^-3), said only in Fig 4.9's footnote.  4.8F marks it with an open circle (a minimum of the grid,
    perhaps not of the map) and a note with its value, its place, the edge, and the thesis's bottom-right
    corner with what it costs on this map (the synthetic plane's minimum is on its bottom edge too)."""
    en = inputs["energetics"]
    assert en.attrs["COT_min_index_y"] == 0 and 0 < en.attrs["COT_min_index_x"] < en.sizes["a"] - 1
    result = drawn("fig4_8")
    marks, notes = _cot_minimum_marks(result.fig)
    assert len(marks) == 1 and len(notes) == 1
    assert marks[0].get_marker() == "o" and marks[0].get_markerfacecolor() == "none"
    np.testing.assert_allclose(
        [marks[0].get_xdata()[0], marks[0].get_ydata()[0]],
        np.log10([en.attrs["COT_min_at_x"], en.attrs["COT_min_at_y"]]),
    )
    note = notes[0]
    assert f"= {en.attrs['COT_min']:.3g} at $a = " in note and "$b = 10^{-3}$" in note
    assert "open circle: on the grid's bottom edge" in note and "may lie beyond it" in note
    cot = en["COT"].transpose("a", "b").values
    assert f"bottom-right corner: {100 * (cot[-1, 0] / np.nanmin(cot) - 1):.1f} % higher here" in note
    assert result.info["COT_min_on_grid_edges"] == ["bottom"] and result.info["COT_min_note"] == note


def test_fig4_8F_marks_an_interior_minimum_with_a_cross(inputs):
    """A minimum inside the grid keeps the filled cross and says nothing of an edge."""
    sweep, _ = synthetic_plane()
    b = sweep["b"]
    sweep["W"] = sweep["W"] * (1 + 0.02 / b)  # dearer at small b: the cheapest b is inside the range
    en = analysis.energetics({"sweep": sweep}, {})
    assert 0 < en.attrs["COT_min_index_y"] < en.sizes["b"] - 1
    result = energetics.fig4_8({**inputs, "energetics": en}, {})
    marks, notes = _cot_minimum_marks(result.fig)
    assert [m.get_marker() for m in marks] == ["x"]
    assert "edge" not in notes[0] and result.info["COT_min_on_grid_edges"] == []


def test_headline_rows_measure_the_synthetic_plane(inputs):
    table = expectations.headline(inputs, {"grid_note": "synthetic"})
    rows = {str(q): i for i, q in enumerate(table["quantity"].values)}
    passed, reproduced, notes = table["passed"].values, table["reproduced"].values, table["note"].values
    assert passed[rows["max |f − 1| over the (a, b) grid"]]  # f = 1 exactly
    i = rows["fraction of a > 10^3 points without λ̄"]
    assert reproduced[i] == 1.0 and passed[i]  # the synthetic λ is NaN exactly for a > 10^3
    i = rows["decades spanned by W"]
    assert reproduced[i] == pytest.approx(inputs["energetics"].attrs["W_span_decades"])
    verdicts = table["verdict"].values
    assert all("synthetic" in str(n) for n, v in zip(notes, verdicts) if v != "reproduced")
    assert not any(str(q).startswith("temporal") for q in rows)  # no Chapter 3 inputs, no Chapter 3 rows


@pytest.mark.parametrize("name, n_boxes", [("fig4_3", 2), ("fig4_4", 6), ("fig4_6", 1), ("fig4_8", 3), ("fig4_9", 3)])
def test_legends_and_labels_cover_no_line_or_marker(drawn, name, n_boxes):
    """Issue 18: labels over lines (4.8A's "B↓" on the homogeneous line, 4.9A/B's b-line value on the
    regime lines, 4.9E's legend on the a_opt line, 4.4C/D's legend crossed by the s_cut line)."""
    fig = drawn(name).fig  # drawn on the inputs its catalogue entry declares
    checked = 0
    for ax, artist, text in boxes_inside(fig):
        assert covered(ax, box_of(artist)) == [], (name, text, covered(ax, box_of(artist)))
        checked += 1
    assert checked >= n_boxes


def test_fig4_9_keeps_the_failed_point_note_beside_the_bmr_title(drawn):
    fig = drawn("fig4_9").fig  # drawn on its declared inputs, regimes and bmr_scan
    for ax in fig.axes[:2]:  # A and B
        assert "failed" in ax.get_title(loc="right") and "BMR" in ax.get_title(loc="left")


def test_fig4_8s_fingerprint_holds_every_function_its_drawing_runs(inputs):
    """Fig 4.8 calls helpers of four other modules (chapter4.regimes and .common, maps, style): the
    fingerprint follows them by name, and a profile of the drawing finds nothing it ran outside.  (The
    saves too: the slow test below, for every figure of the chapter.)"""
    assert outside_fingerprint("fig4_8", inputs) == []


@pytest.mark.slow
@pytest.mark.parametrize("fig_id", [f.id for f in catalogue.FIGURES if f.chapter == 4 and f.kind != "video"])
def test_every_chapter4_fingerprint_holds_what_drawing_and_saving_run(inputs, fig_id, tmp_path):
    assert outside_fingerprint(fig_id, inputs, tmp_path) == []
