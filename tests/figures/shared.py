"""Figures drawn once per test module and shared by the tests that only inspect them.

A module-scoped fixture holds a :class:`Drawn`: ``drawn(*key)`` draws the figure of ``key`` the first
time it is asked for and hands back the same FigureResult afterwards.  A test that changes a figure (or
draws it from changed inputs or options) draws its own.
"""

import matplotlib.pyplot as plt
from matplotlib.backends.backend_agg import FigureCanvasAgg


class Drawn:
    """Cache of FigureResults by key; ``draw(*key)`` makes one."""

    def __init__(self, draw):
        self._draw = draw
        self._results = {}

    def __call__(self, *key):
        if key not in self._results:
            result = self._draw(*key)
            # out of pyplot's registry, on a canvas of its own: closing a pyplot figure (after every test,
            # or in a save) swaps its canvas for one that cannot draw, and the next test needs to lay it out
            plt.close(result.fig)
            FigureCanvasAgg(result.fig)
            self._results[key] = result
        return self._results[key]

    def close(self):
        """Drop every figure (they are no longer in pyplot's registry: releasing them closes them)."""
        for result in self._results.values():
            result.fig.clear()
        self._results.clear()


def on_declared_inputs(datasets):
    """``draw(name)`` for :class:`Drawn`: figure ``name`` (its registered draw function) on those of
    ``datasets`` its catalogue entry declares."""
    from undulate.figures import draw_figure
    from undulate.pipeline.catalogue import figure

    def draw(name):
        return draw_figure(name, {key: datasets[key] for key in figure(name).inputs}, {})

    return draw


def outside_fingerprint(fig_id, datasets, tmp_path=None):
    """The functions that drawing ``fig_id`` on ``datasets`` (those its entry declares), and saving it
    into ``tmp_path`` if given, run outside its rule's code fingerprint
    (:func:`fingerprints.run_outside_fingerprint`)."""
    from fingerprints import run_outside_fingerprint
    from undulate.figures import draw_figure
    from undulate.figures.style import save
    from undulate.pipeline.catalogue import figure

    entry = figure(fig_id)

    def draw_and_save():
        result = draw_figure(fig_id, {key: datasets[key] for key in entry.inputs}, {})
        if tmp_path is not None:
            save(result.fig, [tmp_path / f"{fig_id}.png"])

    return run_outside_fingerprint(draw_and_save, *entry.code)
