"""The compiled time step against the numpy solver it replaced (tests/model/reference_solver.py,
release cb4c10c) and its banded LU against a dense solve.

The compiled loop does the same arithmetic in the same order except sums over the nodes, which numpy
adds pairwise and the loop adds in sequence; every physical scalar of a run therefore agrees to
round-off (measured ≤ 2e-13 relative), and the balance residuals, which are themselves differences
of order 1e-8 of W, agree to ≤ 1e-14 of W.
"""

from __future__ import annotations

import numpy as np
import pytest

from model import reference_solver
from undulate.model import banded, integrator, rod
from undulate.model.parameters import make_parameters
from undulate.model.solver import simulate_batch

#: scalars that are physical results; compared relative to themselves
PHYSICAL = ("U", "U_signed", "U_pca", "W", "D_I", "D_F", "R_final2", "R_final3")
#: residuals and differences of nearly equal numbers; compared relative to the work W
RESIDUALS = ("V_change", "power_balance_error", "energy_balance_error")
#: small but varied: every option of the discretisation the loop branches on
POINTS = [
    dict(a=1.0, b=0.01, N=33, dt=0.02, k=2, T=2),
    dict(a=100.0, b=0.1, Kc=0.7, N=33, dt=0.02, k=3, T=2, iterate=False),
    dict(a=0.05, b=1e-3, N=33, mesh="graded", phi="spheroid", k=5, dt=0.02, T=2),
    dict(a=3.0, b=0.3, N=33, dt=0.02, k=4, T=2, ramp=False, c0=1.4, lam0=0.7),
    dict(a=1e4, b=1e-2, N=33, dt=0.02, k=1, T=2, Kc=1.8),
]


def _agree(new, old):
    sn, so = new.scalars(), old.scalars()
    assert sn["status"] == so["status"]
    for key in PHYSICAL:
        assert sn[key] == pytest.approx(so[key], rel=1e-9, abs=1e-14), key
    for key in RESIDUALS:
        assert abs(sn[key] - so[key]) <= 1e-9 * abs(so["W"]) + 1e-15, key
    assert sn["newton_per_step"] == so["newton_per_step"]
    for name in new.fields:
        assert np.max(np.abs(new.fields[name] - old.fields[name])) < 1e-9, name


@pytest.mark.parametrize("point", POINTS, ids=lambda p: ",".join(f"{k}={v}" for k, v in p.items()))
def test_compiled_run_agrees_with_the_numpy_reference(point):
    params = make_parameters(**point)
    _agree(simulate_batch([params])[0], reference_solver.simulate_batch([params])[0])


def test_a_compiled_batch_gives_each_point_its_numpy_reference_alone():
    """The numpy batch kept iterating points that had converged while others had not, so its numbers
    depended on the batch (up to 1e-5 relative in R_final2 here); each compiled system has its own
    Newton loop and gives the numbers of the point alone."""
    params = [make_parameters(a=a, b=b, N=33, dt=0.02, k=3, T=2) for a, b in ((0.1, 0.01), (10.0, 0.1), (1e3, 1e-3))]
    for new, p in zip(simulate_batch(params), params):
        _agree(new, reference_solver.simulate_batch([p])[0])


def test_an_initially_bent_and_moved_rod_agrees_with_the_numpy_reference():
    params = make_parameters(a=1.0, b=0.05, N=33, dt=0.02, k=3, T=2)
    initial = dict(initial_angle=0.4, initial_offset=(1.0, -2.0), initial_curvature=lambda s: 3.0 * np.sin(np.pi * s))
    _agree(simulate_batch([params], **initial)[0], reference_solver.simulate_batch([params], **initial)[0])


def _band(A):
    n = A.shape[0]
    ab = np.zeros((n, banded.BAND_ROWS))
    for i in range(n):
        for j in range(max(0, i - banded.KL), min(n, i + banded.KU + 1)):
            ab[j, banded.KV + i - j] = A[i, j]
    return ab


def _random_band_matrix(rng, n, dominant):
    A = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - banded.KL), min(n, i + banded.KU + 1)):
            A[i, j] = rng.standard_normal()
        if dominant:
            A[i, i] += 20.0
    return A


@pytest.mark.parametrize("dominant", [True, False], ids=["no-interchanges", "interchanges"])
def test_band_lu_solves_like_a_dense_solver(dominant):
    rng = np.random.default_rng(3)
    for n in (1, 5, 9, 40):
        A = _random_band_matrix(rng, n, dominant)
        b = rng.standard_normal(n)
        ab, pivots = _band(A), np.empty(n, dtype=np.int64)
        x = b.copy()
        assert banded.factor_and_solve(ab, pivots, np.empty(n), x)
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-10, atol=1e-12)
        swapped = bool((pivots != np.arange(n)).any())
        if dominant:
            assert not swapped  # the fast path
        elif n >= 9:
            assert swapped  # the general path with fill-in


@pytest.mark.parametrize("n", [*range(1, 15), 60])
def test_band_lu_keeps_lapacks_pivots_and_factors_between_its_two_paths(n):
    """Columns of the fixed-length loop and columns with a row interchange, mixed: a dominant band with
    small pivots at a few columns (an interchange there and pending fill-in after), and every size up
    to the band's width, where the last columns have fewer rows below the diagonal.  The row
    interchanges are LAPACK's (dgbtrf) exactly, the factors its to rounding."""
    from scipy.linalg import lapack

    rng = np.random.default_rng(n)
    A = _random_band_matrix(rng, n, dominant=True)
    for j in (3, 10, 23, 24, 50):
        if j < n:
            A[j, j] = 1e-3  # a neighbour below is larger: an interchange
    ab = _band(A)
    b = rng.standard_normal(n)
    lapack_band = np.zeros((2 * banded.KL + banded.KU + 1, n))
    for j in range(n):
        for i in range(max(0, j - banded.KU), min(n, j + banded.KL + 1)):
            lapack_band[banded.KV + i - j, j] = A[i, j]
    lu, ipiv, info = lapack.dgbtrf(lapack_band, banded.KL, banded.KU)
    assert info == 0
    pivots, x = np.empty(n, dtype=np.int64), b.copy()
    assert banded.factor_and_solve(ab, pivots, np.empty(n), x)
    np.testing.assert_array_equal(pivots, ipiv)
    np.testing.assert_allclose(ab.T, lu, rtol=1e-12, atol=1e-12 * np.abs(lu).max())
    np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-10, atol=1e-12)
    if n >= 12:
        assert (pivots != np.arange(n)).any() and (pivots == np.arange(n)).sum() > n // 2


def test_band_lu_reports_a_singular_matrix():
    A = np.eye(6)
    A[2, 2] = 0.0
    A[3, 2] = 0.0
    assert not banded.factor_and_solve(_band(A), np.empty(6, dtype=np.int64), np.empty(6), np.ones(6))


def test_band_lu_agrees_with_lapack_to_rounding_on_a_jacobian_of_the_showcase():
    """The compiled LU follows dgbtf2/dgbtrs, multiplying by the reciprocal pivots where dgbtrs divides
    and fusing multiply-adds: on a real Jacobian its solution solves the system as well as LAPACK's
    (backward error), and the two differ by rounding times the condition number (docs/CHOICES.md,
    "Compiled time step")."""
    from scipy.linalg import lapack

    from undulate.model import solver

    params = make_parameters("showcase", N=33, dt=0.02, k=2, T=1)
    integ = solver._Integrator([params])
    system = integ.system(0)
    N, n = params.N, 3 * params.N
    q = integ.run_system(0)["q"][-1].copy()
    frame = rod.Frame(np.empty(N - 1), np.empty(N - 1), np.empty(N - 1), np.empty(N - 1), np.empty(N - 2))
    rod.frame_trig(q, frame.cos_t, frame.sin_t)
    res, ab = np.empty(n), np.zeros((n, banded.BAND_ROWS))
    past = rod.State(np.zeros(n), np.zeros(N - 1), np.zeros(N - 1), np.zeros(N - 2))
    work = integrator.assembly_work(N)
    integrator.assemble(q, np.zeros(N - 2), past, 1.5, params.dt, system["rod"], frame, work, res, ab, True)
    dense = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - banded.KU), min(n, j + banded.KL + 1)):
            dense[i, j] = ab[j, banded.KV + i - j]
    _, _, expected, info = lapack.dgbsv(banded.KL, banded.KU, np.asfortranarray(ab.T), res.copy())
    assert info == 0
    pivots, x = np.empty(n, dtype=np.int64), res.copy()
    assert banded.factor_and_solve(ab, pivots, np.empty(n), x)

    def backward_error(y):
        return np.max(np.abs(dense @ y - res)) / (np.max(np.abs(dense)) * np.max(np.abs(y)) + np.max(np.abs(res)))

    eps = np.finfo(float).eps
    assert backward_error(x) <= max(4 * backward_error(expected), 8 * eps)
    assert np.max(np.abs(x - expected)) <= eps * np.linalg.cond(dense) * np.max(np.abs(expected))
    assert not np.array_equal(pivots, np.arange(n))  # the general path with interchanges ran too


def test_the_time_steps_wave_is_the_wave_of_every_other_user():
    """κ0 from the sines of the nodes taken once and of the time taken per step (integrator.target_curvature)
    is Eq. 3.68 as actuation.preferred_curvature evaluates it, to rounding."""
    from undulate.model import actuation, solver

    params = make_parameters("showcase", N=65, ramp=True)
    gait = solver._Integrator([params]).system(0)["gait"]
    sin_space, cos_space = integrator.space_phases(gait)
    kappa0 = np.empty(gait.s_inner.shape[0])
    for t in (0.0, 0.37, 1.5, 4.99, 123.4):
        integrator.target_curvature(gait, t, sin_space, cos_space, kappa0)
        expected = actuation.preferred_curvature(params, gait.s_inner, t)
        np.testing.assert_allclose(kappa0, expected, rtol=0, atol=16 * np.finfo(float).eps * params.A0)
