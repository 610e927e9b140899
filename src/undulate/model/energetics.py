"""Energies of one period from the powers the solver accumulates at every time step (thesis §3.4.4).

The solver stores the actuation power Ẇ*, the dissipation rates Ḋ*_I, Ḋ*_F, the elastic energy
V* and its rate V̇* at every step of the last period.  Integrating those step values (not the
coarser output samples) gives the last-period energies (Eq. 3.73) and the energy balance
W + D_I + D_F = ΔV (Eq. 3.37) to the scheme's own accuracy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .quadrature import cumulative_trapezoid

__all__ = [
    "POWER_ROWS",
    "PeriodEnergies",
    "last_period_energies",
    "relative_error",
    "ROUNDOFF_ENERGY",
]

#: rows of the solver's power array, shape (5, n_steps + 1)
POWER_ROWS = ("W_dot", "D_I_dot", "D_F_dot", "V", "V_dot")
#: energies below this are round-off of a rod at rest (energies are O(1e-4 … 1e4) otherwise)
ROUNDOFF_ENERGY = 1e-14


@dataclass(frozen=True)
class PeriodEnergies:
    """W*, D*_I, D*_F and ΔV* over t ∈ [T − 1, T], and their running values at every output sample."""

    W: float
    D_I: float
    D_F: float
    V_change: float
    t_last: np.ndarray  # output sample times within the last period
    accumulated: dict  # W_last, D_I_last, D_F_last, V_change_last over t_last
    power_balance_max: float  # max |V̇ − Ẇ − Ḋ_I − Ḋ_F| over the last period's steps


def relative_error(error: float, *scales: float) -> float:
    """|error| relative to the largest of ``scales`` (W normally); 0 for a motionless rod."""
    scale = max(abs(x) for x in scales)
    return float(abs(error) / scale) if scale > ROUNDOFF_ENERGY else 0.0


def last_period_energies(powers: np.ndarray, n_steps: int, dt: float, every: int) -> PeriodEnergies:
    """Integrate the step powers over the last period (Eq. 3.73) and accumulate them (Eq. 3.98).

    ``powers`` has the rows :data:`POWER_ROWS` over the steps 0 … n_steps; output samples are every
    ``every`` steps.
    """
    w_dot, d_int, d_fluid, energy, v_dot = powers
    first = n_steps - int(round(1.0 / dt))
    window = slice(first, n_steps + 1)
    accumulated = {
        name: cumulative_trapezoid(rate[window], dx=dt)
        for name, rate in (("W_last", w_dot), ("D_I_last", d_int), ("D_F_last", d_fluid))
    }
    samples = np.arange(0, n_steps - first + 1, every)
    running = {name: values[samples] for name, values in accumulated.items()}
    running["V_change_last"] = energy[window][samples] - energy[first]
    balance = v_dot - w_dot - d_int - d_fluid
    return PeriodEnergies(
        W=float(accumulated["W_last"][-1]),
        D_I=float(accumulated["D_I_last"][-1]),
        D_F=float(accumulated["D_F_last"][-1]),
        V_change=float(energy[n_steps] - energy[first]),
        t_last=np.arange(first, n_steps + 1)[samples] * dt,
        accumulated=running,
        power_balance_max=float(np.max(np.abs(balance[window]))),
    )
