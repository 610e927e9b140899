"""Chapter 4 analysis products (thesis §4.2–4.3): the compute functions the registry names.

Each function has the signature ``compute(inputs, options) -> xarray.Dataset`` with the named
inputs of its catalogue entry (undulate.pipeline.catalogue.chapter4):

* :func:`regimes` — regime map I/II/III, Ia/IIa/IIb/III and their boundary lines
  (:func:`undulate.analysis.regimes.regime_map`) plus the wave-kinematics maps of Figs 4.2E/F,
  4.3E/F, 4.4E/F (φ̄, σφ, Ā/A0, σA/Ā, λ̄/λ0, σλ/λ̄, f);
* :func:`regime_points` — one grid point per regime for Fig 4.7 (a DependentSweep source);
* :func:`energetics` — the maps of Fig 4.8 (:func:`undulate.analysis.costs.energetics`);
* :func:`bmr_scan` — Fig 4.9 (:func:`undulate.analysis.costs.bmr_scan`) on the caption's b-line, and
  :func:`bmr_scan_text` — Video 4.1 on the text's b-line (E23);
* :func:`example_profiles` — A(s), φ(s), CC curves and maps, κ spectra, zero-curvature isolines
  and λ(s) of the example runs of Figs 4.2–4.4 (:mod:`undulate.analysis.waves`);
* :func:`regime_snapshots` — centrelines at six times of the last period at the regime points
  (Fig 4.7) and the amplitude measures the headline table checks (its rows:
  :mod:`undulate.analysis.expectations.chapter4`).

Options come from ``config["analysis"][<id>]``; every ambiguity of the thesis is one option
with its default named (docs/CHOICES.md, Chapter 4).
"""

from __future__ import annotations

import json
import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ...model import kinematics
from ...model.results import usable as status_usable
from .. import costs, waves
from .. import regimes as regime_lib
from ..labels import var_attrs

__all__ = [
    "regimes",
    "regime_points",
    "energetics",
    "bmr_scan",
    "bmr_scan_text",
    "example_profiles",
    "regime_snapshots",
    "wave_maps",
    "gait",
]

#: body position of the time series and the CC curve of Fig 4.2A/B (the midpoint)
MIDPOINT = 0.5
#: the wavelength cutoff of Fig 4.4 (thesis text s_cut = 0.7; the maps use the kinematics default, E15)
FIG_4_4_S_CUT = waves.S_CUT_TEXT
#: number of snapshots of Fig 4.7, equally spaced over the last period
N_SNAPSHOTS = 6


def gait(ds: xr.Dataset) -> tuple[float, float]:
    """(A0, λ0) of a sweep with a constant gait: global attributes, or A0 = 2π c0/λ0 (§3.2)."""
    lam0 = float(ds.attrs.get("lam0", 1.0))
    if "A0" in ds.attrs:
        return float(ds.attrs["A0"]), lam0
    return 2 * math.pi * float(ds.attrs.get("c0", 1.0)) / lam0, lam0


def _failed(sweep: xr.Dataset, x: str, y: str) -> xr.DataArray:
    return xr.DataArray(
        ~np.isfinite(regime_lib.usable(sweep, "U").transpose(x, y).values),
        dims=(x, y),
        coords={x: sweep[x], y: sweep[y]},
        attrs=var_attrs("point failed (status not ok/retried or no finite U)"),
    )


def wave_maps(
    kin: xr.Dataset, A0: float, lam0: float, *, spread_normalisation: str = "mean", valid: xr.DataArray | None = None
) -> xr.Dataset:
    """Normalised wave-kinematics maps (Figs 4.2E/F, 4.3E/F, 4.4E/F, 4.6A–D) from a kinematics aggregate.

    ``spread_normalisation``: σA divided by Ā (``"mean"``, thesis text, the 0.15 threshold's
    normalisation) or by A0 (``"A0"``, caption of Fig 4.3F); docs/CHOICES.md E14.  ``valid``
    masks points whose simulation failed.
    """
    if spread_normalisation not in ("mean", "A0"):
        raise ValueError(f"spread_normalisation must be 'mean' or 'A0', got {spread_normalisation!r}")

    def get(name):
        values = regime_lib.usable(kin, name)
        return values.where(valid) if valid is not None else values

    A_mean, A_std = get("A_mean"), get("A_std")
    # a wavelength exists only for a wave that travels head to tail: where the anterior mean is ≤ 0 the
    # curvature wave's "propagation speed becomes negative … and no meaningful undulation wavelength can be
    # determined (white area)" (caption of Fig 4.6C, §4.2); the per-point estimator keeps the signed value
    lam_all = get("lam_mean")
    backward = lam_all <= 0
    lam_mean = lam_all.where(~backward)
    out = xr.Dataset()
    out["f"] = get("f").assign_attrs(var_attrs("undulation frequency f / f0 (D9)"))
    out["phase_lag_mean"] = get("phase_lag_mean").assign_attrs(var_attrs("mean phase lag φ̄ (Eq. 4.4)", "rad"))
    out["phase_lag_std"] = get("phase_lag_std").assign_attrs(var_attrs("phase-lag spread σφ (Eq. 4.4)", "rad"))
    out["A_rel"] = (A_mean / A0).assign_attrs(var_attrs("mean curvature amplitude Ā/A0 (Eq. 4.5)"))
    out["A_spread"] = (A_std / (A_mean if spread_normalisation == "mean" else A0)).assign_attrs(
        var_attrs("amplitude spread " + ("σA/Ā" if spread_normalisation == "mean" else "σA/A0") + " (E14)")
    )
    # the anterior cutoff the kinematics used (recorded by the kinematics aggregate; the default otherwise)
    s_cut = float(json.loads(kin.attrs.get("kinematics_options", "{}")).get("s_cut", waves.S_CUT_CODE))
    out["lam_rel"] = (lam_mean / lam0).assign_attrs(
        var_attrs(f"anterior mean wavelength λ̄/λ0 over s ≤ {s_cut:g} (Eq. 4.6)", s_cut=s_cut)
    )
    out["lam_spread"] = (get("lam_std").where(~backward) / lam_mean).assign_attrs(
        var_attrs(f"wavelength spread σλ/λ̄ over s ≤ {s_cut:g} (Eq. 4.6)", s_cut=s_cut)
    )
    out.attrs.update(
        A0=float(A0),
        lam0=float(lam0),
        spread_normalisation=spread_normalisation,
        s_cut=s_cut,
        n_backward_wave=int(backward.sum()),
    )
    return out


def regimes(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Regime map and wave maps over the S2 plane.

    Inputs ``sweep`` (S2 aggregate) and ``kinematics`` (its kinematics aggregate).  Options:
    ``upper`` (0.95), ``lower`` (0.05), ``homogeneity`` (0.15) (§4.2, E21) and
    ``spread_normalisation`` ("mean", E14) for the amplitude-spread map of Fig 4.3F.
    """
    sweep, kin = inputs["sweep"], inputs["kinematics"]
    x, y = "a", "b"
    out = regime_lib.regime_map(
        sweep,
        kin,
        upper=float(options.get("upper", 0.95)),
        lower=float(options.get("lower", 0.05)),
        homogeneity=float(options.get("homogeneity", 0.15)),
        x=x,
        y=y,
    )
    failed = _failed(sweep, x, y)
    A0, lam0 = gait(sweep)
    maps = wave_maps(
        kin, A0, lam0, spread_normalisation=str(options.get("spread_normalisation", "mean")), valid=~failed
    )
    out = out.assign({name: maps[name].transpose(x, y) for name in maps.data_vars})
    out["failed"] = failed
    out.attrs.update(
        A0=float(A0),
        lam0=float(lam0),
        spread_normalisation=maps.attrs["spread_normalisation"],
        s_cut=maps.attrs["s_cut"],
        n_backward_wave=maps.attrs["n_backward_wave"],
    )
    return out


def regime_points(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """The four regime representatives of Fig 4.7 (input ``regimes``; option ``edge_is_boundary``, true)."""
    picked = regime_lib.pick_regime_points(
        inputs["regimes"], edge_is_boundary=bool(options.get("edge_is_boundary", True))
    )
    picked.attrs["distance_decades"] = " ".join(f"{d:.3g}" for d in np.atleast_1d(picked.attrs["distance_decades"]))
    return picked


def energetics(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig 4.8 maps (input ``sweep``; option ``work_normalisation``: "min" caption / "max" text, E22)."""
    out = costs.energetics(inputs["sweep"], work_normalisation=str(options.get("work_normalisation", "min")))
    out["failed"] = _failed(inputs["sweep"], "a", "b")
    return out


def bmr_scan(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig 4.9 / Video 4.1 (inputs ``sweep``, ``regimes`` for the thresholds).

    Options: ``b_line`` ("caption" = 10^-2.5 default, "text" = 5e-3, or a number; E23), ``n_bmr``
    (41 frames), ``panel_bmr`` ([0.1, 10]), ``refine`` (true), ``line_normalisation`` ("line").
    """
    reg = inputs["regimes"]
    b_line = options.get("b_line", "caption")
    out = costs.bmr_scan(
        inputs["sweep"],
        b_line=b_line if isinstance(b_line, str) else float(b_line),
        n_bmr=int(options.get("n_bmr", 41)),
        panel_bmr=[float(v) for v in options.get("panel_bmr", (0.1, 10.0))],
        refine=bool(options.get("refine", True)),
        line_normalisation=str(options.get("line_normalisation", "line")),
        upper=float(reg.attrs["upper"]),
        lower=float(reg.attrs["lower"]),
    )
    out["failed"] = _failed(inputs["sweep"], "a", "b")
    return out


def bmr_scan_text(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """:func:`bmr_scan` on the b-line of the thesis text and Video 4.1, b = 5e-3 (E23 asks for both lines)."""
    return bmr_scan(inputs, {"b_line": "text", **options})


def _point_value(ds: xr.Dataset, name: str, i: int) -> float:
    """Parameter ``name`` of point ``i``: a coordinate along ``point`` or a constant global attribute."""
    if name in ds.variables and ds[name].dims == ("point",):
        return float(ds[name].values[i])
    if name in ds.attrs:
        return float(ds.attrs[name])
    raise KeyError(f"the point sweep has neither a coordinate nor an attribute {name!r}")


def _point_ok(ds: xr.Dataset, i: int) -> bool:
    return "status" not in ds or bool(status_usable(ds["status"]).values[i])


def _single_run(ds: xr.Dataset, i: int) -> xr.Dataset:
    run = ds.isel(point=i)
    return run.drop_vars([c for c in run.coords if c not in ("t", "s")])


def _pad(arrays: list[np.ndarray], fill=np.nan) -> np.ndarray:
    n = max([len(a) for a in arrays] + [0])
    out = np.full((len(arrays), n), fill, dtype=float)
    for i, a in enumerate(arrays):
        out[i, : len(a)] = a
    return out


#: per-point arrays of :func:`example_profiles` (None for a failed point, NaN-filled when stacked)
_PROFILE_ARRAYS = (
    "kappa_mid",
    "kappa0_mid",
    "cc_mid",
    "cc_map",
    "power",
    "A_profile",
    "lam_profile",
    "t_fit",
    "kappa_last",
    "zero_t",
    "zero_s",
    "zero_t_aligned",
    "zero_isoline",
)
#: per-point scalars of :func:`example_profiles` measured from the fields (NaN for a failed point)
_PROFILE_SCALARS = (
    "A_mean",
    "A_std",
    "lam_mean",
    "lam_std",
    "phase_lag_mid",
    "lag_max_mid",
    "phase_lag_mean",
    "phase_lag_std",
)


def _cross_correlation_profiles(run: xr.Dataset) -> tuple[dict, dict, np.ndarray]:
    """CC(s, Δt_lag) of one run (Eqs. 4.1–4.3, E16), its cut at s = 0.5, and the phase lag φ (mid, mean, spread).

    Returns (arrays, scalars, lags); the time lag of maximum correlation at s = 0.5 is φ/(2π) T.
    """
    phi = waves.phase_lag(run)
    cc_map = phi.cc.transpose("s", "lag")
    phi_mid = float(phi.profile.interp(s=MIDPOINT))
    arrays = {"cc_map": cc_map.values, "cc_mid": cc_map.interp(s=MIDPOINT).values}
    scalars = {
        "phase_lag_mid": phi_mid,
        "lag_max_mid": phi_mid / (2 * math.pi) * waves.PERIOD,
        "phase_lag_mean": phi.mean,
        "phase_lag_std": phi.std,
    }
    return arrays, scalars, cc_map["lag"].values


def _wavelength_profiles(run: xr.Dataset, s: np.ndarray, s_cut: float) -> tuple[dict, dict, str]:
    """λ(s), the spline t(s) and the zero-curvature points of one run (Fig 4.4), λ̄ and σλ up to ``s_cut``.

    Returns (arrays, scalars, reason): ``reason`` says why λ̄ is NaN (empty if it is not).
    """
    lam = waves.wavelength(run, s_cut=s_cut)
    blank_s = np.full(len(s), np.nan)
    zeros = lam.zeros
    empty = np.zeros(0)
    zero_t = zeros["t"].values if zeros is not None else empty
    arrays = {
        "lam_profile": lam.profile.values if lam.profile is not None else blank_s,
        "t_fit": lam.spline(s) if lam.spline is not None else blank_s,
        "zero_t": zero_t,
        "zero_s": zeros["s"].values if zeros is not None else empty,
        "zero_t_aligned": (
            zeros["t_aligned"].values if zeros is not None and "t_aligned" in zeros else np.full(len(zero_t), np.nan)
        ),
        "zero_isoline": zeros["isoline"].values if zeros is not None else empty,
    }
    return arrays, {"lam_mean": lam.mean, "lam_std": lam.std}, lam.reason or ""


def _run_profiles(
    run: xr.Dataset, s: np.ndarray, last: np.ndarray, freqs, s_cut: float, estimator: str
) -> tuple[dict, dict, str, np.ndarray, np.ndarray]:
    """Every profile of one successful example run: κ and κ0 at s = 0.5, the cross-correlation and phase lag,
    the κ power spectrum (on ``freqs``, the first run's frequencies when given), A(s) with Ā and σA, the
    wavelength and its zero-curvature points, and the last-period kymogram.

    Returns (arrays, scalars, reason, lags, freqs).
    """
    kappa = run["kappa"].transpose("t", "s")
    arrays = {
        "kappa_mid": kappa.interp(s=MIDPOINT).values,
        "kappa0_mid": run["kappa0"].transpose("t", "s").interp(s=MIDPOINT).values,
    }
    cc_arrays, scalars, lags = _cross_correlation_profiles(run)
    arrays.update(cc_arrays)
    power = waves.curvature_power_spectrum(run).transpose("s", "f")
    freqs = power["f"].values if freqs is None else freqs
    arrays["power"] = power.interp(f=freqs).values
    amp = waves.amplitude(run, estimator=estimator)
    arrays["A_profile"] = amp.profile.values
    scalars.update(A_mean=amp.mean, A_std=amp.std)
    lam_arrays, lam_scalars, reason = _wavelength_profiles(run, s, s_cut)
    arrays.update(lam_arrays)
    scalars.update(lam_scalars)
    arrays["kappa_last"] = kappa.values[last]
    return arrays, scalars, reason, lags, freqs


def _collect_profiles(ex: xr.Dataset, last: np.ndarray, s_cut: float, estimator: str) -> dict[str, Any]:
    """:func:`_run_profiles` of every point of the example sweep; failed points give None arrays, NaN scalars.

    The lag axis is the last successful run's, the frequency axis the first one's (empty if none ran).
    """
    s = np.asarray(ex["s"].values, dtype=float)
    arrays: dict[str, list] = {k: [] for k in _PROFILE_ARRAYS}
    scalars: dict[str, list] = {k: [] for k in (*_PROFILE_SCALARS, "a", "b")}
    reasons, lags, freqs = [], None, None
    for i in range(ex.sizes["point"]):
        scalars["a"].append(_point_value(ex, "a", i))
        scalars["b"].append(_point_value(ex, "b", i))
        if not _point_ok(ex, i):
            reasons.append("simulation failed")
            for key in arrays:
                arrays[key].append(None)
            for key in _PROFILE_SCALARS:
                scalars[key].append(np.nan)
            continue
        run_arrays, run_scalars, reason, lags, freqs = _run_profiles(
            _single_run(ex, i), s, last, freqs, s_cut, estimator
        )
        for key in arrays:
            arrays[key].append(run_arrays[key])
        for key in _PROFILE_SCALARS:
            scalars[key].append(run_scalars[key])
        reasons.append(reason)
    return {
        "arrays": arrays,
        "scalars": scalars,
        "reasons": reasons,
        "lags": lags if lags is not None else np.zeros(0),
        "freqs": freqs if freqs is not None else np.zeros(0),
    }


def _add_profile_arrays(out: xr.Dataset, arrays: Mapping[str, list], estimator: str) -> None:
    """The per-point curves and maps, NaN for a failed point (shapes from the product's coordinates)."""
    n_t, n_s, n_lag, n_f, n_last = (out.sizes[d] for d in ("t", "s", "lag", "f", "t_last"))

    def stack(key, shape):
        return np.stack([np.asarray(v, dtype=float) if v is not None else np.full(shape, np.nan) for v in arrays[key]])

    out["kappa_mid"] = (("point", "t"), stack("kappa_mid", n_t), var_attrs("body curvature κ(0.5, t) L0"))
    out["kappa0_mid"] = (("point", "t"), stack("kappa0_mid", n_t), var_attrs("preferred curvature κ0(0.5, t) L0"))
    out["cc_mid"] = (("point", "lag"), stack("cc_mid", n_lag), var_attrs("normalised cross-correlation at s = 0.5"))
    out["cc_map"] = (
        ("point", "s", "lag"),
        stack("cc_map", (n_s, n_lag)),
        var_attrs("normalised cross-correlation CC(s, Δt_lag) (Eqs. 4.1-4.3, E16)"),
    )
    out["power"] = (
        ("point", "s", "f"),
        stack("power", (n_s, n_f)),
        var_attrs("curvature power spectrum |κ̂(s, f)|² L0² (t ≥ 1)"),
    )
    out["A_profile"] = (
        ("point", "s"),
        stack("A_profile", n_s),
        var_attrs(f"curvature amplitude A(s) L0 ({estimator})"),
    )
    out["lam_profile"] = (("point", "s"), stack("lam_profile", n_s), var_attrs("wavelength λ(s) / L0"))
    out["t_fit"] = (("point", "s"), stack("t_fit", n_s), var_attrs("spline t(s) through the aligned isolines / T"))
    out["kappa_last"] = (
        ("point", "t_last", "s"),
        stack("kappa_last", (n_last, n_s)),
        var_attrs("body curvature κ L0 in the last period"),
    )


def _add_zero_points(out: xr.Dataset, arrays: Mapping[str, list]) -> None:
    """The zero-curvature points of the last-period kymograms, padded along ``zero`` (isoline −1 = padding)."""
    for key, long_name in (
        ("zero_t", "time of a zero-curvature point / T"),
        ("zero_s", "body position of a zero-curvature point / L0"),
        ("zero_t_aligned", "aligned time of a zero-curvature point / T"),
        ("zero_isoline", "isoline of a zero-curvature point (-1 = noise or padding)"),
    ):
        fill = -1.0 if key == "zero_isoline" else np.nan
        out[key] = (
            ("point", "zero"),
            _pad([v if v is not None else np.zeros(0) for v in arrays[key]], fill),
            var_attrs(long_name),
        )


def _add_profile_scalars(out: xr.Dataset, scalars: Mapping[str, list], reasons: list, s_cut: float) -> None:
    """Ā, σA, λ̄, σλ (up to ``s_cut``) and the phase lags per point, with why λ̄ is NaN where it is."""
    for key, long_name, units in (
        ("A_mean", "body-mean amplitude Ā L0", "1"),
        ("A_std", "amplitude spread σA L0", "1"),
        ("lam_mean", f"anterior mean wavelength λ̄ (s ≤ {s_cut:g})", "1"),
        ("lam_std", f"anterior wavelength spread σλ (s ≤ {s_cut:g})", "1"),
        ("phase_lag_mid", "phase lag φ at s = 0.5", "rad"),
        ("lag_max_mid", "time lag of maximum correlation at s = 0.5 / T", "1"),
        ("phase_lag_mean", "mean phase lag φ̄", "rad"),
        ("phase_lag_std", "phase-lag spread σφ", "rad"),
    ):
        out[key] = ("point", np.array(scalars[key], dtype=float), var_attrs(long_name, units))
    out["wavelength_note"] = ("point", np.array(reasons, dtype=object), var_attrs("why λ̄ is NaN (empty if it is not)"))


def example_profiles(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Everything Figs 4.2A–D, 4.3A–D and 4.4A–D plot for the example runs (input ``examples``).

    The input is a point sweep with fields (dims ``point``, ``t``, ``s``).  Per point:
    κ(0.5, t), κ0(0.5, t); CC(Δt_lag) at s = 0.5 and its peak; the CC(s, Δt_lag) map; the
    κ power spectrum P(s, f); A(s), Ā, σA (estimator ``amplitude_estimator``, "max" = thesis code,
    E14); the last-period κ kymogram with its zero-curvature points, their aligned times and
    the spline t(s); λ(s), λ̄, σλ with the cutoff ``s_cut`` (0.7, the text's value for Fig 4.4,
    E15).  Failed points are all NaN (attr ``n_failed``).
    """
    ex = inputs["examples"]
    s_cut = float(options.get("s_cut", FIG_4_4_S_CUT))
    estimator = str(options.get("amplitude_estimator", "max"))
    t = np.asarray(ex["t"].values, dtype=float)
    s = np.asarray(ex["s"].values, dtype=float)
    n = ex.sizes["point"]
    last = t >= t[-1] - waves.PERIOD - 1e-9
    got = _collect_profiles(ex, last, s_cut, estimator)
    out = xr.Dataset(
        coords={
            "point": np.arange(n),
            "t": ("t", t, var_attrs("time t / T")),
            "s": ("s", s, var_attrs("arc length s / L0")),
            "lag": ("lag", got["lags"], var_attrs("time lag Δt_lag / T")),
            "f": ("f", got["freqs"], var_attrs("frequency f / f0")),
            "t_last": ("t_last", t[last], var_attrs("time t / T in the last period")),
        }
    )
    out["a"] = ("point", np.array(got["scalars"]["a"]), var_attrs("fluid response time a"))
    out["b"] = ("point", np.array(got["scalars"]["b"]), var_attrs("internal damping time b"))
    _add_profile_arrays(out, got["arrays"], estimator)
    _add_zero_points(out, got["arrays"])
    _add_profile_scalars(out, got["scalars"], got["reasons"], s_cut)
    A0, lam0 = gait(ex)
    out.attrs.update(
        A0=float(A0),
        lam0=float(lam0),
        s_cut=s_cut,
        amplitude_estimator=estimator,
        n_failed=int(sum(not _point_ok(ex, i) for i in range(n))),
    )
    return out


def regime_snapshots(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig 4.7: centrelines at ``n_snapshots`` (6) equally spaced times of the last period per regime point.

    Input ``points``: the dependent sweep of :func:`regime_points` (dims ``point``, ``t``, ``s``,
    with ``label``).  Also the measures the headline checks: the transverse half-width of the
    body (time mean over the last period of half the spread of r·e2 over s), the net centroid
    displacement over the run, and the amplitude ratio ends/middle, ½(A(0.1) + A(0.9))/A(0.5).
    """
    pts = inputs["points"]
    n_snap = int(options.get("n_snapshots", N_SNAPSHOTS))
    t = np.asarray(pts["t"].values, dtype=float)
    s = np.asarray(pts["s"].values, dtype=float)
    times = t[-1] - waves.PERIOD + waves.PERIOD * np.arange(n_snap) / n_snap
    idx = np.array([int(np.argmin(np.abs(t - tk))) for tk in times])
    last = t >= t[-1] - waves.PERIOD - 1e-9
    n = pts.sizes["point"]
    labels = [str(v) for v in (pts["label"].values if "label" in pts.variables else range(n))]
    r2 = np.full((n, n_snap, len(s)), np.nan)
    r3 = np.full((n, n_snap, len(s)), np.nan)
    half_width, displacement, end_ratio = (np.full(n, np.nan) for _ in range(3))
    A_profile = np.full((n, len(s)), np.nan)
    for i in range(n):
        if not _point_ok(pts, i):
            continue
        run = _single_run(pts, i)
        x2 = run["r2"].transpose("t", "s").values
        x3 = run["r3"].transpose("t", "s").values
        r2[i], r3[i] = x2[idx], x3[idx]
        half_width[i] = 0.5 * float(np.mean(np.ptp(x2[last], axis=1)))
        R = kinematics.centroid(x2, x3, s)
        displacement[i] = float(np.hypot(*(R[-1] - R[0])))
        amp = waves.amplitude(run)
        A_profile[i] = amp.profile.values
        A_at = amp.profile.interp(s=[0.1, MIDPOINT, 0.9]).values
        end_ratio[i] = 0.5 * (A_at[0] + A_at[2]) / A_at[1]
    out = xr.Dataset(
        coords={"point": np.arange(n), "snapshot": np.arange(n_snap), "s": ("s", s, var_attrs("arc length s / L0"))}
    )
    out["label"] = ("point", np.array(labels, dtype=object), var_attrs("regime of the point"))
    out["a"] = ("point", np.array([_point_value(pts, "a", i) for i in range(n)]), var_attrs("fluid response time a"))
    out["b"] = ("point", np.array([_point_value(pts, "b", i) for i in range(n)]), var_attrs("internal damping time b"))
    out["t_snapshot"] = ("snapshot", t[idx], var_attrs("time of the snapshot t / T"))
    out["r2"] = (("point", "snapshot", "s"), r2, var_attrs("centreline r·e2 / L0"))
    out["r3"] = (("point", "snapshot", "s"), r3, var_attrs("centreline r·e3 / L0"))
    out["A_profile"] = (("point", "s"), A_profile, var_attrs("curvature amplitude A(s) L0 (max over the last period)"))
    out["half_width"] = ("point", half_width, var_attrs("transverse half-width of the body, last-period mean / L0"))
    out["displacement"] = ("point", displacement, var_attrs("net centroid displacement over the run / L0"))
    out["end_ratio"] = ("point", end_ratio, var_attrs("amplitude ends/middle ½(A(0.1) + A(0.9)) / A(0.5)"))
    out.attrs.update(n_failed=int(sum(not _point_ok(pts, i) for i in range(n))))
    return out
