"""Chapter 5 expectations (§5.2–5.3, Figs 5.1–5.8): gait modulation over frequency, waveform, viscosity.

Row builders ``rows_<product>`` read one analysis product each (``frequency_modulation``,
``waveform_modulation``, ``frequency_waveform``, ``frequency_adaptation``, ``viscosity_waveform``);
:func:`headline` is the registry's ``headline_ch5``.  Tolerances: docs/CHOICES.md, Chapter 5 "Headline
rows"; the thesis's own contradictions: "Errata of the headline table"; optima on a shape-grid edge
(the products' ``*_on_grid_edge`` flags) make a miss ``grid-limited``.

One module per part: ``frequency`` (Figs 5.1, 5.4), ``waveform`` (Figs 5.2, 5.3), ``viscosity``
(Figs 5.5–5.8), over ``shared`` (helpers of several parts); this package re-exports their public names.
"""

from __future__ import annotations

from typing import Any, Mapping

import xarray as xr

from ...headline import grid_note, rows_dataset
from .frequency import THESIS_FREQUENCY_5_1, rows_frequency_adaptation, rows_frequency_modulation
from .viscosity import (
    A_MAX_CHANGE,
    A_MAX_CHANGE_THESIS,
    A_MAX_CHANGE_TOL,
    C0_MAX_RULED_OUT,
    FASTEST_5_5_TOL,
    FLATNESS_RULED_OUT,
    THESIS_FASTEST_5_5,
    THESIS_FASTEST_SPEED_1E4,
    rows_viscosity_waveform,
)
from .waveform import POWER_LIMITED_CHANGE, POWER_LIMITED_NOTE, rows_frequency_waveform, rows_waveform_modulation

__all__ = [
    "headline",
    "rows_frequency_modulation",
    "rows_waveform_modulation",
    "rows_frequency_waveform",
    "rows_frequency_adaptation",
    "rows_viscosity_waveform",
    "THESIS_FREQUENCY_5_1",
    "THESIS_FASTEST_5_5",
    "FASTEST_5_5_TOL",
    "THESIS_FASTEST_SPEED_1E4",
    "C0_MAX_RULED_OUT",
    "FLATNESS_RULED_OUT",
    "A_MAX_CHANGE_THESIS",
    "A_MAX_CHANGE_TOL",
    "A_MAX_CHANGE",
    "POWER_LIMITED_CHANGE",
    "POWER_LIMITED_NOTE",
]

#: (input product, its row builder), in the order of the table
_SECTIONS = (
    ("frequency_modulation", rows_frequency_modulation),
    ("waveform_modulation", rows_waveform_modulation),
    ("frequency_waveform", rows_frequency_waveform),
    ("frequency_adaptation", rows_frequency_adaptation),
    ("viscosity_waveform", rows_viscosity_waveform),
)


def headline(inputs: Mapping[str, xr.Dataset], options: Mapping[str, Any]) -> xr.Dataset:
    """Analysis ``headline_ch5``: every Chapter 5 number and expectation (a missing product drops its rows)."""
    rows = [row for name, builder in _SECTIONS if inputs.get(name) is not None for row in builder(inputs[name])]
    return rows_dataset(grid_note(rows, options, "headline_ch5"), chapter="5")
