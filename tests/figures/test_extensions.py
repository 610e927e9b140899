"""ext6_uncertainty and ext5_pareto (the figures beyond the thesis) drawn from products of synthetic inputs."""

import json
import math

import numpy as np
import pytest
import xarray as xr

from undulate.figures import extensions
from undulate.figures.style import save
from undulate.pipeline.catalogue import analysis_product, chapter5, chapter6, figure


@pytest.fixture(scope="module")
def uncertainty_product():
    from analysis.test_uncertainty import with_resimulation
    from figures import test_chapter6 as t6
    from undulate.analysis.experiments import DATA_DIR
    from undulate.analysis.products import chapter6 as ch6
    from undulate.analysis.uncertainty import uncertainty

    fits = ch6.fits({"data": DATA_DIR / "fang_yen_2010.csv"}, {})
    s9, kin = t6._s9()
    s8 = t6._s8()
    inputs = {
        "fits": fits,
        "S8": s8,
        "water": ch6.water({"S6": t6._water_map(), "S6_diag": t6._water_line()}, {}),
        "inference": ch6.inference({"S8": s8, "fits": fits}, {}),
        "gait": ch6.gait_transition({"S9": s9, "S9_kin": kin, "fits": fits}, {}),
        "drag_fit": ch6.drag_fit(
            {"S10": t6._s10(), "sznitman": DATA_DIR / "sznitman_2010.csv", "gagnon": DATA_DIR / "gagnon.csv"}, {}
        ),
    }
    options = {"samples": 200, "resimulate": 3}
    return uncertainty(with_resimulation(inputs, options)[0], options)


@pytest.fixture(scope="module")
def drawn_uncertainty(uncertainty_product):
    """The figure drawn once for the tests that only inspect it."""
    from figures.shared import Drawn

    results = Drawn(lambda: extensions.ext6_uncertainty({"uncertainty": uncertainty_product}, {}))
    yield results()
    results.close()


def test_ext6_uncertainty_is_registered_beside_ext5_pareto():
    fig = figure("ext6_uncertainty")
    assert not fig.in_thesis and fig.chapter == 6 and fig in chapter6.FIGURES
    assert not figure("ext5_pareto").in_thesis and figure("ext5_pareto") in chapter5.FIGURES
    assert fig.inputs["uncertainty"].name == analysis_product("uncertainty").id


def test_ext6_uncertainty_draws_four_panels(drawn_uncertainty, tmp_path):
    result = drawn_uncertainty
    panels = [ax for ax in result.fig.axes if ax.get_label() != "<colorbar>"]
    labelled = [ax for ax in panels if any(t.get_text() in "ABCD" and t.get_text() for t in ax.texts)]
    assert len(labelled) == 4
    for ax in labelled:
        assert ax.get_xlabel() and ax.get_ylabel()
    text = json.dumps(result.info)  # the sidecar must be serialisable
    assert "P_regime_I" in text
    lo, hi = result.info["log10_mu_ip_interval"]
    assert lo <= result.info["log10_mu_ip_mean"] <= hi or math.isinf(hi)
    assert np.isfinite(result.info["log10_E_at_xi"])
    path = tmp_path / "ext6_uncertainty.png"
    save(result.fig, [path])
    assert path.stat().st_size > 10_000


def test_ext6_legends_and_notes_cover_no_line_or_marker(drawn_uncertainty):
    """Issue 18: B's legend and its off-axis note lay on the interval lines, D's legend on the regime
    lines; a legend that fits no corner goes outside its panel."""
    from figures.overlap import box_of, boxes_inside, covered

    fig = drawn_uncertainty.fig
    hits = {text: covered(ax, box_of(artist)) for ax, artist, text in boxes_inside(fig)}
    assert all(not h for h in hits.values()), {t: h for t, h in hits.items() if h}
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert len(legends) == 4
    assert "beyond the axis" in fig.axes[1].get_xlabel()


# ------------------------------------------------------------------------------------------------ ext5_pareto


@pytest.fixture(scope="module")
def pareto_inputs():
    """The pareto product of test_chapter5's synthetic S4 (one site, no simulation) and its Fig 5.1 product."""
    from figures import test_chapter5 as t5
    from undulate.analysis import pareto as pa
    from undulate.analysis.products import chapter5 as ch5

    S4, _ = t5.shape_sweep("x", np.logspace(0, 2, 5), amplitude="A0")
    fm = ch5.frequency_modulation({"S2": t5.s2_grid(), "S2_diag": t5.s2_diag()}, {})
    product = pa.pareto(
        {"S4": S4, "frequency_modulation": fm},
        {"simulate": False, "refine": 31, "front_levels": (0.2, 0.4, 0.6, 0.8)},
    )
    return {"pareto": product, "frequency_modulation": fm}


def _pareto(inputs, **changes):
    from undulate.figures.chapter5.pareto import ext5_pareto

    return ext5_pareto({**inputs, **changes}, {})


#: ratios over the joint grid front at U/U_top = 0.5, 0.7, 0.9 as in the full configuration: at 0.5
#: frequency only is the cheaper single strategy at two sites and waveform only at the other two, at 0.7
#: and 0.9 waveform only is (or is within 1 % of) the cheaper one everywhere; one target is unreachable
_RATIOS = {
    "A": {"frequency": ([1.09, 1.12, 1.12], [1.15, 1.15, 1.14]), "waveform": ([1.21, 1.05, 1.0], [1.34, 1.07, 1.0])},
    "B": {"frequency": ([1.06, 1.24, 1.26], [1.06, 1.30, 1.30]), "waveform": ([1.0, 1.0, 1.0], [1.0, 1.0, 1.0])},
    "C": {"frequency": ([1.0, 1.009, 1.07], [1.0, 1.0, 1.08]), "waveform": ([1.16, 1.0, 1.0], [1.27, 1.0005, 1.0])},
    "D": {"frequency": ([1.08, 1.54, None], [1.09, 1.72, None]), "waveform": ([1.0, 1.0, 1.0], [1.0, 1.0, 1.0])},
}


def _ratios():
    return {
        site: {
            f"{s}/{case}": list(v[s][k]) for s in ("frequency", "waveform") for k, case in enumerate(("BMR", "no BMR"))
        }
        for site, v in _RATIOS.items()
    }


def test_ext5_pareto_takeaway_says_per_target_speed_which_single_strategy_is_cheaper():
    """Referee (ext5): 'waveform only is the better single strategy, saves a median 0 %' went against the
    panels at U/U_top = 0.5, where frequency only was cheaper at two of the four sites.  The answer is
    now given per target speed, with the sites by panel letter and the excess over the joint optimum."""
    from undulate.figures.chapter5.pareto import _pareto_takeaway

    take = _pareto_takeaway(_ratios(), [0.5, 0.7, 0.9], {s: s for s in _RATIOS})
    text = take["text"]
    assert "better single strategy" not in text and "median" not in text
    assert take["cheaper_single"]["0.5"] == {"A": "frequency", "B": "waveform", "C": "frequency", "D": "waveform"}
    assert set(take["cheaper_single"]["0.7"].values()) == {"waveform", "tie"}  # C: within 1 % in both cases
    assert r"at $U/U_\mathrm{top}$ = 0.5 frequency only is cheaper in A, C (+0–15 % vs +16–34 %)" in text
    assert "waveform only in B, D (+0 % vs +6–9 %)" in text
    assert r"at $U/U_\mathrm{top}$ = 0.7, 0.9 waveform only is cheaper, or within 1 %, at every site (+0–7 %)" in text
    assert "frequency only +0–72 % (D: 0.9 unreachable)" in text
    # every site a strategy is called cheaper at is so in both cost cases, on the ratios given
    for t, by_site in take["cheaper_single"].items():
        i = [0.5, 0.7, 0.9].index(float(t))
        for site, verdict in by_site.items():
            if verdict != "tie":
                other = "waveform" if verdict == "frequency" else "frequency"
                for k in (0, 1):
                    mine, theirs = _RATIOS[site][verdict][k][i], _RATIOS[site][other][k][i]
                    assert theirs is None or mine < theirs, (t, site)


def test_ext5_pareto_takeaway_gives_the_refined_gains_only_where_a_star_is_drawn():
    from undulate.figures.chapter5.pareto import _pareto_takeaway

    ratios = _ratios()
    for site in ratios:
        for case in ("BMR", "no BMR"):
            ratios[site][f"refined_joint/{case}"] = [0.9, 1.0, 1.0]
    ratios["D"]["refined_joint/BMR"] = [None, 1.0, 1.0]  # not refined: its gain (0.5, below) is the grid's
    gains = {
        name: {
            f"{s}/{c}": [0.5 if (s, c) == ("D", "BMR") else 0.04 + 0.01 * k, 0.02, 0.0]
            for s in ratios
            for k, c in enumerate(("BMR", "no BMR"))
        }
        for name in ("gain_vs_frequency", "gain_vs_waveform")
    }
    take = _pareto_takeaway(ratios, [0.5, 0.7, 0.9], {s: s for s in ratios}, gains)
    # referee (ext5): the stars are refined, the single-strategy fronts they are compared with are not
    assert take["text"].endswith(
        "Refined by simulation (stars), the joint optimum saves 4–5 % at 0.5 and 0–2 % at 0.7, 0.9 over the "
        "cheaper single strategy;\nthe single strategies' fronts it is compared with are the grids', not refined."
    )
    # without a star anywhere there is no such line
    plain = _pareto_takeaway(_ratios(), [0.5, 0.7, 0.9], {s: s for s in ratios}, gains)
    assert "Refined" not in plain["text"]


def test_ext5_pareto_answers_its_question_in_one_plain_sentence_first():
    """Referee (ext5): the answer was five dense lines of ranges by panel letter, never one sentence.  The
    answer now opens with one plain sentence computed from the drawn ratios; the details follow."""
    from undulate.figures.chapter5.pareto import _pareto_takeaway

    take = _pareto_takeaway(_ratios(), [0.5, 0.7, 0.9], {s: s for s in _RATIOS})
    assert take["plain"] == (
        r"at $U/U_\mathrm{top}$ = 0.5 the cheaper single strategy depends on the site; at 0.7, 0.9 waveform only "
        "is cheaper (or within 1 %) at every site, at most 7 % above the joint optimum (frequency only: up "
        "to 72 %, or unreachable)."
    )
    text = take["text"]
    answer = "Answer on the grids' fronts (lines): "
    assert text.startswith(answer) and text.replace("\n", " ").startswith(answer + take["plain"])
    assert len(text.split("In detail")[0].strip().split("\n")) <= 2  # wrapped to the title's width, no orphan
    # from the ratios, not typed: dearer ratios give other numbers
    ratios = _ratios()
    ratios["A"]["waveform/BMR"][1] = 1.09
    ratios["B"]["frequency/no BMR"][2] = 1.9
    other = _pareto_takeaway(ratios, [0.5, 0.7, 0.9], {s: s for s in _RATIOS})["plain"]
    assert "at most 9 % above" in other and "up to 90 %" in other


def test_ext5_pareto_shows_curves_equal_to_the_joint_optimum(pareto_inputs):
    """Referee (ext5 B–D): curves equal to the joint optimum vanished under the ratio-1 line, and markers
    at ratio 1 under the stars.  The ratio-1 line is thin and under the curves; the target markers are
    open, above the stars and about as wide as the filled one, so that their outline shows around it;
    the note under the panels says what a curve on 1 means."""
    from undulate.figures.style import lay_out

    result = _pareto(pareto_inputs, pareto=_with_stars_on_the_joint_front(pareto_inputs["pareto"]))
    ax = result.fig.axes[0]
    lines = ax.get_lines()
    one = [ln for ln in lines if list(ln.get_ydata()) == [1, 1] and ln.get_transform() == ax.get_yaxis_transform()]
    assert len(one) == 1
    curves = [ln for ln in lines if ln.get_linestyle() not in ("None", "", " ") and ln is not one[0]]
    assert curves and all(one[0].get_zorder() < c.get_zorder() for c in curves)
    assert all(one[0].get_linewidth() < c.get_linewidth() for c in curves)
    markers = [ln for ln in lines if ln.get_marker() in ("o", "s") and ln.get_linestyle() == "None"]
    stars = [ln for ln in lines if ln.get_marker() == "*"]
    assert markers and stars
    filled = max(st.get_markersize() for st in stars if st.get_markerfacecolor() != "none")
    for mk in markers:  # the outline passes round the filled star's body (its tips reach ms/2)
        assert mk.get_markerfacecolor() == "none" and mk.get_markersize() > 0.8 * filled
        assert all(mk.get_zorder() > st.get_zorder() for st in stars)
    note = result.fig.legends[0].get_title().get_text()
    assert "A curve on the ratio-1 line is the joint optimum there" in note and result.info["note"] == note
    # the longer title still fits the figure's width
    lay_out(result.fig)
    assert result.fig._suptitle.get_window_extent().width <= result.fig.bbox.width


def test_ext5_pareto_states_its_question_first(pareto_inputs):
    result = _pareto(pareto_inputs)
    lines = result.fig._suptitle.get_text().split("\n")
    assert lines[0] == result.info["question"] and lines[0].startswith("Question: at each site")
    assert "frequency only or waveform only" in lines[0] and "joint optimum" in lines[0] and lines[0].endswith("?")
    assert lines[1].startswith("Answer")


def _with_stars_on_the_joint_front(pareto: xr.Dataset) -> xr.Dataset:
    """The pareto product with refined joint optima equal to the joint grid front at the targets (both
    cost cases' stars at ratio 1)."""
    ds = pareto.copy(deep=True)
    joint = ds["front_COT"].sel(strategy="joint")
    at = xr.apply_ufunc(
        np.interp, ds["target"], ds["speed"], joint, input_core_dims=[[], ["speed"], ["speed"]], vectorize=True
    )
    ds["refined_COT"] = at.transpose(*ds["refined_COT"].dims)
    return ds


def test_ext5_pareto_draws_both_stars_visible_where_they_coincide(pareto_inputs):
    """Referee (ext5): in A and C the BMR star lay under the grey one.  Without BMR: a large open star;
    with BMR a smaller filled one on top, so either shows where both sit at the same ratio."""
    result = _pareto(pareto_inputs, pareto=_with_stars_on_the_joint_front(pareto_inputs["pareto"]))
    ax = result.fig.axes[0]
    stars = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
    assert len(stars) == 2
    np.testing.assert_allclose(stars[0].get_ydata(), stars[1].get_ydata())
    below, above = sorted(stars, key=lambda ln: ln.get_zorder())
    assert below.get_markersize() > 1.5 * above.get_markersize()  # the lower star's outline shows around
    assert below.get_markerfacecolor() == "none"  # and the upper star shows through it
    assert above.get_markerfacecolor() != "none"


def test_ext5_pareto_marks_where_a_front_ends_and_names_the_unreachable_target(pareto_inputs):
    """Referee (ext5): in D frequency only stops at U/U_top = 0.86 and nothing said that 0.9 cannot be
    reached.  A front ending inside the panel gets a cross at its end and a note naming the target."""
    from figures.overlap import box_of, covered

    assert _pareto(pareto_inputs).info["front_ends"] == {"characteristic": []}
    ds = pareto_inputs["pareto"].copy(deep=True)
    speed = ds["speed"].values
    gone = (ds["strategy"] == "frequency") & (ds["speed"] > 0.8 + 1e-9)
    ds["front_COT"] = ds["front_COT"].where(~gone)
    result = _pareto(pareto_inputs, pareto=ds)
    ax = result.fig.axes[0]
    end = float(speed[speed <= 0.8 + 1e-9].max())
    assert result.info["front_ends"]["characteristic"] == [
        {"strategy": "frequency", "ends_at": end, "unreachable_targets": [0.9]}
    ]
    crosses = [ln for ln in ax.get_lines() if ln.get_marker() == "x"]
    assert len(crosses) == 2 and all(list(ln.get_xdata()) == [end] for ln in crosses)  # one per cost case
    notes = [t for t in ax.texts if "unreachable" in t.get_text()]
    assert len(notes) == 1 and f"faster than {end:.2f}" in notes[0].get_text() and "0.9 " in notes[0].get_text()
    assert covered(ax, box_of(notes[0])) == []
    labels = [t.get_text() for t in result.fig.legends[0].get_texts()]
    assert "end of a front: no faster gait (×)" in labels


def test_ext6_uncertainty_states_its_question_and_an_answer_from_the_product(drawn_uncertainty, uncertainty_product):
    """Referee (ext6): no title stated the question or the answer."""
    ds, result = uncertainty_product, drawn_uncertainty
    lines = result.fig._suptitle.get_text().split("\n")
    assert (
        lines[0]
        == f"How sure are the Chapter 6 inferences, given the uncertainty of the Fang-Yen fits ({ds.sizes['sample']} bootstrap refits)?"
    )
    answer = "\n".join(lines[1:])
    assert answer == result.info["answer"] and answer.startswith("Answer, log10 with 95% intervals")
    lo, hi = ds["log10_mu_ip_interval"].values
    assert f"{float(ds['log10_mu_ip_mean']):.2f} [{lo:.2f}, " in answer
    E_lo, E_hi = ds["first_log10_E_at_xi_interval"].values
    assert (
        f"{float(ds['nominal_log10_E_at_xi']):.2f} [{E_lo:.2f}, " + ("∞)" if np.isinf(E_hi) else f"{E_hi:.2f}]")
        in answer
    )
    eta = ds["first_log10_eta_interval"].values
    assert f"{float(ds['nominal_log10_eta']):.2f} [{eta[0]:.2f}, " in answer
    p = ds["P_regime_I"].values
    assert (f"regime I in all {len(p)} cases" in answer) == bool(p.min() >= 0.995)


def _fmt(lo, hi):
    return f"[{lo:.2f}, " + ("∞)" if np.isinf(hi) else f"{hi:.2f}]")


#: the shares of samples beyond the grid's high end in :func:`_open_over_all_samples`
_OPEN_SHARES = {"log10_E_at_xi": 0.04, "log10_eta": 0.03}


def _open_over_all_samples(ds: xr.Dataset) -> xr.Dataset:
    """The product with E's and η's first-order intervals over all samples open above (4 % and 3 % of them
    beyond the grid) and closed on the resimulated samples, as in the full configuration."""
    ds = ds.copy(deep=True)
    n = ds.sizes["sample"]
    for key, beyond in _OPEN_SHARES.items():
        ds[f"first_{key}_interval"].values[1] = np.inf
        ds[f"first_{key}_beyond_high"] = ((), int(round(beyond * n)))
    return ds


def test_ext6_answer_quotes_E_and_eta_by_one_method_and_checks_both_on_the_resimulated_samples(
    uncertainty_product,
):
    """Referee (ext6, wrong): the headline quoted E first order over all samples ([5.31, ∞)) and η
    resimulated on 50 ([3.20, 3.78]), which read as if resimulation bounded η; first order on the same 50
    is finite too.  E and η are now both first order over all samples; a check gives both methods on the
    resimulated samples side by side and says why their ends are closed there."""
    ds = _open_over_all_samples(uncertainty_product)
    result = extensions.ext6_uncertainty({"uncertainty": ds}, {})
    lines = result.info["answer"].split("\n")
    material = next(ln for ln in lines if "first order through the S8 map" in ln)
    assert material.startswith(r"$E$ and $\eta$ first order")
    assert _fmt(*ds["first_log10_E_at_xi_interval"].values) in material
    assert _fmt(*ds["first_log10_eta_interval"].values) in material and "resimulated" not in material
    m = ds.sizes["resample"] - 1
    check = next(ln for ln in lines if ln.startswith("Check"))
    assert f"the same {m} resimulated samples" in check
    first, resim = check.split("resimulated samples:")[1].split(";  resimulated")
    for key, symbol in (("log10_E_at_xi", "$E$"), ("log10_eta", r"$\eta$")):
        assert f"{symbol} {_fmt(*ds[f'paired_first_{key}_interval'].values)}" in first
        assert f"{symbol} {_fmt(*ds[f'resim_{key}_interval'].values)}" in resim
    n = ds.sizes["sample"]
    assert any(ln.startswith("∞: 3.0%–4.0% of the samples") and "2.5% tail" in ln for ln in lines)
    closed = next(ln for ln in lines if ln.startswith("Closed there by both methods"))
    assert "beyond that µ range, under the 2.5% tail" in closed
    info = result.info
    for name, var in (
        ("log10_eta_first_order_resimulated_samples_interval", "paired_first_log10_eta_interval"),
        ("log10_E_at_xi_first_order_resimulated_samples_interval", "paired_first_log10_E_at_xi_interval"),
        ("log10_E_at_xi_resimulated_interval", "resim_log10_E_at_xi_interval"),
    ):
        np.testing.assert_allclose(info[name], ds[var].values)
    assert info["beyond_high"]["first_log10_eta"] == round(_OPEN_SHARES["log10_eta"] * n)


def test_ext6_c_names_each_band_by_its_method_and_samples(drawn_uncertainty, uncertainty_product):
    """Referee (ext6 C): the open first-order band (all samples) and the closed resimulated one (50) read
    as a contrast of methods.  C also draws first order on the resimulated samples, and each entry names
    its method and its samples."""
    ds = uncertainty_product
    ax = drawn_uncertainty.fig.axes[2]
    entries = [t.get_text() for t in ax.get_legend().get_texts()]
    n, m = ds.sizes["sample"], ds.sizes["resample"] - 1
    assert rf"$\eta$ 95%, first order, all {n}" in entries
    assert rf"$\eta$ 95%, resimulated, {m}" in entries
    assert rf"$\eta$ 95%, first order, same {m}" in entries
    edges = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
    grid_E = edges[0].get_xdata()
    lo, hi = ds["paired_first_log10_eta_interval"].values
    np.testing.assert_allclose(sorted(ln.get_ydata()[0] + grid_E[0] for ln in edges), [lo, hi])


def test_ext6_d_zooms_on_the_samples_clear_of_the_map_lines(drawn_uncertainty, uncertainty_product):
    """Referee (ext6 D): the bootstrap cloud of (a_c, b_c) lay under the case markers.  An inset zooms on
    it (a box on the map marks the window): the drawn samples, the case markers on top, placed where it
    covers none of the panel's lines and markers."""
    from figures.overlap import covered
    from undulate.figures.style import lay_out

    fig = drawn_uncertainty.fig
    ax = fig.axes[3]
    assert len(ax.child_axes) == 1
    inset = ax.child_axes[0]
    drawn = drawn_uncertainty.info["regime_samples"]["drawn"]
    dots = [ln for ln in inset.get_lines() if len(ln.get_xdata()) == drawn]
    assert len(dots) == 1
    x, y = dots[0].get_xdata(), dots[0].get_ydata()
    (x0, x1), (y0, y1) = inset.get_xlim(), inset.get_ylim()
    inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
    assert inside.mean() >= 0.95  # the window holds the cloud
    cases = [ln for ln in inset.get_lines() if ln is not dots[0]]
    assert len(cases) == uncertainty_product.sizes["regime_case"]
    assert all(c.get_zorder() > dots[0].get_zorder() and c.get_markerfacecolor() == "none" for c in cases)
    box = [pt for pt in ax.patches if pt.get_width() == pytest.approx(x1 - x0)]
    assert len(box) == 1 and box[0].get_xy() == pytest.approx((x0, y0))
    lay_out(fig)
    assert covered(ax, inset.get_window_extent()) == []


def _star_and_points(ax):
    stars = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
    solved = [ln for ln in ax.get_lines() if ln.get_marker() in ("o", "s") and ln.get_markersize() >= 5]
    return stars, solved


def test_ext6_c_draws_the_thesis_points_on_top_and_names_them(drawn_uncertainty):
    """Referee (ext6 C): the thesis star lay under the square and it was unclear which thesis point it was."""
    ax = drawn_uncertainty.fig.axes[2]
    stars, solved = _star_and_points(ax)
    assert len(stars) == 1 and len(solved) == 2
    for point in solved:
        assert point.get_markerfacecolor() == "none"  # open: the star shows inside
        assert stars[0].get_zorder() > point.get_zorder() and stars[0].get_markersize() < point.get_markersize()
    label = stars[0].get_label()
    assert "§6.2" in label and "10^{5.42}" in label and "10^{-1.7}" in label and "Fig 6.3" not in label
    assert label in [t.get_text() for t in ax.get_legend().get_texts()]


def test_ext6_d_says_whose_samples_are_drawn_and_where_the_others_are(uncertainty_product):
    """Referee (ext6 D): '(600 of 1933)' did not say which case, or where the other samples were; the
    cloud ends at the a = 10^-2 edge of the S6 grid.  The entry names the case and the counts; the samples
    off the map are counted by the grid edge they lie beyond; only samples on the map are drawn."""
    ds = uncertainty_product.copy(deep=True)
    main = [str(c) for c in ds["regime_case"].values].index("inferred")
    a_lo = float(ds["a"].min())
    ds["a_c_samples"].values[main, :3] = a_lo / 10  # three samples beyond the grid's low-a edge
    ds["U_rel_samples"].values[main, :3] = np.nan
    result = extensions.ext6_uncertainty({"uncertainty": ds}, {})
    ax = result.fig.axes[3]
    on = int(np.isfinite(ds["U_rel_samples"].values[main]).sum())
    counts = result.info["regime_samples"]
    assert counts["on_map"] == on and counts["drawn"] == min(on, extensions._MAX_DOTS)
    assert counts["off_map"]["a_below"] == 3 + int(
        (~np.isfinite(ds["U_rel_samples"].values[main, 3:]) & (ds["a_c_samples"].values[main, 3:] < a_lo)).sum()
    )
    entries = [t.get_text() for t in ax.get_legend().get_texts()]
    sample_entry = next(t for t in entries if "bootstrap" in t)
    assert r"of the $\xi$ = 0.01 s case" in sample_entry
    assert f"{counts['drawn']} of the {on} (of {ds.sizes['sample']}) on the map drawn" in sample_entry
    off = next(t for t in entries if t.startswith("off the map"))
    assert "S6 grid's" in off and rf"{counts['off_map']['a_below']} with $a_c$ < $10^{{-2}}$" in off
    # every drawn sample lies inside the map (none is cut by its edge), the case markers are open
    dots = next(ln for ln in ax.get_lines() if ln.get_label() == sample_entry)
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    assert len(dots.get_xdata()) == counts["drawn"]
    assert np.all(
        (dots.get_xdata() >= x0) & (dots.get_xdata() <= x1) & (dots.get_ydata() >= y0) & (dots.get_ydata() <= y1)
    )
    cases = [
        ln
        for ln in ax.get_lines()
        if ln.get_label().endswith(("P(I) = 1.00", "P(I) = 0.00")) or "P(I)" in ln.get_label()
    ]
    assert len(cases) == ds.sizes["regime_case"]
    assert all(ln.get_markerfacecolor() == "none" and ln.get_markersize() <= 5 for ln in cases)


def test_ext6_legends_under_c_and_d_clear_their_x_labels(drawn_uncertainty, tmp_path):
    fig = drawn_uncertainty.fig
    save(fig, [tmp_path / "ext6.png"], close=False)
    for ax in fig.axes[2:4]:
        legend, label = ax.get_legend().get_window_extent(), ax.xaxis.label.get_window_extent()
        assert legend.y1 <= label.y0, ax.get_xlabel()
