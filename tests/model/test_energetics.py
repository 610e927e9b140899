"""Energies of the last period (undulate.model.energetics) from synthetic step powers with known integrals."""

import numpy as np
import pytest

from undulate.model.energetics import (
    POWER_ROWS,
    ROUNDOFF_ENERGY,
    last_period_energies,
    relative_error,
)


def _powers(t, w_dot, d_int, d_fluid, energy, v_dot):
    return np.vstack(
        [np.broadcast_to(np.asarray(f(t), dtype=float), t.shape) for f in (w_dot, d_int, d_fluid, energy, v_dot)]
    )


def test_power_rows_are_the_solver_layout():
    assert POWER_ROWS == ("W_dot", "D_I_dot", "D_F_dot", "V", "V_dot")


def test_last_period_integrals_of_polynomial_and_periodic_rates():
    dt, n_steps = 0.01, 300  # T = 3, the last period is t in [2, 3]
    t = np.arange(n_steps + 1) * dt
    powers = _powers(
        t,
        lambda t: 2.0 + 0 * t,  # ∫ 2 dt = 2
        lambda t: -(t - 2.0),  # ∫_2^3 −(t − 2) = −1/2, exact for the trapezoid
        lambda t: -(np.sin(2 * np.pi * t) ** 2),  # −1/2 (the trapezoid is exact for it too)
        lambda t: t**2,
        lambda t: 2 * t,
    )
    e = last_period_energies(powers, n_steps, dt, every=10)
    assert e.W == pytest.approx(2.0, rel=1e-12)
    assert e.D_I == pytest.approx(-0.5, rel=1e-12)
    assert e.D_F == pytest.approx(-0.5, rel=1e-12)
    assert e.V_change == pytest.approx(3.0**2 - 2.0**2, rel=1e-12)  # V(T) − V(T − 1), not over the whole run


def test_only_the_last_period_counts():
    dt, n_steps = 0.02, 200
    t = np.arange(n_steps + 1) * dt
    early = _powers(
        t,
        lambda t: np.where(t < 3.0 - 1e-9, 100.0, 1.0),
        lambda t: 0 * t,
        lambda t: 0 * t,
        lambda t: 0 * t,
        lambda t: 0 * t,
    )
    assert last_period_energies(early, n_steps, dt, every=1).W == pytest.approx(1.0, rel=1e-12)


def test_running_values_are_sampled_at_the_output_times():
    dt, n_steps, every = 0.01, 250, 5  # T = 2.5, outputs every 0.05
    t = np.arange(n_steps + 1) * dt
    e = last_period_energies(
        _powers(
            t,
            lambda t: 3.0 + 0 * t,
            lambda t: -1.0 + 0 * t,
            lambda t: -2.0 + 0 * t,
            lambda t: 5 * t,
            lambda t: 5 + 0 * t,
        ),
        n_steps,
        dt,
        every,
    )
    np.testing.assert_allclose(e.t_last, np.arange(1.5, 2.5 + 1e-9, 0.05), atol=1e-12)
    elapsed = e.t_last - 1.5
    np.testing.assert_allclose(e.accumulated["W_last"], 3.0 * elapsed, atol=1e-12)
    np.testing.assert_allclose(e.accumulated["D_I_last"], -1.0 * elapsed, atol=1e-12)
    np.testing.assert_allclose(e.accumulated["D_F_last"], -2.0 * elapsed, atol=1e-12)
    np.testing.assert_allclose(e.accumulated["V_change_last"], 5.0 * elapsed, atol=1e-12)
    assert set(e.accumulated) == {"W_last", "D_I_last", "D_F_last", "V_change_last"}
    assert e.accumulated["W_last"][-1] == pytest.approx(e.W)


def test_power_balance_is_the_largest_residual_of_the_last_period():
    dt, n_steps = 0.01, 200
    t = np.arange(n_steps + 1) * dt
    rng = np.random.default_rng(3)
    w, d_i, d_f = rng.normal(size=(3, t.size))
    v_dot = w + d_i + d_f
    v_dot[150] += 0.25  # inside the last period (t = 1.5)
    v_dot[20] += 9.0  # before it: ignored
    powers = np.vstack([w, d_i, d_f, np.zeros_like(t), v_dot])
    assert last_period_energies(powers, n_steps, dt, every=1).power_balance_max == pytest.approx(0.25, rel=1e-12)
    v_dot[150] -= 0.5  # the sign of the residual does not matter
    assert last_period_energies(powers, n_steps, dt, every=1).power_balance_max == pytest.approx(0.25, rel=1e-12)


def test_relative_error_uses_the_largest_scale_and_zero_for_a_rod_at_rest():
    assert relative_error(0.5, 2.0, -10.0, 4.0) == pytest.approx(0.05)
    assert relative_error(-0.5, 2.0) == pytest.approx(0.25)
    assert relative_error(1e-20, 0.0, -1e-15) == 0.0  # every scale is round-off
    assert ROUNDOFF_ENERGY == 1e-14
    assert relative_error(1e-16, 2e-14) == pytest.approx(5e-3)  # just above round-off it is relative again
    assert relative_error(1e-16, ROUNDOFF_ENERGY) == 0.0
    assert isinstance(relative_error(1, 2), float)
