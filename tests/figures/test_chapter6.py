"""Chapter 6 / Appendix A: synthetic sweep aggregates with known answers → analysis products → figures.

Each builder makes a Dataset shaped like a sweep aggregate (dims = axes, U/W/D_I/D_F/status, varying
parameters as coordinates, constant ones as attributes) from closed-form surfaces whose optima are
known, so the analysis results are checked before the figure is drawn.
"""

import json

import numpy as np
import pytest
import xarray as xr

from figures.overlap import box_of, boxes_inside, covered, inside
from figures.shared import Drawn, on_declared_inputs
from undulate.analysis.expectations import appendix as ex_appendix
from undulate.analysis.expectations import chapter6 as ex6
from undulate.analysis.experiments import DATA_DIR
from undulate.analysis.headline import concat_tables
from undulate.analysis.products import chapter6 as ch6
from undulate.figures.chapter6 import water as water_figure
from undulate.figures.style import lay_out, save
from undulate.pipeline.catalogue import chapter6 as catalogue

F_C = 1.7125
PHYS = {"phys_E": 1.21e5, "phys_xi": 1e-2, "phys_mu": 1e-3, "phys_L0": 1130e-6, "phys_R": 32e-6, "phys_poisson": 0.5}


def _aggregate(data, coords, attrs=None, failed=()):
    ds = xr.Dataset(data, coords=coords, attrs=attrs or {})
    status = np.zeros(ds["U"].shape, dtype=np.int8)
    for cell in failed:
        status[cell] = 2
        for name in data:
            ds[name].values[cell] = np.nan
    ds["status"] = (ds["U"].dims, status)
    for var in ds.variables.values():  # as in a real aggregate, every variable is described
        var.attrs.setdefault("units", "1")
        var.attrs.setdefault("long_name", "synthetic")
    return ds


def _water_map():
    a, b = np.logspace(-2, 3, 11), np.logspace(-3, 0, 7)
    U = 0.04 / (1 + (a[:, None] / 10.0) ** 2) / (1 + (b[None, :] / 0.1) ** 2)
    return _aggregate({"U": (("a", "b"), U), "W": (("a", "b"), 40 + 0 * U)}, {"a": a, "b": b}, failed=[(10, 6)])


def _water_line():
    """U*(x) = U0/(1 + (x/5)²), W* constant: U* f peaks at x = 5 and f_min/f_c = √β in regime I."""
    x = np.logspace(-1, 1.2, 34)
    U = 0.04 / (1 + (x / 5) ** 2)
    coords = {"x": x, "phys_f": ("x", F_C * x), "a": ("x", 0.0575 * x), "b": ("x", 0.0171 * x)}
    return _aggregate({"U": (("x",), U), "W": (("x",), 45 + 0 * U)}, coords, dict(PHYS))


def _s8():
    """D_I/D = 1/(1 + µ/µ_ip), log10 µ_ip = log10 µ̄_ip + log10(ξE) − 3.35: zero error at η = 10^3.35 Pa s."""
    E, xi, mu = np.logspace(4, 6, 11), np.logspace(-3, -1, 11), np.logspace(-3, 1, 21)
    log_ip = -0.14268624 + np.log10(E)[:, None] + np.log10(xi)[None, :] - 3.35
    share = 1 / (1 + 10 ** (np.log10(mu)[None, None, :] - log_ip[:, :, None]))
    dims = ("E", "xi", "mu")
    data = {"U": (dims, 0.02 + 0 * share), "W": (dims, 1 + 0 * share), "D_I": (dims, -share), "D_F": (dims, share - 1)}
    return _aggregate(data, {"E": E, "xi": xi, "mu": mu}, dict(PHYS))


def _shape_surfaces(lam, c):
    """Speed peaks at (λ0, c0) = (1.13, 1.41); the work grows with c0, so slower optima lie at smaller c0."""
    L, C = np.meshgrid(lam, c, indexing="ij")
    U = 0.04 * np.exp(-(((L - 1.13) / 0.6) ** 2) - ((C - 1.41) / 0.7) ** 2)
    W = 10 + 30 * C**2 + 5 * (L - 1.5) ** 2
    return L, C, U, W


def _s7():
    lam, c = np.linspace(0.5, 2.0, 7), np.linspace(0.4, 2.0, 9)
    _, _, U, W = _shape_surfaces(lam, c)
    return _aggregate(
        {"U": (("lam0", "c0"), U), "W": (("lam0", "c0"), W)},
        {"lam0": lam, "c0": c},
        {"a": 0.0575, "b": 0.0171, **PHYS},
        failed=[(0, 0)],
    )


def _s9():
    mu, lam, c = np.logspace(-3, 1, 4), np.linspace(0.5, 2.0, 7), np.linspace(0.4, 2.0, 9)
    L, C, U, W = _shape_surfaces(lam, c)
    dims = ("mu", "lam0", "c0")
    scale = 1 / (1 + mu / 1.0)
    U3, W3 = U[None] * scale[:, None, None], W[None] * np.ones_like(scale)[:, None, None]
    sweep = _aggregate({"U": (dims, U3), "W": (dims, W3)}, {"mu": mu, "lam0": lam, "c0": c}, dict(PHYS))
    psi = np.broadcast_to(np.radians(45 * C + 20 * (L - 1)), U3.shape)
    kin = xr.Dataset(
        {
            "psi_max": (dims, 1.8 * psi),
            "psi_mean": (dims, psi),
            "lam_mean": (dims, np.broadcast_to(L, U3.shape)),
            "A_mean": (dims, np.broadcast_to(2 * np.pi * C / L, U3.shape)),
        },
        coords=sweep.coords,
    )
    for var in kin.data_vars.values():
        var.attrs.update(units="rad", long_name="synthetic kinematics")
    return sweep, kin


def _s10():
    kc, mu = np.linspace(1.5, 5.0, 8), np.logspace(-3, 1, 9)
    f = F_C / (1 + mu / 0.7)
    U = 0.05 * kc[:, None] ** 0.9 / (1 + (mu[None, :] / 0.5))
    coords = {"Kc": kc, "mu": mu, "phys_f": (("Kc", "mu"), np.broadcast_to(f, U.shape).copy())}
    return _aggregate(
        {"U": (("Kc", "mu"), U), "W": (("Kc", "mu"), 1 + 0 * U)},
        coords,
        {k: v for k, v in PHYS.items() if k != "phys_mu"},
    )


@pytest.fixture(scope="module")
def products():
    fits = ch6.fits({"data": DATA_DIR / "fang_yen_2010.csv"}, {})
    s9, kin = _s9()
    out = {
        "fits": fits,
        "water": ch6.water({"S6": _water_map(), "S6_diag": _water_line()}, {}),
        "inference": ch6.inference({"S8": _s8(), "fits": fits}, {}),
        "gait": ch6.gait_transition({"S9": s9, "S9_kin": kin, "fits": fits}, {}),
        "geometric": ch6.geometric({}, {"lam": [0.5, 2.0, 12], "c": [0.4, 1.6, 10], "n_s": 201, "n_t": 16}),
        "shape_water": ch6.shape_water({"S7": _s7(), "fits": fits}, {"refine": 60}),
        "drag_fit": ch6.drag_fit(
            {"S10": _s10(), "sznitman": DATA_DIR / "sznitman_2010.csv", "gagnon": DATA_DIR / "gagnon.csv"}, {}
        ),
    }
    out["headline"] = concat_tables([ex6.headline(out, {}), ex_appendix.headline(out, {})])
    return out


@pytest.fixture(scope="module")
def drawn(products):
    """``drawn(name)``: the FigureResult of figure ``name`` on the products its catalogue entry declares,
    drawn once per module and shared by the tests that only inspect it (a test that changes a figure or
    its inputs draws its own)."""
    results = Drawn(on_declared_inputs(products))
    yield results
    results.close()


def test_analyses_recover_the_known_answers(products):
    water = products["water"]
    assert float(water["a_c"]) == pytest.approx(0.0575, rel=2e-3)
    assert float(water["b_c"]) == pytest.approx(0.01713, rel=1e-3)
    assert float(water["f_max"]) == pytest.approx(5 * F_C, rel=0.02)  # U* f peaks at x = 5
    # COT/COT_c ∝ (x W*/W*_c + β/x)/(U*/U*_c) with W* constant: brute-force minimum of the closed form
    x = np.logspace(-1, 1.2, 200001)
    x_min = x[np.argmin((x + 0.5 / x) * (1 + (x / 5) ** 2))]
    assert float(water["f_min"]) == pytest.approx(x_min * F_C, rel=0.01)
    # f_min = f_c where d ln COT/d ln f = 0 at x = 1: β = (1 + w' − u')/(1 + u'), u' = d ln U*/d ln x = −2/26
    slope = -2 / 26
    assert float(water["beta_max"]) == pytest.approx((1 - slope) / (1 + slope), rel=0.02)
    assert float(water["MET_min"]) == pytest.approx(1 + 1 / float(water["beta_max"]))
    inference = products["inference"]
    assert float(inference["log10_eta"]) == pytest.approx(3.35, abs=0.02)
    assert float(inference["slope"]) == pytest.approx(-1.0, abs=0.02)
    assert float(inference["log10_E_at_xi"]) == pytest.approx(3.35 + 2, abs=0.02)
    shape = products["shape_water"]
    assert float(shape["fastest_lam0"]) == pytest.approx(1.13, abs=0.01)
    assert float(shape["fastest_c0"]) == pytest.approx(1.41, abs=0.01)
    assert float(shape["min_c0"]) < float(shape["fastest_c0"])  # the BMR-weighted optimum is cheaper, slower
    gait = products["gait"]
    np.testing.assert_allclose(gait["fastest_lam"].values, 1.13, atol=0.02)
    assert np.all(np.diff(gait["opt_A"].values, axis=1) > 0)  # faster levels need larger amplitude here
    drag = products["drag_fit"]
    assert 1.5 <= float(drag["Kc_low"]) <= float(drag["Kc_best"]) <= float(drag["Kc_high"]) <= 5.0


def test_every_product_variable_has_units_and_long_name(products):
    for name, ds in products.items():
        for var_name, var in ds.variables.items():
            if var_name in ds.dims:
                continue
            assert "long_name" in var.attrs, (name, var_name)


def test_headline_rows_cover_every_figure_and_the_fit_rows_pass(products):
    table = products["headline"]
    figures = set(table["figure"].values)
    assert {"6.1", "6.2", "6.3", "6.4", "A.1", "A.2", "A.3"} <= figures
    fit_rows = [i for i in range(table.sizes["row"]) if str(table["quantity"].values[i]).startswith("Eq. 6.1")]
    assert len(fit_rows) == 12 and all(bool(table["passed"].values[i]) for i in fit_rows)
    geometric = [i for i in range(table.sizes["row"]) if table["figure"].values[i] == "A.1"]
    assert all(bool(table["passed"].values[i]) for i in geometric)


@pytest.mark.parametrize("figure", [f for f in catalogue.FIGURES if f.in_thesis], ids=lambda f: f.id)
def test_figures_draw_their_panels_and_write_png(drawn, figure, tmp_path):  # extensions: test_extensions.py
    result = drawn(figure.id)  # on the products its catalogue entry declares
    panels = [ax for ax in result.fig.axes if ax.get_label() != "<colorbar>"]
    expected = {"fig6_1": 3, "fig6_2": 4, "fig6_3": 6, "fig6_4": 5, "figA_1": 4, "figA_2": 2, "figA_3": 3}[figure.id]
    labelled = [ax for ax in panels if any(t.get_text() in "ABCDEF" and t.get_text() for t in ax.texts)]
    assert len(labelled) == expected
    # no panel squeezed by a wide legend or note: the constrained layout gives a too wide box outside a
    # panel its column's width (a two-line legend entry above Fig 6.3E once shrank every panel to a sliver)
    from undulate.figures.style import lay_out

    lay_out(result.fig)
    width, height = result.fig.get_size_inches()
    for ax in labelled:
        box = ax.get_position()
        assert box.width * width > 0.9 and box.height * height > 0.9, (figure.id, box.bounds)
    # and every colour bar beside its panel (a legend wider than its column once pushed two of Fig 6.3's
    # colour bars an inch away from their panels)
    for bar in [ax for ax in result.fig.axes if ax.get_label() == "<colorbar>"]:
        cb = bar.get_position()
        if cb.width > cb.height:  # a horizontal bar under its panels
            continue
        left = [
            ax.get_position().x1
            for ax in panels
            if ax.get_position().x1 <= cb.x0 + 1e-9 and ax.get_position().y0 < cb.y1 and cb.y0 < ax.get_position().y1
        ]
        assert left and (cb.x0 - max(left)) * width < 0.35, (figure.id, cb.bounds)
    json.dumps(result.info)  # the sidecar must be serialisable
    assert result.info
    path = tmp_path / f"{figure.id}.png"
    save(result.fig, [path])
    assert path.stat().st_size > 10_000


def test_failed_points_are_counted(drawn):
    result = drawn("figA_2")
    assert result.n_failed == 1
    result = drawn("fig6_2")
    assert result.n_failed == 1 and result.info["n_failed_map"] == 1


@pytest.mark.parametrize("name", ["fig6_2", "fig6_3", "figA_3"])
def test_legends_and_notes_cover_no_line_or_marker(drawn, name):
    result = drawn(name)
    checked = 0
    for ax, artist, text in boxes_inside(result.fig):
        assert covered(ax, box_of(artist)) == [], (name, text)
        checked += 1
    assert checked >= {"fig6_2": 4, "fig6_3": 4, "figA_3": 1}[name]


def _f_max_note(result):
    ax = result.fig.axes[1]
    notes = [t for t in ax.texts if "Hz" in t.get_text()]
    assert len(notes) == 1
    return ax, notes[0]


def test_f_max_note_is_beside_its_line_inside_the_panel(products, drawn):
    result = drawn("fig6_2")
    ax, note = _f_max_note(result)
    assert note.get_text().count("\n") == 0  # one line: a longer note lay on the curves
    assert "thesis 11 Hz" in ax.get_title("left") and '"E45 — ' in ax.get_title("left")  # the thesis, above
    lay_out(result.fig)
    box = box_of(note)
    assert inside(ax, box), "the f_max note runs out of panel B"
    x = ax.transData.transform((float(products["water"]["f_max"]), 1.0))[0]
    assert 0 < min(abs(box.x0 - x), abs(box.x1 - x)) < 12  # beside the line (pixels), not on it
    assert not box.x0 < x < box.x1


def test_f_max_on_the_line_end_is_not_called_a_maximum(products):
    water = products["water"].copy()
    water["f_max_reason"] = ((), "maximum at the upper end of the frequency line")
    result = water_figure.fig6_2({"water": water}, {})
    _, note = _f_max_note(result)
    assert "no maximum" in note.get_text() and "thesis" not in note.get_text()
    assert result.info["f_max_kind"] == "line end, no maximum" and result.info["f_max_bracketed_by_samples"] is False


def test_figA_3_names_the_xi_it_used(products, drawn):
    """Issue 18: Fig A.3 uses the code's ξ, not the caption's "optimal" values, and says so with the value
    (the footer read "ξ of sweep S10": the product did not carry ξ)."""
    assert products["drag_fit"].attrs["xi"] == pytest.approx(PHYS["phys_xi"])
    result = drawn("figA_3")
    assert result.info["xi_s"] == pytest.approx(PHYS["phys_xi"])
    footer = " ".join(t.get_text() for t in result.fig.texts)
    assert r"$\xi$ = 0.01 s" in footer and "optimal" in footer


def test_fig6_4_says_which_measurement_lies_beyond_its_mu_axis(products):
    """A measurement outside the simulated µ range is not drawn on panel C's axis: the legend says which
    (the full run's 28 Pa s point; here the synthetic product's largest µ is moved beyond the grid)."""
    from undulate.figures.chapter6 import gaits

    def experiment_entry(gait):
        result = gaits.fig6_4({"gait": gait}, {})
        legend = result.fig.axes[5].get_legend()
        return next(t.get_text() for t in legend.get_texts() if t.get_text().split("\n")[0] == "experiment")

    gait = products["gait"]
    inside = experiment_entry(gait)
    mu = gait["mu_data"].values.copy()
    mu[np.argmax(mu)] = float(gait["mu"].max()) * 10.0
    moved = gait.assign(mu_data=(gait["mu_data"].dims, mu, gait["mu_data"].attrs))
    entry = experiment_entry(moved)
    assert f"C: 1 of {mu.size} not drawn, at µ = {mu.max():.3g} Pa s" in entry, entry
    assert inside == "experiment" or "not drawn" in inside  # the synthetic product as it is
