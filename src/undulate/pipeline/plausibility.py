"""Physical plausibility of a stored point's scalars: what no run of this model can produce.

The point store (:func:`.store.read_batch`) refuses a batch holding such a point as it refuses a
damaged one.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from ..model.results import USABLE, Status

__all__ = ["ENERGY_BALANCE_BOUND", "SIGN_TOLERANCE", "implausible"]

#: the solver declares a run failed above this period energy-balance error (docs/ARCHITECTURE.md)
ENERGY_BALANCE_BOUND = 1.0
#: relative slack of the sign checks (W ≥ 0, D_I ≤ 0, D_F ≤ 0) against round-off in the quadrature
SIGN_TOLERANCE = 1e-9


def implausible(status: str, scalars: Mapping[str, Any]) -> str | None:
    """Why the stored scalars of a point cannot come from this model, or None.

    For a usable result: U, W, D_I, D_F finite; W ≥ 0 (actuation work), D_I ≤ 0 and D_F ≤ 0
    (dissipation, Eqs. 3.70–3.71), each up to :data:`SIGN_TOLERANCE` of the energy scale; the period
    energy balance |W + D_I + D_F − ΔV| / W (Eq. 3.37), recomputed from the stored numbers, within
    :data:`ENERGY_BALANCE_BOUND`, the bound above which the solver calls a run failed.  A failed
    point must carry no U.
    """

    def get(key: str) -> float:
        value = scalars.get(key)
        return math.nan if value is None else float(value)

    if Status.of(status) not in USABLE:
        return None if not math.isfinite(get("U")) else f"a {status} point carries a finite U = {get('U')}"
    U, W, D_I, D_F = get("U"), get("W"), get("D_I"), get("D_F")
    for name, value in (("U", U), ("W", W), ("D_I", D_I), ("D_F", D_F)):
        if not math.isfinite(value):
            return f"{name} = {value} is not finite"
    scale = abs(W) + abs(D_I) + abs(D_F)
    slack = SIGN_TOLERANCE * scale
    if W < -slack:
        return f"negative actuation work W = {W}"
    if D_I > slack:
        return f"positive internal dissipation D_I = {D_I}"
    if D_F > slack:
        return f"positive fluid dissipation D_F = {D_F}"
    dV = get("V_change")
    if math.isfinite(dV) and W > 0:
        balance = abs(W + D_I + D_F - dV) / W
        if balance > ENERGY_BALANCE_BOUND:
            return f"energy balance |W + D_I + D_F - dV| / W = {balance:.3g} exceeds {ENERGY_BALANCE_BOUND}"
    return None
