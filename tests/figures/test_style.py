"""The figures' theme (undulate.figures.theme.THEME) is seaborn's, written out so that a figure job does
not import seaborn."""

import subprocess
import sys

import matplotlib
import seaborn as sns

from undulate.figures import style, theme


def _rc_after(activate) -> dict:
    with matplotlib.rc_context():
        matplotlib.rcdefaults()
        activate()
        return dict(matplotlib.rcParams)


def test_the_written_out_theme_is_exactly_seaborns():
    ours = _rc_after(style.apply)
    theirs = _rc_after(lambda: sns.set_theme(context="paper", style="ticks", palette=style.PALETTE, rc=style._RC))
    differing = {key: (ours[key], theirs[key]) for key in theirs if ours[key] != theirs[key]}
    assert not differing


def test_the_theme_names_every_key_seaborn_sets():
    seaborn_keys = {*sns.axes_style("ticks"), *sns.plotting_context("paper"), "axes.prop_cycle"}
    assert set(theme.THEME) == seaborn_keys


def test_drawing_a_figure_does_not_import_seaborn():
    code = "import sys; from undulate.figures import style; style.figure(1, 2); print('seaborn' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def _crowded_figure():
    """Four constrained panels with titles, labels and ticks: their text extents measured at 72 dpi and
    at 200 dpi differ enough to move the layout and the crop by a pixel or more."""
    import numpy as np

    fig, axes = style.figure(2, 2, width="double", panel_labels=True)
    x = np.linspace(0.0, 10.0, 50)
    for i, ax in enumerate(axes):
        ax.plot(x, np.sin(x + i) * 10.0 ** (i - 1))
        ax.set_title(f"panel {i}: a title long enough to matter, $U^*/U^*_\\mathrm{{max}}$ = {i / 7:.4f}")
        ax.set_xlabel("f / Hz")
        ax.set_ylabel(f"quantity {i} / units")
    # a note that overhangs the right panels sets the crop's right edge (as Fig 6.2D's heading does)
    axes[-1].set_title(
        "thesis's value (docs/CHOICES.md, section on a long name) is well beyond the panel's edge", loc="left"
    )
    return fig


def _pdf_page_inches(path):
    import re

    (box,) = re.findall(rb"/MediaBox \[ *0 +0 +([\d.]+) +([\d.]+) *\]", path.read_bytes())
    return float(box[0]) / 72.0, float(box[1]) / 72.0


def test_save_writes_the_pdf_and_the_png_from_one_layout_and_one_crop(tmp_path):
    """Both files of a figure come from one layout at savefig.dpi and one tight box: the PDF's page and
    the PNG's pixels have the same size in inches (before, the PDF was laid out and cropped anew at its
    own 72 dpi: 6 px wider here)."""
    from PIL import Image

    fig = _crowded_figure()
    pdf, png = style.save(fig, [tmp_path / "f.pdf", tmp_path / "f.png", tmp_path / "f.json"], close=False)
    dpi = matplotlib.rcParams["savefig.dpi"]
    width, height = _pdf_page_inches(pdf)
    pixels = Image.open(png).size
    assert abs(pixels[0] - width * dpi) <= 1.0 and abs(pixels[1] - height * dpi) <= 1.0, (pixels, width, height)


def test_save_gives_the_figure_back_with_its_layout_engine_and_the_rc_unchanged(tmp_path):
    fig = _crowded_figure()
    engine = fig.get_layout_engine()
    rc = dict(matplotlib.rcParams)
    dpi = fig.dpi
    style.save(fig, [tmp_path / "f.png"], close=False)
    assert fig.get_layout_engine() is engine and fig.dpi == dpi
    assert dict(matplotlib.rcParams) == rc


def test_save_crops_a_figure_without_a_layout_engine_to_what_it_draws(tmp_path):
    """No engine: the figure is drawn once at savefig.dpi for its crop, and the PNG is that crop."""
    import matplotlib.pyplot as plt
    from PIL import Image

    fig = plt.figure(figsize=(4.0, 3.0), layout=None)
    fig.text(0.5, 0.5, "only this", ha="center", va="center", fontsize=12)
    (png,) = style.save(fig, [tmp_path / "f.png"], close=False)
    width, height = Image.open(png).size
    dpi = matplotlib.rcParams["savefig.dpi"]
    assert width < 0.5 * 4.0 * dpi and height < 0.2 * 3.0 * dpi, (width, height)  # the text, not the page


def test_save_lays_the_figure_out_once_for_all_its_files(tmp_path):
    """One constrained-layout pass, at savefig.dpi, for a PDF and a PNG (a savefig of its own lays the
    figure out again for every file)."""
    fig = _crowded_figure()
    engine = fig.get_layout_engine()
    dpis = []
    execute = engine.execute

    def counting(figure):
        dpis.append(figure.dpi)
        return execute(figure)

    engine.execute = counting
    style.save(fig, [tmp_path / "f.pdf", tmp_path / "f.png"], close=False)
    assert dpis == [matplotlib.rcParams["savefig.dpi"]]
