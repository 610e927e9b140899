"""How the render job writes an animation (undulate.figures._save_animation): one draw per frame, into a
layout that holds still, and the figure as it was afterwards."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.animation import FuncAnimation
from PIL import Image, ImageSequence

from undulate.figures import LAYOUT_PASSES, FigureResult, _save_animation

N_FRAMES = 12
DPI = 80


def _moving_dot(n_frames=N_FRAMES):
    """An equal-aspect panel under the constrained layout (which converges over several draws) with a
    dot that moves across it and a title that changes every frame."""
    fig, ax = plt.subplots(figsize=(3, 3), layout="constrained")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$x\,/\,L_0$")
    ax.set_ylabel(r"$y\,/\,L_0$")
    (dot,) = ax.plot([], [], "o", color="black")

    def draw(i):
        dot.set_data([0.1 + 0.8 * i / n_frames], [0.5])
        ax.set_title(f"frame {i:02d}")
        return (dot,)

    return fig, FuncAnimation(fig, draw, frames=n_frames, blit=False)


def _frames(path):
    with Image.open(path) as im:
        return [np.asarray(frame.convert("L")) for frame in ImageSequence.Iterator(im)]


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    fig, anim = _moving_dot()
    draws = []
    fig.canvas.mpl_connect("draw_event", lambda event: draws.append(event))
    engine = fig.get_layout_engine()
    path = tmp_path_factory.mktemp("animation") / "dot.gif"
    _save_animation(FigureResult(fig, animation=anim, fps=5), path, DPI)
    yield fig, engine, draws, _frames(path)
    plt.close(fig)


def test_every_frame_is_drawn_once(written):
    _, _, draws, frames = written
    assert len(frames) == N_FRAMES
    # the settling passes and one draw per frame (matplotlib alone draws each frame twice)
    assert N_FRAMES < len(draws) <= N_FRAMES + LAYOUT_PASSES


def test_the_layout_holds_still_while_the_dot_moves(written):
    _, _, _, frames = written
    first = frames[0]
    # the panel's frame: the darkest row and column outside the dot's row are where the spines are
    spines = [(int(np.argmax((f < 100).sum(axis=1))), int(np.argmax((f < 100).sum(axis=0)))) for f in frames]
    assert len(set(spines)) == 1, spines
    # below the panel (tick labels, axis label) nothing changes from frame to frame
    bottom = spines[0][0] + 1
    for f in frames[1:]:
        assert np.array_equal(f[bottom:], first[bottom:])
    # and the dot did move: the frames differ inside the panel
    assert not np.array_equal(frames[-1], first)


def test_the_figure_is_as_it_was_afterwards(written):
    fig, engine, _, _ = written
    assert fig.get_layout_engine() is engine
    assert "draw_idle" not in vars(fig.canvas)  # the canvas's own redraw, not the stand-in
