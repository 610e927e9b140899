"""Gait rules: how a point's parameters follow from its sweep coordinates (thesis §5.1, §5.3, §6).

Each rule maps a point (its coordinates over the parameters set so far) and keyword arguments
from the sweep configuration to parameter overrides.  The sweep language
(:mod:`undulate.pipeline.sweeps`) does not import this module; the pipeline registers
:data:`GAIT_RULES` into it (``undulate.pipeline.register_gait_rules``).
Errors are ``ValueError``s; the sweep language reports them with the offending config key.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping, Sequence

__all__ = ["GAIT_RULES", "frequency_diagonal", "frequency_adaptation", "fang_yen_gait"]


def _value(point: Mapping[str, Any], name: str, rule: str) -> Any:
    if name not in point:
        raise ValueError(f"{rule}: the point has no value for {name!r} (available: {sorted(point)})")
    return point[name]


def frequency_diagonal(point: Mapping[str, Any], a_c: float, b_c: float, x: str = "x") -> dict[str, float]:
    """Move along the frequency diagonal (a, b) = (a_c, b_c)·x, since a and b are both ∝ f (Eq. 3.56)."""
    value = float(_value(point, x, "frequency_diagonal"))
    return {"a": a_c * value, "b": b_c * value}


def frequency_adaptation(
    point: Mapping[str, Any],
    a0: float,
    b0: float,
    theta: float = 2.0,
    alpha: float = 3.0,
    f_min: float = 0.1,
    adapt: bool = True,
    mu_rel: str = "mu_rel",
) -> dict[str, float]:
    """Generic swimmer in a fluid µ = µ0·mu_rel with an adapted frequency (thesis §5.3.1, Fig 5.4).

    f/f0 = f_min + (1 − f_min)/(1 + exp(α (log10(µ/µ0) − θ))), and since a ∝ µ f, b ∝ f:
    (a, b) = (a0 (µ/µ0)(f/f0), b0 f/f0).  ``adapt: false`` keeps f = f0 (the fixed-frequency path).
    docs/CHOICES.md E26 lists the (a0, b0, θ, α) of the caption and of the code.
    """
    ratio = float(_value(point, mu_rel, "frequency_adaptation"))
    if not ratio > 0:
        raise ValueError(f"frequency_adaptation: {mu_rel} must be > 0, got {ratio!r}")
    f_rel = f_min + (1.0 - f_min) / (1.0 + math.exp(alpha * (math.log10(ratio) - theta))) if adapt else 1.0
    return {"a": a0 * ratio * f_rel, "b": b0 * f_rel}


def fang_yen_gait(
    point: Mapping[str, Any], mu: str = "mu", set: Sequence[str] = ("f", "lam0", "A0")
) -> dict[str, float]:
    """f, lam0, A0 of C. elegans at viscosity µ (Pa s) from the Fang-Yen sigmoid fits of log10 µ (Eq. 6.1)."""
    # imported here: every Snakemake invocation and job imports the gait rules (the sweep language), and
    # the fits' module brings xarray and pandas (0.3 s) that a parse or a non-Fang-Yen sweep never uses
    from .fang_yen import gait_at_viscosity

    gait = gait_at_viscosity(float(_value(point, mu, "fang_yen_gait")))
    return {key: float(gait[key]) for key in set}


#: rule name (as written in a sweep's ``derived:`` list) → function
GAIT_RULES: dict[str, Callable[..., Mapping[str, Any]]] = {
    "frequency_diagonal": frequency_diagonal,
    "frequency_adaptation": frequency_adaptation,
    "fang_yen_gait": fang_yen_gait,
}
