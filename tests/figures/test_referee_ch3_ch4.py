"""Referee items on the chapter 3 and 4 figures: each figure says what it shows (the width used, the
iteration and the reference run, the thresholds of its contours, what white cells and marks mean),
with the numbers read from the data, and the added texts cover no data."""

# ruff: noqa: F811 (the chapter 4 tests take the fixture ``inputs`` imported below as an argument)

import matplotlib.pyplot as plt
import numpy as np
import pytest

from figures.overlap import box_of, boxes_inside, covered
from figures.synthetic_data import synthetic_convergence, synthetic_convergence_lines, write_convergence_inputs
from figures.test_chapter4 import inputs  # noqa: F401 (the synthetic (a, b) plane and example runs)
from undulate.analysis import waves
from undulate.analysis.expectations.chapter3 import THESIS_MASK_WIDTH, THESIS_RUNTIMES_S
from undulate.figures import draw_figure, open_inputs
from undulate.figures.chapter4 import common as chapter4_common
from undulate.figures.chapter4 import energetics, kinematics, regimes
from undulate.model.parameters import Parameters


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def _texts(fig) -> list[str]:
    return [t.get_text() for t in fig.findobj(plt.Text)]


def _clear(fig) -> None:
    hits = {text: covered(ax, box_of(artist)) for ax, artist, text in boxes_inside(fig)}
    assert all(not h for h in hits.values()), {t: h for t, h in hits.items() if h}


def test_fig3_4_names_the_used_width_and_the_mask_centres():
    result = draw_figure("fig3_4", {}, {})
    ax = result.fig.axes[0]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    used, thesis = Parameters().mask_width, THESIS_MASK_WIDTH
    assert any(f"{used:g}" in t and "(used)" in t for t in legend), legend
    assert any(f"{thesis:g}" in t and "thesis §3.4.1" in t for t in legend), legend
    texts = _texts(result.fig)
    assert any("s_H = 0.05" in t for t in texts) and any("s_T = 0.95" in t for t in texts), texts
    assert result.info["used_width"] == used
    _clear(result.fig)


@pytest.mark.parametrize("fig_id, how", [("fig3_8", "with Newton iteration"), ("fig3_10", "without iteration")])
def test_fig3_8_and_3_10_name_iteration_reference_and_fit_range(tmp_path, fig_id, how):
    data = open_inputs(write_convergence_inputs(tmp_path, synthetic_convergence_lines()))
    an = data["convergence_analysis"].sel(iterate=int(fig_id == "fig3_8"))
    result = draw_figure(fig_id, data, {})
    heading = result.fig.get_suptitle()
    assert how in heading and heading == result.info["heading"]
    ref = f"Δt = {float(an['reference_dt']):g} T, N = {int(an['reference_N'])}, k = {int(an['reference_k'])}"
    assert ref in heading, heading
    assert f"N ≤ N_ref/2 = {int(an['reference_N']) // 2}" in heading, heading
    for ax, m in zip(result.fig.axes[3:6], "RUW"):
        fit = result.info["space_slopes"][m]
        label = [t.get_text() for t in ax.texts if "slope" in t.get_text()]
        rng = f"N = {round(1 / fit['h_max'])}–{round(1 / fit['h_min'])}, k ≥ 2 ({fit['n_points']} points)"
        # the label beside the line gives the slope; the heading names the points the fit pooled
        assert len(label) == 1 and "\n" not in label[0] and rng in heading, (label, rng, heading)
        assert result.info["space_fit_ranges"][m] == rng
    _clear(result.fig)


def test_fig3_9_reads_the_runtime_comparison(tmp_path):
    sweep = synthetic_convergence(dts=(1e-2, 5e-3, 2e-3, 1e-3))  # holds §3.5.2's pair (1e-3 against 1e-2)
    data = open_inputs(write_convergence_inputs(tmp_path, sweep))
    result = draw_figure("fig3_9", data, {})
    info, note = result.info, result.fig.get_supxlabel()
    ranking = info["thesis_ranking"]
    ours = ranking["no_iterate_s"] / ranking["iterate_s"]
    thesis = THESIS_RUNTIMES_S["no_iterate"] / THESIS_RUNTIMES_S["iterate"]
    ordering = "the same" if (ours < 1) == (thesis < 1) else "reversed"
    assert f"The ordering is {ordering}: no iteration takes {ours:.2f}×" in note, note
    ratio = float(data["convergence_analysis"]["runtime_ratio_median"])
    assert f"saves only {100 * (1 - 1 / ratio):.0f} %" in note and f"{ratio:.2f}" in note, note
    if "median_newton_per_step" in info:
        assert f"{info['median_newton_per_step']['iterate']:.2f} Newton solves" in note, note
    legend = [t.get_text() for t in result.fig.axes[1].get_legend().get_texts()]
    assert "Newton iteration (thesis: Picard)" in legend, legend


def test_fig4_2_names_the_example_run_the_cross_and_the_white_rows(inputs):
    plain = kinematics.fig4_2(inputs, {})
    assert plain.fig.axes[3].get_title(loc="right") == "" and plain.info["cc_undefined_s"] == []
    ex = inputs["example_profiles"].copy(deep=True)
    ex["cc_map"][:, [0, -1], :] = np.nan  # the free ends of a real run: κ ≡ 0, CC is 0/0
    ex["kappa_last"][:, :, [0, -1]] = 0.0
    result = kinematics.fig4_2({**inputs, "example_profiles": ex}, {})
    a, b = result.info["example"]["a"], result.info["example"]["b"]
    heading = result.fig.get_suptitle()
    assert f"a = {a:g}" in heading and f"b = {b:g}" in heading and "marked × in E and F" in heading, heading
    i = int(np.flatnonzero((ex["a"].values == a) & (ex["b"].values == b))[0])
    undefined = ex["s"].values[np.isnan(ex["cc_map"].values[i]).all(axis=1)]
    assert list(undefined) == result.info["cc_undefined_s"] and len(undefined), undefined
    title = result.fig.axes[3].get_title(loc="right")
    assert title.startswith(f"white rows s = {', '.join(f'{v:g}' for v in undefined)}") and "CC undefined" in title
    _clear(result.fig)


def _white(reg, name):
    failed = reg["failed"].values.astype(bool) if "failed" in reg else False
    return int((np.isnan(reg[name].values) & ~failed).sum())


def test_fig4_4_and_4_6_say_what_white_means_and_which_cutoff(inputs):
    reg = inputs["regimes"]
    s_cut = chapter4_common.maps_s_cut(reg)
    r4 = kinematics.fig4_4(inputs, {})
    r6 = regimes.fig4_6({"regimes": reg}, {})
    notes = {
        "4.4E": (r4.info["white_notes"]["E"], "lam_rel"),
        "4.4F": (r4.info["white_notes"]["F"], "lam_spread"),
        "4.6C": (r6.info["white_note"], "lam_spread"),
    }
    titles = {ax.get_title(loc="right") for fig in (r4.fig, r6.fig) for ax in fig.axes}
    for panel, (text, name) in notes.items():
        n = _white(reg, name)
        assert text in titles, (panel, text)
        assert n > 0 and f"λ̄ undefined ({n} points" in text, (panel, text)
        assert f"s_cut = {s_cut:g} (thesis {waves.S_CUT_TEXT:g}; docs/CHOICES.md" in text, (panel, text)
        assert chapter4_common.S_CUT_SECTION in text, (panel, text)  # the reason is one section away


@pytest.mark.parametrize("fig_id, n_panels", [("fig4_5", 4), ("fig4_6", 1)])
def test_regime_boundaries_carry_their_thresholds(inputs, fig_id, n_panels):
    reg = inputs["regimes"]
    result = draw_figure(fig_id, {"regimes": reg}, {})
    wanted = {rf"$U/U_\max = {float(reg.attrs[key]):g}$" for key in ("upper", "lower")}
    labelled = [ax for ax in result.fig.axes if wanted <= {t.get_text() for t in ax.texts}]
    assert len(labelled) == n_panels, [sorted(t.get_text() for t in ax.texts) for ax in result.fig.axes]
    _clear(result.fig)


def test_fig4_8F_explains_the_gradient_arrow_the_corner_and_the_contour_shape(inputs):
    en = inputs["energetics"]
    result = energetics.fig4_8({"regimes": inputs["regimes"], "energetics": en}, {})
    ax = next(a for a in result.fig.axes if "steepest increase" in a.get_title(loc="right"))
    assert any(t.get_text() == r"$\nabla\,\mathrm{COT}$" for t in ax.texts)  # the arrow's own label
    note = result.info["COT_min_note"]
    corner = float(en["COT_rel"].transpose("a", "b").values[-1, 0])
    if corner > 1 + 1e-9:
        last = f"thesis's minimum, the bottom-right corner: {100 * (corner - 1):.1f} % higher here"
        assert note.splitlines()[-1] == last, note
    bend = result.info["COT_contour_bend"]
    assert bend["text"] and ax.get_title(loc="right").splitlines()[2:] == bend["text"].splitlines()
    assert f"{bend['direction_low_deg']:.0f}°" in bend["text"] and f"{bend['direction_high_deg']:.0f}°" in bend["text"]
    assert ("they bend" in bend["text"]) == (abs(bend["turn_deg"]) > energetics.BEND_MIN_DEG)
    assert bend["text"].startswith("thesis: straight, parallel contours")
