"""Uncertainty of the Chapter 6 conclusions: fits, coverage, propagation, regime probability, the product."""

import math

import numpy as np
import pytest
import xarray as xr
from scipy.stats import t as student_t

from undulate.analysis import uncertainty as unc
from undulate.analysis.experiments import load_fang_yen
from undulate.analysis.fang_yen import fit_fang_yen, sigmoid

X = load_fang_yen(None)["log10_mu"].values  # the eight viscosities of the Fang-Yen data
FREQUENCY = (-1.633, -0.229, 1.812, 1.723)  # thesis Eq. 6.1 fit of f (§6.2)
AMPLITUDE = (3.949, 0.125, 2.134, 2.940)


def _coverage(truth, sigma, replicates, samples, seed, redraw=True):
    """Fraction of seeded replicates whose 95 % bootstrap interval covers each true parameter."""
    rng = np.random.default_rng(seed)
    truth = np.asarray(truth, float)
    Y = sigmoid(X, *truth)[None] + sigma * rng.standard_normal((replicates, X.size))
    P, _, ok = unc.fit_sigmoid_batch(X, Y, truth)
    assert ok.all()
    boot = unc.bootstrap_fit(X, Y, P, samples, rng, redraw_sigma=redraw)
    lo, hi = unc.percentile_interval(boot["samples"], 0.95, axis=1)
    return np.mean((lo <= truth) & (truth <= hi), axis=0)


def _binomial_band(p, n, k=3.0):
    half = k * math.sqrt(p * (1 - p) / n)
    return p - half, p + half


def test_batched_fit_matches_curve_fit_on_the_data():
    data = load_fang_yen(None)
    for q, fit in fit_fang_yen().items():
        start = np.array(fit.params) * 1.1 + 0.02  # not the answer
        P, rss, ok = unc.fit_sigmoid_batch(X, data[q].values, start)
        assert ok[0]
        np.testing.assert_allclose(P[0], fit.params, rtol=1e-4, atol=1e-5)
        cov = unc.covariance_batch(X, P, rss)[0]
        np.testing.assert_allclose(np.sqrt(np.diag(cov)), fit.stderr, rtol=1e-3)


def test_noise_free_data_give_the_true_parameters_and_a_degenerate_bootstrap():
    truth = np.array(FREQUENCY)
    P, rss, ok = unc.fit_sigmoid_batch(X, sigmoid(X, *truth), truth + [0.2, 0.1, -0.3, 0.05])
    np.testing.assert_allclose(P[0], truth, atol=1e-6)
    assert rss[0] < 1e-12
    boot = unc.bootstrap_fit(X, sigmoid(X, *truth), truth, 50, np.random.default_rng(0))
    np.testing.assert_allclose(boot["samples"], np.broadcast_to(truth, (50, 4)), atol=1e-6)


def test_bootstrap_intervals_cover_at_the_nominal_rate():
    """400 seeded replicates of the f sigmoid with noise: coverage within 3 binomial s.d. of 95 %."""
    n = 400
    coverage = _coverage(FREQUENCY, 0.045, n, 200, seed=11)
    lo, hi = _binomial_band(0.95, n)
    assert np.all((coverage >= lo) & (coverage <= hi)), coverage
    # the plain parametric bootstrap (σ fixed at s, 4 residual dof) undercovers: the test can tell them apart
    plain = _coverage(FREQUENCY, 0.045, n, 200, seed=11, redraw=False)
    assert np.all(plain < lo), plain


@pytest.mark.slow
def test_bootstrap_coverage_of_the_amplitude_fit_slow():
    n = 1000
    coverage = _coverage(AMPLITUDE, 0.22, n, 400, seed=5)
    lo, hi = _binomial_band(0.95, n)
    assert np.all((coverage >= lo) & (coverage <= hi)), coverage


def test_wald_interval_is_the_t_interval_and_welch_adds_dofs():
    lo, hi = unc.wald_interval(1.0, 0.1, 4, 0.95)
    assert hi - 1.0 == pytest.approx(student_t.ppf(0.975, 4) * 0.1)
    assert 1.0 - lo == pytest.approx(hi - 1.0)
    assert unc.welch_dof([1.0, 1.0, 1.0], [4, 4, 4]) == pytest.approx(12.0)
    assert unc.welch_dof([1.0, 0.0], [4, 4]) == pytest.approx(4.0)


def test_sigmoid_gradient_matches_finite_differences():
    p = np.array(AMPLITUDE)
    g = unc.sigmoid_gradient(-3.0, p)
    for i in range(4):
        step = np.zeros(4)
        step[i] = 1e-6
        fd = (sigmoid(-3.0, *(p + step)) - sigmoid(-3.0, *(p - step))) / 2e-6
        assert g[i] == pytest.approx(fd, rel=1e-5, abs=1e-9)


def _linear_map(alpha=1.3, beta=1.3, gamma=-4.05):
    E, xi = np.logspace(4, 6, 11), np.logspace(-3, -1, 11)
    values = alpha * np.log10(E)[:, None] + beta * np.log10(xi)[None, :] + gamma
    return xr.DataArray(values, dims=("E", "xi"), coords={"E": E, "xi": xi}), (alpha, beta, gamma)


def test_first_order_propagation_recovers_a_linear_maps_interval():
    log_ip, (alpha, beta, gamma) = _linear_map()
    rng = np.random.default_rng(3)
    targets = rng.normal(-0.15, 0.05, 1000)
    out = unc.propagate_map(log_ip, targets, xi_slice=1e-2, E_slice=1e5)
    # log E = (t − β log ξ − γ)/α at ξ = 1e-2; log ξ = (t − 5α − γ)/β at E = 1e5;
    # log η = (t − γ)/β (α = β)
    np.testing.assert_allclose(out["log10_E_at_xi"], (targets + 2 * beta - gamma) / alpha, atol=1e-9)
    np.testing.assert_allclose(out["log10_xi_at_E"], (targets - 5 * alpha - gamma) / beta, atol=1e-9)
    np.testing.assert_allclose(out["log10_eta"], (targets - gamma) / beta, atol=1e-9)
    np.testing.assert_allclose(out["slope"], -1.0, atol=1e-9)
    lo, hi = unc.percentile_interval(out["log10_E_at_xi"], 0.95)
    t_lo, t_hi = unc.percentile_interval(targets, 0.95)
    assert lo == pytest.approx((t_lo + 2 * beta - gamma) / alpha, abs=1e-9)
    assert hi == pytest.approx((t_hi + 2 * beta - gamma) / alpha, abs=1e-9)
    # off-grid ξ: linear in log ξ between rows, so exact too
    assert unc.log10_E_at_xi(log_ip, 5e-3, -0.15) == pytest.approx((-0.15 - beta * math.log10(5e-3) - gamma) / alpha)


def test_targets_beyond_the_map_are_censored_not_dropped():
    log_ip, _ = _linear_map()
    top = float(log_ip.max())
    out = unc.propagate_map(log_ip, [top + 1.0, float(log_ip.min()) - 1.0], xi_slice=1e-2, E_slice=1e5)
    assert out["log10_E_at_xi"][0] == math.inf and out["log10_E_at_xi"][1] == -math.inf
    assert out["log10_eta"][0] == math.inf and out["log10_eta"][1] == -math.inf
    lo, hi = unc.percentile_interval(np.r_[np.zeros(90), np.full(10, np.inf)], 0.9)
    assert lo == 0.0 and hi == math.inf
    assert math.isnan(unc.beyond([np.nan, np.nan], 0.5))


def _regime_map():
    """U/Umax = 1 for log10 a < 0 falling to 0 at log10 a = 2, independent of b: the I|II line at log10 a ≈ 0.1."""
    a, b = np.logspace(-2, 3, 26), np.logspace(-3, 0, 16)
    la = np.log10(a)[:, None] + 0 * np.log10(b)[None, :]
    U = np.clip(1 - la / 2, 0, 1)
    ds = xr.Dataset({"U_rel": (("a", "b"), U, {"units": "1", "long_name": "U/Umax"})}, coords={"a": a, "b": b})
    from undulate.analysis.regimes import contour_lines

    lines = contour_lines(ds["U_rel"], 0.95, "U_upper")
    ds = ds.assign(lines)
    ds.attrs["contour_lines"] = "U_upper"
    return ds


def test_regime_probability_is_one_or_zero_far_inside_a_regime():
    ds = _regime_map()
    rng = np.random.default_rng(0)
    b = 10 ** rng.uniform(-2.5, -0.5, 500)
    p_in, U_in = unc.regime_probability(ds, 10 ** rng.uniform(-1.8, -1.0, 500), b, 0.95)
    p_out, _ = unc.regime_probability(ds, 10 ** rng.uniform(1.0, 2.5, 500), b, 0.95)
    assert p_in == 1.0 and p_out == 0.0
    a = np.array([10**-1.0, 10**1.0])
    _, U = unc.regime_probability(ds, a, [0.01, 0.01], 0.95)
    d = unc.signed_distance(ds, a, [0.01, 0.01], U, 0.95)
    assert d[0] == pytest.approx(1.1, abs=0.02) and d[1] == pytest.approx(-0.9, abs=0.02)  # line at log10 a = 0.1
    p_half, _ = unc.regime_probability(ds, 10 ** rng.normal(0.1, 0.3, 4000), np.full(4000, 0.01), 0.95)
    assert p_half == pytest.approx(0.5, abs=0.04)


def test_characteristic_point_of_the_thesis_body():
    a_c, b_c = unc.characteristic_ab(1.21e5, 1e-2, 1.7125, 1e-3, 1130e-6, 32e-6)
    assert float(a_c) == pytest.approx(0.0575, rel=3e-3) and float(b_c) == pytest.approx(0.017125)
    # ε = 2R/L0 (E1's other reading) raises c∥ and with it a_c
    from undulate.model.parameters import PhysicalParameters

    a_alt, _ = unc.characteristic_ab(
        1.21e5, 1e-2, 1.7125, 1e-3, 1130e-6, 32e-6, PhysicalParameters(L0=1130e-6, R=64e-6).drag_parallel
    )
    assert float(a_alt) > float(a_c)


# ---------------------------------------------------------------------------- the product on synthetic inputs


def _gait_free_share(E, xi, mu):
    """The closed form of the synthetic S8 (tests/figures/test_chapter6.py: D_I/D = 1/(1 + µ/µ_ip)), gait-free."""
    log_ip = -0.14268624 + np.log10(E) + np.log10(xi) - 3.35
    return 1.0 / (1.0 + 10 ** (np.log10(mu) - log_ip))


def resim_sweep(points: xr.Dataset, share=_gait_free_share, failed=()) -> xr.Dataset:
    """The dependent sweep S8_resim as the pipeline lays it out (dim ``point``, coordinates ``label`` and the
    resolved parameters), simulated by ``share(E, xi, mu)`` instead of the solver; labels in ``failed`` diverged."""
    E, xi, mu = (points[k].values.astype(float) for k in ("E", "xi", "mu"))
    d_share = np.asarray(share(E, xi, mu), float)
    bad = np.isin(points["label"].values.astype(str), list(failed))
    status = np.where(bad, 2, 0).astype(np.int8)  # 2 = diverged (model.results.Status)
    coords = {"point": np.arange(points.sizes["point"]), "label": ("point", points["label"].values.astype(str))}
    for name in ("E", "xi", "mu", "f"):
        coords[f"phys_{name}"] = ("point", points[name].values.astype(float))
    for name in ("lam0", "A0"):
        coords[name] = ("point", points[name].values.astype(float))
    return xr.Dataset(
        {
            "D_I": ("point", np.where(bad, np.nan, -d_share)),
            "D_F": ("point", np.where(bad, np.nan, d_share - 1.0)),
            "status": ("point", status),
            "cpu_time_s": ("point", np.full(points.sizes["point"], 0.05)),
            "wall_time_s": ("point", np.full(points.sizes["point"], 0.06)),
        },
        coords=coords,
        attrs={"sweep": "S8_resim", "n_simulated": 0, "n_reused": int(points.sizes["point"])},
    )


def with_resimulation(inputs, options, **kw):
    """``inputs`` and the S8_resim sweep of the points :func:`resimulation_points` chooses for ``options``."""
    points = unc.resimulation_points({k: inputs[k] for k in ("fits", "inference", "S8")}, options)
    return {**inputs, "S8_resim": resim_sweep(points, **kw)}, points


@pytest.fixture(scope="module")
def synthetic_products():
    from figures import test_chapter6 as t6
    from undulate.analysis.experiments import DATA_DIR
    from undulate.analysis.products import chapter6 as ch6

    fits = ch6.fits({"data": DATA_DIR / "fang_yen_2010.csv"}, {})
    s9, kin = t6._s9()
    s8 = t6._s8()
    return {
        "fits": fits,
        "S8": s8,
        "water": ch6.water({"S6": t6._water_map(), "S6_diag": t6._water_line()}, {}),
        "inference": ch6.inference({"S8": s8, "fits": fits}, {}),
        "gait": ch6.gait_transition({"S9": s9, "S9_kin": kin, "fits": fits}, {}),
        "drag_fit": ch6.drag_fit(
            {"S10": t6._s10(), "sznitman": DATA_DIR / "sznitman_2010.csv", "gagnon": DATA_DIR / "gagnon.csv"}, {}
        ),
    }


PRODUCT_OPTIONS = {"samples": 300, "resimulate": 6}


@pytest.fixture(scope="module")
def resim_points(synthetic_products):
    return unc.resimulation_points(synthetic_products, PRODUCT_OPTIONS)


@pytest.fixture(scope="module")
def product(synthetic_products, resim_points):
    return unc.uncertainty({**synthetic_products, "S8_resim": resim_sweep(resim_points)}, PRODUCT_OPTIONS)


def test_product_nominal_values_are_the_chapter6_ones(product, synthetic_products):
    inf, fits = synthetic_products["inference"], synthetic_products["fits"]
    assert float(product["nominal_log10_E_at_xi"]) == pytest.approx(float(inf["log10_E_at_xi"]), abs=1e-9)
    assert float(product["nominal_log10_xi_at_E"]) == pytest.approx(float(inf["log10_xi_at_E"]), abs=1e-9)
    assert float(product["nominal_log10_eta"]) == pytest.approx(float(inf["log10_eta"]), abs=1e-9)
    assert float(product["log10_mu_ip_mean"]) == pytest.approx(float(fits["log10_mu_ip_mean"]), abs=1e-12)
    assert float(product["f_c"]) == pytest.approx(float(fits["frequency_water"]), abs=1e-12)
    np.testing.assert_allclose(product["stderr"].values, fits["stderr"].values, rtol=1e-9)
    thesis = list(product["regime_case"].values).index("thesis_body")
    # the same body; f_c of the fit (1.71254 Hz) against the line's rounded 1.7125 Hz
    assert float(product["a_c"][thesis]) == pytest.approx(float(synthetic_products["water"]["a_c"]), rel=1e-4)


def test_gait_free_model_gives_second_order_equal_to_first(product):
    """The synthetic map ignores the gait, so resimulating changes nothing beyond the interpolation rule."""
    assert abs(float(product["resim_check_difference"])) < 1e-6  # the resimulated point is S8's own
    for key in ("log10_E_at_xi", "log10_xi_at_E", "log10_eta"):
        resim, first = product[f"resim_{key}"].values, product[f"paired_first_{key}"].values
        ok = np.isfinite(resim) & np.isfinite(first)
        assert ok.sum() >= 5
        np.testing.assert_allclose(resim[ok], first[ok], atol=0.03)
        assert abs(float(product[f"second_order_shift_{key}"])) < 0.01
    # the first-order E at ξ grows one-for-one with log10 µ̄_ip on this map (log µ_ip = … + log E)
    d = product["first_log10_E_at_xi"].values - product["log10_mu_ip_samples"].values
    d = d[np.isfinite(d)]
    np.testing.assert_allclose(d, d[0], atol=1e-9)


def test_product_carries_first_order_on_the_resimulated_samples_and_the_open_counts(product):
    """Referee (ext6): the figure compared η resimulated on 50 samples with E first order on all 2000, as if
    resimulation closed η's open end.  The product carries the like-for-like pair: first order on the
    resimulated samples alone, and per method the count of samples beyond the grid's high end (+inf)."""
    from undulate.analysis.uncertainty.intervals import percentile_interval

    m = product.sizes["resample"] - 1
    level = float(product.attrs["level"])
    for key in ("log10_E_at_xi", "log10_xi_at_E", "log10_eta", "slope"):
        paired = product[f"paired_first_{key}"].values[:-1]  # the last one is the nominal gait
        np.testing.assert_allclose(product[f"paired_first_{key}_interval"].values, percentile_interval(paired, level))
        np.testing.assert_array_equal(paired, product[f"first_{key}"].values[:m])  # the same samples
        for how, values in (
            ("first", product[f"first_{key}"].values),
            ("paired_first", paired),
            ("resim", product[f"resim_{key}"].values[:-1]),
        ):
            assert int(product[f"{how}_{key}_beyond_high"]) == int(np.isposinf(values).sum()), (how, key)


def test_product_is_labelled_and_renders_its_table(product):
    for name, var in product.variables.items():
        if name in product.dims and name not in product.coords:
            continue
        assert "long_name" in var.attrs and "units" in var.attrs, name
    csv_text, md = unc.render_table(product)
    assert csv_text.splitlines()[0] == "quantity,thesis,reproduced,low,high,low_68,high_68,method,units"
    assert len(csv_text.splitlines()) == product.sizes["row"] + 1
    assert "| log10 µ̄_ip [Pa s] |" in md and "Cost:" in md
    rows = {str(q): i for i, q in enumerate(product["row_quantity"].values)}
    i = rows["log10 µ̄_ip [Pa s]"]
    assert product["row_low"].values[i] <= product["row_reproduced"].values[i] <= product["row_high"].values[i]
    assert (
        product["row_low"].values[i]
        <= product["row_low_68"].values[i]
        <= product["row_high_68"].values[i]
        <= product["row_high"].values[i]
    )


def test_bad_options_are_named(synthetic_products):
    with pytest.raises(ValueError, match="unknown option"):
        unc.uncertainty(synthetic_products, {"sample": 10})
    with pytest.raises(ValueError, match="samples >= 10"):
        unc.uncertainty(synthetic_products, {"samples": 3})


def test_without_resimulation_the_second_order_is_absent(synthetic_products):
    ds = unc.uncertainty(synthetic_products, {"samples": 20, "resimulate": 0})
    assert ds.sizes["resample"] == 1 and np.isnan(ds["resim_log10_eta_interval"].values).all()
    assert ds.attrs["resim_runs"] == 0
    assert not any("resimulated" in str(q) for q in ds["row_quantity"].values)
    assert math.isnan(unc.percentile_interval(np.zeros(0), 0.95)[0])


# ---------------------------------------------------------------------------- the resimulated points and their sweep


def test_resimulation_points_are_each_cases_gait_on_the_S8_bodies(resim_points, product, synthetic_products):
    """Every case (the first samples, then the nominal fits) is its Eq. 6.1 gait at its µ̄_ip* on every S8 body."""
    s8, fits = synthetic_products["S8"], synthetic_products["fits"]
    E, xi = s8["E"].values, s8["xi"].values
    labels = [str(v) for v in resim_points["label"].values]
    assert labels[-1] == unc.CHECK_LABEL and resim_points.sizes["point"] == 7 * E.size * xi.size + 1
    cases = resim_points.isel(point=slice(0, -1))
    params = product["param_samples"].values  # (sample, quantity, parameter)
    quantities = list(product["quantity"].values)
    for k in range(7):
        case = cases.isel(point=slice(k * E.size * xi.size, (k + 1) * E.size * xi.size))
        target = float(product["resim_log10_mu_ip"][k])
        assert np.all(case["mu"].values == 10.0**target)
        np.testing.assert_array_equal(case["E"].values, np.repeat(E, xi.size))
        np.testing.assert_array_equal(case["xi"].values, np.tile(xi, E.size))
        theta = params[k] if k < 6 else product["estimate"].values
        for name, q in (("f", "frequency"), ("lam0", "wavelength"), ("A0", "amplitude")):
            expected = sigmoid(target, *theta[quantities.index(q)])
            np.testing.assert_allclose(case[name].values, expected, rtol=1e-13)
    # the trust check: the nominal gait at the grid viscosity nearest µ̄_ip, at the Fig 6.3 slices
    check = resim_points.isel(point=-1)
    inf = synthetic_products["inference"]
    assert float(check["E"]) == float(inf["E_slice"]) and float(check["xi"]) == float(inf["xi_slice"])
    mu = s8["mu"].values
    assert float(check["mu"]) == mu[np.argmin(np.abs(np.log10(mu) - float(fits["log10_mu_ip_mean"])))]
    f_fit = fits["estimate"].sel(quantity="frequency").values
    assert float(check["f"]) == pytest.approx(sigmoid(math.log10(float(check["mu"])), *f_fit), rel=1e-13)
    for name in ("E", "xi", "mu", "f", "lam0", "A0"):
        assert "long_name" in resim_points[name].attrs and resim_points[name].dtype == np.float64


def test_the_seed_and_the_options_choose_the_points(synthetic_products, resim_points):
    again = unc.resimulation_points(synthetic_products, PRODUCT_OPTIONS)
    xr.testing.assert_identical(again, resim_points)
    other = unc.resimulation_points(synthetic_products, {**PRODUCT_OPTIONS, "seed": 7})
    assert other.sizes["point"] == resim_points.sizes["point"]
    cases = slice(0, 6 * 121)  # the sampled cases (the nominal case and the check do not depend on the seed)
    assert not np.any(other["mu"].values[cases] == resim_points["mu"].values[cases])
    assert not np.any(other["f"].values[cases] == resim_points["f"].values[cases])
    nominal = slice(6 * 121, None)
    np.testing.assert_array_equal(other["f"].values[nominal], resim_points["f"].values[nominal])
    assert unc.resimulation_points(synthetic_products, {"samples": 20, "resimulate": 0}).sizes["point"] == 0
    with pytest.raises(ValueError, match="unknown option"):
        unc.resimulation_points(synthetic_products, {"resimulated": 3})


def test_the_product_reads_the_zero_set_of_a_known_resimulated_sweep(synthetic_products, resim_points):
    """D_I/D = 1/2 + (log10 E + log10 ξ − 3.3)/10 on the resimulated bodies, whatever the gait: every case's
    zero set is E ξ = 10^3.3 Pa s exactly (the share is linear in log E and log ξ, so is the interpolation)."""
    c = 3.3

    def share(E, xi, mu):
        return 0.5 + (np.log10(E) + np.log10(xi) - c) / 10

    failed = "case 2, E[3], xi[4]"
    ds = unc.uncertainty(
        {**synthetic_products, "S8_resim": resim_sweep(resim_points, share, failed=[failed])}, PRODUCT_OPTIONS
    )
    usable = np.isfinite(ds["resim_log10_mu_ip"].values)
    assert usable.all()
    np.testing.assert_allclose(ds["resim_log10_E_at_xi"].values, c + 2.0, atol=1e-9)  # ξ = 1e-2 s
    np.testing.assert_allclose(ds["resim_log10_xi_at_E"].values, c - 5.0, atol=1e-9)  # E = 1e5 Pa
    np.testing.assert_allclose(ds["resim_log10_eta"].values, c, atol=1e-9)
    np.testing.assert_allclose(ds["resim_slope"].values, -1.0, atol=1e-9)
    E, xi = ds["E"].values, ds["xi"].values
    expected = share(E[:, None], xi[None, :], None)
    shares = ds["resim_share"].values
    assert np.isnan(shares[2, 3, 4]) and ds.attrs["resim_failed"] == 1
    shares[2, 3, 4] = expected[3, 4]
    np.testing.assert_allclose(shares, np.broadcast_to(expected, shares.shape), rtol=1e-12)
    # the check point reads this sweep too: the difference to S8's own D_I/D is that of the two formulas
    inf, fits = synthetic_products["inference"], synthetic_products["fits"]
    mu = synthetic_products["S8"]["mu"].values
    mu_check = mu[np.argmin(np.abs(np.log10(mu) - float(fits["log10_mu_ip_mean"])))]
    E_s, xi_s = float(inf["E_slice"]), float(inf["xi_slice"])
    assert float(ds["resim_check_difference"]) == pytest.approx(
        share(E_s, xi_s, mu_check) - _gait_free_share(E_s, xi_s, mu_check), abs=1e-12
    )
    # the cost is the sweep's: 7 cases x 121 bodies at 0.05 s each, all reused by the sweep's last job
    assert ds.attrs["resim_runs"] == 7 * 121 and ds.attrs["resim_cpu_s"] == pytest.approx(7 * 121 * 0.05, abs=0.01)
    assert ds.attrs["resim_reused"] == resim_points.sizes["point"] and ds.attrs["resim_simulated"] == 0
    assert "reused" in unc.render_table(ds)[1].splitlines()[-1]


def test_a_sweep_of_other_cases_is_refused(synthetic_products, resim_points):
    other = unc.resimulation_points(synthetic_products, {**PRODUCT_OPTIONS, "seed": 7})
    with pytest.raises(ValueError, match="built from other fits or options"):
        unc.uncertainty({**synthetic_products, "S8_resim": resim_sweep(other)}, PRODUCT_OPTIONS)
    fewer = unc.resimulation_points(synthetic_products, {**PRODUCT_OPTIONS, "resimulate": 3})
    with pytest.raises(ValueError, match="has no point"):
        unc.uncertainty({**synthetic_products, "S8_resim": resim_sweep(fewer)}, PRODUCT_OPTIONS)
    with pytest.raises(ValueError, match="needs the resimulated sweep"):
        unc.uncertainty(synthetic_products, PRODUCT_OPTIONS)
