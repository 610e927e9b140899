"""``results/tables/uncertainty.{csv,md}``: the rows of the uncertainty product against the thesis's numbers."""

from __future__ import annotations

import math
from typing import Any

import xarray as xr
from scipy.stats import t as student_t

from ..regimes import REGIME_UPPER
from .intervals import percentile_interval

__all__ = ["THESIS", "table_rows", "format_interval", "render_table"]


#: the thesis's numbers (§6.2, Fig 6.3, App. A.4.2) for the table
THESIS = {
    "log10_mu_ip_mean": -0.143,
    "f_c": 1.71,
    "lam_c": 1.46,
    "A_c": 2.94,
    "log10_E_at_xi": 5.42,
    "log10_xi_at_E": -1.7,
    "log10_eta": 3.35,
    "B_tilde": 1.84e-15,
    "Kc_low": 3.25,
    "Kc_high": 4.0,
    "level_A_low": 0.3,
    "level_A_high": 0.6,
}


def _interval(values, level) -> tuple[float, float]:
    lo, hi = percentile_interval(values, level)
    return float(lo), float(hi)


class _Rows:
    """The table being built: each row carries its ``level`` interval and, from samples, the 68 % one."""

    def __init__(self, level: float):
        self.level = level
        self.rows: list[dict[str, Any]] = []

    def add(self, quantity, thesis, reproduced, lo, hi, method, units="1", samples=None) -> None:
        """A row with a given interval [lo, hi]; the 68 % interval from ``samples`` when there are any."""
        lo68, hi68 = _interval(samples, 0.68) if samples is not None else (math.nan, math.nan)
        self.rows.append(
            {
                "quantity": quantity,
                "thesis": float(thesis),
                "reproduced": float(reproduced),
                "low": float(lo),
                "high": float(hi),
                "low_68": lo68,
                "high_68": hi68,
                "method": method,
                "units": units,
            }
        )

    def boot(self, quantity, thesis, reproduced, samples, method, units="1") -> None:
        """A row whose intervals are the percentile intervals of ``samples``."""
        self.add(quantity, thesis, reproduced, *_interval(samples, self.level), method, units, samples=samples)


def _rows_inflection_points(t: _Rows, ds: xr.Dataset, boot: str, pct: str, nu: int, ip_dof: float) -> None:
    """Rows of step 1: each fit's inflection point b (Eq. 6.1) and their mean log10 µ̄_ip (§6.2), both methods."""
    symbol = {"wavelength": "λ", "frequency": "f", "amplitude": "A"}
    for q in ds["quantity"].values:
        e = ds.sel(quantity=q)
        t.boot(
            f"log10 µ_ip of the {symbol[str(q)]} fit (b)",
            math.nan,
            e["estimate"].sel(parameter="b"),
            e["param_samples"].sel(parameter="b").values,
            boot,
        )
        t.add(
            f"log10 µ_ip of the {symbol[str(q)]} fit (b), covariance",
            math.nan,
            e["estimate"].sel(parameter="b"),
            e["wald_low"].sel(parameter="b"),
            e["wald_high"].sel(parameter="b"),
            f"covariance × t_{nu}, {pct}",
        )
    t.boot(
        "log10 µ̄_ip [Pa s]", THESIS["log10_mu_ip_mean"], ds["log10_mu_ip_mean"], ds["log10_mu_ip_samples"].values, boot
    )
    t.add(
        "log10 µ̄_ip [Pa s], covariance",
        THESIS["log10_mu_ip_mean"],
        ds["log10_mu_ip_mean"],
        ds["log10_mu_ip_wald_low"],
        ds["log10_mu_ip_wald_high"],
        f"covariance × t (Welch–Satterthwaite ν = {ip_dof:.1f}), {pct}",
    )


def _rows_water_gait(t: _Rows, ds: xr.Dataset, boot: str, pct: str, nu: int, level: float) -> None:
    """Rows of step 1d: f_c, λ_c, A_c (Eq. 6.1 at µ0, Fig 6.3), bootstrap and delta method × t."""
    k = float(student_t.ppf((1 + level) / 2, nu))
    for name, units, label in (
        ("f_c", "Hz", "f_c = f_fit(µ0) [Hz]"),
        ("lam_c", "L0", "λ_c = λ_fit(µ0) [L0]"),
        ("A_c", "1/L0", "A_c = A_fit(µ0) [1/L0]"),
    ):
        t.boot(label, THESIS[name], ds[name], ds[f"{name}_samples"].values, boot, units)
        t.add(
            label + ", covariance",
            THESIS[name],
            ds[name],
            float(ds[name]) - k * float(ds[f"{name}_stderr"]),
            float(ds[name]) + k * float(ds[f"{name}_stderr"]),
            f"delta method × t_{nu}, {pct}",
            units,
        )


def _rows_material(t: _Rows, ds: xr.Dataset) -> None:
    """Rows of step 2: E at ξ, ξ at E, η of the zero-error manifold (first order, resimulated) and B̃ = η I."""
    n_res = ds.sizes["resample"] - 1
    xi_s, E_s = ds.attrs.get("xi_slice", 1e-2), ds.attrs.get("E_slice", 1e5)
    for key, label, thesis in (
        ("log10_E_at_xi", f"log10 E [Pa] at ξ = {xi_s:g} s", THESIS["log10_E_at_xi"]),
        ("log10_xi_at_E", f"log10 ξ [s] at E = {E_s:g} Pa", THESIS["log10_xi_at_E"]),
        ("log10_eta", "log10 η [Pa s] (constant-η manifold)", THESIS["log10_eta"]),
    ):
        t.boot(
            label,
            thesis,
            ds[f"nominal_{key}"],
            ds[f"first_{key}"].values,
            "first order: µ̄_ip samples on the S8 map of the nominal gait",
        )
        if n_res:
            resim = ds[f"resim_{key}"].values
            t.boot(
                label + f", first order, the {n_res} resimulated samples",
                thesis,
                ds[f"nominal_{key}"],
                ds[f"paired_first_{key}"].values[:-1],
                "first order, same samples as the next row",
            )
            t.boot(
                label + ", resimulated",
                thesis,
                resim[-1],
                resim[:-1],
                f"second order: S8 (E, ξ) grid resimulated with {n_res} sampled gaits at µ̄_ip* "
                f"(paired shift against first order {float(ds[f'second_order_shift_{key}']):+.3f} ± "
                f"{float(ds[f'second_order_shift_sd_{key}']):.3f} (sd) beyond the method offset "
                f"{float(ds[f'method_offset_{key}']):+.3f} of the nominal gait)",
            )
    moment = float(ds["second_moment"])  # I = π R⁴/4
    t.boot(
        "B̃ = η I [N m² s]",
        THESIS["B_tilde"],
        10 ** float(ds["nominal_log10_eta"]) * moment,
        10 ** ds["first_log10_eta"].values * moment,
        "first order, from log10 η",
        "N m2 s",
    )


def _rows_regime(t: _Rows, ds: xr.Dataset, pct: str) -> None:
    """Rows of step 3: P(regime I) and the signed distance to the I|II line for each regime case."""
    for j, case in enumerate(ds["regime_case"].values):
        note = str(ds["regime_case_note"].values[j])
        t.add(
            f"P(regime I) [{case}]",
            math.nan,
            ds["P_regime_I"].values[j],
            math.nan,
            math.nan,
            f"fraction of (a_c, b_c) samples with U/Umax ≥ {ds.attrs.get('upper', REGIME_UPPER):g} "
            f"({float(ds['off_map_fraction'].values[j]):.1%} off the map); {note}",
        )
        t.boot(
            f"distance to the I|II line [decades] [{case}]",
            math.nan,
            ds["distance_c"].values[j],
            ds["distance_samples"].values[j],
            f"signed (> 0 in I), {pct} percentile; {note}",
            "decades",
        )


def _rows_transition(t: _Rows, ds: xr.Dataset, boot: str, pct: str) -> None:
    """Rows of step 4: Kc three ways (App. A.4.2) and the U/Umax range of the measured amplitude (Fig 6.4)."""
    t.boot(
        "Kc (least squares)",
        math.nan,
        ds["Kc_best"],
        ds["Kc_samples"].values,
        f"parametric bootstrap of the speeds with the model scaled by each f sample, {pct} percentile",
    )
    t.boot(
        "Kc (least squares), speeds only",
        math.nan,
        ds["Kc_best"],
        ds["Kc_noise_samples"].values,
        f"parametric bootstrap of the speeds, {pct} percentile",
    )
    t.add(
        "Kc (least squares), profile F-test",
        math.nan,
        ds["Kc_best"],
        ds["Kc_low"],
        ds["Kc_high"],
        f"S(Kc) ≤ S_min (1 + F_1,n-1/(n-1)), {pct} (drag_ratio_fit)",
    )
    t.boot(
        "lowest U/Umax of the measured A",
        THESIS["level_A_low"],
        ds["level_A_low"],
        ds["level_A_low_samples"].values,
        boot + " of the A fit",
    )
    t.boot(
        "highest U/Umax of the measured A",
        THESIS["level_A_high"],
        ds["level_A_high"],
        ds["level_A_high_samples"].values,
        boot + " of the A fit",
    )


def table_rows(ds: xr.Dataset, level: float, nu: int, ip_dof: float) -> list[dict[str, Any]]:
    """Rows (quantity, thesis, reproduced, low, high, method) of ``results/tables/uncertainty``."""
    pct = f"{level:.0%}"
    boot = f"parametric bootstrap ({ds.sizes['sample']} samples, noise redrawn), {pct} percentile"
    t = _Rows(level)
    _rows_inflection_points(t, ds, boot, pct, nu, ip_dof)
    _rows_water_gait(t, ds, boot, pct, nu, level)
    _rows_material(t, ds)
    _rows_regime(t, ds, pct)
    _rows_transition(t, ds, boot, pct)
    return t.rows


def _fmt(value: float) -> str:
    if value == math.inf:
        return "beyond grid (+)"
    if value == -math.inf:
        return "beyond grid (−)"
    if not math.isfinite(value):
        return "–"
    return f"{value:.3g}" if abs(value) < 1e-2 or abs(value) >= 1e4 else f"{value:.3f}"


def format_interval(low: float, high: float) -> str:
    """ "[low, high]" with grid-censored ends spelt out; "–" when there is no interval."""
    low, high = float(low), float(high)
    return "–" if math.isnan(low) or math.isnan(high) else f"[{_fmt(low)}, {_fmt(high)}]"


def render_table(ds: xr.Dataset) -> tuple[str, str]:
    """(csv, markdown) text of the table rows stored in an :func:`uncertainty` product."""
    import csv
    import io

    keys = ("quantity", "thesis", "reproduced", "low", "high", "low_68", "high_68", "method", "units")
    rows = [
        {
            k: ds[f"row_{k}"].values[i].item()
            if hasattr(ds[f"row_{k}"].values[i], "item")
            else ds[f"row_{k}"].values[i]
            for k in keys
        }
        for i in range(ds.sizes["row"])
    ]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(keys), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    level = float(ds.attrs.get("level", 0.95))
    md = [
        f"| quantity | thesis | reproduced | {level:.0%} interval | 68% interval | method |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        md.append(
            f"| {r['quantity']} | {_fmt(float(r['thesis']))} | {_fmt(float(r['reproduced']))} | "
            f"{format_interval(r['low'], r['high'])} | {format_interval(r['low_68'], r['high_68'])} | "
            f"{r['method']} |"
        )
    cost = (
        f"\nCost: {ds.attrs.get('cpu_time_s')} s of CPU for the product; its {ds.attrs.get('resim_runs')} "
        f"resimulated runs (dependent sweep S8_resim) took {ds.attrs.get('resim_cpu_s')} s of CPU when simulated "
        f"({ds.attrs.get('resim_cpu_per_run_s')} s each; {ds.attrs.get('resim_failed')} failed; the sweep's last "
        f"job simulated {ds.attrs.get('resim_simulated')} points and reused {ds.attrs.get('resim_reused')} from "
        f"the point store); S8 grid {ds.attrs.get('grid_S8')}, {ds.attrs.get('numerics')}.\n"
    )
    return buffer.getvalue(), "\n".join(md) + "\n" + cost
