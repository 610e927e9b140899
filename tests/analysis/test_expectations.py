"""Headline expectations (undulate.analysis.expectations): the derivations from the thesis's numbers,
the Chapter 3 orders and the wiring of the declared causes, on inputs with known answers."""

import math

import numpy as np
import pytest
import xarray as xr

from figures.synthetic_data import synthetic_convergence
from undulate.analysis.expectations import chapter3 as ex3
from undulate.analysis.expectations import chapter6 as ex6
from undulate.analysis.headline import GRID_LIMITED, MISSED, NOT_COMPARABLE, REPRODUCED, THESIS_INCONSISTENT
from undulate.analysis.products import chapter3


@pytest.mark.parametrize("p", [1.0, 2.0, 2.5])
def test_richardson_order_of_a_known_power_law_on_unequal_steps(p):
    h = np.array([1 / 125, 1 / 250, 1 / 750])  # N = 125, 250, 750: the ratios are 2 and 3
    q = 0.37 + 4.0 * h**p
    assert ex3.richardson_order(h, q) == pytest.approx(p, abs=1e-8)
    # errors against a reference that is itself off by C h_ref^p give the same order (the reference cancels)
    assert ex3.richardson_order(h, np.abs(q - (0.37 + 4.0 * (1 / 1000) ** p))) == pytest.approx(p, abs=1e-8)


def test_richardson_order_is_nan_without_monotone_convergence_and_checks_its_steps():
    h = np.array([0.04, 0.02, 0.01])
    assert math.isnan(ex3.richardson_order(h, [1.0, 0.5, 0.7]))  # the differences change sign
    assert math.isnan(ex3.richardson_order(h, [1.0, 1.0, 0.5]))
    with pytest.raises(ValueError, match="h1 > h2 > h3"):
        ex3.richardson_order(h[::-1], [1.0, 0.5, 0.25])


def test_chapter3_orders_reproduce_and_floors_are_not_comparable():
    conv = chapter3.convergence({"convergence": synthetic_convergence()}, {})
    table = ex3.headline({"convergence": conv}, {})
    rows = {
        str(q): (str(v), float(r))
        for q, v, r in zip(table["quantity"].values, table["verdict"].values, table["reproduced"].values)
    }
    # the synthetic ε = C Δt^k + D/N² + floor: Richardson orders are exactly k in Δt and 2 in N
    for k in (1, 2):
        verdict, order = rows[f"temporal Richardson order, k = {k} (three coarsest Δt, N = N_max)"]
        assert verdict == REPRODUCED and order == pytest.approx(k, abs=0.02)
    verdict, order = rows["spatial Richardson order (three coarsest N, Δt = Δt_min; median over k ≥ 2)"]
    assert verdict == REPRODUCED and order == pytest.approx(2.0, abs=0.02)
    # the thesis's floors and spatial exponent are shown, not compared, with the same quantity in both columns
    for q in ("R", "U", "W"):
        verdict, level = rows[f"saturation level of ε_{q} (Picard)"]
        assert verdict == NOT_COMPARABLE
        assert level == pytest.approx(float(conv["saturation"].sel(iterate=1, quantity=q)))
    assert rows["spatial convergence exponent (power-law fit against the N = 1000 reference)"][0] == NOT_COMPARABLE


def test_the_thesis_derivations_of_beta_max_and_the_manifold_slope():
    # E43: f_min = f_c √β through (β, f_min) = (0.5, 1.20 Hz) reaches f_c = 1.71 Hz at β ≈ 1.02, not 1.44
    assert ex6.BETA_MAX_DERIVED == pytest.approx(1.015, abs=1e-3)
    low, high = ex6.BETA_MAX_DERIVED_BAND
    assert low < ex6.BETA_MAX_DERIVED < high and not low <= 1.44 <= high
    assert 1.71 * math.sqrt(0.5 / 1.44) == pytest.approx(1.01, abs=0.005)  # what 1.44 would need at β = 0.5
    # E44: the line through (5.42, −2) and (5, −1.7) has slope −0.71; the printed digits exclude −1
    assert ex6.PAIRS_SLOPE == pytest.approx(-0.714, abs=1e-3)
    low, high = ex6.PAIRS_SLOPE_BAND
    assert low < ex6.PAIRS_SLOPE < high and not low <= -1.0 <= high


def _water(**values):
    base = {
        "xi": 0.01,
        "a_c": 0.0575,
        "b_c": 0.0171,
        "U_rel_c": 0.97,
        "distance_c_upper": 0.3,
        "f_max": 16.9,
        "f_min": 1.205,
        "beta_max": 1.02,
        "MET_min": 1.98,
        "f_max_on_line_end": 0,
    }
    base.update(values)
    ds = xr.Dataset({k: ((), float(v)) for k, v in base.items()})
    ds["f_max_reason"] = ((), "")
    return ds


def test_water_rows_declare_their_erratum_and_compare_the_derived_values():
    rows = {r.quantity: r for r in ex6.rows_c_elegans_water(_water())}
    assert rows["β_max (f_min = f_c)"].verdict == THESIS_INCONSISTENT and "E43" in rows["β_max (f_min = f_c)"].note
    assert rows["MET_min = 1 + 1/β_max"].verdict == THESIS_INCONSISTENT
    assert rows["β_max against the thesis's own f_c = 1.71 Hz and f_min(0.5) = 1.20 Hz"].verdict == REPRODUCED
    assert rows["MET_min against §5.2.1's MET(f_min) ≈ 2 in regime I"].verdict == REPRODUCED
    f_max = rows["f_max [Hz]"]
    assert f_max.verdict == MISSED and "0.0154" in f_max.note
    # a model that did give 1.44 would reproduce the printed row and miss the derived one
    rows = {r.quantity: r for r in ex6.rows_c_elegans_water(_water(beta_max=1.44, MET_min=1 + 1 / 1.44))}
    assert rows["β_max (f_min = f_c)"].verdict == REPRODUCED
    assert rows["β_max against the thesis's own f_c = 1.71 Hz and f_min(0.5) = 1.20 Hz"].verdict == MISSED


def test_a_shape_optimum_on_the_grid_edge_makes_its_rows_grid_limited():
    from undulate.analysis.expectations import appendix

    ds = xr.Dataset(
        {
            k: ((), v)
            for k, v in {
                "a": 0.057,
                "b": 0.017,
                "fastest_lam0": 1.13,
                "fastest_A0": 7.8,
                "fastest_c0": 1.40,
                "min_lam0": 2.0,
                "min_A0": 2.5,
                "min_c0": 0.8,
                "fastest_on_grid_edge": 0,
                "min_on_grid_edge": 1,
            }.items()
        },
        coords={"lam0": np.arange(0.5, 2.01, 0.1), "c0": np.arange(0.4, 2.01, 0.1)},
    )
    ds["fastest_grid_edge"] = ((), "")
    rows = {r.quantity: r for r in appendix.rows_c_elegans_shape_water(ds)}
    assert rows["λ0,max"].verdict == REPRODUCED
    # λ0,min is shown, not compared (a flat COT valley, E33); the rows that compare the minimum carry the edge
    assert rows["λ0,min (β = 0.5)"].verdict == NOT_COMPARABLE
    cot = rows["COT/COT_min − 1 at the caption's (λ0,min, A0,min) = (1.61, 3.8) (β = 0.5)"]
    assert cot.verdict == GRID_LIMITED and "S7" in cot.note
    assert rows["A0,min (β = 0.5)"].verdict == GRID_LIMITED
    assert rows["optima (fastest, most cost-effective) on a shape-grid edge"].verdict == MISSED


def _shape_water_with_valley(lam_min: float, excess_per_lam2: float) -> xr.Dataset:
    """A Fig A.2 product whose COT (with BMR) is COT_min (1 + k (λ0 − λ_min)²) along A0 = 3.8, steep across it."""
    lam = np.linspace(0.5, 2.0, 100)
    c0 = np.linspace(0.4, 2.0, 100)
    L, C = np.meshgrid(lam, c0, indexing="ij")
    A = 2 * np.pi * C / L
    cot_min, cot_max = 1000.0, 2000.0
    cot = cot_min * (1 + excess_per_lam2 * (L - lam_min) ** 2 + 0.05 * (A - 3.8) ** 2)
    values = {
        "a": 0.057,
        "b": 0.017,
        "fastest_lam0": 1.13,
        "fastest_A0": 7.84,
        "fastest_c0": 1.41,
        "fastest_U": 1.0,
        "fastest_W": cot_max - 10.0,
        "bmr": 10.0,
        "min_lam0": lam_min,
        "min_A0": 3.8,
        "min_c0": 3.8 * lam_min / (2 * np.pi),
        "min_U": 0.1,
        "min_W": cot_min * 0.1 - 10.0,
        "fastest_on_grid_edge": 0,
        "min_on_grid_edge": 0,
    }
    ds = xr.Dataset(
        {k: ((), v) for k, v in values.items()},
        coords={"lam0": np.arange(0.5, 2.01, 0.1), "c0": np.arange(0.4, 2.01, 0.1), "lam0_fine": lam, "c0_fine": c0},
    )
    ds["COT_bmr_rel"] = (("lam0_fine", "c0_fine"), cot / cot_max)
    ds["fastest_grid_edge"] = ((), "")
    return ds


def test_a_minimum_in_a_flat_cot_valley_compares_the_cot_at_the_printed_waveform():
    from undulate.analysis.expectations import appendix

    # Fig A.2 in this model: the COT valley is flat along λ0 at A0 ≈ 3.8 (1.1e-3 at 1.61 from 1.553)
    rows = {r.quantity: r for r in appendix.rows_c_elegans_shape_water(_shape_water_with_valley(1.553, 0.33))}
    lam_min = rows["λ0,min (β = 0.5)"]
    assert lam_min.verdict == NOT_COMPARABLE and "next row" in lam_min.note
    cot = rows["COT/COT_min − 1 at the caption's (λ0,min, A0,min) = (1.61, 3.8) (β = 0.5)"]
    assert cot.reproduced == pytest.approx(0.33 * (1.61 - 1.553) ** 2, rel=1e-3)
    assert cot.verdict == REPRODUCED and "§3.5.2" in cot.note
    assert "λ0 ∈ [1.48, 1.62]" in lam_min.note
    # a valley ten times steeper puts the printed waveform outside the thesis's accuracy: a miss
    rows = {r.quantity: r for r in appendix.rows_c_elegans_shape_water(_shape_water_with_valley(1.553, 3.3))}
    assert rows["COT/COT_min − 1 at the caption's (λ0,min, A0,min) = (1.61, 3.8) (β = 0.5)"].verdict == MISSED


def _plane_with_wavelength_slope(slope: float):
    """An S2-like (a, b) plane whose λ̄/λ0 = 1 − slope·σA/Ā (the deviation grows towards the homogeneity boundary)."""
    from undulate.analysis.products import chapter4

    a, b = np.logspace(-2, 4, 25), np.logspace(-3, 0, 7)
    A, B = np.meshgrid(a, b, indexing="ij")
    damping = 1 / ((1 + A / 30) * (1 + 3 * B))
    spread = 0.4 * A / (A + 30)
    zeros = np.zeros(A.shape, dtype=np.int8)
    sweep = xr.Dataset(
        {"U": (("a", "b"), 0.1 * damping), "W": (("a", "b"), 1 / np.sqrt(A)), "status": (("a", "b"), zeros)},
        coords={"a": a, "b": b},
        attrs={"A0": 2 * np.pi, "lam0": 1.0, "c0": 1.0},
    )
    A_mean = 2 * np.pi * np.sqrt(damping)
    kin = xr.Dataset(
        {
            "f": (("a", "b"), np.ones_like(A)),
            "A_mean": (("a", "b"), A_mean),
            "A_std": (("a", "b"), A_mean * spread),
            "phase_lag_mean": (("a", "b"), 1 - damping),
            "phase_lag_std": (("a", "b"), 0.5 * A / (A + 100)),
            "lam_mean": (("a", "b"), 1 - slope * spread),
            "lam_std": (("a", "b"), 0.1 * spread),
            "status": (("a", "b"), zeros),
        },
        coords={"a": a, "b": b},
    )
    return chapter4.regimes({"sweep": sweep, "kinematics": kin}, {})


def test_the_homogeneous_wavelength_row_reads_approximately_with_the_regime_definition():
    from undulate.analysis.expectations import chapter4 as ex4

    quantity = "max |λ̄/λ0 − 1| in the homogeneous regimes Ia, IIa"
    # S2 at full configuration: 0.117 at σA/Ā = 0.148, just inside the boundary (IIa); the definition calls
    # σA/Ā ≤ 0.15 'approximately zero' (§4.2 (a)), so 'λ̄ ≈ λ0' in the same passage allows the same 0.15
    reg = _plane_with_wavelength_slope(0.8)
    row = {r.quantity: r for r in ex4.rows_regimes(reg)}[quantity]
    assert 0.05 < row.reproduced <= 0.15 * 0.8 + 1e-12
    assert row.tolerance == "in [0, 0.15]" and row.verdict == REPRODUCED
    assert "§4.2 (a)" in row.note and "IIa" in row.note and "Ia alone" in row.note
    # a wavelength that deviates more than the definition's own tolerance still misses
    row = {r.quantity: r for r in ex4.rows_regimes(_plane_with_wavelength_slope(1.5))}[quantity]
    assert row.reproduced > 0.15 and row.verdict == MISSED


def _energetics_with_interior_minimum():
    """An S2-like COT* map: minimum at a = 10^3.3 on b = 10^-3, flat in regime III (a ≥ 10^3), where the
    gradient turns; elsewhere log COT* rises with slope 1 towards small a and large b."""
    from undulate.analysis import costs

    a, b = np.logspace(-2, 4, 61), np.logspace(-3, 0, 31)
    la, lb = np.meshgrid(np.log10(a), np.log10(b), indexing="ij")
    log_cot = np.where(la <= 3, (3 - la) + (lb + 3), 0.05 * (la - 3.3) ** 2 + 0.01 * (lb + 3) * (la - 2))
    log_cot = log_cot + np.where(la <= 3, 0.05 * 0.3**2 + 0.01 * (lb + 3) * (la - 2), 0)
    W = 10**log_cot
    share = 1 / (1 + 10 ** (la - lb - 3))
    zeros = np.zeros(la.shape, dtype=np.int8)
    sweep = xr.Dataset(
        {
            "U": (("a", "b"), np.ones_like(W)),
            "W": (("a", "b"), W),
            "D_I": (("a", "b"), -W * share),
            "D_F": (("a", "b"), -W * (1 - share)),
            "status": (("a", "b"), zeros),
        },
        coords={"a": a, "b": b},
    )
    return costs.energetics(sweep)


def test_the_cot_rows_of_fig4_8f_say_what_they_ruled_out():
    from undulate.analysis.expectations import chapter4 as ex4

    rows = {r.quantity: r for r in ex4.rows_energetics(_energetics_with_interior_minimum())}
    corner = rows["grid cells between the COT* minimum and the bottom-right corner"]
    assert corner.verdict == MISSED and corner.reproduced == 7
    assert "not diagnosed" not in corner.note and "more than the minimum" in corner.note
    assert "on the thesis code's a ≤ 10^3 the minimum is the corner" in corner.note
    assert "s2_cot_minimum.py" in corner.note
    spread = rows["circular spread of the direction of ∇log COT* (degrees)"]
    assert spread.verdict == MISSED and spread.reproduced > 10
    assert "over a ≤ 10^3 (the thesis code's grid) the spread is" in spread.note
    assert "weighted by |∇ log COT*|" in spread.note and "not diagnosed" not in spread.note


def test_the_regime_III_amplitude_and_white_area_rows_say_what_they_ruled_out():
    from undulate.analysis.expectations import chapter4 as ex4

    # the synthetic plane's U follows Ā² (U = 0.1 d, Ā = 2π √d), as the full S2 does (exponent 2.10), and its
    # wave never reverses, so λ̄ exists everywhere
    rows = {r.quantity: r for r in ex4.rows_regimes(_plane_with_wavelength_slope(0.8))}
    third = rows["max Ā/A0 in regime III"]
    assert third.verdict == MISSED and third.reproduced == pytest.approx(0.05**0.5, abs=0.03)
    assert "follows Ā^2.00 over II and III" in third.note and "not diagnosed" not in third.note
    assert "lie below 0.1" in third.note and "'Ā ≪ A0' with no amount" in third.note
    white = rows["fraction of a > 10^3 points without λ̄"]
    assert white.verdict == MISSED and white.reproduced == 0
    assert "0.465 with the text's 0.7" in white.note and "s2_wave_reversal.py" in white.note


def test_the_floor_rows_compare_the_orders_that_saturate_and_the_runtime_row_says_what_it_ruled_out():
    raw = synthetic_convergence()
    conv = chapter3.convergence({"convergence": raw}, {})
    rows = {r.quantity: r for r in ex3.rows_convergence(conv)}
    # ε = 5 Δt^k + 3/N² + floor: k = 1 is 0.025 at the smallest Δt, 25 times the bound, as the thesis's k = 1
    # "decreases linearly over the full range of ∆t"; the floors of k > 1 are what §3.5.2 calls below the bounds
    row = rows["log10 max over k ≥ 2 of ε_W at the smallest Δt (Picard) − log10 bound"]
    assert row.verdict == REPRODUCED and row.reproduced < 0
    assert "k = 1 at the smallest Δt: ε_W = 0.02" in row.note and "For k > 1" in row.note
    # an iteration that costs 5 % per step misses the thesis's 10 % gain; the note gives the ratio per Δt and the
    # thesis's per-step cost of its Picard iteration, 250/500 against 218/5000 s
    slow = raw.copy()
    slow["wall_time_s"] = slow["wall_time_s"] * np.where(slow["iterate"] == 1, 1.05 / 1.6, 1.0)
    rows = {r.quantity: r for r in ex3.rows_convergence(chapter3.convergence({"convergence": slow}, {}))}
    runtime = rows["runtime with / without Picard, median at matched (Δt, N, k)"]
    assert runtime.verdict == MISSED and runtime.reproduced == pytest.approx(1.05)
    assert "1.05 at Δt = 0.005" in runtime.note and "11.5 times a linear step" in runtime.note
    assert "not diagnosed" not in runtime.note


def test_the_cot_spread_note_of_fig4_8f_survives_a_grid_with_one_line_past_a_1e3():
    """The smoke grid has a single a ≥ 10^3 line: the note says its spread is unknown instead of failing."""
    from undulate.analysis.expectations.chapter4.energetics import _cot_spread_ruled_out

    a, b = np.logspace(-2, 3, 6), np.logspace(-3, 0, 4)
    A, B = np.meshgrid(a, b, indexing="ij")
    en = xr.Dataset({"COT": (("a", "b"), (1 + A) * (1 + B))}, coords={"a": a, "b": b})
    with np.errstate(all="ignore"):
        note = _cot_spread_ruled_out(en)
    assert "the decade a ≥ 10^3 alone spreads by nan°" in note and "over a ≤ 10^3" in note
