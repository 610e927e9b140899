"""ext6_uncertainty: the uncertainty product on the synthetic Chapter 6 inputs, drawn into four labelled panels."""

import json
import math

import numpy as np
import pytest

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
