"""Physics and numerics checks of the rod solver (fast: small N, few periods)."""

import math

import numpy as np
import pytest

from undulate.model import banded, integrator, rod, solver
from undulate.model.parameters import make_parameters
from undulate.model.results import SimulationFailure
from undulate.model.solver import SimulationDiverged, _Integrator, simulate, simulate_batch

FAST = dict(N=33, dt=0.02, k=3, T=2)


def _slope(x, y):
    return np.polyfit(np.log(x), np.log(y), 1)[0]


def test_jacobian_matches_finite_differences():
    p = make_parameters(
        "showcase", N=10, dt=0.01, k=2, phi="spheroid", mesh="graded", mask_width=0.05, a=3.0, b=0.2, Kc=0.7
    )
    integ = _Integrator([p])
    system = integ.system(0)
    rng = np.random.default_rng(1)
    N, n = p.N, 3 * p.N
    q = np.zeros(n)
    q[1::3] = integ.s_node
    q += 0.05 * rng.standard_normal(n)
    q[-1] = 0.0
    past = rod.State(
        0.1 * rng.standard_normal(n),
        0.01 * rng.standard_normal(N - 1),
        0.01 * rng.standard_normal(N - 1),
        rng.standard_normal(N - 2),
    )
    kappa0 = rng.standard_normal(N - 2)
    work = integrator.assembly_work(N)

    def residual(q, jacobian=False):
        res, ab = np.empty(n), np.zeros((n, banded.BAND_ROWS))
        frame = rod.Frame(np.empty(N - 1), np.empty(N - 1), np.empty(N - 1), np.empty(N - 1), np.empty(N - 2))
        rod.frame_trig(q, frame.cos_t, frame.sin_t)
        integrator.assemble(q, kappa0, past, 1.5, p.dt, system["rod"], frame, work, res, ab, jacobian)
        return res, ab

    _, band = residual(q, jacobian=True)
    J = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - banded.KL), min(n, i + banded.KU + 1)):
            J[i, j] = band[j, banded.KV + i - j]
    eps = 1e-6
    J_fd = np.zeros_like(J)
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = eps
        J_fd[:, j] = (residual(q + dq)[0] - residual(q - dq)[0]) / (2 * eps)
    J_fd[n - 1, n - 1] = 1.0  # the unused θ slot of the last node
    assert np.max(np.abs(J - J_fd)) < 1e-8 * np.max(np.abs(J))


def test_unactuated_straight_rod_stays_put():
    r = simulate(make_parameters(A0=0.0, **FAST))
    assert np.max(np.abs(r.fields["r2"])) < 1e-12
    np.testing.assert_allclose(r.fields["r3"], np.broadcast_to(r.s, r.fields["r3"].shape), atol=1e-12)
    assert r.U == 0.0 and abs(r.W) < 1e-20 and r.status == "ok"


def test_rigid_translation_and_rotation_of_the_start_change_nothing():
    p = make_parameters("showcase", newton_tol=1e-12, max_newton=20, **FAST)  # invariance up to round-off
    base = simulate(p)
    moved = simulate(p, initial_angle=0.9, initial_offset=(2.0, -3.0))
    for key in ("U", "W", "D_I", "D_F"):
        assert moved.scalars()[key] == pytest.approx(base.scalars()[key], rel=1e-9)
    # the trajectory is the rotated, translated one: check the centroid displacement length
    d0 = np.hypot(base.series["R2"] - base.series["R2"][0], base.series["R3"] - base.series["R3"][0])
    d1 = np.hypot(moved.series["R2"] - moved.series["R2"][0], moved.series["R3"] - moved.series["R3"][0])
    np.testing.assert_allclose(d1, d0, atol=1e-10)


def test_mirrored_actuation_mirrors_the_motion():
    p = make_parameters("showcase", **FAST)
    plus = simulate(p)
    minus = simulate(p.replace(A0=-p.A0))
    np.testing.assert_allclose(minus.fields["r2"], -plus.fields["r2"], atol=1e-10)
    np.testing.assert_allclose(minus.fields["r3"], plus.fields["r3"], atol=1e-10)
    assert minus.W == pytest.approx(plus.W, rel=1e-10)


def _decay_rate(result, s_at=0.5):
    t = result.t
    j = np.argmin(np.abs(result.s - s_at))
    kappa = np.abs(result.fields["kappa"][:, j])
    window = (t > 0.05) & (kappa > 1e-8 * kappa[0])
    return -np.polyfit(t[window], np.log(kappa[window]), 1)[0]


def test_prebent_rod_relaxes_on_the_internal_damping_time_b():
    """a ≪ b: fluid is negligible and every curvature mode decays as exp(−t/b)."""
    b = 0.1
    p = make_parameters(A0=0.0, a=1e-4, b=b, N=33, dt=0.005, k=3, T=1, dt_report=0.005)
    r = simulate(p, initial_curvature=lambda s: 0.5 * np.cos(np.pi * s) ** 2)
    assert _decay_rate(r) == pytest.approx(1.0 / b, rel=0.02)


def test_prebent_rod_relaxes_on_the_fluid_time_a_kc_over_k4():
    """b = 0: the first free–free bending mode (k L = 4.730) decays at rate k⁴/(a Kc) (linear theory)."""
    k_mode = 4.730040745
    sigma = (math.cosh(k_mode) - math.cos(k_mode)) / (math.sinh(k_mode) - math.sin(k_mode))

    def mode_curvature(s):
        x = k_mode * s
        return 0.01 * (np.cosh(x) - np.cos(x) - sigma * (np.sinh(x) - np.sin(x)))

    a = 1.0
    p = make_parameters(A0=0.0, a=a, b=0.0, Kpar=0.0, N=65, dt=0.0005, k=3, T=1, dt_report=0.0005)
    expected = k_mode**4 / (a * p.Kc)  # ≈ 332 per period
    r = simulate(p.replace(T=1.0), initial_curvature=mode_curvature)
    t = r.t
    kappa = np.abs(r.fields["kappa"][:, np.argmin(np.abs(r.s - 0.5))])
    window = (t > 0.002) & (t < 0.02)
    rate = -np.polyfit(t[window], np.log(kappa[window]), 1)[0]
    assert rate == pytest.approx(expected, rel=0.03)


def test_isotropic_drag_gives_no_propulsion_and_kc_below_one_reverses():
    """App. A.3.1: U → 0 for Kc = 1; the swimmer moves with the wave (backwards) for Kc < 1."""
    forward, isotropic, reverse = simulate_batch(
        [make_parameters(a=0.1, b=0.01, Kc=kc, **FAST) for kc in (1.5, 1.0, 0.7)]
    )
    assert forward.scalars()["U_signed"] > 0.05
    assert abs(isotropic.U) < 1e-6 * forward.U + 1e-12
    assert reverse.scalars()["U_signed"] < -0.01


def test_energies_have_the_right_signs_and_balance():
    points = [(0.01, 1e-3), (1.0, 0.1), (100.0, 1e-3)]
    results = simulate_batch([make_parameters(a=a, b=b, N=33, dt=0.01, k=4, T=2) for a, b in points])
    for r in results:
        s = r.scalars()
        assert s["W"] > 0 and s["D_I"] <= 0 and s["D_F"] <= 0
        assert s["energy_balance_error"] < 1e-2
        assert s["power_balance_error"] < 1e-2


def test_showcase_at_default_discretisation_reproduces_thesis_numbers():
    """§3.5.1: U = 0.1; Fig. 3.7: power balance ≤ 1e-2, energy balance ≤ 1e-3."""
    r = simulate(make_parameters("showcase"))
    s = r.scalars()
    assert s["U"] == pytest.approx(0.1, abs=1e-3)
    assert s["power_balance_error"] <= 1e-2
    assert s["energy_balance_error"] <= 1e-3
    assert s["R_final3"] == pytest.approx(0.055, abs=0.01)  # started at 0.5, swims toward the head (−e3)
    assert abs(s["V_change"]) < 1e-3 * s["W"]


def test_default_discretisation_is_within_1e3_of_a_refined_run():
    """The defaults (N = 129, Δt = 0.01, k = 4) against N = 385, Δt = 1/400 (benchmarks/default_discretisation.py)."""
    default = simulate(make_parameters("showcase"))
    refined = simulate(make_parameters("showcase", N=385, dt=1 / 400))
    assert default.U == pytest.approx(refined.U, rel=1e-3)
    assert default.W == pytest.approx(refined.W, rel=1e-3)


def test_temporal_order_is_k_for_k_1_2_3():
    """Fig. 3.8A–C: slope 1.00 (k = 1) and 2.06 (k = 2) of ε_W vs Δt; same N, refined reference."""
    base = dict(N=33, T=2, retry=False)
    ref = simulate(make_parameters("showcase", dt=1 / 1600, k=4, **base))
    for k, expected in [(1, 1.0), (2, 2.0), (3, 3.0)]:
        dts = [0.01, 0.005, 0.0025]
        runs = simulate_batch([make_parameters("showcase", dt=dt, k=k, dt_report=0.04, **base) for dt in dts])
        errors = [abs(r.W - ref.W) / ref.W for r in runs]
        assert _slope(dts, errors) == pytest.approx(expected, abs=0.25)


def test_spatial_convergence_of_U_W_and_centroid_is_second_order():
    """Fig. 3.8D–F: errors fall as N^-2 (thesis β = 2.18).

    The mask is widened (and moved in, so that the actuation still vanishes at the ends as
    Eq. 3.81 demands) so that N = 33 … 129 is in the asymptotic regime.
    """
    base = dict(dt=0.01, k=4, T=2, mask_width=0.025, s_head=0.15, s_tail=0.85, retry=False)
    Ns = [33, 65, 129]
    ref = simulate(make_parameters("showcase", N=513, **base))
    runs = simulate_batch([make_parameters("showcase", N=N, **base) for N in Ns])
    h = [1.0 / (N - 1) for N in Ns]
    for key in ("U", "W", "R_final3"):
        errors = [abs(r.scalars()[key] - ref.scalars()[key]) / abs(ref.scalars()[key]) for r in runs]
        assert _slope(h, errors) == pytest.approx(2.0, abs=0.35), key


def test_corners_of_the_thesis_parameter_range_do_not_diverge():
    corners = [(a, b) for a in (1e-2, 0.1, 1e4) for b in (1e-3, 1.0)]
    results = simulate_batch([make_parameters(a=a, b=b, c0=1.0, lam0=1.0) for a, b in corners])
    for (a, b), r in zip(corners, results):
        assert r.status == "ok", (a, b, r.status, r.message)
        assert np.isfinite(r.U) and r.energy_balance_error < 1e-3


def test_batched_and_single_runs_agree():
    params = [make_parameters(a=a, b=0.01, **FAST) for a in (0.1, 10.0)]
    batched = simulate_batch(params)
    for p, r in zip(params, batched):
        single = simulate(p)
        assert single.U == pytest.approx(r.U, rel=1e-10)
        assert single.W == pytest.approx(r.W, rel=1e-10)


def test_divergence_raises_with_parameters_and_time(monkeypatch):
    monkeypatch.setattr(solver, "STRAIN_LIMIT", 1e-9)
    p = make_parameters("showcase", retry=False, **FAST)
    with pytest.raises(SimulationDiverged) as info:
        simulate(p)
    assert info.value.params == p
    assert 0 < info.value.t_reached <= p.T
    assert "a=" in str(info.value) and "runaway strain" in str(info.value)


def test_failed_point_in_a_batch_does_not_stop_the_others(monkeypatch):
    monkeypatch.setattr(solver, "STRAIN_LIMIT", 0.5)
    good = make_parameters(a=1.0, **FAST)
    bad = make_parameters(a=1.0, A0=1e4, retry=False, **FAST)  # absurd amplitude tears the rod apart
    results = simulate_batch([good, bad, good])
    assert results[0].status == "ok" and results[2].status == "ok"
    assert isinstance(results[1], SimulationFailure) and results[1].status == "diverged"
    assert results[0].U == pytest.approx(results[2].U, rel=1e-12)
    assert math.isnan(results[1].scalars()["U"])


def test_retry_with_a_smaller_step_is_recorded(monkeypatch):
    original = solver._Integrator.run_system

    def fail_at_coarse_dt(self, i, progress=None):
        raw = original(self, i, progress)
        if self.dt > 0.015:
            raw.update(alive=False, t_fail=0.5, reason="injected failure")
        return raw

    monkeypatch.setattr(solver._Integrator, "run_system", fail_at_coarse_dt)
    result = simulate_batch([make_parameters("showcase", **FAST)])[0]
    assert result.status == "retried"
    assert result.scalars()["dt_used"] == pytest.approx(0.01)
    assert result.scalars()["retries"] == 1
    assert result.to_dataset().attrs["dt"] == 0.02  # requested value kept for provenance


@pytest.mark.slow
def test_default_discretisation_is_within_1e3_of_the_thesis_resolution():
    """Thesis resolution (N = 750, Δt = 1e-3, k = 3) against the default; run with -m slow (~10 s)."""
    default = simulate(make_parameters("showcase"))
    thesis = simulate(make_parameters("showcase", N=750, dt=1e-3, k=3, iterate=False))
    assert default.U == pytest.approx(thesis.U, rel=1e-3)
    assert default.W == pytest.approx(thesis.W, rel=1e-3)


def test_progress_is_reported_for_every_point_up_to_its_end(monkeypatch):
    monkeypatch.setattr(solver, "SEGMENT_WORK", 3 * 17 * 10)  # a segment of 10 steps at N = 17
    calls = []
    params = [make_parameters(a=1.0, N=17, dt=0.05, k=2, T=2), make_parameters(a=5.0, N=17, dt=0.05, k=2, T=2)]
    simulate_batch(params, progress=lambda i, t, T: calls.append((i, t, T)))
    for i in (0, 1):
        times = [t for j, t, _ in calls if j == i]
        assert len(times) == 4 and times == sorted(times)  # 40 steps in segments of 10
        assert times[-1] == pytest.approx(2.0)


def test_simulate_scalars_simulates_chunk_by_chunk_and_keeps_the_batch_numbers(monkeypatch):
    from undulate.model import solver

    points = [make_parameters("showcase", N=33, T=1.0, a=a) for a in (0.5, 1.0, 2.0, 4.0, 8.0)]
    whole = [r.scalars() for r in solver.simulate_batch(points)]
    sizes = []
    original = solver.simulate_batch

    def counting(params, **kw):
        sizes.append(len(params))
        return original(params, **kw)

    monkeypatch.setattr(solver, "simulate_batch", counting)
    scalars = solver.simulate_scalars(points, chunk=2)
    assert sizes == [2, 2, 1]  # never more than one chunk's histories in memory
    assert all(isinstance(s, dict) for s in scalars)
    for got, want in zip(scalars, whole):
        assert {k: got[k] for k in ("U", "W", "D_I", "D_F", "status")} == {
            k: want[k] for k in ("U", "W", "D_I", "D_F", "status")
        }


def test_a_run_s_time_excludes_loading_the_compiled_code():
    """The first run of a process loads the compiled time step (45 ms from the cache, 17 s compiling it
    without one); that is the process's cost, not the run's: Fig 3.9's runtimes ringed one run at 125x
    its twin for it.  In a fresh process the first of two equal runs takes about as long as the second."""
    import subprocess
    import sys

    script = (
        "from undulate.model.parameters import make_parameters\n"
        "from undulate.model.solver import simulate_batch\n"
        "p = make_parameters(N=33, T=1)\n"
        "print(*[r.scalars()['cpu_time_s'] for r in simulate_batch([p, p])])\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    first, second = map(float, out.stdout.split())
    assert 0 < first < second + 0.01, (first, second)
