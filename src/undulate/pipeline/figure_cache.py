"""Drawn figures kept by what they were drawn from, so that a figure whose data did not change is not
drawn again.

A figure's rule reruns whenever an input file is rewritten, and an input is rewritten whenever
anything upstream reruns: an edit of the kinematics code that changes no number still redraws every
figure (673 s of figure jobs in the 12.7 min of such a rebuild on the full configuration, 2026-12-22).  The render
job (`undulate.figures.render_figure`) therefore computes a key from everything the drawing depends
on: the figure, its options, its code fingerprint and the render code's, the numerics it states, the
plotting packages' versions, and the content of every input Dataset (:func:`dataset_digest`: values,
dims, coordinates and attributes, except the attributes that record when, where and how long an
input was made).  If the figure's cache holds that key, its images are copied into place and checked
against the checksums recorded when they were drawn; otherwise the figure is drawn and kept.

Snakemake deletes a job's outputs before it runs, so the kept copies live apart, one per figure, in
``<results>/cache/figures/<figure id>/`` (only the latest drawing of each figure is kept).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path
from typing import Any, Mapping

from .io import atomic_path, read_json, write_json
from .provenance import BOOKKEEPING_ATTRS
from .store import file_digest

__all__ = ["CACHE_FOLDER", "VOLATILE_ATTRS", "dataset_digest", "drawing_key", "reuse", "keep"]

#: where, under the results directory, the drawings are kept
CACHE_FOLDER = ("cache", "figures")
#: attributes of an input that say when, where, with what and how long it was made; nothing a figure
#: draws reads them (the sidecar reports them afresh from the inputs on every render)
VOLATILE_ATTRS = BOOKKEEPING_ATTRS


def dataset_digest(ds: Any) -> str:
    """blake2b of a Dataset's content: every variable and coordinate (name, dims, dtype, bytes, attrs)
    and the global attributes except :data:`VOLATILE_ATTRS`."""
    import numpy as np

    h = hashlib.blake2b(digest_size=32)

    def add(*parts) -> None:
        for part in parts:
            h.update(part if isinstance(part, bytes) else repr(part).encode())
            h.update(b"\0")

    add(sorted((k, repr(v)) for k, v in ds.attrs.items() if k not in VOLATILE_ATTRS))
    for name in sorted(map(str, ds.variables)):
        var = ds.variables[name]
        values = np.asarray(var.values)
        add(name, var.dims, str(values.dtype), values.shape, sorted((k, repr(v)) for k, v in var.attrs.items()))
        if values.dtype.kind == "O":  # strings held as objects: their text
            add(repr(values.tolist()))
        else:
            add(np.ascontiguousarray(values).tobytes())
    return h.hexdigest()


def drawing_key(fig_id: str, datasets: Mapping[str, Any], **depends_on: Any) -> str:
    """The key of a drawing: the figure, the content of its input Datasets and whatever else it depends
    on (``depends_on``: options, code fingerprints, numerics, versions; anything JSON can write)."""
    payload = {
        "figure": fig_id,
        "inputs": {name: dataset_digest(ds) for name, ds in sorted(datasets.items())},
        **depends_on,
    }
    text = json.dumps(payload, sort_keys=True, default=repr, separators=(",", ":"))
    return hashlib.blake2b(text.encode(), digest_size=16).hexdigest()


def _folder(results_dir: str | os.PathLike, fig_id: str) -> Path:
    return Path(results_dir).joinpath(*CACHE_FOLDER, fig_id)


class _Altered(Exception):
    """A kept file's copy does not match the checksum recorded when it was drawn."""


def reuse(results_dir: str | os.PathLike, fig_id: str, key: str, outputs: Mapping[str, Path]) -> dict | None:
    """Copy the kept drawing of ``key`` to ``outputs`` ({format: path}) and return what the figure's
    draw function reported (its sidecar fields), or None when there is none to reuse: no drawing kept
    under this key, a format missing, or a kept file whose copy does not match its checksum (that
    copy is never put in place; the caller draws the figure again and overwrites any earlier one)."""
    folder = _folder(results_dir, fig_id)
    try:
        manifest = read_json(folder / "drawing.json")
    except (OSError, ValueError):
        return None
    if manifest.get("key") != key or not set(outputs) <= set(manifest.get("files", {})):
        return None
    try:
        for fmt, target in outputs.items():
            with atomic_path(target, suffix=target.suffix) as tmp:
                shutil.copyfile(folder / f"{fig_id}.{fmt}", tmp)
                if file_digest(tmp) != manifest["files"][fmt]:  # each byte read once, from the copy
                    raise _Altered(fmt)
    except (OSError, _Altered):
        return None
    return dict(manifest["info"])


def keep(results_dir: str | os.PathLike, fig_id: str, key: str, outputs: Mapping[str, Path], info: Mapping) -> None:
    """Keep the freshly drawn ``outputs`` ({format: path}) and what the draw function reported under
    ``key``, replacing the figure's previous drawing (the manifest is written last: a kill in between
    leaves files that match no manifest, which :func:`reuse` refuses)."""
    folder = _folder(results_dir, fig_id)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "drawing.json").unlink(missing_ok=True)
    files = {}
    for fmt, source in outputs.items():
        target = folder / f"{fig_id}.{fmt}"
        with atomic_path(target, suffix=target.suffix) as tmp:
            shutil.copyfile(source, tmp)
        files[fmt] = file_digest(target)
    write_json(folder / "drawing.json", {"key": key, "files": files, "info": dict(info)})
