"""Chapter 4 expectations (§4.2–4.3, Figs 4.2–4.9): regimes, wave kinematics, energetics, BMR.

Row builders ``rows_<product>`` read one analysis product each (``regimes``, ``example_profiles``,
``regime_snapshots``, ``energetics``, ``bmr_scan``; ``rows_regimes_energetics`` reads two);
:func:`headline` is the registry's ``headline_ch4``.  Bands for the qualitative words:
docs/CHOICES.md, "Headline bands"; the thesis's own contradictions: "Errata of the headline table".

One module per part: ``regimes`` (Figs 4.2–4.6), ``kinematics`` (single runs, Figs 4.3D, 4.4, 4.7),
``energetics`` (Fig 4.8), ``bmr`` (Fig 4.9), over ``shared``; this package re-exports their public names.
"""

from __future__ import annotations

from typing import Any, Mapping

import xarray as xr

from ...headline import grid_note, rows_dataset
from .bmr import MET_DROP, crossing, rows_bmr_scan
from .energetics import CODE_A_MAX, rows_energetics, rows_regimes_energetics
from .kinematics import MIDPOINT, rows_example_profiles, rows_regime_snapshots
from .regimes import HOMOGENEITY, WHITE_AREA_RULED_OUT, homogeneous_wavelength_row, rows_regimes

__all__ = [
    "headline",
    "rows_regimes",
    "rows_example_profiles",
    "rows_regime_snapshots",
    "rows_energetics",
    "rows_regimes_energetics",
    "rows_bmr_scan",
    "crossing",
    "homogeneous_wavelength_row",
    "HOMOGENEITY",
    "WHITE_AREA_RULED_OUT",
    "MIDPOINT",
    "CODE_A_MAX",
    "MET_DROP",
]


def headline(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Analysis ``headline_ch4``: Chapter 4's rows as a Dataset over ``row``.

    Inputs: the analysis products ``regimes``, ``energetics``, ``bmr_scan`` and (optional: a missing one
    drops its rows) ``example_profiles``, ``regime_snapshots``.  Option ``grid_note``: appended to the
    note of every row that is not reproduced (e.g. that the smoke grid ran).
    """
    reg, en = inputs["regimes"], inputs["energetics"]
    rows = rows_regimes(reg)
    if inputs.get("example_profiles") is not None:
        rows += rows_example_profiles(inputs["example_profiles"])
    if inputs.get("regime_snapshots") is not None:
        rows += rows_regime_snapshots(inputs["regime_snapshots"])
    rows += rows_energetics(en) + rows_regimes_energetics(reg, en) + rows_bmr_scan(inputs["bmr_scan"])
    return rows_dataset(grid_note(rows, options, "headline_ch4"), chapter="4")
