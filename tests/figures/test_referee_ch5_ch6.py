"""Referee items on the Chapter 5 and 6 figures: what each figure must state on its panels.

The products are real outputs of the Chapter 5/6 analyses on the synthetic sweeps of test_chapter5 and
test_chapter6 (analytic speed and work surfaces), so every number the texts print comes from a product.
"""

import math

import numpy as np
import pytest
from matplotlib.colors import same_color

from figures.overlap import box_of, boxes_inside, covered, inside
from undulate.analysis.products import chapter5 as ch5
from undulate.figures.chapter5 import optimal_waveforms, shape_maps


@pytest.fixture(scope="module")
def ch5_products():
    from figures import test_chapter5 as t5

    S4, kin4 = t5.shape_sweep("x", np.logspace(0, 2, 5), amplitude="A0")
    S5, kin5 = t5.shape_sweep("mu_rel", np.logspace(0, 4, 4))
    out = {"frequency_modulation": ch5.frequency_modulation({"S2": t5.s2_grid(), "S2_diag": t5.s2_diag()}, {})}
    out["frequency_waveform"] = ch5.frequency_waveform({"S4": S4, "kin_S4": kin4, **out}, {"refine": 31})
    out["viscosity_waveform"] = ch5.viscosity_waveform({"S5": S5, "kin_S5": kin5}, {"refine": 31})
    return out


def _texts(fig) -> list[str]:
    """Every text of the figure: its own texts, titles, axis labels, legend entries."""
    found = [t.get_text() for t in fig.texts]
    for ax in fig.axes:
        found += [t.get_text() for t in ax.texts]
        found += [ax.get_title(loc) for loc in ("left", "center", "right")]
        legend = ax.get_legend()
        if legend is not None:
            found += [t.get_text() for t in legend.get_texts()]
    if fig._suptitle is not None:
        found.append(fig._suptitle.get_text())
    if fig._supxlabel is not None:
        found.append(fig._supxlabel.get_text())
    return [t for t in found if t]


def _no_overlap(fig) -> None:
    for ax, artist, text in boxes_inside(fig):
        assert covered(ax, box_of(artist)) == [], (text, covered(ax, box_of(artist)))


# ------------------------------------------------------------------------------------------------ Fig 5.3


def test_fig5_3_names_its_bands_and_f_max_and_states_f_c_from_the_line(ch5_products):
    fw = ch5_products["frequency_waveform"]
    fm = ch5_products["frequency_modulation"]
    result = optimal_waveforms.fig5_3({"frequency_waveform": fw}, {})
    # (a_c, b_c) read from the line's own a and b at f/f_c = 1: the characteristic point of Fig 5.1
    assert result.info["a_c"] == pytest.approx(float(fm.attrs["a_c"]), rel=1e-6)
    assert result.info["b_c"] == pytest.approx(float(fm.attrs["b_c"]), rel=1e-6)
    head = result.fig._suptitle.get_text()
    assert f"({result.info['a_c']:.3g}, {result.info['b_c']:.3g})" in head and "$f_c$" in head
    legend = [t.get_text() for t in result.fig.axes[2].get_legend().get_texts()]
    cap = float(fw.attrs["amplitude_cap"])
    assert legend[0] == "not power-limited"
    assert legend[1] == f"power-limited ($A_0$ = {cap:g})"
    assert f"{result.info['f_max']:.3g} $f_c$" in legend[2]
    _no_overlap(result.fig)


# ------------------------------------------------------------------------------------------------ Fig 5.5


def test_fig5_5_states_the_bmr_of_e_and_f_and_what_is_known_of_the_c0_miss(ch5_products):
    vw = ch5_products["viscosity_waveform"].copy(deep=True)
    vw.attrs["bmr_fraction"] = 0.25  # read from the product, not a literal 0.1
    result = shape_maps.fig5_5({"viscosity_waveform": vw}, {})
    for ax in result.fig.axes[4:6]:
        assert ax.get_title("left") == r"BMR*/W*$_\mathrm{max}$ = 0.25 at this µ"
    hi = float(vw["mu_map"].max())
    # a miss of the thesis's c0,max = 1.75 at 10^4 µ0 is explained as far as docs/CHOICES.md knows it
    vw["fastest_c0"].loc[{"mu_rel": hi}] = 1.99
    vw["fastest_grid_edge"] = vw["fastest_grid_edge"].astype(object)
    vw["fastest_grid_edge"].loc[{"mu_rel": hi}] = ""
    note = shape_maps.fig5_5({"viscosity_waveform": vw}, {}).fig._supxlabel.get_text()
    assert "1.99 vs thesis 1.75, interior" in note and "no cause found" in note and '"E25' in note
    # on the grid edge the note says so; met within the row's tolerance, nothing is said
    vw["fastest_grid_edge"].loc[{"mu_rel": hi}] = "c0 = 2.4 (max)"
    assert "on the grid edge c0 = 2.4 (max)" in shape_maps._c0_miss_note(vw, "c0")
    vw["fastest_c0"].loc[{"mu_rel": hi}] = 1.80
    assert shape_maps._c0_miss_note(vw, "c0") == ""
    assert "vs thesis" not in shape_maps.fig5_5({"viscosity_waveform": vw}, {}).fig._supxlabel.get_text()


# ------------------------------------------------------------------------------------------------ Fig 5.7


@pytest.mark.parametrize("a_spread", [0.197, 0.25])
def test_fig5_7_header_agrees_with_the_a_max_row_and_cites_choices_sections_by_title(ch5_products, a_spread):
    from undulate.analysis.expectations import chapter5 as ex5

    vw = ch5_products["viscosity_waveform"].copy(deep=True)
    # scale A_max so that its relative change over µ is a_spread; the headline row judges the same number
    A = vw["fastest_A_mean"].values
    lo, hi = np.nanmin(A), np.nanmax(A)
    mean = np.nanmean((A - lo) / (hi - lo))
    t = (A - lo) / (hi - lo)
    base = (1 - a_spread * mean) / a_spread  # (max − min)/mean = 1/(base + mean) = a_spread
    vw["fastest_A_mean"].values[...] = base + t
    (row,) = [r for r in ex5.rows_viscosity_waveform(vw) if r.quantity == "relative change of A_max over µ"]
    header = optimal_waveforms.fig5_7({"viscosity_waveform": vw}, {}).fig._suptitle.get_text()
    assert f"varies by {a_spread:.0%} across µ" in header
    assert row.reproduced == pytest.approx(a_spread)
    assert ("reproduced" in header) == (row.verdict == "reproduced")
    assert ("outside the row's band" in header) == (row.verdict != "reproduced")
    assert "erratum" not in header and '"E47 — ' in header
    assert '"Fig 5.7F flatness: what the miss is and what it is not"' in header
    assert "hump" in header and "flat speed ridge" in header


# ------------------------------------------------------------------------------------------------ Fig 6.2


@pytest.fixture(scope="module")
def water():
    from figures import test_chapter6 as t6
    from undulate.analysis.products import chapter6 as ch6

    return ch6.water({"S6": t6._water_map(), "S6_diag": t6._water_line()}, {})


def _f_max_note(fig) -> str:
    ax = fig.axes[1]
    (note,) = [t.get_text() for t in ax.texts if "f_\\mathrm{max}" in t.get_text()]
    return note


def test_fig6_2_states_xi_and_does_not_call_a_still_rising_end_a_confirmed_maximum(water):
    from undulate.analysis.expectations.chapter6 import BETA_MAX_DERIVED
    from undulate.figures.chapter6 import water as water_figure

    ds = water.copy(deep=True)
    ds["xi"] = ds["xi"] * 0 + 0.0123  # read from the product
    ds["f_max_reason"] = ds["f_max_reason"].copy(data=np.array("", dtype=object))  # an extremum per the analysis
    rising = np.linspace(0.1, 1.0, ds.sizes[ds["U_body_line"].dims[0]])
    ds["U_body_line"].values[...] = rising  # the largest sample is the line's last
    result = water_figure.fig6_2({"water": ds}, {})
    assert r"$\xi$ = 0.0123 s" in result.fig._suptitle.get_text()
    assert result.info["f_max_kind"] == water_figure.F_MAX_LAST_INTERVAL
    assert result.info["f_max_bracketed_by_samples"] is False
    assert _f_max_note(result.fig).count("\n") == 0  # one line beside the line, clear of the curves
    assert water_figure.F_MAX_LAST_INTERVAL in result.fig.axes[1].get_title("left")  # what it is, above
    title_b, title_d = result.fig.axes[1].get_title("left"), result.fig.axes[3].get_title("left")
    assert '"E45 — ' in title_b and "0.0154 s" in title_b
    assert '"E43 — ' in title_d and f"{BETA_MAX_DERIVED:.2f}" in title_d
    for ax in result.fig.axes:
        assert not any(t.get_text().endswith("E45)") for t in ax.texts)
    # an interior sampled maximum is labelled as one
    ds["U_body_line"].values[...] = rising[::-1] * rising
    result = water_figure.fig6_2({"water": ds}, {})
    assert result.info["f_max_kind"] == water_figure.F_MAX_BRACKETED
    assert result.info["f_max_bracketed_by_samples"] is True
    assert _f_max_note(result.fig).count("\n") == 0 and "thesis 11 Hz" in result.fig.axes[1].get_title("left")
    assert water_figure.F_MAX_LAST_INTERVAL not in result.fig.axes[1].get_title("left")


# ------------------------------------------------------------------------------------------------ ext6_uncertainty


@pytest.fixture(scope="module")
def uncertainty_ds():
    from figures.test_extensions import uncertainty_product

    return uncertainty_product.__wrapped__()


def _legend(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


@pytest.mark.parametrize("open_end", [True, False])
def test_ext6_uncertainty_says_where_an_interval_has_no_upper_end_and_names_the_samples(uncertainty_ds, open_end):
    from undulate.figures.extensions import ext6_uncertainty

    ds = uncertainty_ds.copy(deep=True)
    for name in ("first_log10_eta_interval", "first_log10_E_at_xi_interval", "first_log10_xi_at_E_interval"):
        lo = float(ds[name].values[0])
        ds[name].values[1] = math.inf if open_end and name == "first_log10_E_at_xi_interval" else lo + 0.5
    fig = ext6_uncertainty({"uncertainty": ds}, {}).fig
    text = "no upper bound: beyond\nthe simulated µ range"
    assert (text in _legend(fig.axes[2])) == open_end
    samples = [t for t in _legend(fig.axes[3]) if "one per bootstrap" in t]
    assert len(samples) == 1 and r"of the $\xi$ = 0.01 s case, one per bootstrap" in samples[0]
    # the entry right below the samples is the main case's nominal point
    entries = _legend(fig.axes[3])
    assert entries[entries.index(samples[0]) + 1].startswith(r"$\xi$ = 0.01 s, $E$ inferred")


# ------------------------------------------------------------------------------------------------ numerics footer

_NUMERICS = {
    "S4": {"N": 129, "dt": 0.01, "k": 4, "iterate": 1, "fields": {"window": "all", "every": 0.02, "nodes": 65}},
    "S5": {"N": 129, "dt": 0.01, "k": 4, "iterate": 1},
    "S2_path": {"N": 65, "dt": 0.001, "k": 3, "iterate": 0},
}


def test_footer_groups_sweeps_by_their_discretisation():
    from undulate.figures.numerics import footer_text

    text = footer_text(_NUMERICS)
    assert text.startswith("numerics: N = 129, Δt = 0.01, k = 4, iterated (S4, S5); ")
    assert "N = 65, Δt = 0.001, k = 3, one Newton step (S2_path)" in text
    assert '"E20 — Discretisation"' in text and "\n" not in text
    assert footer_text({}) == ""


@pytest.mark.parametrize("fig_id, footed", [("fig5_3", True), ("ext6_uncertainty", True), ("fig3_5", False)])
def test_render_puts_the_numerics_footer_below_everything_drawn(monkeypatch, tmp_path, fig_id, footed):
    import matplotlib.pyplot as plt

    import undulate.figures as figures
    from undulate.figures import numerics as nm

    drawn = {}

    def draw(fid, datasets, options):
        fig, ax = plt.subplots(figsize=(4, 3), layout="constrained")
        ax.plot([0, 1], [0, 1], label="a line")
        ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.2))  # a legend below the panel
        fig.supxlabel("a footnote")
        drawn["fig"] = fig
        return figures.FigureResult(fig, {})

    monkeypatch.setattr(figures, "draw_figure", draw)
    monkeypatch.setattr(nm, "figure_numerics", lambda fid, paths: _NUMERICS)
    out = tmp_path / "f.png"
    figures.render_figure(fig_id, {}, {"png": out}, tmp_path / "f.json")
    fig = drawn["fig"]
    footers = [t for t in fig.texts if t.get_text().startswith("numerics: ")]
    assert len(footers) == int(footed)
    if footed:
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        renderer = FigureCanvasAgg(fig).get_renderer()  # the figure was closed after saving
        fig.draw_without_rendering()
        top = footers[0].get_window_extent(renderer).y1
        others = [ax.get_tightbbox(renderer) for ax in fig.axes] + [fig._supxlabel.get_window_extent(renderer)]
        assert top < min(b.y0 for b in others)  # below every panel, legend and footnote: covers nothing
        assert footers[0].get_fontsize() >= 6


@pytest.mark.parametrize("loc", ["outside lower center", "outside lower right", "outside right upper"])
def test_a_figure_legend_stays_clear_of_the_footer_in_the_saved_image(tmp_path, loc):
    """The tight saving box ends below the footer; a figure legend anchored to the figure's box slid
    onto the footer in the written image (Figs 4.7, 5.6, A.2, ext5). Measured in the draw that writes
    the PNG, not in a later one."""
    import matplotlib.pyplot as plt

    from undulate.figures import style
    from undulate.figures.numerics import add_footer

    fig, axes = style.figure(1, 2, width=5.0, height=3.0, panel_labels=False)  # the house style: tight saving
    for ax in axes:
        ax.plot([0, 1], [0, 1], label="one")
        ax.plot([0, 1], [1, 0], label="two")
    legend = fig.legend(*axes[0].get_legend_handles_labels(), loc=loc, ncols=2)
    footer = add_footer(fig, "numerics: N = 129, Δt = 0.01, k = 4 (a footer wide enough to reach the legend)")
    seen = {}

    def measure(event):
        renderer = event.renderer
        seen["legend"] = legend.get_window_extent(renderer).frozen()  # pixels of this draw
        seen["footer"] = footer.get_window_extent(renderer).frozen()
        seen["axes"] = [ax.get_tightbbox(renderer).frozen() for ax in axes]  # with tick labels
        seen["size"] = (event.canvas.figure.bbox.width, event.canvas.figure.bbox.height)

    fig.canvas.mpl_connect("draw_event", measure)
    style.save(fig, [tmp_path / "f.png"], close=False)
    leg, foot = seen["legend"], seen["footer"]
    assert not leg.overlaps(foot), (leg, foot)
    assert foot.y1 < leg.y0  # the footer is below the legend, as below everything else
    assert not any(leg.overlaps(a) for a in seen["axes"])  # and the legend keeps its room beside the panels
    width, height = seen["size"]
    assert 0 <= leg.x0 and leg.x1 <= width and 0 <= leg.y0 and leg.y1 <= height  # inside the written image
    plt.close(fig)


# ------------------------------------------------------------------ Figs 5.1 and 5.3, second referee round


def test_fig5_1_keys_the_regime_markers_and_says_what_b_s_ratios_depend_on(ch5_products):
    """Referee: A, C and D draw the line's points as small markers coloured by regime (yellow I, teal II)
    with no key; B prints U_max = 2.75 U_c against the thesis's 2.4 (and f_max 5.6 against 5) without a
    reason.  A key above A names each regime drawn with its marker; B's title says its ratios are to f_c,
    cites the CHOICES section on where f_c is by its title, and gives the f_c (from the line) at which
    U_max/U_c would be the thesis's 2.4."""
    from undulate.analysis.expectations.chapter5 import THESIS_FREQUENCY_5_1
    from undulate.figures.chapter5 import frequency

    fm = ch5_products["frequency_modulation"]
    result = frequency.fig5_1({"frequency_modulation": fm}, {})
    fig = result.fig
    fig.draw_without_rendering()
    ax_a = fig.axes[0]
    key = ax_a.get_legend()
    codes = sorted(set(fm["regime_line"].values.tolist()))
    names = {1: "I", 2: "II", 3: "III"}
    assert [t.get_text() for t in key.get_texts()] == [f"regime {names[c]}" for c in codes]
    assert "(A, C, D)" in key.get_title().get_text()
    drawn = {ln.get_markerfacecolor() for ln in ax_a.get_lines() if ln.get_markersize() == 3.5}
    for handle in key.legend_handles:
        assert any(same_color(handle.get_markerfacecolor(), c) for c in drawn)
    assert box_of(key).y0 >= ax_a.get_window_extent().y1  # above the map: inside it covered lines or markers
    assert result.info["regimes_on_line"] == [names[c] for c in codes]
    title = fig.axes[1].get_title(loc="left")
    assert 'docs/CHOICES.md, "E24 — where $f_c$ is"' in title, title
    # where f_c would have to be for the thesis's ratio, from the line itself
    f, u = fm["f_rel"].values, fm["U_phys_rel"].values
    rising = f <= float(fm["f_max"])
    target = float(fm["U_max_rel"]) / THESIS_FREQUENCY_5_1["U_max"]
    at = float(np.exp(np.interp(np.log(target), np.log(u[rising]), np.log(f[rising]))))
    thesis_f_c = result.info["f_c_giving_thesis_U_max"]
    assert thesis_f_c["f_rel"] == pytest.approx(at) and thesis_f_c["f_max_over_it"] == pytest.approx(
        float(fm["f_max"]) / at
    )
    assert f"({at:.2f}× ours) would give the thesis's" in title and f"= {float(fm['f_max']) / at:.2g} $f_c$" in title
    _no_overlap(fig)


def _bunched(fw):
    """``fw`` with λ_opt falling to a minimum at the middle frequency below f/f_c = 4 and rising again by
    0.02-0.05 L0 (more for the lower levels), the lines 0.01 L0 apart at the ends and crossing between."""
    fw = fw.copy(deep=True)
    capped = list(fw["limit"].values).index("capped")
    levels = fw["level"].values
    for j, _ in enumerate(levels):
        fw["opt_lam_mean"].values[capped, :3, j] = [1.30 - 0.01 * j, 1.20 + 0.004 * (j % 3), 1.25 - 0.005 * j]
    return fw


def test_fig5_3E_states_what_lambda_opt_does_and_labels_its_levels_beside_their_lines(ch5_products):
    """Referee: E's λ_opt turns up again above f/f_c ≈ 2 on most levels while the thesis says it falls, with
    no comment; and the levels are drawn out of order, so the colours are hard to tell apart.  E's title
    states, from the data, the change over the plotted range and which levels rise after an interior
    minimum, where and by how much (facts, no cause); each level's value is written beside its line in its
    colour, nearer its own line than any other and covering none."""
    fw = _bunched(ch5_products["frequency_waveform"])
    result = optimal_waveforms.fig5_3({"frequency_waveform": fw}, {})
    capped = fw.sel(limit="capped")
    below = capped["f_rel"].values < float(fw.attrs["optimal_f_limit"])
    f = capped["f_rel"].values[below]
    lam = capped["opt_lam_mean"].transpose("x", "level").values[below]
    change, rise = lam[-1] - lam[0], lam[-1] - lam.min(axis=0)
    ax_e = result.fig.axes[4]
    title = ax_e.get_title(loc="left")
    assert np.all(change < 0) and np.all(np.argmin(lam, axis=0) == 1)
    assert (
        f"falls over $f/f_c$ = {f[0]:.2g}–{f[-1]:.2g} at every level, by {-change.max():.2g}–{-change.min():.2g} $L_0$"
        in title
    )
    assert "(thesis §5.2.2: falls with f); levels 0.3–0.9 pass a minimum at" in title, title
    assert f"$f/f_c$ = {f[1]:.2g}–{f[1]:.2g} and rise by {rise.min():.2g}–{rise.max():.2g} $L_0$ after it" in title
    info = result.info["lam_opt"]
    assert info["change_over_f"]["0.3"] == pytest.approx(change[0])
    assert info["minimum_then_rise"]["0.9"] == {"f_rel": pytest.approx(f[1]), "rise": pytest.approx(rise[-1])}
    _check_level_labels(result, capped["level"].values)
    # the unchanged product: levels well apart, every one labelled, no interior minimum named
    plain = optimal_waveforms.fig5_3({"frequency_waveform": ch5_products["frequency_waveform"]}, {})
    labels = _check_level_labels(plain, capped["level"].values)
    assert set(labels) == {f"{lv:g}" for lv in capped["level"].values}


def _check_level_labels(result, levels) -> dict:
    """E's level labels: each nearer (vertically) to one of its own levels' lines than to any other line,
    over no line, single levels in their line's colour; the lowest and the highest level labelled.  Returns
    {label text: axis text}."""
    from undulate.figures.chapter5.optimal_waveforms import LEVEL_LINE

    fig = result.fig
    fig.draw_without_rendering()
    ax = fig.axes[4]
    lines = {
        float(ln.get_label()[len(LEVEL_LINE) :]): ln for ln in ax.get_lines() if ln.get_label().startswith(LEVEL_LINE)
    }
    labels = {t.get_text(): t for t in ax.texts if t.get_text() not in "ABCDEF"}
    assert labels and set(result.info["E_level_labels"].values()) == set(labels)
    named = {lv for lv, text in result.info["E_level_labels"].items()}
    assert {f"{levels.min():g}", f"{levels.max():g}"} <= named, named
    for text, artist in labels.items():
        box = box_of(artist)
        assert covered(ax, box) == [], (text, covered(ax, box))
        own = [float(lv) for lv, t in result.info["E_level_labels"].items() if t == text]
        xs = np.linspace(box.x0, box.x1, 7)
        distance = {}
        for lv, ln in lines.items():
            pix = ln.get_transform().transform(np.asarray(ln.get_xydata(), float))
            pix = pix[np.all(np.isfinite(pix), axis=1)]
            y = np.interp(xs, pix[:, 0], pix[:, 1], left=np.nan, right=np.nan)
            gap = np.where(y > box.y1, y - box.y1, np.where(y < box.y0, box.y0 - y, 0.0))
            distance[lv] = np.nanmin(gap) if np.isfinite(gap).any() else np.inf
        assert min(distance[lv] for lv in own) <= min(d for lv, d in distance.items() if lv not in own) + 1, (
            text,
            distance,
        )
        if len(own) == 1:
            assert same_color(artist.get_color(), lines[own[0]].get_color())
    return labels


# ------------------------------------------------------------------ Figs 5.2, 5.3, 6.2 and 6.3, third referee round


def test_fig5_2_states_the_a_b_it_was_computed_at_against_fig5_1s_point_and_keys_the_fastest_cross(ch5_products):
    """Referee: Fig 5.2 never says where in (a, b) it was computed; S3 runs at the thesis code's (1, 10^-2.5),
    not at Fig 5.1's (a_c, b_c).  The header prints the product's (a, b) and, with Fig 5.1's product, its
    f/f_c on Fig 5.1's line and Fig 5.1's (a_c, b_c); panel F's black × has a legend entry."""
    from figures import test_chapter5 as t5

    S3, kin3 = t5.shape_sweep(None)
    wm = ch5.waveform_modulation({"S3": S3, "kin_S3": kin3}, {"refine": 31})
    fm = ch5_products["frequency_modulation"]
    a, b, a_c, b_c = float(wm.attrs["a"]), float(wm.attrs["b"]), float(fm.attrs["a_c"]), float(fm.attrs["b_c"])
    assert (a, b) == pytest.approx((1.0, 10**-2.5)) and a_c != pytest.approx(a)
    section = '(docs/CHOICES.md, "E24 — where $f_c$ is, and the frequency axes of Figs 5.1 and 5.3")'
    alone = shape_maps.fig5_2({"waveform_modulation": wm}, {})
    head = alone.fig._suptitle.get_text()
    assert "computed at (a, b) = (1, $10^{-2.5}$), the thesis code's $(a_c, b_c)$" in head and section in head
    assert alone.info["a"] == pytest.approx(a) and alone.info["b"] == pytest.approx(b)
    result = shape_maps.fig5_2({"waveform_modulation": wm, "frequency_modulation": fm}, {})
    head = result.fig._suptitle.get_text()
    assert f"$f/f_c$ = {a / a_c:.2g} on Fig 5.1's frequency line, not Fig 5.1's $(a_c, b_c)$" in head
    assert f"= ({a_c:.3g}, {b_c:.3g})" in head and section in head
    assert result.info["f_over_f_c"] == pytest.approx(a / a_c) and result.info["fig5_1_a_c"] == pytest.approx(a_c)
    # at Fig 5.1's own point the header says so; off its line, that too
    at_c = wm.assign_attrs(a=a_c, b=b_c)
    head = shape_maps.fig5_2({"waveform_modulation": at_c, "frequency_modulation": fm}, {}).fig._suptitle.get_text()
    assert "= Fig 5.1's $(a_c, b_c)$" in head and "not Fig 5.1's" not in head
    off = wm.assign_attrs(b=2 * b)
    head = shape_maps.fig5_2({"waveform_modulation": off, "frequency_modulation": fm}, {}).fig._suptitle.get_text()
    assert "off Fig 5.1's frequency line, not Fig 5.1's" in head
    # panel F: the black × at (1, 1) is named in the legend, and the legend covers nothing
    ax_f = result.fig.axes[5]
    legend = ax_f.get_legend()
    entries = dict(zip([t.get_text() for t in legend.get_texts()], legend.legend_handles))
    cross = entries[r"fastest (COT$_\mathrm{max}$)"]
    assert cross.get_marker() == "x" and cross.get_color() == "black"
    (drawn,) = [ln for ln in ax_f.get_lines() if ln.get_marker() == "x"]
    assert np.allclose(drawn.get_xydata(), [[1.0, 1.0]])
    result.fig.draw_without_rendering()
    assert covered(ax_f, box_of(legend)) == []


@pytest.fixture(scope="module")
def dense_frequency_waveform(ch5_products):
    """Fig 5.3's product on 12 frequencies (9 below f/f_c = 4), with E's λ_opt lines bunched within 0.02 L0
    and crossing at every sample, as the full run's 0.3-0.7 lines do."""
    from figures import test_chapter5 as t5

    S4, kin4 = t5.shape_sweep("x", np.logspace(0, 2, 12), amplitude="A0")
    fw = ch5.frequency_waveform({"S4": S4, "kin_S4": kin4, **ch5_products}, {"refine": 31})
    capped = list(fw["limit"].values).index("capped")
    f = fw["f_rel"].values
    for j, _ in enumerate(fw["level"].values):
        fw["opt_lam_mean"].values[capped, :, j] = 1.25 - 0.03 * np.log(f) + 0.003 * ((3 * j) % 7 - 3) * np.cos(3 * f)
    return fw


def test_fig5_3_marks_every_level_with_its_own_shape_on_d_e_f_and_in_the_key(dense_frequency_waveform):
    """Referee: of E's seven λ_opt levels only five carry a label, and 0.4 and 0.5 are told apart by colour
    alone (in grey scale not at all).  Each level's line in D, E and F carries markers of a shape of its own
    (on samples of that line, in its colour), at least one per level; the colour bar carries the same shapes
    on the levels' cells; no two markers in a panel hide each other, even where E's lines bunch."""
    from undulate.figures.chapter5.optimal_waveforms import LEVEL_LINE, LEVEL_MARK

    fw = dense_frequency_waveform
    result = optimal_waveforms.fig5_3({"frequency_waveform": fw}, {})
    fig = result.fig
    fig.draw_without_rendering()
    shapes = result.info["level_markers"]
    levels = [f"{lv:g}" for lv in fw["level"].values]
    assert list(shapes) == levels and len(set(shapes.values())) == len(levels)  # one shape per level

    def by_level(ax, prefix):
        return {ln.get_label()[len(prefix) :]: ln for ln in ax.get_lines() if ln.get_label().startswith(prefix)}

    for ax in (fig.axes[3], fig.axes[4], fig.axes[5]):
        marks, lines = by_level(ax, LEVEL_MARK), by_level(ax, LEVEL_LINE)
        assert set(marks) == set(levels)
        pix = []
        for lv, mark in marks.items():
            assert mark.get_marker() == shapes[lv] and same_color(mark.get_markerfacecolor(), lines[lv].get_color())
            xy = mark.get_xydata()
            assert len(xy) >= 1 and all(np.isclose(lines[lv].get_xydata(), p).all(axis=1).any() for p in xy)
            pix += list(ax.transData.transform(xy))
        pix = np.array(pix)
        apart = np.hypot(*(pix[:, None] - pix[None]).transpose(2, 0, 1)) + np.eye(len(pix)) * 1e9
        assert apart.min() >= max(ln.get_markersize() for ln in marks.values()) * fig.dpi / 72
    (bar,) = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    key = {f"{float(ln.get_ydata()[0]):g}": ln.get_marker() for ln in bar.get_lines()}
    assert key == shapes
    for label in [t for t in fig.axes[4].texts if t.get_text() in levels]:  # E's labels cover no marker
        assert covered(fig.axes[4], box_of(label)) == [], label.get_text()


def _full_like_water(water, end: float):
    """``water`` with the full run's shape along the line: U*/U*max 1 at low f falling to ``end`` at the
    line's end, U* f rising to the end, f_max a spline peak in the last interval."""
    ds = water.copy(deep=True)
    f = ds["f_line"].values
    rel = 1 / np.sqrt(1 + (np.sqrt(1 / end**2 - 1) * f / f[-1]) ** 2)
    ds["U_line_rel"].values[...] = rel
    ds["U_body_line"].values[...] = rel * f / f[-1] * 0.36
    ds["f_max"] = ds["f_max"] * 0 + 0.985 * f[-1]
    ds["f_max_reason"] = ds["f_max_reason"].copy(data=np.array("", dtype=object))
    return ds


def test_fig6_2A_says_panel_B_carries_the_speed_of_the_white_line_markers(water):
    """Referee: A's markers along the frequency line are plain white where the caption has them coloured
    by U*/U*max (coloured, they vanish into the map, whose colour beneath them is that speed).  A's legend
    says so: their U*/U*max is panel B's curve."""
    from undulate.figures.chapter6 import water as water_figure

    fig = water_figure.fig6_2({"water": water}, {}).fig
    entry = [t.get_text() for t in fig.axes[0].get_legend().get_texts() if "frequency line" in t.get_text()]
    assert len(entry) == 1 and r"white: their $U^*/U^*_\mathrm{max}$ is panel B's curve" in entry[0]


def _f_max_note_covers(water, ends) -> dict:
    """For each end of B's U*/U*max curve, whether the rotated "f_max ≈ 16.8 Hz" note covers a curve."""
    import matplotlib.pyplot as plt

    from undulate.figures.chapter6 import water as water_figure

    hit = {}
    for end in ends:
        fig = water_figure.fig6_2({"water": _full_like_water(water, end)}, {}).fig
        fig.draw_without_rendering()
        ax = fig.axes[1]
        (note,) = [t for t in ax.texts if "f_\\mathrm{max}" in t.get_text()]
        hit[round(end, 3)] = covered(ax, box_of(note))
        assert note.get_rotation() == 90 and note.get_text().count("\n") == 0
        plt.close(fig)
    return hit


def test_fig6_2B_keeps_the_f_max_note_off_the_curves(water):
    """Referee: B's rotated "f_max ≈ 16.8 Hz" was crossed by the U*/U*max curve (placed before D's title and
    the header shrank panel B).  Placed in the final layout, the note covers no curve for curves ending at
    six places across U*/U*max = 0.3-0.75, the full run's 0.49 among them (every 0.025: the slow test below;
    each end draws the whole figure, 3.4 s)."""
    hit = _f_max_note_covers(water, [0.30, 0.39, 0.49, 0.57, 0.66, 0.75])
    assert all(not v for v in hit.values()), {k: v for k, v in hit.items() if v}


@pytest.mark.slow
def test_fig6_2B_keeps_the_f_max_note_off_the_curves_wherever_they_end(water):
    hit = _f_max_note_covers(water, np.arange(0.30, 0.76, 0.025))
    assert all(not v for v in hit.values()), {k: v for k, v in hit.items() if v}


def test_fig6_3E_legend_names_the_zero_error_points(ch5_products):
    """Referee: the white dots along E's zero-error line (the per-E crossings the free fit is fitted to) had
    no entry in the "panel E" legend below the figure.  The entry names them as ext6 does, with the sweep
    the product read, and its marker is the dots' own, visible on the legend's white."""
    from figures import test_chapter6 as t6
    from undulate.analysis.experiments import DATA_DIR
    from undulate.analysis.products import chapter6 as ch6
    from undulate.figures.chapter6 import inference

    fits = ch6.fits({"data": DATA_DIR / "fang_yen_2010.csv"}, {})
    ds = ch6.inference({"S8": t6._s8(), "fits": fits}, {})
    ds.attrs["inputs"] = "S8=S8.nc, fits=fang_yen_fits.nc"  # as the pipeline stores it
    fig = inference.fig6_3({"inference": ds}, {}).fig
    (legend,) = fig.legends
    entries = dict(zip([t.get_text() for t in legend.get_texts()], legend.legend_handles))
    (label,) = [t for t in entries if t.startswith("zero-error points (S8)")]
    handle = entries[label]
    (dots,) = [
        ln
        for ln in fig.axes[4].get_lines()
        if len(ln.get_xydata()) == ds["line_log10_E"].size
        and np.allclose(ln.get_xydata(), np.c_[ds["line_log10_E"].values, ds["line_log10_xi"].values])
    ]
    assert dots.get_label() == label and handle.get_marker() == dots.get_marker() != "None"
    assert same_color(handle.get_markerfacecolor(), "white") and not same_color(handle.get_markeredgecolor(), "white")


def test_fig5_2_and_5_5_label_every_constant_speed_line_with_its_level(ch5_products):
    """Referee: the red dashed U/Umax = ℓ lines of Figs 5.2D/E and 5.5C–F had no values.  Each now names its
    level in red on a halo, in the panel, over no marker or text; one without room, under the x label."""
    from figures.test_chapter5 import shape_sweep

    wm = ch5.waveform_modulation(dict(zip(("S3", "kin_S3"), shape_sweep(None))), {"refine": 31})
    vw = ch5_products["viscosity_waveform"]
    figs = [
        shape_maps.fig5_2({"waveform_modulation": wm}, {}).fig,
        shape_maps.fig5_5({"viscosity_waveform": vw}, {}).fig,
    ]
    for fig, panels, ds in zip(figs, ((3, 4), (2, 3, 4, 5)), (wm, vw)):
        fig.draw_without_rendering()
        for ax in (fig.axes[i] for i in panels):
            labels = [t for t in ax.texts if same_color(t.get_color(), shape_maps.RED)]
            note = ax.get_xlabel().split("no room for its label: $U/U_\\mathrm{max}$ = ")[1:]
            names = [t.get_text() for t in labels] + (note[0].split(", ") if note else [])
            assert labels and sorted(names) == sorted(f"{lv:g}" for lv in ds["level"].values), names
            for box, label in ((t.get_window_extent(), t) for t in labels):
                assert inside(ax, box) and label.get_path_effects() and covered(ax, box) == [], label.get_text()
                assert sum(box.overlaps(o.get_window_extent()) for o in ax.texts if o.get_text()) == 1  # itself
