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
