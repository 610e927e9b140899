"""The report's captions say what their figures show.

A caption paraphrases the thesis's caption; where the reproduction differs it gives the thesis's claim marked
as the thesis's ("(thesis: …)" or a clause opening with "Thesis:").  Everything else a caption states is the
reproduction's, so it must be what the figure's sidecar says: a number at the precision the caption writes
it, the cutoff, N or operating point the figure uses, where the COT minimum lies and whether the contours
bend.  The figures are drawn from the synthetic inputs of the figure tests, whose numbers are not the full
run's: a caption that gives one of the run-dependent numbers looked for here as its own fails, which is the
point (such numbers belong on the figure, with the caption pointing to the note that prints them).  A figure
is drawn only for a claim its caption makes.
"""

import math
import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
import yaml

from figures import test_chapter5 as chapter5_synthetic
from figures.synthetic_data import synthetic_convergence, write_convergence_inputs, write_showcase_inputs
from figures.test_chapter4 import inputs  # noqa: F401 (the synthetic (a, b) plane of the Chapter 4 figures)
from undulate.analysis.expectations.chapter3 import THESIS_RUNTIME_N
from undulate.analysis.products import chapter5 as chapter5_products
from undulate.figures import draw_figure, open_inputs
from undulate.figures.chapter4.energetics import BEND_MIN_DEG
from undulate.pipeline import catalogue

REPO = Path(__file__).resolve().parents[2]
CHOICES = (REPO / "docs" / "CHOICES.md").read_text()

#: a span giving the thesis's claim: a parenthesis opening with "thesis", or a clause opening with "thesis:"
#: up to the clause's end
THESIS_SPAN = re.compile(r"\(thesis\b[^()]*\)|\bthesis:.*?(?:;|\.\s|\.?$)", re.IGNORECASE)
NUMBER_WORDS = {w: i for i, w in enumerate("zero one two three four five six seven eight nine ten".split())}
#: "3 decades", "three decades", "3 (energy) decades"
DECADES = re.compile(r"\b(\d+(?:\.\d+)?|" + "|".join(NUMBER_WORDS) + r")\s+(?:\([^()]*\)\s+)?decades?\b")
#: the counts a figure's text writes before "decades": one or a comma-separated list
FIGURE_DECADES = re.compile(r"((?:\d+(?:\.\d+)?,\s*)*\d+(?:\.\d+)?)\s+decades?\b")
ITERATION_LABEL = re.compile(r"(\w+) iteration \(thesis: (\w+)\)")


def caption(fig_id: str) -> str:
    return catalogue.figure(fig_id).caption


def ours(text: str) -> str:
    """What a caption states as the reproduction's: the caption without its thesis spans."""
    return THESIS_SPAN.sub(" ", text)


def agrees(written: str, value: float) -> bool:
    """``value`` written to the precision of ``written`` ("0.5", "2.4", "35") is ``written``."""
    decimals = len(written.split(".")[1]) if "." in written else 0
    return math.isfinite(value) and round(float(value), decimals) == float(written)


def texts(fig) -> list[str]:
    return [t.get_text() for t in fig.findobj(plt.Text) if t.get_text()]


@pytest.fixture(scope="module")
def drawn(tmp_path_factory, inputs):  # noqa: F811
    """``drawn(fig_id)``: the figure on synthetic inputs, drawn once per module (its info is the sidecar)."""
    tmp = tmp_path_factory.mktemp("captions")
    # every N and both Δt of §3.5.2's comparison, so the note can compare at the thesis's N
    convergence = open_inputs(
        write_convergence_inputs(tmp, synthetic_convergence(dts=(1e-2, 1e-3), Ns=(250, 750, 1000), ks=(1, 2)))
    )
    (tmp / "showcase").mkdir()
    showcase = open_inputs(write_showcase_inputs(tmp / "showcase"))
    sources = {"fig3_7": showcase, "fig3_9": convergence}
    results = {}

    def draw(fig_id):
        if fig_id not in results:
            data = sources.get(fig_id) or {key: inputs[key] for key in catalogue.figure(fig_id).inputs}
            results[fig_id] = draw_figure(fig_id, data, {})
            plt.close(results[fig_id].fig)
        return results[fig_id]

    yield draw
    results.clear()


def test_no_caption_names_as_ours_an_iteration_scheme_the_figures_do_not_use(drawn):
    """Fig 3.9's legend names the scheme of the iterated runs and the thesis's: a caption gives the thesis's
    only as the thesis's, and the captions of the iterated-run figures name the one used."""
    labels = [m for t in texts(drawn("fig3_9").fig) if (m := ITERATION_LABEL.search(t))]
    assert labels, texts(drawn("fig3_9").fig)
    used, thesis = labels[0].groups()
    assert used != thesis
    for fig in catalogue.FIGURES:
        assert thesis not in ours(fig.caption), (fig.id, ours(fig.caption))
    for fig_id in ("fig3_8", "fig3_9"):
        assert used in ours(caption(fig_id)), fig_id


def test_fig3_9_caption_names_the_N_its_note_compares_at(drawn):
    ranking = drawn("fig3_9").info["thesis_ranking"]
    named = re.search(r"our pair at the thesis's N = (\d+)", ours(caption("fig3_9")))
    assert named, caption("fig3_9")
    assert int(named.group(1)) == ranking["N"] == THESIS_RUNTIME_N
    thesis = re.search(r"Thesis: [^;]*?at N = (\d+)", caption("fig3_9"))
    assert thesis and int(thesis.group(1)) == THESIS_RUNTIME_N


def _figure_decades(result) -> list[float]:
    """The decade counts a figure gives as the reproduction's: the numbers its texts write before "decades"
    ("2 decades", "6.3, 7.0, 3.9 decades"; not inside a thesis span) and the sidecar's ``*_decades`` entries
    (not the thesis's)."""
    found = [
        float(n)
        for t in texts(result.fig)
        for counts in FIGURE_DECADES.findall(ours(t))
        for n in re.findall(r"\d+(?:\.\d+)?", counts)
    ]

    def walk(info):
        for key, value in info.items():
            if isinstance(value, dict):
                walk(value)
            elif "decades" in key and not key.startswith("thesis") and isinstance(value, (int, float)):
                found.append(float(value))

    walk(result.info)
    return found


@pytest.mark.parametrize("fig_id", ["fig3_7", "fig4_8", "fig4_9"])
def test_a_decade_count_a_caption_gives_as_ours_is_its_figures(drawn, fig_id):
    """Drawn only where the caption gives a count as the reproduction's."""
    for written in DECADES.findall(ours(caption(fig_id))):
        written, figure_counts = str(NUMBER_WORDS.get(written, written)), _figure_decades(drawn(fig_id))
        assert any(agrees(written, v) for v in figure_counts), (fig_id, written, figure_counts)


def test_fig4_4_caption_names_the_cutoff_its_figure_uses(drawn):
    info = drawn("fig4_4").info
    used = re.search(r"s_cut = ([\d.]+)", ours(caption("fig4_4")))
    assert used and agrees(used.group(1), info["s_cut"]), (caption("fig4_4"), info["s_cut"])
    thesis = re.search(r"s_cut = [\d.]+ \(thesis:? ([\d.]+)", caption("fig4_4"))
    assert thesis is None or agrees(thesis.group(1), info["s_cut_thesis"])


def test_fig4_8_caption_places_the_cot_minimum_and_the_contours_as_panel_F_does(drawn):
    info, text = drawn("fig4_8").info, ours(caption("fig4_8"))
    edges, turn = set(info["COT_min_on_grid_edges"]), abs(info["COT_contour_bend"]["turn_deg"])
    claims = {
        "bottom-right corner": {"bottom", "right"} <= edges,
        "short of the corner": not {"bottom", "right"} <= edges,
        "bottom edge": "bottom" in edges,
        "straight, parallel": turn <= BEND_MIN_DEG,
        "bend": turn > BEND_MIN_DEG,
    }
    made = {claim: holds for claim, holds in claims.items() if claim in text}
    assert any(c in made for c in ("bottom-right corner", "short of the corner", "bottom edge")), text
    assert any(c in made for c in ("straight, parallel", "bend")), text
    assert all(made.values()), (made, info["COT_min_on_grid_edges"], info["COT_contour_bend"])


@pytest.mark.parametrize("fig_id", ["fig4_9", "video4_1"])
def test_a_caption_says_where_the_global_cot_minimum_lies_only_where_its_sidecar_does(drawn, fig_id):
    text = ours(caption(fig_id))
    if "global COT minimum" in text:
        info = drawn(fig_id).info
        assert "fraction_min_on_bottom_edge" in info, (fig_id, sorted(info))
        assert "bottom edge" not in text or info["fraction_min_on_bottom_edge"] == 1.0


def test_fig5_2_caption_names_the_point_S3_runs_at_and_the_section_that_says_whose_it_is():
    text = ours(caption("fig5_2"))
    named = re.search(r"\(a, b\) = \(([\d.]+), 10\^(-?[\d.]+)\)", text)
    assert named, caption("fig5_2")
    fixed = yaml.safe_load((REPO / "config" / "config.yaml").read_text())["sweeps"]["S3"]["fixed"]
    assert float(named.group(1)) == pytest.approx(fixed["a"], rel=1e-9)
    assert 10 ** float(named.group(2)) == pytest.approx(fixed["b"], rel=1e-9)
    section = re.search(r"docs/CHOICES\.md (E\d+)", caption("fig5_2")).group(1)
    body = CHOICES.split(f"### {section} ", 1)[1].split("\n### ", 1)[0]
    assert f"({named.group(1)}, 10^{named.group(2)})" in body and "thesis code" in body


def test_every_choices_section_a_caption_cites_exists():
    headings = set(re.findall(r"^### (E\d+(?:, E\d+)*)\b", CHOICES, re.MULTILINE))
    sections = {e for h in headings for e in h.split(", ")}
    for fig in catalogue.FIGURES:
        for cited in re.findall(r"docs/CHOICES\.md (E\d+)", fig.caption):
            assert cited in sections, (fig.id, cited)


def _chapter5_products(fig_id: str) -> dict:
    """The product of ``fig_id`` from the Chapter 5 figure tests' synthetic sweeps."""
    syn, ch5 = chapter5_synthetic, chapter5_products
    if fig_id == "fig5_1":
        return {"frequency_modulation": ch5.frequency_modulation({"S2": syn.s2_grid(), "S2_diag": syn.s2_diag()}, {})}
    if fig_id == "fig5_2":
        S3, kin3 = syn.shape_sweep(None)
        return {"waveform_modulation": ch5.waveform_modulation({"S3": S3, "kin_S3": kin3}, {"refine": 31})}
    if fig_id == "fig5_4":
        path = {"S2": syn.s2_grid(), "S2_path": syn.s2_path()}
        return {"frequency_adaptation": ch5.frequency_adaptation(path, {})}
    S5, kin5 = syn.shape_sweep("mu_rel", np.logspace(0, 4, 4))
    return {"viscosity_waveform": ch5.viscosity_waveform({"S5": S5, "kin_S5": kin5}, {"refine": 31})}


def _chapter5_sidecar(fig_id: str) -> dict:
    """The sidecar of ``fig_id`` on the synthetic products.  Fig 5.1's two entries asked for are its product's
    f_max and U_max_rel (its sidecar writes them unchanged), read without drawing its six panels."""
    products = _chapter5_products(fig_id)
    if fig_id == "fig5_1":
        fm = products["frequency_modulation"]
        return {"f_max": float(fm["f_max"]), "U_max_over_U_c": float(fm["U_max_rel"])}
    result = draw_figure(fig_id, products, {})
    plt.close(result.fig)
    return result.info


def _viscosity_ends(info: dict, name: str) -> list[float]:
    """``name`` of Fig 5.5's fastest waveform at the lowest and the highest viscosity of its sidecar."""
    ends = sorted((k for k in info if k.startswith("mu_rel=")), key=lambda k: float(k.split("=")[1]))
    return [info[ends[0]][name], info[ends[-1]][name]]


#: numbers a Chapter 5 caption might give as the reproduction's: (figure, pattern, the sidecar's values)
CHAPTER5_CLAIMS = [
    ("fig5_1", r"f_max ≈ ([\d.]+) f_c", lambda i: [i["f_max"]]),
    ("fig5_1", r"U_max ≈ ([\d.]+) U_c", lambda i: [i["U_max_over_U_c"]]),
    ("fig5_2", r"a 10 % speed cut saves ≈\s*([\d.]+) %", lambda i: [100 * (1 - i["COT_opt_rel"]["0.9"])]),
    (
        "fig5_4",
        r"rising ~([\d.]+)× without and ~([\d.]+)× with",
        lambda i: [i["COT_rise_fixed"], i["COT_rise_adapted"]],
    ),
    ("fig5_5", r"λ0,max = ([\d.]+) and ([\d.]+)", lambda i: _viscosity_ends(i, "lam0_max")),
    ("fig5_5", r"c0,max = ([\d.]+) and ([\d.]+)", lambda i: _viscosity_ends(i, "c0_max")),
    ("fig5_7", r"A_max changes ≈\s*([\d.]+) %", lambda i: [100 * i["A_max_spread"]]),
]


@pytest.mark.parametrize(
    "fig_id, pattern, values", CHAPTER5_CLAIMS, ids=[f"{c[0]}-{n}" for n, c in enumerate(CHAPTER5_CLAIMS)]
)
def test_a_number_a_chapter5_caption_gives_as_ours_is_its_figures(fig_id, pattern, values):
    """Drawn only where the caption gives the number as the reproduction's."""
    for match in re.finditer(pattern, ours(caption(fig_id))):
        expected = values(_chapter5_sidecar(fig_id))
        assert all(agrees(w, v) for w, v in zip(match.groups(), expected)), (fig_id, match.group(0), expected)
