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
from undulate.figures import draw_figure, maps, open_inputs
from undulate.figures.chapter4 import basal_metabolism, energetics, kinematics, regimes
from undulate.figures.chapter4 import common as chapter4_common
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


# ------------------------------------------------------------------ Figs 3.8-3.10, second referee round


def _decades(ax) -> np.ndarray:
    """The exponents of the labelled y ticks inside the axis' limits."""
    lo, hi = ax.get_ylim()
    ticks = [t for t in ax.yaxis.get_majorticklocs() if lo <= t <= hi]
    return np.round(np.log10(ticks)).astype(int)


@pytest.mark.parametrize("fig_id", ["fig3_8", "fig3_10"])
def test_fig3_8_error_axes_end_at_the_data_and_label_every_decade_or_two(tmp_path, fig_id):
    """Referee: A–C ran up to 10^3-10^5 (relative errors far above 1) to make room for the slope block, with
    ticks every 3-4 decades.  Each of the six error axes now ends within a decade of the highest value drawn
    (data, fits, bound), and labels every decade or every second one, at least three."""
    data = open_inputs(write_convergence_inputs(tmp_path, synthetic_convergence_lines()))
    fig = draw_figure(fig_id, data, {}).fig
    fig.draw_without_rendering()
    for ax in fig.axes[:6]:
        drawn = np.concatenate([np.asarray(ln.get_ydata(), float) for ln in ax.get_lines()])
        highest = drawn[np.isfinite(drawn) & (drawn > 0)].max()
        assert np.log10(ax.get_ylim()[1] / highest) < 1.0, (ax.get_ylabel(), ax.get_ylim(), highest)
        exps = _decades(ax)
        assert len(exps) >= 3 and set(np.diff(exps)) <= {1, 2}, (ax.get_ylabel(), exps)
        if np.log10(ax.get_ylim()[1] / ax.get_ylim()[0]) > 7:  # a long axis: every second decade, none skipped
            assert set(np.diff(exps)) == {2}, (ax.get_ylabel(), exps)


def _dt_limited_sweep():
    """The S1 layout with Δt_min = 2e-3: k = 2's time error there (5 Δt² = 2e-5) holds its N line up above
    N = 250 (3/N² = 1.2e-5 at N = 500), while k ≥ 3's falls below 1e-7."""
    return synthetic_convergence_lines(dts=(1e-2, 5e-3, 2e-3))


def test_fig3_8F_names_the_points_of_the_fit_and_the_order_held_at_its_dt_error(tmp_path):
    """Referee: F's fit (r² = 0.79) pools k = 2, whose N-line errors stop at its Δt error at Δt_min.  The
    panel says which points the fit pools and which order stops at which error (the Δt line's point at
    (Δt_min, N_max), read here from the analysis), beside that order's line or under the panel, covering no
    data; without such an order there is no note."""
    data = open_inputs(write_convergence_inputs(tmp_path, _dt_limited_sweep()))
    result = draw_figure("fig3_8", data, {})
    an = data["convergence_analysis"].sel(iterate=1)
    dt, N, k = an["dt"].values, an["N"].values, an["k_point"].values
    at_dt_min = an["on_time_line"].values.astype(bool) & np.isclose(dt, dt.min()) & (N == N.max()) & (k == 2)
    limited = result.info["time_limited_orders"]
    assert set(limited) == {"R", "U", "W"} and all(set(v) == {"2"} for v in limited.values()), limited
    fig = result.fig
    fig.draw_without_rendering()
    for ax, m, letter in zip(fig.axes[3:6], "RUW", "ABC"):
        notes = [t for t in ax.texts if "stops at its Δt error" in t.get_text()]
        assert len(notes) == 1, [t.get_text() for t in ax.texts]
        text = notes[0].get_text()
        error = float(an["error"].sel(quantity=m).values[at_dt_min][0])
        mantissa, power = f"{error:.1e}".split("e")
        fit = result.info["space_slopes"][m]
        assert f"fit: k ≥ 2, N = {round(1 / fit['h_max'])}–{round(1 / fit['h_min'])};" in text, text
        assert "k = 2 stops at its Δt error" in text and rf"${mantissa} \times 10^{{{int(power)}}}$, {letter})" in text
        assert limited[m]["2"] == pytest.approx(error)
        if fit["r2"] < 0.95:
            assert f"$r^2$ = {fit['r2']:.2f}" in text
        box, frame = box_of(notes[0]), ax.get_window_extent()
        if box.y1 <= frame.y0:  # under the panel: below its axis label
            assert box.y1 <= box_of(ax.xaxis.label).y0 + 1
        else:
            assert covered(ax, box) == [], covered(ax, box)
    (tmp_path / "plain").mkdir()
    plain = draw_figure(
        "fig3_8", open_inputs(write_convergence_inputs(tmp_path / "plain", synthetic_convergence_lines())), {}
    )
    assert plain.info["time_limited_orders"] == {}
    assert not [t for ax in plain.fig.axes for t in ax.texts if "Δt error" in t.get_text()]


def _iterated_errors_for_both(sweep):
    """The sweep with the non-iterated runs given the iterated runs' results and Newton counts (1.1 solves
    per iterated step, 1 without): Fig 3.10's errors are then Fig 3.8's."""
    sweep = sweep.copy(deep=True)
    it = sweep["iterate"].values == 1
    for i in np.flatnonzero(~it):
        j = np.flatnonzero(
            it
            & (sweep["dt"].values == sweep["dt"].values[i])
            & (sweep["N"].values == sweep["N"].values[i])
            & (sweep["k"].values == sweep["k"].values[i])
        )[0]
        for name in ("U", "W", "R_final2", "R_final3"):
            sweep[name].values[i] = sweep[name].values[j]
    sweep["newton_per_step"] = ("point", np.where(it, 1.1, 1.0))
    return sweep


def test_fig3_10_heading_compares_its_errors_with_fig3_8_and_says_why_they_agree(tmp_path):
    """Referee: Fig 3.10 looks like Fig 3.8 although §3.5.2 says that skipping Picard needs a smaller Δt, and
    only Fig 3.9 said why.  Its heading gives the median and largest ratio of its errors to Fig 3.8's at the
    same (Δt, N, k); where they agree, that no smaller Δt is needed because one Newton step converges (the
    iterated runs' median Newton solves per step); where they do not, §3.5.2's statement.  Fig 3.8's
    heading has no such line."""
    lines = synthetic_convergence_lines()
    (tmp_path / "same").mkdir()
    same = draw_figure(
        "fig3_10", open_inputs(write_convergence_inputs(tmp_path / "same", _iterated_errors_for_both(lines))), {}
    )
    against = same.info["errors_against_iterated"]
    assert against["median_relative_difference"] == 0.0 and against["largest_ratio"]["ratio"] == pytest.approx(1.0)
    assert against["median_newton_per_iterated_step"] == pytest.approx(1.1)
    heading = same.fig.get_suptitle()
    assert "errors as in Fig 3.8 (median difference 0 %, largest 1.00×): unlike §3.5.2, no smaller Δt needed" in heading
    assert "one Newton step converges (Fig 3.9)" in heading, heading
    data = open_inputs(write_convergence_inputs(tmp_path, lines))  # iterate = 0: a 1.5× larger Δt term
    differ = draw_figure("fig3_10", data, {})
    an = data["convergence_analysis"]
    ratios = []
    for m in "RUW":
        e0, e1 = (an["error"].sel(iterate=f, quantity=m).values for f in (0, 1))
        drawn = [
            (an.sel(iterate=f)["on_time_line"] | an.sel(iterate=f)["on_space_line"]).values.astype(bool) for f in (0, 1)
        ]
        for i in np.flatnonzero(drawn[0]):
            j = np.flatnonzero(
                drawn[1]
                & (an["dt"].values == an["dt"].values[i])
                & (an["N"].values == an["N"].values[i])
                & (an["k_point"].values == an["k_point"].values[i])
            )
            if len(j) and e0[i] > 0 and e1[j[0]] > 0:
                ratios.append(e0[i] / e1[j[0]])
    median, spread = float(np.median(ratios)), float(np.median(np.abs(np.array(ratios) - 1)))
    assert differ.info["errors_against_iterated"]["median_ratio"] == pytest.approx(median)
    assert differ.info["errors_against_iterated"]["median_relative_difference"] == pytest.approx(spread)
    assert spread > 0.01
    heading = differ.fig.get_suptitle()
    assert f"errors a median {median:.2f}× Fig 3.8's" in heading, heading
    assert "§3.5.2: skipping the iteration needs a smaller Δt" in heading and "converges" not in heading
    assert "errors_against_iterated" not in draw_figure("fig3_8", data, {}).info
    assert "Fig 3.8" not in draw_figure("fig3_8", data, {}).fig.get_suptitle()
    assert "(its Fig 3.10 states none)" in differ.info["saturation_note"]


def test_fig3_9_rings_and_explains_a_timing_outlier(tmp_path):
    """Referee: one run (N = 1000, k = 3, Δt = 5e-4, iterated) took 13 s against about 2 s for its neighbours
    and spiked both panels without comment.  A run whose time per Newton solve is more than 4× its twin's
    (same Δt, N, k, other iterate flag) is ringed in both panels, the ring is in the legend, and the footnote
    gives what it and its twin cost, its Newton solves per step and retries; a sweep without one has no ring."""
    sweep = synthetic_convergence(dts=(1e-2, 5e-3, 2e-3, 1e-3))
    sweep["newton_per_step"] = ("point", np.ones(sweep.sizes["point"]))
    sweep["retries"] = ("point", np.zeros(sweep.sizes["point"]))
    (tmp_path / "plain").mkdir()
    plain = draw_figure("fig3_9", open_inputs(write_convergence_inputs(tmp_path / "plain", sweep)), {})
    assert plain.info["timing_outliers"] == [] and "Red ring" not in plain.fig.get_supxlabel()
    slow = int(
        np.flatnonzero((sweep["iterate"].values == 1) & (sweep["N"].values == 65) & (sweep["dt"].values == 2e-3))[0]
    )
    sweep["wall_time_s"].values[slow] *= 6.0
    data = open_inputs(write_convergence_inputs(tmp_path, sweep))
    result = draw_figure("fig3_9", data, {})
    (outlier,) = result.info["timing_outliers"]
    an = data["convergence_analysis"]
    twin = int(
        np.flatnonzero(
            (an["point_iterate"].values == 0)
            & (an["N"].values == 65)
            & (an["dt"].values == 2e-3)
            & (an["k_point"].values == int(sweep["k"].values[slow]))
        )[0]
    )
    assert outlier["point"] == slow and outlier["iterate"] is True
    assert outlier["ratio"] == pytest.approx(float(an["wall_time"].values[slow] / an["wall_time"].values[twin]))
    for ax, name in zip(result.fig.axes[:2], ("wall_time", "time_per_step")):
        rings = [ln for ln in ax.get_lines() if ln.get_label() == "_timing outlier"]
        assert len(rings) == 1 and rings[0].get_markerfacecolor() == "none"
        assert (rings[0].get_xdata()[0], rings[0].get_ydata()[0]) == (2e-3, float(an[name].values[slow]))
    legend = [t.get_text() for t in result.fig.axes[1].get_legend().get_texts()]
    assert "timing outlier (below)" in legend, legend
    note = result.fig.get_supxlabel()
    k = int(sweep["k"].values[slow])
    assert f"Red ring: N = 65, k = {k}, Δt = 0.002, iterated: {outlier['runtime_s']:#.3g} wall-clock s, " in note, note
    assert f"{outlier['ratio']:.2f}× its twin without iteration ({outlier['twin_runtime_s']:#.3g} s)" in note
    assert (
        "with 1.0000 Newton solves per step against 1.0000, no retry: a timing outlier, not extra solver work" in note
    )


# ------------------------------------------------------------------ Fig 4.8A and Video 4.1, third referee round


def _distance_to_line(line, xy) -> float:
    """Distance (data units) from point ``xy`` to the polyline of Line2D ``line``."""
    v = np.asarray(line.get_xydata(), float)
    a, d = v[:-1], np.diff(v, axis=0)
    t = np.clip(np.einsum("ij,ij->i", np.asarray(xy) - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
    return float(np.min(np.hypot(*(a + t[:, None] * d - np.asarray(xy)).T)))


def test_fig4_8A_names_the_homogeneity_line_beside_itself(inputs):
    """Referee: panel A's green dashed line (σA/Ā = 0.15, the a | b boundary) was unlabelled and the colour
    key names only I/II/III.  Panel A now carries Fig 4.6's label of that line, with the product's
    threshold, in the line's colour, anchored on the line and covering no data."""
    from matplotlib.colors import same_color

    reg = inputs["regimes"]
    result = energetics.fig4_8({"regimes": reg, "energetics": inputs["energetics"]}, {})
    ax = next(a for a in result.fig.axes if any(t.get_text() == r"$B\downarrow$" for t in a.texts))
    want = rf"$\sigma_A/\bar A = {float(reg.attrs['homogeneity_threshold']):g}$"
    (label,) = [t for t in ax.texts if t.get_text() == want]
    colour = maps.LINE_STYLES["homogeneous"]["color"]
    assert same_color(label.get_color(), colour)
    green = [ln for ln in ax.get_lines() if ln.get_linestyle() != "-" and same_color(ln.get_color(), colour)]
    assert green and min(_distance_to_line(ln, label.xy) for ln in green) < 1e-6  # its anchor is on the line
    assert result.info["boundary_labels"] == {"homogeneous": want}
    _clear(result.fig)


#: Video 4.1's labels must read in its GIF (frames at VIDEO_DPI = 160): 8 pt gives capitals of about 13 px
#: (the stills' 6.5 pt gave ~7 px subscripts, criticised before)
VIDEO_MIN_PT = 8.0


def test_video4_1_labels_its_boundaries_names_the_regimes_and_marks_the_global_minimum(inputs):
    """Referee: no frame labelled the two blue dashed regime boundaries nor named the regimes, so the
    optimum's path from III through II to I could not be read, and no frame marked the global COT minimum
    the caption places on the bottom edge.  In every frame both maps label each U/Umax boundary with its
    threshold and name every regime present inside its own region, at ≥ 8 pt, covering no data; panel A
    marks the frame's grid minimum of COT/COT_min (an open circle on the grid's edge), the key under the
    panels names the mark and the regimes, and the sidecar gives each frame's minimum."""
    from undulate.analysis.regimes import REGIMES

    reg, scan = inputs["regimes"], inputs["bmr_scan"]
    result = basal_metabolism.video4_1(inputs, {"fps": 2})
    fig = result.fig
    panel_a = next(ax for ax in fig.axes if ax.get_title(loc="right").startswith("BMR"))
    panel_b = next(ax for ax in fig.axes if ax.get_title(loc="right").startswith("$a_"))
    wanted = {rf"$U/U_\max = {float(reg.attrs[key]):g}$" for key in ("upper", "lower")}
    fine = chapter4_common.refined_regimes(reg, "regime").transpose("a", "b")
    fine_x, fine_y = np.log10(fine["a"].values), np.log10(fine["b"].values)
    present = {REGIMES[int(c)] for c in np.unique(reg["regime"].values) if c}
    (legend,) = fig.legends
    entries = [t.get_text() for t in legend.get_texts()]
    assert "global COT minimum (A), on the grid's edge" in entries, entries
    assert all(f"{n} {basal_metabolism.REGIME_WORDS[n]}" in legend.get_title().get_text() for n in present)
    values = scan["COT_rel_map"].transpose("bmr", "a", "b").values
    for k in range(result.info["n_frames"]):
        result.animation._func(k)
        for ax in (panel_a, panel_b):
            labels = [t for t in ax.texts if t.get_text() in wanted]
            assert {t.get_text() for t in labels} == wanted and len(labels) == 2, [t.get_text() for t in ax.texts]
            names = [t for t in ax.texts if t.get_text() in present]
            assert {t.get_text() for t in names} == present, (k, [t.get_text() for t in ax.texts])
            for t in names:  # inside its own region
                x, y = t.get_position()
                code = fine.values[np.argmin(np.abs(fine_x - x)), np.argmin(np.abs(fine_y - y))]
                assert REGIMES[int(code)] == t.get_text(), (k, t.get_text(), x, y)
            b_label = [t for t in ax.texts if t.get_text().startswith("$b =")]
            assert all(t.get_fontsize() >= VIDEO_MIN_PT for t in labels + names + b_label) and b_label
        i, j = np.unravel_index(np.nanargmin(values[k]), values[k].shape)
        at = [float(scan["a"].values[i]), float(scan["b"].values[j])]
        (mark,) = [ln for ln in panel_a.get_lines() if ln.get_label() == "_global COT minimum"]
        assert (mark.get_xdata()[0], mark.get_ydata()[0]) == pytest.approx(tuple(np.log10(at)))
        assert mark.get_marker() == "o" and mark.get_markerfacecolor() == "none"  # on the bottom edge here
        assert result.info["COT_min_at"][k] == pytest.approx(at)
        _clear(fig)
    on_bottom = np.mean([b == scan["b"].values.min() for _, b in result.info["COT_min_at"]])
    assert result.info["fraction_min_on_bottom_edge"] == pytest.approx(on_bottom)
