"""Body-wave kinematics (undulate.analysis.waves) against synthetic waves with known answers.

The synthetic curvature is κ(s, t) = A(s) sin(θ(s) − 2π f t + φ(s)) with θ' = 2π/λ(s), so that κ lags
κ0 = A0 sin(2π s − 2π t) by φ(s) (κ(t) = κ0(t − φ/2π) when λ = 1) and its zeros travel one
wavelength λ(s) per period.
"""

import json
import math

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import cumulative_trapezoid

from undulate.analysis import waves as W
from undulate.analysis.waves.phase import _wrap
from undulate.analysis.waves.wavelength import _components, _spacing_below
from undulate.model.parameters import make_parameters


def _theta(s, lam):
    """θ(s) = 2π ∫0^s ds'/λ(s'), integrated on a fine grid."""
    fine = np.linspace(0.0, 1.0, 4001)
    inv = 1.0 / lam(fine)
    th = 2 * np.pi * cumulative_trapezoid(inv, fine, initial=0.0)
    return np.interp(s, fine, th)


def wave(dt=0.01, ns=65, t0=0.0, T=5.0, f=1.0, lam=None, A=None, phi=None, A0=5.0, dtype=float, kappa0=True):
    t = np.arange(t0, T + dt / 2, dt)
    s = np.linspace(0.0, 1.0, ns)
    lam = lam or (lambda x: 1.0 + 0 * x)
    A = A or (lambda x: 2.0 + np.sin(np.pi * x))
    phi = phi or (lambda x: 0 * x)
    kappa = A(s) * np.sin(_theta(s, lam) - 2 * np.pi * f * t[:, None] + phi(s))
    data = {"kappa": (("t", "s"), kappa.astype(dtype))}
    if kappa0:
        data["kappa0"] = (("t", "s"), (A0 * np.sin(2 * np.pi * s - 2 * np.pi * t[:, None])).astype(dtype))
    return xr.Dataset(data, coords={"t": t.astype(dtype), "s": s.astype(dtype)})


GRIDS = [dict(dt=0.01, ns=129), dict(dt=0.02, ns=33), dict(dt=0.01, ns=65, dtype=np.float32)]


# ---------------------------------------------------------------------------------------------- helper


def test_body_stats_trapezoid_is_mesh_independent_and_nodes_is_arithmetic():
    s = np.concatenate([np.linspace(0, 0.5, 41), np.linspace(0.5, 1, 6)[1:]])  # graded mesh
    mean, std = W.body_stats(s, s, window=(0.1, 0.9))
    assert mean == pytest.approx(0.5, abs=1e-12)  # linear: trapezoid exact
    assert std == pytest.approx(0.8 / math.sqrt(12), rel=2e-2)
    node_mean, _ = W.body_stats(s, s, window=(0.1, 0.9), weighting="nodes")
    assert node_mean < 0.45  # biased toward the dense half, as an arithmetic node mean must be
    m2, _ = W.body_stats(np.vstack([s, 2 * s]), s)
    assert np.allclose(m2, [0.5, 1.0])
    assert math.isnan(W.body_stats(s, s, window=(2, 3))[0])
    with pytest.raises(ValueError):
        W.body_stats(s, s, weighting="median")


# ---------------------------------------------------------------------------------------------- frequency


@pytest.mark.parametrize("grid", GRIDS)
@pytest.mark.parametrize("f", [1.0, 1.3])
def test_frequency_recovered_over_four_periods(grid, f):
    est = W.frequency(wave(f=f, t0=0.0, T=5.0, **grid))  # analysed over t ≥ 1: four periods
    assert est.reason is None
    assert est.mean == pytest.approx(f, abs=1e-4)
    assert est.std < 1e-4
    assert est.profile.sel(s=0.5, method="nearest") == pytest.approx(f, abs=1e-4)


def test_frequency_two_periods_suffice_and_last_period_is_too_short():
    assert W.frequency(wave(f=0.8, t0=1.0, T=3.0)).mean == pytest.approx(0.8, abs=1e-3)
    short = W.frequency(wave(t0=4.0, T=5.0))
    assert math.isnan(short.mean) and "window shorter than 2 periods" in short.reason


# ---------------------------------------------------------------------------------------------- amplitude


@pytest.mark.parametrize("grid", GRIDS)
def test_amplitude_both_estimators(grid):
    ds = wave(phi=lambda x: 0.3 + 0 * x, **grid)
    s = ds.s.values.astype(float)
    exact = 2.0 + np.sin(np.pi * s)
    mean, std = W.body_stats(exact, s)
    # max over samples: at worst the crest falls half a step between samples, A cos(π Δt)
    worst = 1 - math.cos(math.pi * grid["dt"])
    A = W.amplitude(ds)
    assert np.all(A.profile.values <= exact + 1e-5) and np.all(A.profile.values >= exact * (1 - worst) - 1e-5)
    assert A.mean == pytest.approx(mean, rel=worst + 1e-6) and A.std == pytest.approx(std, rel=1e-2)
    F = W.amplitude(ds, estimator="fft")  # whole periods: the f = 1 line sits on a Fourier bin
    assert np.allclose(F.profile.values, exact, atol=1e-5)
    assert F.mean == pytest.approx(mean, rel=1e-6) and F.std == pytest.approx(std, rel=1e-4)
    last = W.amplitude(ds.sel(t=slice(3.999, None)), estimator="fft")  # one period is enough
    assert last.mean == pytest.approx(mean, rel=1e-6)


def test_amplitude_signed_max_differs_only_for_offset_oscillation():
    ds = wave(A=lambda x: 1.0 + 0 * x)
    ds["kappa"] = ds["kappa"] + 0.5
    assert W.amplitude(ds).mean == pytest.approx(1.5, rel=1e-3)
    assert W.amplitude(ds, estimator="max_signed").mean == pytest.approx(1.5, rel=1e-3)
    ds["kappa"] = ds["kappa"] - 1.0  # now negative mean: |κ| peaks on the negative side
    assert W.amplitude(ds).mean == pytest.approx(1.5, rel=1e-3)
    assert W.amplitude(ds, estimator="max_signed").mean == pytest.approx(0.5, rel=1e-2)
    assert W.amplitude(ds, estimator="fft").mean == pytest.approx(1.0, rel=1e-6)
    power = W.curvature_power_spectrum(ds)
    assert float(power.sel(f=1.0, method="nearest").mean()) == pytest.approx(1.0, rel=1e-6)  # A² at f = 1
    with pytest.raises(ValueError):
        W.amplitude(ds, estimator="rms")


# ---------------------------------------------------------------------------------------------- phase lag


def _lag(x):
    return 0.3 + 1.2 * x  # 0.42 … 1.38 rad over the body window


@pytest.mark.parametrize("grid", GRIDS)
@pytest.mark.parametrize("window", ["run", "last"])
def test_phase_lag_recovers_varying_lag(grid, window):
    ds = wave(phi=_lag, **grid)
    if window == "last":
        ds = ds.sel(t=slice(3.999, None))
    est = W.phase_lag(ds)
    assert est.method == ("linear" if window == "run" else "circular")
    s = ds.s.values.astype(float)
    body = (s >= 0.1) & (s <= 0.9)
    assert np.max(np.abs(est.profile.values[body] - _lag(s[body]))) < 2e-4
    mean, std = W.body_stats(_lag(s), s)
    assert est.mean == pytest.approx(mean, abs=2e-4) and est.std == pytest.approx(std, abs=2e-4)
    assert np.all(np.abs(est.cc.values[body]) <= 1 + 1e-9)
    assert np.allclose(est.peak_cc.values[body], 1.0, atol=1e-3)  # κ is a scaled, shifted copy of κ0


def test_phase_lag_sign_wrap_and_cc_curve():
    lead = W.phase_lag(wave(phi=lambda x: -0.5 + 0 * x))  # κ ahead of κ0: negative lag
    assert lead.mean == pytest.approx(-0.5, abs=2e-4)
    for phi in (3.0, -3.0, math.pi):  # peaks at the edge of the lag range still interpolate
        est = W.phase_lag(wave(phi=lambda x, p=phi: p + 0 * x))
        expect = phi if phi != -math.pi else math.pi
        assert -math.pi < est.mean <= math.pi
        assert abs(_wrap(est.mean - expect)) < 2e-4
    # φ(s) crossing ±π along the body: the mean is taken on the unwrapped profile
    ds = wave(phi=lambda x: math.pi + 0.4 * (x - 0.5))
    across = W.phase_lag(ds)
    s = ds.s.values
    assert np.ptp(across.profile.values[(s > 0.1) & (s < 0.9)]) > 6  # the wrapped profile jumps by 2π
    assert abs(_wrap(across.mean - math.pi)) < 2e-4
    assert across.std == pytest.approx(W.body_stats(0.4 * (s - 0.5), s)[1], abs=2e-4)
    curve = W.cross_correlation(wave(phi=lambda x: 0.9 + 0 * x), s=0.5)
    assert curve.dims == ("lag",)
    assert float(curve.lag[int(np.argmax(curve.values))]) == pytest.approx(0.9 / (2 * math.pi), abs=0.011)


def _slip_wave(c: float, phi_front: float = 2.4, s_slip: float = 0.7, width: float = 0.05):
    """κ with lag ``phi_front`` ahead of s_slip and 0 behind, its complex amplitude moving along a bowed
    chord: c < cos(phi_front/2) passes the origin on the near side (φ turns down by phi_front), c above it
    on the far side (φ turns up by 2π − phi_front).  |κ| nearly vanishes at the slip, as at a ≳ 10^3."""
    z1, z2 = np.exp(1j * phi_front), 1.0 + 0j

    def Z(x):
        h = 0.5 * (1 + np.tanh((x - s_slip) / width))
        return z1 + (z2 - z1) * h - c * 4 * h * (1 - h) * np.exp(0.5j * phi_front)

    return wave(A=lambda x: np.abs(Z(x)), phi=lambda x: np.angle(Z(x)))


def test_phase_lag_statistics_do_not_depend_on_the_direction_of_a_phase_slip():
    near, far = math.cos(1.2) - 0.06, math.cos(1.2) + 0.06  # the two sides of the origin
    est = {c: W.phase_lag(_slip_wave(c)) for c in (near, far)}
    s = _slip_wave(near).s.values
    sel = (s >= 0.1) & (s <= 0.9)
    unwrapped = {c: np.unwrap(e.profile.values[sel]) for c, e in est.items()}
    # the scenario is the one the figures showed: unwrapping along s moves the posterior body by 2π
    assert np.ptp(unwrapped[far]) > 3.5 > np.ptp(unwrapped[near])
    assert abs(W.body_stats(unwrapped[far], s[sel])[0] - W.body_stats(unwrapped[near], s[sel])[0]) > 1.0
    assert abs(_wrap(est[near].mean - est[far].mean)) < 0.05
    assert est[near].std == pytest.approx(est[far].std, abs=0.15)  # the two slip nodes differ
    # both equal Eq. 4.4 of the step profile 2.4 (s < 0.7), 0 (s > 0.7) up to the few slip nodes
    step = np.where(s < 0.7, 2.4, 0.0)
    ref_mean, ref_std = W.body_stats(step, s)
    for e in est.values():
        assert abs(_wrap(e.mean - ref_mean)) < 0.1 and e.std == pytest.approx(ref_std, abs=0.1)


def test_phase_lag_spanning_more_than_half_a_period_is_unwrapped():
    # φ rises by 5 rad along the window (passes T/2 at φ = π): the least-spread branch is the unwrapped one
    ds = wave(phi=lambda x: 0.5 + 5.0 * (x - 0.1) / 0.8)
    est = W.phase_lag(ds)
    s = ds.s.values
    assert est.std == pytest.approx(W.body_stats(0.5 + 5.0 * (s - 0.1) / 0.8, s)[1], abs=2e-3)
    assert abs(_wrap(est.mean - 3.0)) < 2e-3


def test_phase_lag_rebuilds_kappa0_from_attrs():
    params = make_parameters(A0=3.0, lam0=1.0, T=5.0)
    t = np.arange(3.0, 5.0001, 0.02)
    s = np.linspace(0, 1, 65)
    from undulate.model.actuation import preferred_curvature

    k0 = preferred_curvature(params, s, t)
    ds = xr.Dataset({"kappa": (("t", "s"), 0.7 * np.roll(k0, 3, axis=0))}, coords={"t": t, "s": s})
    ds.attrs.update({k: (int(v) if isinstance(v, bool) else v) for k, v in params.to_dict().items()})
    est = W.phase_lag(ds)  # κ(t) = κ0(t − 3 Δt) away from the wrapped rows
    assert est.mean == pytest.approx(2 * math.pi * 3 * 0.02, abs=2e-4)
    bare = W.phase_lag(ds.drop_attrs())
    assert math.isnan(bare.mean) and "kappa0" in bare.reason


# ---------------------------------------------------------------------------------------------- wavelength


LAMBDAS = {
    "constant 1": (lambda x: 1.0 + 0 * x, 1e-5),
    "constant 0.5": (lambda x: 0.5 + 0 * x, 1e-4),
    "constant 0.3": (lambda x: 0.3 + 0 * x, 1e-3),
    "constant 2": (lambda x: 2.0 + 0 * x, 1e-4),
    "linear 0.8 + 0.4 s": (lambda x: 0.8 + 0.4 * x, 3e-3),
    "diverging 1/(1 − s)": (lambda x: 1.0 / (1.0 - x + 1e-12), 1e-4),
}


@pytest.mark.parametrize("grid", GRIDS)
@pytest.mark.parametrize("name", list(LAMBDAS))
def test_wavelength_profile_and_anterior_mean(grid, name):
    lam, tol = LAMBDAS[name]
    ds = wave(lam=lam, **grid)
    est = W.wavelength(ds)
    assert est.reason is None and est.n_isolines >= 2
    s = ds.s.values.astype(float)
    ant = (s >= 0.1) & (s <= 0.5)
    assert np.max(np.abs(est.profile.values[ant] / lam(s[ant]) - 1)) < tol
    mean, std = W.body_stats(lam(s), s, window=(0.1, 0.5))
    assert est.mean == pytest.approx(mean, rel=tol)
    assert est.std == pytest.approx(std, abs=tol * mean)
    # the aligned isolines collapse onto the spline; the text's cutoff 0.7 is an option (E15)
    z = est.zeros.where(est.zeros.isoline >= 0, drop=True)
    assert np.sqrt(np.mean((z.t_aligned.values - est.spline(z.s.values)) ** 2)) < 2e-3
    text = W.wavelength(ds, s_cut=W.S_CUT_TEXT)
    assert text.mean == pytest.approx(W.body_stats(lam(s), s, window=(0.1, 0.7))[0], rel=tol)


def test_isolated_zero_crossings_are_noise():
    ds = wave(ns=65)
    clean = W.wavelength(ds)
    kappa = ds["kappa"].values.copy()
    t = ds.t.values
    # flip the sign of single samples at crests of the last period (|κ| = A): each flip makes a
    # falling and a rising zero a quarter period away from every isoline
    for t_crest, j in ((4.25 + 20 / 64, 20), (4.25 + 40 / 64 - 0.5, 40), (4.25 + 30 / 64, 30)):
        kappa[np.argmin(np.abs(t - t_crest)), j] *= -1
    noisy = W.wavelength(ds.assign(kappa=(("t", "s"), kappa)))
    assert int((noisy.zeros.isoline < 0).sum()) == int((clean.zeros.isoline < 0).sum()) + 6
    assert noisy.n_isolines == clean.n_isolines
    assert noisy.mean == pytest.approx(clean.mean, rel=1e-9)


def test_isoline_components_are_numbered_as_csgraph_numbers_them():
    """The isoline ranking breaks ties of size by component number, so the component search must
    number components as scipy's connected_components does (by their smallest node)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    # known answer: {0, 3, 5}, {1}, {2, 4} (edges in a scrambled order, one repeated)
    u, v = np.array([5, 4, 3, 5]), np.array([3, 2, 0, 3])
    assert _components(6, u, v).tolist() == [0, 1, 2, 0, 2, 0]
    assert _components(3, np.zeros(0, int), np.zeros(0, int)).tolist() == [0, 1, 2]
    rng = np.random.default_rng(7)
    for trial in range(300):
        n = int(rng.integers(1, 200))
        if trial % 2:  # long chains in random order: many hooking rounds
            perm = rng.permutation(n)
            cut = rng.random(max(n - 1, 0)) < 0.05
            u, v = perm[:-1][~cut], perm[1:][~cut]
        else:
            m = int(rng.integers(0, 2 * n))
            u, v = rng.integers(0, n, m), rng.integers(0, n, m)
        graph = coo_matrix((np.ones(len(u)), (u, v)), shape=(n, n))
        expected = connected_components(graph, directed=False)[1]
        got = _components(n, u, v)
        assert got.dtype == expected.dtype and np.array_equal(got, expected)


def test_spacing_shortcut_only_claims_what_the_tree_finds():
    """_spacing_below may skip the tree query only when every nearest neighbour is closer than the spacing."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(3)
    claimed = 0
    for _ in range(200):
        n = int(rng.integers(2, 120))
        spread = 10 ** rng.uniform(-2, 0)
        pts = np.column_stack(
            [rng.random(n) * spread, rng.random(n) * spread, W.DIRECTION_SEPARATION * rng.choice([-1.0, 1.0], n)]
        )
        spacing = 10 ** rng.uniform(-2.5, -0.5)
        if _spacing_below(pts, spacing):
            claimed += 1
            assert np.max(cKDTree(pts).query(pts, k=2)[0][:, 1]) < spacing
    assert claimed > 20  # the shortcut does apply
    lone = np.array([[0.0, 0.0, 10.0], [0.01, 0.0, 10.0], [0.02, 0.0, -10.0]])  # one falling zero alone
    assert not _spacing_below(lone, 0.05)


def test_wavelength_ignores_a_reversal_behind_the_cutoff_and_is_nan_for_one_in_front_of_it():
    # dt/ds ∝ 1 − s/0.7: the phase velocity diverges at s = 0.7 and changes sign behind it (§4.2)
    lam = lambda x: 1.0 / (1.0 - x / 0.7)  # noqa: E731
    ds = wave(lam=lam)
    est = W.wavelength(ds)  # s_cut = 0.5: the reversal lies behind the averaged window
    assert est.reason is None and math.isfinite(est.mean)
    s = ds.s.values.astype(float)
    assert est.mean == pytest.approx(W.body_stats(lam(s), s, window=(0.1, 0.5))[0], rel=0.02)
    grid = np.linspace(0.1, 0.9, 801)
    s_change = grid[np.argmax(est.spline.derivative()(grid) < 0)]  # the spline still shows where
    assert s_change == pytest.approx(0.7, abs=0.02)
    # a cutoff behind the reversal averages across it: no wavelength
    across = W.wavelength(ds, s_cut=0.8)
    assert math.isnan(across.mean) and math.isnan(across.std) and "reverses sign" in across.reason


def test_wavelength_nan_with_fewer_than_two_isolines_and_without_undulation():
    slow = wave(f=0.2)  # zeros drift by 0.2 L0 in the last period: short, unconnected pieces
    est = W.wavelength(slow)
    assert math.isnan(est.mean) and "isolines" in est.reason
    still = wave(A=lambda x: 0 * x)
    assert "no undulation" in W.wavelength(still).reason


# ---------------------------------------------------------------------------------------------- ψ, u_T


def _rod_dataset(r_shape, t, s, e_S, U=0.1, u=None):
    """Rod of shape r_shape(t) (nt, ns, 2 components in (e_S, e_W)) with centroid moving at U along e_S."""
    e_W = np.array([-e_S[1], e_S[0]])
    x, y = r_shape[..., 0], r_shape[..., 1]
    x = x - np.trapezoid(x, s, axis=1)[:, None] + U * t[:, None]
    y = y - np.trapezoid(y, s, axis=1)[:, None]
    data = {"r2": (("t", "s"), x * e_S[0] + y * e_W[0]), "r3": (("t", "s"), x * e_S[1] + y * e_W[1])}
    if u is not None:
        ux, uy = u
        data["u2"] = (("t", "s"), ux * e_S[0] + uy * e_W[0])
        data["u3"] = (("t", "s"), ux * e_S[1] + uy * e_W[1])
    return xr.Dataset(data, coords={"t": t, "s": s})


E_S = np.array([math.cos(0.4), math.sin(0.4)])


@pytest.mark.parametrize("beta", [0.0, 0.3, 1.2, 2.5])
def test_straight_rod_at_known_angle(beta):
    t = np.arange(4.0, 5.0001, 0.02)
    s = np.linspace(0, 1, 33)
    # head at s = 0; the tail → head tangent −∂s r makes the angle β with e_S
    shape = -s[None, :, None] * np.array([math.cos(beta), math.sin(beta)]) + 0 * t[:, None, None]
    est = W.angle_of_attack(_rod_dataset(shape, t, s, E_S))
    assert est.reason is None and np.allclose(est.e_S, E_S)
    assert est.mean == pytest.approx(beta, abs=1e-6) and est.max == pytest.approx(beta, abs=1e-6)


@pytest.mark.parametrize("c", [0.3, 1.0, 1.4])
def test_geometric_model_mean_angle_of_attack(c):
    # App. A.3: tangent angle α = −c cos(2π s − 2π t) (Eq. A.84) at λ = 1 gives ψ̄ = (2/π) c, ψ_max = c
    t = np.arange(4.0, 5.0001, 0.01)
    fine = np.linspace(0, 1, 4097)
    alpha = -c * np.cos(2 * np.pi * fine - 2 * np.pi * t[:, None])
    shape = -np.stack(
        [
            cumulative_trapezoid(np.cos(alpha), fine, initial=0, axis=1),
            cumulative_trapezoid(np.sin(alpha), fine, initial=0, axis=1),
        ],
        axis=-1,
    )
    idx = np.linspace(0, 4096, 129).astype(int)
    ds = _rod_dataset(shape[:, idx], t, fine[idx], E_S)
    est = W.angle_of_attack(ds)
    assert est.mean == pytest.approx(2 * c / math.pi, rel=1e-3)
    assert est.max == pytest.approx(c, rel=1e-3)
    assert np.all((est.psi.values >= 0) & (est.psi.values <= math.pi))
    f32 = W.angle_of_attack(ds.astype(np.float32))
    assert f32.mean == pytest.approx(2 * c / math.pi, rel=2e-3)


def test_transverse_velocity_time_mean_of_body_max_and_global_max():
    t = np.arange(4.0, 5.0001, 0.01)
    s = np.linspace(0, 1, 129)
    shape = np.stack([-s + 0 * t[:, None], 0 * s + 0 * t[:, None]], axis=-1)
    envelope = 1.0 + 0.5 * np.cos(2 * np.pi * t)[:, None]
    uW = envelope * np.sin(2 * np.pi * (s - t[:, None]))
    ds = _rod_dataset(shape, t, s, E_S, u=(0.1 + 0 * uW, uW))
    est = W.transverse_velocity_max(ds)
    assert np.allclose(est.e_W, [-E_S[1], E_S[0]])
    assert est.max == pytest.approx(1.0, abs=1e-3)  # time mean of (1 + 0.5 cos 2πt)
    assert W.transverse_velocity_max(ds, statistic="global").max == pytest.approx(1.5, abs=1e-3)


def test_angle_of_attack_needs_a_moving_centroid():
    t = np.arange(4.0, 5.0001, 0.02)
    s = np.linspace(0, 1, 17)
    ds = _rod_dataset(np.stack([-s + 0 * t[:, None], 0 * s + 0 * t[:, None]], -1), t, s, E_S, U=0.0)
    assert "swimming direction" in W.angle_of_attack(ds).reason


# ---------------------------------------------------------------------------------------------- point summary


def test_point_kinematics_keys_units_notes_and_failure():
    ds = wave(phi=_lag).sel(t=slice(3.999, None))  # last period, no centreline stored
    out = W.point_kinematics(ds)
    assert set(out) == set(W.KINEMATICS_META) | {"notes"}
    assert all(isinstance(out[k], float) for k in W.KINEMATICS_META)
    nan_keys = {k for k in W.KINEMATICS_META if math.isnan(out[k])}
    assert nan_keys == set(out["notes"]) == {"f", "psi_mean", "psi_max", "uT_max"}
    assert "window shorter than 2 periods" in out["notes"]["f"]
    assert out["c_mean"] == pytest.approx(out["A_mean"] * out["lam_mean"] / (2 * math.pi))
    kd = W.kinematics_dataset(ds, s_cut=0.7)
    assert set(kd.data_vars) == set(W.KINEMATICS_META)
    assert all(kd[v].dims == () and {"units", "long_name"} <= set(kd[v].attrs) for v in kd.data_vars)
    assert json.loads(kd.attrs["notes"]) == out["notes"]
    failed = ds.assign_attrs(status="diverged", message="NaN state")
    bad = W.point_kinematics(failed)
    assert all(math.isnan(bad[k]) for k in W.KINEMATICS_META)
    assert set(bad["notes"]) == set(W.KINEMATICS_META) and "diverged" in bad["notes"]["f"]
    with pytest.raises(ValueError, match="s_cutoff"):
        W.point_kinematics(ds, s_cutoff=0.7)


def test_real_short_simulation():
    from undulate.model.solver import simulate

    params = make_parameters(a=1.0, b=0.01, N=65, dt=0.01, k=2, iterate=False)
    ds = simulate(params).to_dataset()
    out = W.point_kinematics(ds)
    assert out["notes"] == {}
    assert out["f"] == pytest.approx(1.0, abs=1e-3)
    assert 0.3 < out["A_mean"] / params.A0 < 1.05
    assert out["lam_mean"] == pytest.approx(1.0, abs=0.2)
    assert math.radians(20) < out["psi_mean"] < math.radians(70)
    assert 0 < out["phase_lag_mean"] < 1.0  # the body lags its preferred curvature (E12)
    assert out["uT_max"] > 0
    # the cached windows give the same numbers: last period only, κ0 rebuilt, float32, 0.02 sampling
    last = ds[["kappa", "r2", "r3", "u2", "u3"]].sel(t=slice(3.999, None)).isel(t=slice(None, None, 2))
    last = last.astype(np.float32).assign_attrs(ds.attrs)
    lp = W.point_kinematics(last)
    assert set(lp["notes"]) == {"f"}
    for key, tol in (
        ("A_mean", 1e-2),
        ("phase_lag_mean", 5e-3),
        ("lam_mean", 1e-2),
        ("psi_mean", 1e-3),
        ("uT_max", 2e-2),
    ):
        assert lp[key] == pytest.approx(out[key], rel=tol, abs=1e-4), key


@pytest.mark.parametrize("n_w, n_ref, dtype", [(51, 13, np.float64), (101, 26, np.float32), (64, 64, np.float64)])
def test_the_time_correlation_gives_the_bits_of_scipys_fft_convolution(n_w, n_ref, dtype):
    """The phase lag's correlation along t reproduces scipy.signal.fftconvolve exactly, so leaving that
    module unimported changed no kinematics."""
    from scipy.signal import fftconvolve

    from undulate.analysis.waves.phase import _correlate_in_time

    rng = np.random.default_rng(n_w)
    kappa = rng.standard_normal((n_w, 33)).astype(dtype)
    ref = rng.standard_normal((n_ref, 33)).astype(dtype)
    expected = fftconvolve(kappa, ref[::-1], mode="valid", axes=0)
    got = _correlate_in_time(kappa, ref)
    assert got.shape == expected.shape and got.dtype == expected.dtype
    assert np.array_equal(got, expected)
