"""How the render job writes an animation (undulate.figures._save_animation): one draw per frame, into a
layout that holds still, and the figure as it was afterwards."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.animation import FuncAnimation
from PIL import Image, ImageSequence

from undulate.figures import FigureResult, _save_animation, frame_indices
from undulate.figures.style import LAYOUT_PASSES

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


# --------------------------------------------------------------------------- drawings kept by content


def _render_in(results, fig_id, inputs, options=None):
    from undulate.figures import render_figure

    outs = {"png": results / "figures" / f"{fig_id}.png"}
    info = render_figure(
        fig_id,
        inputs,
        outs,
        results / "figures" / f"{fig_id}.json",
        options or {},
        config={"results_dir": str(results)},
    )
    return info, outs["png"]


def _rewritten_with(path, target, edit):
    """``path`` written again to ``target`` after ``edit(ds)``: a new file, new provenance attributes."""
    import xarray as xr

    with xr.open_dataset(path) as ds:
        ds = edit(ds.load())
    ds.to_netcdf(target)
    return target


def test_a_figure_whose_data_did_not_change_is_not_drawn_again(tmp_path, showcase_paths, monkeypatch):
    import undulate.figures as figures

    results = tmp_path / "results"
    first, png = _render_in(results, "fig3_7", showcase_paths)
    assert first["drawing"]["reused"] is False
    drawn_bytes = png.read_bytes()
    png.unlink()  # Snakemake deletes a job's outputs before it runs it
    # the inputs rewritten with new provenance but the same numbers: the kept drawing is copied back
    inputs = {
        name: _rewritten_with(
            path, tmp_path / f"again_{name}.nc", lambda ds: ds.assign_attrs(created="later", git_commit="0" * 40)
        )
        for name, path in showcase_paths.items()
    }
    monkeypatch.setattr(figures, "draw_figure", lambda *a, **k: pytest.fail("drew a figure whose data did not change"))
    second, png = _render_in(results, "fig3_7", inputs)
    assert second["drawing"] == {"key": first["drawing"]["key"], "reused": True}
    assert png.read_bytes() == drawn_bytes
    volatile = {"drawing", "inputs", "outputs", "provenance", "render_time_s"}
    assert {k: v for k, v in second.items() if k not in volatile} == {
        k: v for k, v in first.items() if k not in volatile
    }


def test_a_changed_number_or_option_draws_the_figure_again(tmp_path, showcase_paths):
    import numpy as np

    results = tmp_path / "results"
    first, _ = _render_in(results, "fig3_7", showcase_paths)

    def nudge(ds):
        name = next(v for v in ds.data_vars if ds[v].dtype.kind == "f" and ds[v].size > 1)
        values = ds[name].values.copy()
        values.flat[0] = np.nextafter(values.flat[0], np.inf)  # one bit of one number
        return ds.assign({name: (ds[name].dims, values, ds[name].attrs)})

    changed = dict(
        showcase_paths, showcase_energy=_rewritten_with(showcase_paths["showcase_energy"], tmp_path / "e.nc", nudge)
    )
    second, _ = _render_in(results, "fig3_7", changed)
    assert second["drawing"]["reused"] is False and second["drawing"]["key"] != first["drawing"]["key"]


def test_the_key_holds_everything_else_the_drawing_depends_on(showcase_paths):
    from undulate.figures import open_inputs
    from undulate.pipeline.figure_cache import drawing_key

    datasets = open_inputs(showcase_paths)
    base = {"options": {}, "code": "a", "numerics": {"N": 100}, "dpi": 160}
    key = drawing_key("fig3_7", datasets, **base)
    assert drawing_key("fig3_7", datasets, **base) == key
    for change in ({"options": {"frames": 12}}, {"code": "b"}, {"numerics": {"N": 129}}, {"dpi": 80}):
        assert drawing_key("fig3_7", datasets, **{**base, **change}) != key, change
    assert drawing_key("fig3_5", datasets, **base) != key
    # provenance is not content; an attribute that is not provenance is
    stamped = {n: ds.assign_attrs(created="later", compute_time_s=9.0) for n, ds in datasets.items()}
    assert drawing_key("fig3_7", stamped, **base) == key
    noted = {n: ds.assign_attrs(note="a different note") for n, ds in datasets.items()}
    assert drawing_key("fig3_7", noted, **base) != key


def test_a_kept_drawing_that_was_altered_is_drawn_again(tmp_path, showcase_paths):
    from undulate.pipeline.figure_cache import CACHE_FOLDER

    results = tmp_path / "results"
    first, png = _render_in(results, "fig3_7", showcase_paths)
    kept = results.joinpath(*CACHE_FOLDER, "fig3_7", "fig3_7.png")
    data = bytearray(kept.read_bytes())
    data[len(data) // 2] ^= 0xFF
    kept.write_bytes(bytes(data))
    second, png = _render_in(results, "fig3_7", showcase_paths)
    assert second["drawing"] == {"key": first["drawing"]["key"], "reused": False}
    assert png.read_bytes() != bytes(data)


def test_a_kept_drawing_without_every_asked_format_is_not_reused(tmp_path):
    from undulate.pipeline.figure_cache import keep, reuse

    png = tmp_path / "out" / "f.png"
    png.parent.mkdir()
    png.write_bytes(b"png bytes")
    keep(tmp_path, "f", "k", {"png": png}, {"n_failed": 0})
    assert reuse(tmp_path, "f", "k", {"png": png}) == {"n_failed": 0}
    assert reuse(tmp_path, "f", "k", {"png": png, "pdf": tmp_path / "out" / "f.pdf"}) is None
    assert reuse(tmp_path, "f", "other key", {"png": png}) is None
    pdf = tmp_path / "out" / "f.pdf"
    pdf.write_bytes(b"pdf bytes")
    keep(tmp_path, "f", "k", {"png": png, "pdf": pdf}, {"n_failed": 0})
    assert reuse(tmp_path, "f", "k", {"png": png, "gif": tmp_path / "out" / "f.gif"}) is None  # not a subset


def test_an_animation_shows_every_stride_th_sample_and_the_last_always():
    assert frame_indices(501, 125) == (list(range(0, 501, 5)), 5)  # Video 3.1 of the smoke run: 101 frames
    assert frame_indices(501, 26) == (list(range(0, 501, 20)), 20)  # the last sample is on the stride
    assert frame_indices(41, 11) == (list(range(0, 41, 4)), 4)
    assert frame_indices(11, 4) == ([0, 3, 6, 9, 10], 3)  # the last added beyond the stride
    assert frame_indices(3, 125) == ([0, 1, 2], 1)  # fewer samples than frames: every one
    assert frame_indices(10, 125, stride=4) == ([0, 4, 8, 9], 4)  # a stride given wins
    assert frame_indices(1, 5) == ([0], 1)
