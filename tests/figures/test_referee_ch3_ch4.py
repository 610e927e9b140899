"""Referee items on the chapter 3 and 4 figures: each figure says what it shows (the width used, the
iteration and the reference run, the thresholds of its contours, what white cells and marks mean),
with the numbers read from the data, and the added texts cover no data."""

import matplotlib.pyplot as plt
import pytest

from figures.overlap import box_of, boxes_inside, covered
from undulate.analysis.expectations.chapter3 import THESIS_MASK_WIDTH
from undulate.figures import draw_figure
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
