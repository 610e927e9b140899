"""Chapter 3 figures draw the analysis products (numbers are tested in tests/analysis/test_chapter3.py).

Each test renders through the registry (``render_figure`` from named files, ``draw_figure`` from
Datasets), checks the panels, the sidecar and that the figure reports the analysis' numbers
unchanged, and writes the images to tmp_path.
"""

import json

import numpy as np
import pytest
import xarray as xr
from matplotlib.colors import same_color

from figures.overlap import annotations, box_of, boxes_inside, covered, inside
from figures.shared import Drawn
from figures.synthetic_data import (
    synthetic_convergence,
    synthetic_convergence_lines,
    synthetic_showcase,
    write_convergence_inputs,
    write_showcase_inputs,
)
from undulate.figures import draw_figure, open_inputs, render_figure
from undulate.figures.style import lay_out
from undulate.pipeline import catalogue

CHAPTER3 = ["fig3_3", "fig3_4", "fig3_5", "fig3_6", "fig3_7", "video3_1", "fig3_8", "fig3_9", "fig3_10"]


def _render(tmp_path, fig_id, inputs, options=None, formats=("png",)):
    """Render ``fig_id`` into tmp_path (PNG only unless asked: PDFs are slow); return (sidecar, output paths)."""
    entry = catalogue.figure(fig_id)
    outs = {fmt: tmp_path / "out" / f"{fig_id}.{fmt}" for fmt in entry.formats if fmt in formats}
    sidecar = tmp_path / "out" / f"{fig_id}.json"
    info = render_figure(fig_id, inputs, outs, sidecar, options or {})
    for path in [*outs.values(), sidecar]:
        assert path.exists() and path.stat().st_size > 0, path
    leftovers = [p for p in sidecar.parent.iterdir() if p.name.startswith(".")]
    assert not leftovers, leftovers  # atomic writes leave no temp files
    assert json.loads(sidecar.read_text()) == json.loads(json.dumps(info))
    assert "numpy==" in info["provenance"]["versions"]  # the versions it ran with
    return info, outs


@pytest.fixture(scope="module")
def lines_paths(tmp_path_factory):
    """The inputs of the configured S1 layout (:func:`synthetic_convergence_lines`), written once."""
    return write_convergence_inputs(tmp_path_factory.mktemp("lines"), synthetic_convergence_lines())


@pytest.fixture(scope="module")
def drawn(showcase_paths, convergence_paths, lines_paths):
    """``drawn(data, fig_id)``: the FigureResult of ``fig_id`` with default options on the ``data`` inputs
    ("showcase", "convergence" or "lines"), drawn once per module and shared by the tests that only
    inspect it (a test that changes a figure, its inputs or its options draws its own)."""
    paths = {"showcase": showcase_paths, "convergence": convergence_paths, "lines": lines_paths}
    results = Drawn(lambda data, fig_id: draw_figure(fig_id, open_inputs(paths[data]), {}))
    yield results
    results.close()


def _left_title(ax):
    """The Text of the axes' left title."""
    from matplotlib.text import Text

    return next(c for c in ax.get_children() if isinstance(c, Text) and c.get_text() == ax.get_title(loc="left"))


def _n_axes_with_data(fig):
    return sum(1 for ax in fig.axes if ax.lines or ax.collections)


def test_registry_declares_chapter3_figures_with_their_analysis_inputs():
    ids = {f.id for f in catalogue.FIGURES}
    assert set(CHAPTER3) <= ids
    with pytest.raises(KeyError):
        catalogue.figure("fig9_9")
    analyses = {a.id: a for a in catalogue.ANALYSES}
    assert analyses["convergence"].inputs == {"convergence": catalogue.sweep("convergence")}
    assert analyses["showcase_energy"].inputs == {"showcase": catalogue.sweep("showcase")}
    for fig_id in ("fig3_5", "fig3_6", "fig3_7", "video3_1"):
        assert catalogue.figure(fig_id).inputs["showcase_energy"] == catalogue.analysis("showcase_energy")
    for fig_id in ("fig3_8", "fig3_9", "fig3_10"):
        assert catalogue.figure(fig_id).inputs["convergence_analysis"] == catalogue.analysis("convergence")
    assert catalogue.figure("video3_1").formats == ("gif",)


@pytest.mark.parametrize("fig_id", ["fig3_3", "fig3_4"])
def test_analytic_figures(tmp_path, fig_id):
    info, _ = _render(tmp_path, fig_id, {}, formats=("pdf", "png"))
    assert info["figure"] == fig_id and info["inputs"] == {} and set(info["outputs"]) == {"pdf", "png"}
    if fig_id == "fig3_4":
        # σ_H σ_T at the ends: 1/(1 + e^5)^2 for Δs = 0.01, 1/(1 + e^0.5)^2 for Δs = 0.1 (Eq. 3.82)
        assert info["mask"]["0.01"]["s=0"] == pytest.approx(0.00669, abs=1e-4)
        assert info["mask"]["0.1"]["s=0"] == pytest.approx(0.3775, abs=1e-3)
    else:
        assert info["c0"] == [0.4, 0.8, 1.2, 1.6]


def test_analytic_figure_options(tmp_path):
    result = draw_figure("fig3_3", {}, {"c0": [0.5, 1.0]})
    assert result.info["c0"] == [0.5, 1.0] and set(result.info["extents"]) == {"0.5", "1"}
    info, _ = _render(tmp_path, "fig3_3", {}, {"c0": [0.5, 1.0]})
    assert info["options"] == {"c0": [0.5, 1.0]}


def test_showcase_figure_renders_with_its_named_inputs(tmp_path, showcase_paths):
    info, _ = _render(tmp_path, "fig3_7", showcase_paths)
    assert set(info["inputs"]) == {"showcase", "showcase_energy"} and info["n_failed"] == 0
    with xr.open_dataset(showcase_paths["showcase_energy"]) as energy:
        assert info["energy_residual_max_abs"] == float(energy["energy_residual_max"])


@pytest.mark.parametrize("fig_id", ["fig3_5", "fig3_6", "fig3_7"])
def test_showcase_figures_report_the_analysis(showcase_paths, drawn, fig_id):
    energy = open_inputs(showcase_paths)["showcase_energy"]
    result = drawn("showcase", fig_id)
    info = result.info
    assert _n_axes_with_data(result.fig) >= 4 and result.n_failed == 0
    if fig_id == "fig3_5":
        assert info["U"] == float(energy["U"]) and info["window"] == [4.0, 5.0]
        assert info["transverse_centroid_velocity"]["mean"] == float(energy["UT_mean"])
    if fig_id == "fig3_6":
        # κ and κ0 share the colour limit; the strains keep their own
        limits = info["colour_limits"]
        assert limits["kappa"] == limits["kappa0"] == float(energy["field_max_abs"].max())
        assert limits["sigma3"] == float(energy["field_max_abs"].sel(field="sigma3"))
        # the sidecar's maxima are each field's own (the referee found max|κ̄| reported as max|κ0|)
        for name in ("kappa", "kappa0", "sigma2", "sigma3"):
            assert info["max_abs"][name] == float(energy["field_max_abs"].sel(field=name))
        assert info["max_sigma_over_max_kappa"] == float(energy["max_strain_over_max_curvature"])
    if fig_id == "fig3_7":
        assert info["power_residual_max_abs_last_period"] == float(energy["power_residual_max"])
        assert info["D_monotone_decreasing"] is True and info["delta_V_source"] == "V"
        assert info["dataset_scalars"]["W"] == 1.0 and info["dataset_scalars"]["D_I"] is None


def test_showcase_nonfinite_samples_counted(tmp_path):
    paths = write_showcase_inputs(tmp_path, synthetic_showcase(nan_tail=3))
    info, _ = _render(tmp_path, "fig3_6", paths)
    assert info["n_failed"] == 3 and info["n_dropped_samples"] == 3
    result = draw_figure("fig3_5", open_inputs(paths), {})
    assert result.n_failed == 3 and any("3 time samples" in n for n in result.info["notes"])


def test_video(tmp_path, showcase_paths):
    info, outs = _render(tmp_path, "video3_1", showcase_paths, {"frames": 12, "fps": 5}, formats=("gif",))
    from PIL import Image

    with Image.open(outs["gif"]) as im:
        assert im.n_frames == info["frames"] >= 12
    assert info["fps"] == 5


@pytest.mark.parametrize("fig_id,iterate", [("fig3_8", True), ("fig3_10", False)])
def test_convergence_figures_count_failures(convergence_paths, drawn, fig_id, iterate):
    sweep = open_inputs(convergence_paths)["convergence"]
    expected = int(((sweep["status"] != "ok") & (sweep["iterate"] == int(iterate))).sum())
    result = drawn("convergence", fig_id)
    assert expected > 0 and result.n_failed == result.info["n_failed"] == expected
    assert result.info["status_counts"]["diverged"] == expected
    assert result.info["reference"]["iterate"] is iterate
    assert set(result.info["mean_time_slope"]) == {"1", "2"}
    assert _n_axes_with_data(result.fig) == 6


def test_convergence_figure_sidecar(tmp_path, convergence_paths, drawn):
    info, _ = _render(tmp_path, "fig3_8", convergence_paths)
    assert set(info["inputs"]) == {"convergence", "convergence_analysis"}
    assert info["n_failed"] == drawn("convergence", "fig3_8").n_failed > 0


def test_convergence_figure_options_select_slice_and_fits(convergence_paths, drawn):
    inputs = open_inputs(convergence_paths)
    as_fig3_10 = draw_figure("fig3_8", inputs, {"iterate": False}).info
    assert as_fig3_10 == drawn("convergence", "fig3_10").info
    only_k1 = draw_figure("fig3_8", inputs, {"fit_orders": [1]})
    assert set(only_k1.info["mean_time_slope"]) == {"1"}
    fit_lines = [
        ln
        for ax in only_k1.fig.axes[:3]
        for ln in ax.get_lines()
        if ln.get_linestyle() == "--" and len(ln.get_xdata()) == 2 and ln.get_color() != "black"
    ]
    assert len(fit_lines) == 3  # one k = 1 fit per quantity on the time row


def test_convergence_single_reference_used_for_both(tmp_path):
    paths = write_convergence_inputs(tmp_path, synthetic_convergence(single_reference=True))
    info = draw_figure("fig3_10", open_inputs(paths), {}).info
    assert info["reference"]["iterate"] is True
    assert any("E42" in n for n in info["notes"])


def test_convergence_int_status_and_bool_iterate(tmp_path):
    ds = synthetic_convergence(n_failed=2)
    ds["status"] = ("point", np.where(ds["status"].values == "ok", 0, 2))
    ds["iterate"] = ds["iterate"].astype(bool)
    inputs = open_inputs(write_convergence_inputs(tmp_path, ds))
    a = draw_figure("fig3_8", inputs, {})
    b = draw_figure("fig3_10", inputs, {})
    assert a.n_failed + b.n_failed == 2


def test_convergence_without_successful_points_says_so(tmp_path):
    paths = write_convergence_inputs(tmp_path, synthetic_convergence(iterates=(1,)))
    result = draw_figure("fig3_10", open_inputs(paths), {})
    assert result.info["n_points"] == 0 and "reference" not in result.info
    assert any("no successful points" in t.get_text() for ax in result.fig.axes for t in ax.texts)


def test_convergence_with_failed_reference_says_so(tmp_path):
    sweep = synthetic_convergence()
    ref = int(np.flatnonzero(sweep["is_reference"].values & (sweep["iterate"].values == 1))[0])
    sweep["status"][ref] = "diverged"
    inputs = open_inputs(write_convergence_inputs(tmp_path, sweep))
    result = draw_figure("fig3_8", inputs, {})
    assert result.n_failed == 1 and "reference" not in result.info
    assert any("reference run failed" in t.get_text() for ax in result.fig.axes for t in ax.texts)
    assert draw_figure("fig3_9", inputs, {}).info["n_failed"] == 1


def test_runtime_figure(tmp_path, convergence_paths):
    info, _ = _render(tmp_path, "fig3_9", convergence_paths)
    assert info["n_failed"] == 3
    with xr.open_dataset(convergence_paths["convergence_analysis"]) as an:
        assert info["runtime_exponent_gamma"]["iterate"] == float(an["runtime_exponent"].sel(iterate=1))
        assert info["runtime_ratio_iterate_over_no_iterate_median"] == float(an["runtime_ratio_median"])
    result = draw_figure("fig3_9", open_inputs(convergence_paths), {})
    assert _n_axes_with_data(result.fig) == 2
    # one line per (N, k, iterate) with successful points: 3 N × 3 k × 2 on the grid + the 2 references
    assert [len(ax.get_lines()) for ax in result.fig.axes[:2]] == [20, 20]


def test_fig3_8_leaves_the_reference_N_out_of_the_N_panels_and_shows_r2(drawn):
    result = drawn("convergence", "fig3_8")
    ref_N = result.info["reference"]["N"]
    assert result.info["space_panels_exclude_N"] == ref_N
    for ax in result.fig.axes[3:6]:  # the N row
        for line in ax.get_lines():
            if line.get_marker() not in (None, "None", ""):
                assert ref_N not in np.asarray(line.get_xdata()), ax.get_xlabel()
    assert any("$r^2$" in t.get_text() for ax in result.fig.axes for t in ax.texts)
    space = result.info["fit_r2"]["space"]
    assert space and all(0 <= v <= 1 for v in space.values())


def test_fig3_9_plots_cpu_seconds_when_the_sweep_records_them(tmp_path):
    sweep = synthetic_convergence(dts=(1e-2, 5e-3, 2e-3, 1e-3))  # holds §3.5.2's pair (1e-3 against 1e-2)
    for sub in ("w", "c"):
        (tmp_path / sub).mkdir()
    wall_only = draw_figure("fig3_9", open_inputs(write_convergence_inputs(tmp_path / "w", sweep)), {})
    assert "wall-clock" in wall_only.fig.axes[0].get_ylabel() and wall_only.info["runtime_clock"] == "wall"
    sweep["cpu_time_s"] = sweep["wall_time_s"] * 0.5  # a loaded machine: wall time twice the CPU time
    result = draw_figure("fig3_9", open_inputs(write_convergence_inputs(tmp_path / "c", sweep)), {})
    assert "CPU" in result.fig.axes[0].get_ylabel() and result.info["runtime_clock"] == "cpu"
    assert result.info["total_wall_time_s"] == pytest.approx(0.5 * wall_only.info["total_wall_time_s"])
    ranking = result.info["thesis_ranking"]
    assert (ranking["dt_no_iterate"], ranking["dt_iterate"]) == (1e-3, 1e-2)
    assert "no iteration" in result.fig.get_supxlabel()


def test_fig3_5_legend_is_outside_the_trajectories(drawn):
    result = drawn("showcase", "fig3_5")
    ax = result.fig.axes[0]
    lay_out(result.fig)
    box = ax.get_legend().get_window_extent()
    for line in ax.get_lines():
        xy = ax.transData.transform(np.column_stack([line.get_xdata(), line.get_ydata()]))
        inside = (xy[:, 0] > box.x0) & (xy[:, 0] < box.x1) & (xy[:, 1] > box.y0) & (xy[:, 1] < box.y1)
        assert not inside.any(), line.get_label()


def test_fig3_9_compares_the_pair_the_thesis_compares():
    """§3.5.2: no iteration at Δt = 1e-3 against iteration at Δt = 1e-2 (not the finest Δt)."""
    import numpy as np

    from undulate.figures.chapter3.runtime import _thesis_ranking

    dt = np.array([1e-2, 1e-3, 1e-4] * 2 * 2)
    it = np.array([True] * 3 + [False] * 3 + [True] * 3 + [False] * 3)
    N = np.array([1000] * 6 + [500] * 6)
    k = np.full(12, 3)
    runtime = np.arange(12, dtype=float) + 1.0
    ranking = _thesis_ranking(dt, N, k, it, runtime, np.zeros(12, bool))
    assert ranking["dt_no_iterate"] == 1e-3 and ranking["dt_iterate"] == 1e-2
    assert ranking["N"] == 1000  # 1000 and 500 are equally far from 750: the larger N is taken
    assert ranking["no_iterate_s"] == runtime[4] and ranking["iterate_s"] == runtime[0]


def test_fig3_7_panels_B_and_D_say_which_balance_they_show(drawn):
    """Thesis caption: B is the instantaneous power balance, D the energy balance over the last period;
    at the thesis's own residual size the titles only compare (no claim of a lower residual)."""
    fig = drawn("showcase", "fig3_7").fig
    titles = [ax.get_title(loc="right") for ax in fig.axes[:4]]
    assert "power balance" in titles[1] and "Eq. 3.36" in titles[1]
    assert "energy balance" in titles[3] and "Eq. 3.37" in titles[3]
    assert all("exact balance" in fig.axes[i].get_ylabel() for i in (1, 3))
    assert r"max $1.7 \times 10^{-3}$, thesis $O(10^{-2})$" in titles[1]  # 1e-3 of the synthetic imbalance
    assert "below" not in titles[1] + titles[3] and "exact energy accounting" not in titles[1] + titles[3]
    fig35 = drawn("showcase", "fig3_5").fig  # 3.5B is U(t): no residual title
    assert "residual" not in fig35.axes[1].get_title(loc="right")


def test_fig3_7_says_how_far_below_the_thesis_the_residuals_are_and_why(tmp_path):
    """Issue 18: the residuals are 8 (power) and 3 (energy) decades below the thesis's O(1e-2) and O(1e-3)
    because the energy is accounted exactly at every step; the titles give the decades and the reason."""
    paths = write_showcase_inputs(tmp_path, synthetic_showcase(imbalance=1e-10))
    fig = draw_figure("fig3_7", open_inputs(paths), {}).fig
    power, energy = fig.axes[1].get_title(loc="right"), fig.axes[3].get_title(loc="right")
    assert r"max $1.7 \times 10^{-10}$: 8 decades below the thesis's $O(10^{-2})$" in power
    assert "exact energy accounting at every step" in power
    # the energy residual of sampled synthetic powers is set by the trapezoid rule: 6.6e-5, 1 decade below
    assert r"max $6.6 \times 10^{-5}$: 1 decade below the thesis's $O(10^{-3})$" in energy


@pytest.mark.parametrize("fig_id", ["fig3_8", "fig3_10"])
def test_fig3_8_labels_the_thesis_N_and_writes_the_slopes_beside_their_lines(drawn, fig_id):
    """The configured S1 layout (N = 125 … 1000, reference at N = 1000): the N panels show N ≤ 750 with a
    labelled 750 tick (§3.5.2's choice); each N panel's fitted slope is written next to its own fit line
    (within 8 px) in a place that covers no line or marker (the fixed offsets of old crossed the error
    bound).  The Δt panels' slopes (k = 1, 2) are the next test's."""
    fig = drawn("lines", fig_id).fig
    lay_out(fig)
    for ax in fig.axes[3:6]:
        labels = {t.get_text(): t.get_position()[0] for t in ax.xaxis.get_majorticklabels() if t.get_text()}
        assert labels.get("750") == 750 and {"125", "250", "500"} <= set(labels), labels
        ticks = sorted((box_of(t) for t in ax.xaxis.get_majorticklabels() if t.get_text()), key=lambda b: b.x0)
        assert all(a.x1 < b.x0 for a, b in zip(ticks[:-1], ticks[1:])), "N tick labels overlap"
    red = "#d62728"
    slopes = [(ax, t) for ax in fig.axes[:6] for t in ax.texts if "slope" in t.get_text()]
    assert len(slopes) == 3 and all(t.get_color() == red for _, t in slopes)
    assert {ax for ax, _ in slopes} == set(fig.axes[3:6])  # one pooled fit per N panel
    for ax, text in slopes:
        box = box_of(text)
        assert inside(ax, box), (ax.get_ylabel(), box, ax.get_window_extent())  # to the pixel (the box's pad)
        assert covered(ax, box) == [], (ax.get_ylabel(), text.get_text(), covered(ax, box))
        fits = [ln for ln in ax.get_lines() if ln.get_color() == red and ln.get_linestyle() == "--"]
        assert covered(ax, box.padded(8), twins=False) and any(
            covered(ax, box.padded(8), skip=[f for f in fits if f is not fit], twins=False) for fit in fits
        ), "slope label not beside a fit line"


@pytest.mark.parametrize("fig_id", ["fig3_8", "fig3_10"])
def test_fig3_8_names_the_k_of_every_time_slope_and_keeps_them_apart(drawn, fig_id):
    """Issue 18: the Δt panels wrote "slope 1.08 slope 2.00" side by side without saying which line each
    belongs to.  Each Δt panel now holds one block titled "fitted slope", a row per fitted k: the k's own
    marker on the fit's red dashed line, then "k = <k>: <its fitted slope> (r² = …)"; the rows do not
    overlap one another.  Referee: inside the panel the block needed room made above the data (the error
    axes ran up to 10^3-10^5); it sits above the panel's title, within the panel's width."""
    result = drawn("lines", fig_id)
    fig = result.fig
    lay_out(fig)
    red = "#d62728"
    for ax, m in zip(fig.axes[:3], "RUW"):
        assert not [t for t in ax.texts if "slope" in t.get_text()], "a loose slope text in a Δt panel"
        block = ax.get_legend()
        assert block is not None, ax.get_ylabel()
        texts = [t.get_text() for t in block.get_texts()]
        fitted = result.info["time_slopes"][m]
        assert texts == [f"k = {kk}: {fitted[kk]['slope']:.2f} ($r^2$ = {fitted[kk]['r2']:.2f})" for kk in (1, 2)], (
            texts
        )
        assert block.get_title().get_text() == "fitted slope"
        assert all(same_color(t.get_color(), red) for t in [*block.get_texts(), block.get_title()])
        rows = [box_of(t) for t in block.get_texts()]
        assert rows[0].y0 >= rows[1].y1 or rows[1].y0 >= rows[0].y1, "the k rows overlap"
        # the row's handle is the k's data marker on the fit's line style
        data_markers = {ln.get_label(): ln.get_marker() for ln in ax.get_lines() if ln.get_label().startswith("$k = ")}
        for kk, handle in zip((1, 2), block.legend_handles):
            assert handle.get_marker() == data_markers[f"$k = {kk}$"] and handle.get_linestyle() == "--"
        box = box_of(block)
        frame = ax.get_window_extent()
        title = box_of(_left_title(ax))
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1, (m, box, frame)
        assert box.y0 >= title.y1 - 1 > frame.y1, (m, box, title, frame)  # above the title, above the data


@pytest.mark.parametrize("fig_id", ["fig3_8", "fig3_10"])
def test_fig3_8_keeps_every_annotation_inside_its_panel_on_the_smoke_grid(tmp_path, fig_id):
    """The smoke grid (Δt = 0.02, 0.01, 0.005, N = 50, 100, 200, k ≤ 3, reference at the finest point) with
    N errors of less than two decades: its y labels (minor ticks labelled) leave panels of about 150 px,
    narrower than the rows "k = 1: slope 1.28 (r² = 1.00)" of old, which stuck out of their panels; the
    layout at saving then narrowed every panel further (to 61 px, the Δt tick labels running together).
    Every slope label lies inside its N panel, and every Δt panel's slope block above its panel within
    the panel's width, once the figure is laid out again."""
    sweep = synthetic_convergence_lines(dts=(0.02, 0.01, 0.005), Ns=(50, 100, 200), ks=(1, 2, 3), space_error=30.0)
    fig = draw_figure(fig_id, open_inputs(write_convergence_inputs(tmp_path, sweep)), {}).fig
    found = list(annotations(fig))
    assert {ax for ax, _, _ in found} == set(fig.axes[:6])  # a slope block or label in every panel
    outside = []
    for ax, artist, text in found:
        box, frame = box_of(artist), ax.get_window_extent()
        if ax in fig.axes[:3]:  # the block above the Δt panel, as wide as the panel at most
            ok = frame.x0 - 1 <= box.x0 and box.x1 <= frame.x1 + 1 and box.y0 >= frame.y1
        else:
            ok = inside(ax, box)
        if not ok:
            outside.append((ax.get_ylabel(), text))
    assert outside == [], outside
    assert min(ax.get_window_extent().width for ax in fig.axes[:6]) > 120  # no panel narrowed


def test_fig3_8_says_why_it_shows_no_plateau_at_the_thesis_levels(lines_paths, drawn):
    """Issue 18: the thesis's Δt panels flatten at 2.81e-4, 1.71e-5, 5.32e-8 (its solver's tolerances,
    §3.5.2); ours do not.  The note under the panels gives the thesis's levels, the smallest error each Δt
    panel draws (read here from the analysis) with the decades between, and our own plateau if one was
    detected."""
    inputs = open_inputs(lines_paths)
    result = drawn("lines", "fig3_8")
    note = result.fig.legends[0].get_title().get_text()
    assert note == result.info["saturation_note"]
    assert r"$2.8 \times 10^{-4}$, $1.7 \times 10^{-5}$, $5.3 \times 10^{-8}$" in note
    assert "linear-solver and Picard tolerances" in note
    an = inputs["convergence_analysis"].sel(iterate=1)
    line = an["on_time_line"].values.astype(bool) & ~an["failed"].values.astype(bool)
    for m, thesis in zip("RUW", (2.81e-4, 1.71e-5, 5.32e-8)):
        e = an["error"].sel(quantity=m).values[line]
        lowest = e[e > 0].min()
        mantissa, power = f"{lowest:.1e}".split("e")
        assert rf"${mantissa} \times 10^{{{int(power)}}}$" in note, (m, lowest)
        assert f"{np.log10(thesis / lowest):.1f}" in note
    saturated = [m for m in "RUW" if np.isfinite(an["saturation"].sel(quantity=m))]
    assert ("the only plateau detected" in note) == bool(saturated)
    # no plateau detected on the grid: the note says nothing of one
    quiet = inputs["convergence_analysis"].copy()
    quiet["saturation"] = quiet["saturation"] * np.nan
    assert (
        "plateau detected"
        not in draw_figure("fig3_8", {**inputs, "convergence_analysis": quiet}, {}).info["saturation_note"]
    )


def test_fig3_8_does_not_crowd_750_and_1000_when_both_are_drawn(tmp_path):
    """With the reference elsewhere (N = 2000) both 750 and 1000 are drawn: 750 stays labelled, 1000 becomes
    an unlabelled tick rather than a label 0.12 decades from 750's."""
    sweep = synthetic_convergence_lines(Ns=(125, 250, 500, 750, 1000, 2000))
    fig = draw_figure("fig3_8", open_inputs(write_convergence_inputs(tmp_path, sweep)), {}).fig
    lay_out(fig)
    for ax in fig.axes[3:6]:
        texts = [t for t in ax.xaxis.get_majorticklabels() if t.get_text()]
        assert "750" in [t.get_text() for t in texts] and "1000" not in [t.get_text() for t in texts]
        assert 1000 in ax.xaxis.get_minorticklocs()
        boxes = sorted((box_of(t) for t in texts), key=lambda b: b.x0)
        assert all(a.x1 < b.x0 for a, b in zip(boxes[:-1], boxes[1:]))


@pytest.mark.parametrize("fig_id", ["fig3_5", "fig3_7", "fig3_8", "fig3_10"])
def test_legends_and_labels_cover_no_line_or_marker(drawn, fig_id):
    """Issue 18: no legend or text inside a panel over a curve (3.7C's legend sat on W(t))."""
    fig = drawn("showcase" if fig_id in ("fig3_5", "fig3_7") else "convergence", fig_id).fig
    hits = {text: covered(ax, box_of(artist)) for ax, artist, text in boxes_inside(fig)}
    assert hits and all(not h for h in hits.values()), {t: h for t, h in hits.items() if h}
