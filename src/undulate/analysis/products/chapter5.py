"""Chapter 5 analysis products: gait modulation over frequency, waveform and viscosity (thesis §5).

Each ``compute(inputs, options) -> xr.Dataset`` below is one entry of the output registry
(src/undulate/pipeline/catalogue/chapter5.py); the numerics live in :mod:`undulate.analysis.optima`
(D16–D21), the regime lines in :mod:`undulate.analysis.regimes` and the costs in
:mod:`undulate.analysis.costs`.  Options are ``config["analysis"][<id>]``; every default is the
choice written in docs/CHOICES.md (Chapter 5 section) and stated next to it here.

=====================  ==============================  =======================================
analysis id            inputs                          figures
=====================  ==============================  =======================================
frequency_modulation   S2, S2_diag                     5.1
waveform_modulation    S3 (+ kinematics)               5.2
frequency_waveform     S4 (+ kinematics)               5.3
frequency_adaptation   S2, S2_path                     5.4
viscosity_waveform     S5 (+ kinematics)               5.5, 5.7, 5.8
s5_optima_points       viscosity_waveform              (source of the dependent sweep S5_optima, 5.6)
(headline rows)        all of the above                undulate.analysis.expectations.chapter5
=====================  ==============================  =======================================
"""

from __future__ import annotations

import json
import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ...model.results import usable as status_usable
from .. import costs, optima, regimes
from ..labels import RAD_TO_DEG, var_attrs
from ..optima import OPTIMAL_F_LIMIT
from ..regimes import REGIME_LOWER, REGIME_UPPER

__all__ = [
    "SHAPE_KINEMATICS",
    "frequency_modulation",
    "waveform_modulation",
    "frequency_waveform",
    "frequency_adaptation",
    "viscosity_waveform",
    "s5_optima_points",
    "shape_inputs",
]

#: emergent kinematics carried to every optimum (undulate.analysis.waves.point_kinematics)
SHAPE_KINEMATICS = ("lam_mean", "A_mean", "c_mean", "psi_mean", "uT_max")
#: BMR of Figs 5.2E/5.5E-F as a fraction of W at the fastest waveform (captions; E34)
BMR_FRACTION = 0.1
#: β = BMR·T_c/W_c of Fig 5.1D/E (caption: BMR* = W*_c, i.e. β = 1; E34)
BETA_FREQUENCY = 1.0
#: β0 = BMR·T0/W0 of Fig 5.4E bottom (caption "BMR/W0 = 0.1"; E34)
BETA_VISCOSITY = 0.1
#: log10 range of β in Fig 5.1F (not stated in the thesis)
BETA_SCAN = {"start": -3.0, "stop": 3.0, "num": 61}
#: the power limit A0 ≤ 12 of Fig 5.3 (§5.2.2)
AMPLITUDE_CAP = 12.0


def _levels(options: Mapping[str, Any]) -> tuple[float, ...]:
    return tuple(float(v) for v in options.get("levels", optima.SPEED_LEVELS))


def shape_inputs(sweep: xr.Dataset, kin: xr.Dataset | None) -> xr.Dataset:
    """U, W, the internal dissipation share D_I/D (D5) and the emergent kinematics of a shape sweep.

    Failed points (status not ok/retried) are NaN in every variable, kinematics included.
    """
    ds = optima.mask_failed(sweep[["U", "W", "D_I", "D_F", "status"]])
    ds["D_I_share"] = costs.dissipation_share(ds["D_I"], ds["D_F"]).assign_attrs(
        var_attrs("internal share of the dissipation D_I/D (D5)")
    )
    if kin is not None:
        missing = [v for v in SHAPE_KINEMATICS if v not in kin]
        if missing:
            raise KeyError(f"the kinematics aggregate lacks {missing}; it has {sorted(kin.data_vars)}")
        good = status_usable(ds["status"])
        for name in SHAPE_KINEMATICS:
            ds[name] = kin[name].where(good).assign_attrs({"units": "1", "long_name": name, **kin[name].attrs})
    ds = ds.drop_vars("status").assign(failed=_failed_mask(sweep))
    return _reduce_coords(ds, ("lam0", "c0", "A0"))


def _reduce_coords(ds: xr.Dataset, along: tuple[str, ...]) -> xr.Dataset:
    """Non-index coordinates that are constant along ``along`` (e.g. a, b of a frequency) lose those dims.

    The aggregates store a varying parameter over every sweep dim; a and b of S4/S5 change with
    the frequency or viscosity only, which is what the optima are labelled with.
    """
    for name in [n for n in ds.coords if n not in ds.dims]:
        variable = ds[name].variable
        for dim in [d for d in variable.dims if d in along]:
            values = variable.values
            first = np.take(values, [0], axis=variable.dims.index(dim))
            if np.allclose(values, first, rtol=1e-12, equal_nan=True):
                variable = variable.isel({dim: 0})
        ds = ds.drop_vars(name).assign_coords({name: variable})
    return ds


def _failed_mask(sweep: xr.Dataset) -> xr.DataArray:
    """True where a sweep point failed, diverged, is missing or absent (shown as missing on the maps)."""
    return (~status_usable(sweep["status"])).assign_attrs(var_attrs("sweep point without a valid result"))


def _carry(ds: xr.Dataset) -> tuple[str, ...]:
    return tuple(v for v in (*SHAPE_KINEMATICS, "D_I_share") if v in ds)


def _shape_dims(ds: xr.Dataset) -> tuple[str, str]:
    """(x, y) shape axes of a shape sweep: λ0 and the amplitude axis c0 or A0."""
    amplitude = [d for d in ("c0", "A0") if d in ds.dims]
    if "lam0" not in ds.dims or len(amplitude) != 1:
        raise ValueError(f"a shape sweep needs dims lam0 and one of c0, A0; got {tuple(ds.dims)}")
    return "lam0", amplitude[0]


def _stored(ds: xr.Dataset) -> xr.Dataset:
    """String variables as fixed-width unicode (netCDF cannot hold object arrays of mixed content)."""
    for name in list(ds.data_vars):
        if ds[name].dtype == object:
            ds[name] = ds[name].astype(str)
    return ds


def _with_regime_lines(out: xr.Dataset, regime: xr.Dataset) -> xr.Dataset:
    """Copy the stored regime boundaries (U/Umax = upper, lower) of a regime map into ``out``."""
    names = [n for n in ("U_upper", "U_lower") if f"{n}_x" in regime]
    for name in names:
        for suffix in ("_x", "_y", "_segment"):
            out[name + suffix] = regime[name + suffix]
    out.attrs["contour_lines"] = " ".join(names)
    return out


# ---------------------------------------------------------------------------- Fig 5.1


def frequency_modulation(inputs: Mapping[str, xr.Dataset], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig 5.1: frequency modulation at the fixed waveform λ0 = 1, A0 = 2π (D19, D20).

    Inputs: ``S2`` (the a–b grid, for the maps) and ``S2_diag`` (the line (a, b) = (a_c, b_c)·f/f_c,
    dim ``x``).  Options: ``beta`` (β of panels D/E, default 1 = BMR* = W*_c), ``beta_scan``
    (log10 range of panel F), ``upper``/``lower`` (regime thresholds), ``characteristic``
    (where f_c is on the line: ``boundary``, the I/II crossing (thesis text, default), ``code``,
    x = 1, or a number; E24), ``cot_normalisation`` (``reference``: COT/COT_c of Eq. 5.2, the
    text; ``minimum``: COT/COT_min, the caption; E27).
    """
    grid, line = inputs["S2"], inputs["S2_diag"]
    beta = float(options.get("beta", BETA_FREQUENCY))
    scan = {**BETA_SCAN, **options.get("beta_scan", {})}
    betas = np.unique(np.concatenate([[0.0, beta], np.logspace(scan["start"], scan["stop"], int(scan["num"]))]))
    normalisation = options.get("cot_normalisation", "reference")
    if normalisation not in ("reference", "minimum"):
        raise ValueError(f"cot_normalisation must be 'reference' or 'minimum', got {normalisation!r}")
    upper, lower = float(options.get("upper", REGIME_UPPER)), float(options.get("lower", REGIME_LOWER))
    regime = regimes.regime_map(grid, upper=upper, lower=lower)

    line = optima.mask_failed(line)
    dim = line["U"].dims[0]
    # Umax over everything the figure plots: the grid and the line (which leaves it at b < 1e-3, E24)
    U_max = max(float(regime.attrs["U_max"]), float(line["U"].max()))
    characteristic = options.get("characteristic", "boundary")
    x_c, x_c_note = _characteristic_x(line[dim].values, line["U"].values / U_max, characteristic, upper)
    f_rel = (line[dim] / x_c).assign_attrs(var_attrs("frequency f/f_c"))
    freq = optima.frequency_optima(line["U"], line["W"], f_rel, betas, dim=dim)
    if normalisation == "minimum":
        freq["COT_rel"] = (freq["COT_rel"] / freq["COT_rel"].min(dim)).assign_attrs(var_attrs("COT/COT_min (caption)"))

    out = xr.Dataset(coords={"a": grid["a"], "b": grid["b"]})
    out["map_U_rel"] = (regimes.usable(grid, "U") / U_max).transpose("a", "b").assign_attrs(var_attrs("U*/U*max"))
    W, U = regimes.usable(grid, "W").transpose("a", "b"), regimes.usable(grid, "U").transpose("a", "b")
    cot_map = costs.cot(W, U)
    bmr_map = beta * float(freq["W_c"])  # BMR* = β W*_c: at f = f_c both are per-period quantities
    cot_bmr_map = costs.cot(W, U, bmr_map)
    out["map_COT_rel"] = (cot_map / float(cot_map.min())).assign_attrs(var_attrs("COT*/COT*min without BMR"))
    out["map_COT_bmr_rel"] = (cot_bmr_map / float(cot_bmr_map.min())).assign_attrs(
        var_attrs(f"COT*/COT*min with BMR* = {beta:g} W*_c")
    )
    out["failed"] = _failed_mask(grid).transpose("a", "b")
    out = _with_regime_lines(out, regime)

    U_line = line["U"] / U_max
    out["U_line"] = U_line.assign_attrs(var_attrs("U*/U*max on the frequency line"))
    out["regime_line"] = (
        dim,
        regimes.classify_speed(U_line.values, upper, lower),
        var_attrs("speed regime on the line (1 I, 2 II, 3 III)"),
    )
    out["a_line"], out["b_line"] = (
        line["a"].assign_attrs(var_attrs("a on the frequency line")),
        line["b"].assign_attrs(var_attrs("b on the frequency line")),
    )
    out["f_rel"] = f_rel
    for name in freq.data_vars:
        out[name] = freq[name]
    out = out.assign_coords(beta=freq["beta"])
    a_c, b_c = (
        float(np.exp(np.interp(np.log(x_c), np.log(line[dim].values), np.log(line[c].values)))) for c in ("a", "b")
    )
    out.attrs.update(
        U_max=U_max,
        beta_panel=beta,
        bmr_map=bmr_map,
        cot_normalisation=normalisation,
        line_dim=dim,
        upper=upper,
        lower=lower,
        characteristic=str(characteristic),
        x_c=x_c,
        x_c_note=x_c_note,
        a_c=a_c,
        b_c=b_c,
        n_failed_grid=int(out["failed"].sum()),
        n_failed_line=int(np.isnan(line["U"].values).sum()),
    )
    return _stored(out)


def _characteristic_x(x: np.ndarray, u_rel: np.ndarray, characteristic, upper: float) -> tuple[float, str]:
    """Line coordinate x_c of the characteristic frequency f_c (docs/CHOICES.md E24).

    ``"boundary"`` (thesis §5.2.1: (a_c, b_c) sits on the regime I/II boundary): where U/Umax
    first falls below ``upper`` along the line, interpolated in log x; ``"code"``: x = 1, the
    author's (a_c, b_c) = (1, 10^-2.5); a number: that x.
    """
    if characteristic == "code":
        return 1.0, "x_c = 1: the thesis code's (a_c, b_c) = (1, 10^-2.5)"
    if not isinstance(characteristic, str):
        return float(characteristic), "x_c set in the options"
    if characteristic != "boundary":
        raise ValueError(f"characteristic must be 'boundary', 'code' or a number, got {characteristic!r}")
    order = np.argsort(x)
    x, u = x[order], u_rel[order]
    below = np.flatnonzero(np.isfinite(u) & (u < upper))
    if below.size == 0 or below[0] == 0:
        return 1.0, f"U/Umax never crosses {upper:g} inside the line: x_c = 1 (code value) used"
    i = below[0]
    w = (upper - u[i - 1]) / (u[i] - u[i - 1])
    return float(
        10 ** (np.log10(x[i - 1]) + w * (np.log10(x[i]) - np.log10(x[i - 1])))
    ), f"U/Umax = {upper:g} crossing of the line (regime I/II boundary)"


# ---------------------------------------------------------------------------- Fig 5.2


def waveform_modulation(inputs: Mapping[str, xr.Dataset], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig 5.2: fastest (D16), optimal (D17) and most cost-effective (D18) waveform at (a_c, b_c).

    Inputs: ``S3`` and its kinematics ``kin_S3``.  Options: ``levels`` (U/Umax), ``bmr_fraction``
    (BMR = fraction × W_max, caption of Fig 5.2E), ``refine``.
    """
    ds = shape_inputs(inputs["S3"], inputs.get("kin_S3"))
    x, y = _shape_dims(ds)
    fraction = float(options.get("bmr_fraction", BMR_FRACTION))
    refine = int(options.get("refine", optima.REFINE))
    out = optima.shape_optima(ds, x, y, carry=_carry(ds), levels=_levels(options), bmr_fraction=fraction, refine=refine)
    out = out.merge(optima.shape_maps(ds, x, y, bmr_fraction=fraction, refine=refine))
    out["U_grid"] = ds["U"].assign_attrs(var_attrs("swimming speed U* on the grid"))
    out["COT_grid"] = costs.cot(ds["W"], ds["U"]).assign_attrs(var_attrs("COT* = W*/U* on the grid"))
    out["psi_deg"] = (ds["psi_mean"] * RAD_TO_DEG).assign_attrs(var_attrs("mean angle of attack (Eq. 5.5)", "deg"))
    out["uT_max"] = ds["uT_max"]
    out["failed"] = ds["failed"]
    out.attrs.update(
        n_failed=int(ds["failed"].sum()),
        a=float(inputs["S3"].attrs.get("a", math.nan)),
        b=float(inputs["S3"].attrs.get("b", math.nan)),
    )
    return _stored(out)


# ---------------------------------------------------------------------------- Fig 5.3


def frequency_waveform(inputs: Mapping[str, xr.Dataset], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig 5.3: fastest and optimal waveform against frequency, with and without the power limit.

    Inputs: ``S4`` (dims x, lam0 and A0 or c0), ``kin_S4`` and ``frequency_modulation`` (for f_c).
    The shape optima of every frequency (:func:`undulate.analysis.optima.shape_optima`) are
    computed free and with A0 ≤ ``amplitude_cap`` (dim ``limit`` = free, capped); along f the
    physical speed of the fastest waveform gives f_max (D19).  f/f_c = x/x_c with the x_c of
    Fig 5.1 (option ``x_c`` overrides it; E24).
    """
    ds = shape_inputs(inputs["S4"], inputs.get("kin_S4"))
    x, y = _shape_dims(ds)
    cap = float(options.get("amplitude_cap", AMPLITUDE_CAP))
    fraction = float(options.get("bmr_fraction", BMR_FRACTION))
    kwargs = dict(
        carry=_carry(ds),
        levels=_levels(options),
        bmr_fraction=fraction,
        refine=int(options.get("refine", optima.REFINE)),
    )
    free = optima.shape_optima(ds, x, y, **kwargs)
    capped = optima.shape_optima(ds, x, y, amplitude_cap=cap, **kwargs)
    out = xr.concat(
        [free, capped],
        dim=xr.DataArray(["free", "capped"], dims="limit", name="limit"),
        coords="different",
        compat="equals",
    )
    freq_dim = [d for d in ds["U"].dims if d not in (x, y)][0]
    x_c = _frequency_reference(inputs, options)
    f_rel = (ds[freq_dim] / x_c).assign_attrs(var_attrs("frequency f/f_c"))
    out = out.assign_coords(f_rel=f_rel)
    speed = []
    for limit in ("free", "capped"):
        sub = out.sel(limit=limit)
        speed.append(
            optima.frequency_optima(sub["fastest_U"], sub["fastest_W"], f_rel, [0.0], dim=freq_dim).isel(
                beta=0, drop=True
            )[["U_phys_rel", "f_max", "U_max_rel", "f_max_reason"]]
        )
    speed = xr.concat(speed, dim=out["limit"])
    out["U_max_rel"] = speed["U_phys_rel"].assign_attrs(
        var_attrs("U_max/U_max,c (physical speed of the fastest waveform)")
    )
    out["f_max"], out["U_top_rel"], out["f_max_reason"] = speed["f_max"], speed["U_max_rel"], speed["f_max_reason"]
    out["fastest_psi_deg"] = (out["fastest_psi_mean"] * RAD_TO_DEG).assign_attrs(
        var_attrs("mean angle of attack of the fastest waveform", "deg")
    )
    limited = out["power_limited"].sel(limit="capped").values
    out.attrs.update(
        x_c=x_c,
        amplitude_cap=cap,
        optimal_f_limit=float(options.get("optimal_f_limit", OPTIMAL_F_LIMIT)),
        power_limited_from=float(f_rel.values[np.argmax(limited)]) if limited.any() else math.nan,
        frequency_dim=freq_dim,
        shape_x=x,
        shape_y=y,
        n_failed=int(ds["failed"].sum()),
    )
    return _stored(out)


def _frequency_reference(inputs: Mapping[str, xr.Dataset], options: Mapping[str, Any]) -> float:
    """x_c of the S4 diagonal: that of Fig 5.1 (input ``frequency_modulation``) unless the options set it.

    Both lines run through (1, 10^-2.5) with a/b = 10^2.5, so Fig 5.1's f_c applies to Fig 5.3
    (docs/CHOICES.md E24: the code's S4 starts at x = 1, the thesis plots f/f_c ∈ [0.1, 10]).
    """
    if "x_c" in options:
        return float(options["x_c"])
    reference = inputs.get("frequency_modulation")
    return float(reference.attrs["x_c"]) if reference is not None else 1.0


# ---------------------------------------------------------------------------- Fig 5.4


def frequency_adaptation(inputs: Mapping[str, xr.Dataset], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig 5.4: fixed against adapted frequency across viscosity at the waveform λ0 = 1, A0 = 2π (D21).

    Inputs: ``S2`` (maps) and ``S2_path`` (dims mu_rel, adapted; coordinates a, b).  Since
    b = b0 f/f0 at fixed material, f/f0 = b/b0 with b0 the fixed-frequency path's b.  The
    reference gait is the fixed path at µ0.  Options: ``beta0`` (BMR·T0/W0 of panel E bottom).
    """
    grid, path = inputs["S2"], optima.mask_failed(inputs["S2_path"])
    beta0 = float(options.get("beta0", BETA_VISCOSITY))
    upper, lower = float(options.get("upper", REGIME_UPPER)), float(options.get("lower", REGIME_LOWER))
    regime = regimes.regime_map(grid, upper=upper, lower=lower)
    mu = path["mu_rel"]
    fixed = path.sel(adapted=False)
    i0 = int(np.argmin(mu.values))
    b0 = float(fixed["b"].values[i0])
    f_rel = (path["b"] / b0).assign_attrs(var_attrs("frequency f/f0"))
    U0, W0 = float(fixed["U"].values[i0]), float(fixed["W"].values[i0])
    betas = xr.DataArray([0.0, beta0], dims="beta", name="beta", attrs=var_attrs("BMR T0/W0"))
    cot = optima.normalised_cot(path["U"], path["W"], f_rel=f_rel, mu_rel=mu, beta=betas, U_ref=U0, W_ref=W0)

    out = xr.Dataset(coords={"a": grid["a"], "b": grid["b"]})
    out["map_U_rel"] = regime["U_rel"]
    U, W = regimes.usable(grid, "U").transpose("a", "b"), regimes.usable(grid, "W").transpose("a", "b")
    cot_map = costs.cot(W, U)
    out["map_COT_rel"] = (cot_map / float(cot_map.min())).assign_attrs(var_attrs("COT*/COT*min without BMR"))
    out["failed"] = _failed_mask(grid).transpose("a", "b")
    out = _with_regime_lines(out, regime)
    out["path_a"] = path["a"].assign_attrs(var_attrs("a on the viscosity path"))
    out["path_b"] = path["b"].assign_attrs(var_attrs("b on the viscosity path"))
    out["f_rel"] = f_rel
    out["U_path"] = path["U"].assign_attrs(var_attrs("swimming speed U* on the path"))
    out["U_rel_path"] = (f_rel * path["U"] / U0).assign_attrs(var_attrs("physical speed U/U0 = (f/f0)(U*/U*0)"))
    out["COT_path"] = cot.assign_attrs(var_attrs("COT/COT0 (Eq. 5.8 with BMR)"))
    out["COT_ratio"] = (cot.sel(adapted=True) / cot.sel(adapted=False)).assign_attrs(var_attrs("COT_adapted/COT_fixed"))
    out["D_I_share_path"] = costs.dissipation_share(path["D_I"], path["D_F"]).assign_attrs(
        var_attrs("D_I/D on the path")
    )
    # the path through the S2 grid, interpolated in (log a, log b), against the direct runs
    log_grid = np.log10(U).assign_coords(a=np.log10(U["a"]), b=np.log10(U["b"]))
    from_grid = 10 ** log_grid.interp(a=np.log10(path["a"]), b=np.log10(path["b"]))
    out["U_path_from_S2"] = from_grid.drop_vars(["a", "b"], errors="ignore").assign_attrs(
        var_attrs("U* on the path interpolated on the S2 grid (log a, log b)")
    )
    out = out.assign_coords(beta=betas)
    out.attrs.update(
        beta0=beta0,
        b0=b0,
        U0=U0,
        W0=W0,
        upper=upper,
        lower=lower,
        n_failed_grid=int(out["failed"].sum()),
        n_failed_path=int(np.isnan(path["U"].values).sum()),
    )
    return _stored(out)


# ---------------------------------------------------------------------------- Figs 5.5, 5.7, 5.8


def viscosity_waveform(inputs: Mapping[str, xr.Dataset], options: Mapping[str, Any]) -> xr.Dataset:
    """Figs 5.5, 5.7, 5.8: fastest and optimal waveforms across viscosity with the adapted frequency.

    Inputs: ``S5`` (dims mu_rel, lam0, c0; coordinates a, b over mu_rel) and ``kin_S5``.
    f/f(µ0) = b/b(µ0) (b ∝ f at fixed material), so the physical top speed is
    U_max/U_0,max = (f/f0) U*_max/U*_0,max.  The refined maps of Fig 5.5 are kept for the lowest
    and the highest viscosity (dim ``mu_map``).  Options: ``levels``, ``bmr_fraction``
    (BMR*/W*max of Fig 5.5E/F, per viscosity; E34), ``refine``.
    """
    ds = shape_inputs(inputs["S5"], inputs.get("kin_S5"))
    x, y = _shape_dims(ds)
    fraction = float(options.get("bmr_fraction", BMR_FRACTION))
    refine = int(options.get("refine", optima.REFINE))
    out = optima.shape_optima(ds, x, y, carry=_carry(ds), levels=_levels(options), bmr_fraction=fraction, refine=refine)
    out = optima.track_optimal_branch(out, "mu_rel")
    mu = ds["mu_rel"]
    i0 = int(np.argmin(mu.values))
    b = ds["b"] if "b" in ds.coords else xr.full_like(mu, float(inputs["S5"].attrs["b"]))
    f_rel = (b / float(b.values[i0])).assign_attrs(var_attrs("frequency f/f0"))
    out = out.assign_coords(f_rel=f_rel)
    out["U_max_rel"] = (f_rel * out["fastest_U"] / float(out["fastest_U"].values[i0])).assign_attrs(
        var_attrs("U_max/U_0,max (physical top speed)")
    )
    out["fastest_psi_deg"] = (out["fastest_psi_mean"] * RAD_TO_DEG).assign_attrs(
        var_attrs("mean angle of attack of the fastest waveform", "deg")
    )
    ends = [float(mu.values.min()), float(mu.values.max())]
    maps = optima.shape_maps(ds.sel(mu_rel=ends), x, y, bmr_fraction=fraction, refine=refine)
    maps = maps.reset_coords(drop=True).rename(mu_rel="mu_map")
    for name in maps.data_vars:
        out[f"map_{name}"] = maps[name]
    out["U_grid"] = (
        ds["U"]
        .sel(mu_rel=ends)
        .reset_coords(drop=True)
        .rename(mu_rel="mu_map")
        .assign_attrs(var_attrs("U* on the grid"))
    )
    out["failed"] = ds["failed"].reset_coords(drop=True)
    out.attrs.update(n_failed=int(ds["failed"].sum()), bmr_normalisation=f"BMR*/W*max = {fraction:g} at each viscosity")
    return _stored(out)


def s5_optima_points(inputs: Mapping[str, xr.Dataset], options: Mapping[str, Any]) -> xr.Dataset:
    """The 4 reruns of Fig 5.6: fastest and most cost-effective preferred waveform at µ0 and µ_max.

    Input: ``viscosity_waveform``.  Returns dim ``point`` with the parameter overrides a, b,
    lam0, c0 and a ``label`` (the shape of a DependentSweep source); µ/µ0 is an attribute
    list because a data variable would be read as a parameter.
    """
    opt = inputs["viscosity_waveform"]
    mu = opt["mu_rel"].values
    ends = [float(mu.min()), float(mu.max())]
    rows = []
    for m in ends:
        sub = opt.sel(mu_rel=m)
        for kind, prefix in (("fastest", "fastest"), ("most efficient", "min")):
            edge = sub[f"{prefix}_grid_edge"].values.item()  # optima.shape_optima writes both
            rows.append(
                {
                    "a": float(sub["a"]),
                    "b": float(sub["b"]),
                    "lam0": float(sub[f"{prefix}_lam0"]),
                    "c0": float(sub[f"{prefix}_c0"]),
                    "label": f"{kind}, mu/mu0 = {m:g}",
                    "grid_edge": str(edge),
                }
            )
    out = xr.Dataset(
        {
            "a": ("point", [r["a"] for r in rows], var_attrs("dimensionless fluid response time a")),
            "b": ("point", [r["b"] for r in rows], var_attrs("dimensionless internal damping time b")),
            "lam0": ("point", [r["lam0"] for r in rows], var_attrs("preferred wavelength lambda0", "L0")),
            "c0": ("point", [r["c0"] for r in rows], var_attrs("preferred shape factor c0")),
            "label": ("point", np.array([r["label"] for r in rows], dtype=str), var_attrs("which optimum")),
        },
        coords={"point": np.arange(len(rows))},
    )
    # attributes, not variables, for the same reason as µ/µ0; "" = interior (optima.grid_edge)
    out.attrs.update(
        mu_rel=[m for m in ends for _ in range(2)],
        kinds="fastest, most efficient (BMR, D18)",
        grid_edge=json.dumps([r["grid_edge"] for r in rows]),
    )
    return out
