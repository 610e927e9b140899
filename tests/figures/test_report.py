"""The reproduction report (undulate.figures.report), on a small synthetic results directory.

The fake registry has two thesis figures registered out of order (4.10 before 4.2), a video and an
extension; their PNGs are drawn with matplotlib, the GIF with Pillow. The page is checked with the
standard library's HTML parser (order, sections, escaping, links that resolve, nothing external)
and then loaded in a real headless Chromium (every image decoded, the headline table's rows).
"""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from undulate.figures.report import ReportError, build_report, figure_files, thesis_order  # noqa: E402
from undulate.pipeline.catalogue import FIGURES, Figure  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--disable-sync",
)

PROVENANCE = {
    "config_hash": "c0ffee0123456789",
    "git_commit": "0123abcd",
    "numerics_version": "1",
    "undulate_version": "0.1.0",
    "created": "2026-12-12T00:00:00+00:00",
}
#: a caption and a headline note with markup: the page must show them as text, not as HTML
HOSTILE_CAPTION = 'Speed U* < 0.1 & "<b>bold</b>" is text'
HOSTILE_NOTE = "<script>alert(1)</script> coarse smoke grid"

FAKE_FIGURES = [
    Figure("fig4_10", "4.10", "Tenth figure", "none:none", caption="A caption of Fig 4.10.", chapter=4),
    Figure(
        "ext5_pareto",
        "Extension 5.1",
        "Pareto front",
        "none:none",
        caption="Not in the thesis.",
        in_thesis=False,
        chapter=5,
    ),
    Figure("video4_1", "Video 4.1", "An animation", "none:none", kind="video", caption="Frames.", chapter=4),
    Figure("figA_1", "A.1", "Appendix figure", "none:none", caption="Registered by chapter 4.", chapter=4),
    Figure("fig4_2", "4.2", "Second figure", "none:none", caption=HOSTILE_CAPTION, chapter=4),
]
FAKE_BY_ID = {fig.id: fig for fig in FAKE_FIGURES}
THESIS_ORDER = ["fig4_2", "fig4_10", "video4_1", "figA_1"]
HEADLINE_ROWS = [
    {
        "figure": "4.2",
        "quantity": "U* max",
        "thesis": "0.1",
        "thesis_value": "0.1",
        "reproduced": "0.1012",
        "tolerance": "±5 %",
        "passed": "True",
        "verdict": "reproduced",
        "note": "",
    },
    {
        "figure": "4.10",
        "quantity": "W span",
        "thesis": "~7 decades",
        "thesis_value": "nan",
        "reproduced": "5.2",
        "tolerance": "in [6, 8]",
        "passed": "False",
        "verdict": "missed",
        "note": HOSTILE_NOTE,
    },
    {
        "figure": "4.10C",
        "quantity": "b*",
        "thesis": "10^-2",
        "thesis_value": "0.01",
        "reproduced": "0.0101",
        "tolerance": "±10 %",
        "passed": "True",
        "verdict": "reproduced",
        "note": "",
    },
    {
        "figure": "4.10C",
        "quantity": "c0,max",
        "thesis": "1.75",
        "thesis_value": "1.75",
        "reproduced": "1.6",
        "tolerance": "±0.1",
        "passed": "False",
        "verdict": "grid-limited",
        "note": "on the c0 = 1.6 edge",
    },
]


def _write_png(path: Path, width_in: float) -> None:
    fig, ax = plt.subplots(figsize=(width_in, 2))
    ax.plot([0, 1], [0, 1])
    fig.savefig(path, dpi=50)
    plt.close(fig)


def _write_gif(path: Path) -> None:
    frames = [Image.new("RGB", (40, 30), colour) for colour in ("red", "blue")]
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=100, loop=0)


@pytest.fixture
def results(tmp_path):
    """A results directory with every fake figure's outputs, sidecars and the headline table."""
    root = tmp_path / "results"
    (root / "figures").mkdir(parents=True)
    for i, fig in enumerate(FAKE_FIGURES):
        for fmt, path in figure_files(fig, root).items():
            if fmt == "png":
                _write_png(path, 3 + i)
            elif fmt == "gif":
                _write_gif(path)
            elif fmt == "pdf":
                path.write_bytes(b"%PDF-1.4 fake\n")
            else:
                path.write_text(
                    json.dumps(
                        {
                            "figure": fig.id,
                            "provenance": PROVENANCE,
                            "n_failed": i,
                            "n_failed_points": 2 * i,
                            "n_missing_points": 0,
                        }
                    )
                )
    (root / "tables").mkdir()
    with open(root / "tables" / "headline.csv", "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(HEADLINE_ROWS[0]))
        writer.writeheader()
        writer.writerows(HEADLINE_ROWS)
    return root


@pytest.fixture
def page(results):
    return build_report(FAKE_FIGURES, results, results / "report" / "index.html")


class _PageParser(HTMLParser):
    """Figure sections in order, the extension block, links, images, headline rows and all text."""

    def __init__(self):
        super().__init__()
        self.stack: list[tuple[str, dict]] = []
        self.sections: list[str] = []
        self.extension_sections: list[str] = []
        self.links: list[str] = []
        self.images: list[str] = []
        self.headline_rows: list[str] = []  # class of each body row
        self.scripts = 0
        self.headings: list[str] = []  # the <h2> texts, in order
        self.text: list[str] = []

    def _inside(self, tag, **attrs):
        return any(t == tag and all(a.get(k) == v for k, v in attrs.items()) for t, a in self.stack)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "section" and "figure" in (attrs.get("class") or "").split():
            (self.extension_sections if self._inside("div", id="extensions") else self.sections).append(attrs["id"])
        if tag in ("a", "link") and attrs.get("href"):
            self.links.append(attrs["href"])
        if tag == "img":
            self.images.append(attrs["src"])
        if tag == "script":
            self.scripts += 1
        if tag == "tr" and self._inside("section", id="headline") and self._inside("tbody"):
            self.headline_rows.append(attrs.get("class", ""))
        if tag not in ("img", "meta", "br", "link"):  # void elements never close
            self.stack.append((tag, attrs))

    def handle_endtag(self, tag):
        while self.stack:
            if self.stack.pop()[0] == tag:
                break

    def handle_data(self, data):
        self.text.append(data)
        if self.stack and self.stack[-1][0] == "h2":
            self.headings.append(data)


def _parse(page: Path) -> _PageParser:
    parser = _PageParser()
    parser.feed(page.read_text(encoding="utf-8"))
    parser.close()
    return parser


def test_thesis_order_is_chapter_then_natural_number():
    figs = [
        Figure(f"f{i}", number, "t", "none:none", chapter=chapter, in_thesis=in_thesis)
        for i, (number, chapter, in_thesis) in enumerate(
            [
                ("4.1", 4, True),
                ("3.10", 3, True),
                ("Video 3.1", 3, True),
                ("3.9", 3, True),
                ("3.3B", 3, True),
                ("3.3", 3, True),
                ("Extension 3.1", 3, False),
                ("A.2", 6, True),
                ("B.1", 3, True),
                ("A.10", 5, True),
                ("6.4", 6, True),
            ]
        )
    ]
    thesis, extensions = thesis_order(figs)
    # appendix figures follow every chapter, whichever chapter registers them
    assert [f.number for f in thesis] == ["3.3", "3.3B", "3.9", "3.10", "Video 3.1", "4.1", "6.4", "A.2", "A.10", "B.1"]
    assert [f.number for f in extensions] == ["Extension 3.1"]


def test_every_figure_in_thesis_order_with_resolving_local_links(page):
    parsed = _parse(page)
    assert parsed.sections == THESIS_ORDER
    assert parsed.extension_sections == ["ext5_pareto"]
    assert parsed.scripts == 0
    base = page.parent
    for link in parsed.links + parsed.images:
        url = urlparse(link)
        assert not url.scheme and not url.netloc, f"external or absolute link {link!r}"
        if url.path:  # '#fig4_2' anchors stay on the page
            target = (base / unquote(url.path)).resolve()
            assert target.is_file() and base.resolve() in target.parents, link
        else:
            assert url.fragment in parsed.sections + parsed.extension_sections + ["headline", "extensions"], link
    # each figure shows its image (the GIF for the video) and links its own sidecar, copied beside the page
    assert sorted(Path(src).name for src in parsed.images) == sorted(
        ["fig4_2.png", "fig4_10.png", "video4_1.gif", "figA_1.png", "ext5_pareto.png"]
    )
    for fig in FAKE_FIGURES:
        sidecar = base / "assets" / f"{fig.id}.json"
        assert f"assets/{fig.id}.json" in parsed.links
        assert json.loads(sidecar.read_text())["figure"] == fig.id
        assert (base / "assets" / f"{fig.id}.{fig.formats[0]}").read_bytes() == figure_files(fig, page.parent.parent)[
            fig.formats[0]
        ].read_bytes()


def test_captions_provenance_counts_and_headline_are_shown(page):
    parsed = _parse(page)
    text = "".join(parsed.text)
    for fig in FAKE_FIGURES:
        assert fig.title in text and fig.caption in text
    assert "Figure 4.10" in text and "Video 4.1" in text and "Figure Video" not in text
    assert HOSTILE_CAPTION in text and HOSTILE_NOTE in text  # markup arrives as text: it was escaped
    assert "<b>bold</b>" not in page.read_text(encoding="utf-8")
    assert text.count(PROVENANCE["config_hash"]) == len(FAKE_FIGURES) + 1  # each figure and the summary
    assert PROVENANCE["git_commit"] in text and "numerics version" in text
    assert "4 rows: 2 reproduced, 0 thesis-inconsistent, 0 not-comparable, 1 grid-limited, 1 missed" in text
    assert parsed.headline_rows == ["v-reproduced", "v-missed", "v-reproduced", "v-grid-limited"]
    assert parsed.links.count("#fig4_10") == 4  # the table of contents, a row for 4.10 and two for its panel 4.10C
    assert "points shown as missing" in text and "failed points in the inputs" in text
    assert "Extensions beyond the thesis" in text
    assert parsed.headings == [
        "Headline numbers",
        "Chapter 4",
        "Appendix A",
        "Extensions beyond the thesis",
        "Chapter 5",
    ]


def test_the_report_knows_the_headline_verdicts_and_refuses_others(results):
    from undulate.figures import report

    path = results / "tables" / "headline.csv"
    path.write_text(path.read_text(encoding="utf-8").replace("grid-limited", "FAIL"), encoding="utf-8")
    with pytest.raises(ReportError, match="verdict 'FAIL'"):
        report.read_headline(path)


def test_a_figure_built_under_another_config_is_named_in_the_header(results):
    sidecar_path = figure_files(FAKE_BY_ID["video4_1"], results)["json"]
    sidecar = json.loads(sidecar_path.read_text())
    sidecar["provenance"] = {**PROVENANCE, "config_hash": "0ld0ld0ld0ld0ld0"}
    sidecar_path.write_text(json.dumps(sidecar))
    parsed = _parse(build_report(FAKE_FIGURES, results, results / "report" / "index.html"))
    text = "".join(parsed.text)
    assert "config hash differs between figures" in text and "0ld0ld0ld0ld0ld0 (video4_1)" in text
    assert f"{PROVENANCE['config_hash']} ({len(FAKE_FIGURES) - 1} figures)" in text
    assert "git commit differs" not in text


def test_a_missing_registered_figure_fails_naming_it(results):
    figure_files(FAKE_BY_ID["ext5_pareto"], results)["png"].unlink()
    figure_files(FAKE_BY_ID["fig4_2"], results)["json"].unlink()
    output = results / "report" / "index.html"
    with pytest.raises(ReportError) as err:
        build_report(FAKE_FIGURES, results, output)
    message = str(err.value)
    assert "2 registered output(s) missing" in message
    assert "ext5_pareto" in message and "ext5_pareto.png" in message and "fig4_2.json" in message
    assert not output.exists()


def test_a_sidecar_of_another_figure_is_rejected(results):
    other_sidecar = figure_files(FAKE_BY_ID["fig4_10"], results)["json"]
    shutil.copy(other_sidecar, figure_files(FAKE_BY_ID["fig4_2"], results)["json"])
    with pytest.raises(ReportError, match=r"fig4_2: sidecar \S+fig4_2.json belongs to 'fig4_10'"):
        build_report(FAKE_FIGURES, results, results / "report" / "index.html")


@pytest.mark.slow  # building the smoke DAG takes 7 s of CPU, 20 s and more on a shared machine
def test_registry_report_rule_requires_every_registered_output(tmp_path):
    """`snakemake report` (dry run) asks for every registered figure's files and the headline table."""
    snakemake = shutil.which("snakemake") or str(Path(sys.executable).with_name("snakemake"))
    if not Path(snakemake).exists():
        pytest.skip("snakemake is not installed")
    results_dir = tmp_path / "r"
    cp = subprocess.run(
        [
            snakemake,
            "report",
            "-n",
            "--cores",
            "1",
            "--configfile",
            "config/smoke.yaml",
            "--config",
            f"results_dir={results_dir}",
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert cp.returncode == 0, cp.stderr[-2000:]
    report_job = cp.stdout[cp.stdout.index("rule report:") :]
    inputs = report_job.split("\n")[1]
    for fig in FIGURES:
        for path in figure_files(fig, results_dir).values():
            assert str(path) in inputs, path
    assert str(results_dir / "tables" / "headline.csv") in inputs


# --------------------------------------------------------------------------- a real browser


@pytest.fixture
def browser(tmp_path):
    if not (CHROMIUM.exists() and CHROMEDRIVER.exists()):
        pytest.skip("Debian's chromium and chromium-driver are not installed (docs/BROWSER.md)")
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (docs/BROWSER.md)")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)  # never a downloaded browser
    for flag in (*CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'chromium-profile'}", "--window-size=1200,2000"):
        options.add_argument(flag)
    driver = webdriver.Chrome(options=options, service=Service(executable_path=str(CHROMEDRIVER)))
    driver.set_page_load_timeout(20)
    yield driver
    driver.quit()


def test_page_renders_offline_in_headless_chromium(page, browser):
    browser.get(page.resolve().as_uri())
    assert browser.execute_script("return document.readyState") == "complete"
    images = browser.execute_script(
        "return Array.from(document.images, i => [i.getAttribute('src'), i.complete, i.naturalWidth]);"
    )
    assert len(images) == len(FAKE_FIGURES)
    for src, complete, width in images:
        assert complete and width > 0, f"{src} did not load"
    rows = browser.execute_script("return document.querySelectorAll('#headline table tbody tr').length;")
    missed = browser.execute_script("return document.querySelectorAll('#headline tbody tr.v-missed').length;")
    assert (rows, missed) == (len(HEADLINE_ROWS), 1)
    sources = browser.execute_script("return Array.from(document.images, i => i.currentSrc);")
    assert all(src.startswith(page.parent.resolve().as_uri() + "/") for src in sources), sources
    external_styles = browser.execute_script("return Array.from(document.styleSheets).filter(s => s.href).length;")
    assert external_styles == 0
    assert browser.execute_script("return document.querySelectorAll('script').length;") == 0


def test_uncertainty_table_gets_its_own_section_among_the_extensions(results):
    table = results / "tables" / "uncertainty.csv"
    table.write_text(
        "quantity,thesis,reproduced,low,high,low_68,high_68,method,units\n"
        "log10 µ̄_ip [Pa s],-0.143,-0.1427,-0.30,inf,-0.2,0.1,bootstrap,1\n",
        encoding="utf-8",
    )
    page = build_report(FAKE_FIGURES, results, results / "report" / "index.html", uncertainty=table)
    text = page.read_text(encoding="utf-8")
    section = text[text.index('<section id="uncertainty">') :]
    assert text.index('id="extensions"') < text.index('<section id="uncertainty">')
    assert "log10 µ̄_ip [Pa s]" in section and "beyond grid (+)" in section and "[-0.200, 0.100]" in section
    assert (page.parent / "assets" / "uncertainty.csv").is_file()
    table.write_text("quantity,thesis\nx,1\n", encoding="utf-8")
    with pytest.raises(ReportError, match="uncertainty table lacks"):
        build_report(FAKE_FIGURES, results, results / "report" / "index.html", uncertainty=table)
