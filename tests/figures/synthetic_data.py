"""Synthetic datasets (builders) with the shapes of the Chapter 3 input contracts (see
undulate.analysis.products.chapter3), and writers of the named input files of the Chapter 3 figures."""

import numpy as np
import xarray as xr

from undulate.analysis.products import chapter3 as analysis


def synthetic_showcase(T=5.0, dt=0.01, N=41, U=0.1, nan_tail=0, imbalance=1e-3):
    """A travelling-wave swimmer with prescribed kinematics and powers balanced up to a relative
    ``imbalance`` (the dissipation rate is off by that fraction, oscillating once a period)."""
    t = np.round(np.arange(0, T + dt / 2, dt), 10)
    s = np.linspace(0, 1, N)
    amp = 0.08 * (1 - np.exp(-4 * t))[:, None]
    phase = 2 * np.pi * (s[None, :] - t[:, None])
    r2 = amp * np.sin(phase) + 0.01 * np.sin(2 * np.pi * t)[:, None]
    r3 = s[None, :] - U * t[:, None]
    kappa = -amp * (2 * np.pi) ** 2 * np.sin(phase)
    kappa0 = 2 * np.pi * np.sin(phase)
    sigma2 = 1e-4 * np.cos(phase)
    sigma3 = 1e-5 * np.sin(2 * phase)
    u2 = np.gradient(r2, t, axis=0)
    u3 = np.gradient(r3, t, axis=0)
    W_dot = 1.0 + 0.3 * np.sin(4 * np.pi * t)
    V = 0.05 * np.sin(4 * np.pi * t)
    V_dot = 0.2 * np.pi * np.cos(4 * np.pi * t)
    D = -(W_dot - V_dot) * (1 + imbalance * np.sin(2 * np.pi * t))
    data = {
        "r2": (("t", "s"), r2),
        "r3": (("t", "s"), r3),
        "theta": (("t", "s"), 0 * r2),
        "kappa": (("t", "s"), kappa),
        "kappa0": (("t", "s"), kappa0),
        "sigma2": (("t", "s"), sigma2),
        "sigma3": (("t", "s"), sigma3),
        "u2": (("t", "s"), u2),
        "u3": (("t", "s"), u3),
        "omega": (("t", "s"), 0 * r2),
        "W_dot": ("t", W_dot),
        "D_I_dot": ("t", 0.3 * D),
        "D_F_dot": ("t", 0.7 * D),
        "V_dot": ("t", V_dot),
        "V": ("t", V),
        "U": ((), U),
        "W": ((), 1.0),
    }
    ds = xr.Dataset(data, coords={"t": t, "s": s}, attrs={"T": T, "dt": dt, "N": N, "k": 3, "status": "ok"})
    ds["R2"] = ("t", np.trapezoid(r2, s, axis=1))
    ds["R3"] = ("t", np.trapezoid(r3, s, axis=1))
    if nan_tail:
        for v in ("r2", "r3"):
            ds[v][-nan_tail:] = np.nan
    return ds


def synthetic_convergence(
    dts=(0.04, 0.02, 0.01, 0.005),
    Ns=(33, 65, 129),
    ks=(1, 2, 3),
    iterates=(1, 0),
    n_failed=0,
    single_reference=False,
    seed=0,
    space_error=3.0,
):
    """Errors ε ≈ C dt^k + D N^-2 + floor around U = 0.1, W = 1, R = (0, -0.5), D = ``space_error``."""
    rng = np.random.default_rng(seed)
    rows = []
    for it in iterates:
        for dt in dts:
            for N in Ns:
                for k in ks:
                    rows.append((dt, N, k, it, False))
        if not single_reference or it == iterates[0]:
            rows.append((min(dts) / 2, 2 * max(Ns), max(ks), it, True))
    dt, N, k, it, ref = (np.array(c) for c in zip(*rows))
    eps = (5.0 * (1 + 0.5 * (1 - it))) * dt**k + space_error / N**2.0 + 1e-7 * rng.uniform(0.5, 1.5, len(dt))
    eps = np.where(ref, 0.0, eps)
    sign = rng.choice([-1, 1], len(dt))
    U = 0.1 * (1 + sign * eps)
    W = 1.0 * (1 + eps)
    R2 = np.zeros(len(dt)) + 0.5 * eps / np.sqrt(2)
    R3 = -0.5 * (1 + eps / np.sqrt(2))
    status = np.array(["ok"] * len(dt), dtype=object)
    wall = 1.5e-4 * N / dt * np.where(it == 1, 1.6, 1.0) * (1 + 0.05 * k)
    bad = np.flatnonzero(~ref)[:: max(1, len(dt) // max(n_failed, 1))][:n_failed] if n_failed else []
    for i in bad:
        status[i] = "diverged"
        U[i] = W[i] = R2[i] = R3[i] = wall[i] = np.nan
    ds = xr.Dataset(
        {
            "U": ("point", U),
            "W": ("point", W),
            "R_final2": ("point", R2),
            "R_final3": ("point", R3),
            "wall_time_s": ("point", wall),
            "status": ("point", status.astype(str)),
        },
        coords={
            "point": np.arange(len(dt)),
            "dt": ("point", dt),
            "N": ("point", N),
            "k": ("point", k),
            "iterate": ("point", it),
            "is_reference": ("point", ref),
        },
        attrs={"sweep": "convergence", "config_hash": "synthetic"},
    )
    return ds


def synthetic_convergence_lines(
    dts=(1e-2, 5e-3, 1e-3, 5e-4, 1e-4),
    Ns=(125, 250, 500, 750, 1000),
    ks=(1, 2, 3, 4, 5),
    iterates=(1, 0),
    seed=0,
    space_error=3.0,
):
    """The layout of the configured S1 sweep: a Δt line at N = max(Ns), an N line at Δt = min(dts), and the
    reference at (min(dts), max(Ns), max(ks)), which lies on both lines (errors as in synthetic_convergence)."""
    full = synthetic_convergence(dts=dts, Ns=Ns, ks=ks, iterates=iterates, seed=seed, space_error=space_error)
    dt, N = full["dt"].values, full["N"].values
    on_lines = ~full["is_reference"].values & (np.isclose(N, max(Ns)) | np.isclose(dt, min(dts)))
    sweep = full.isel(point=np.flatnonzero(on_lines))
    ref = np.isclose(sweep["dt"], min(dts)) & np.isclose(sweep["N"], max(Ns)) & (sweep["k"] == max(ks))
    sweep = sweep.assign_coords(point=np.arange(sweep.sizes["point"]), is_reference=("point", ref.values))
    for name in ("U", "W", "R_final2", "R_final3"):  # the reference is exact: its error against itself is 0
        exact = {"U": 0.1, "W": 1.0, "R_final2": 0.0, "R_final3": -0.5}[name]
        sweep[name] = sweep[name].where(~sweep["is_reference"], exact)
    return sweep


def write_showcase_inputs(tmp_path, run=None) -> dict:
    """``{input name: path}`` of the showcase figures: the run and its ``showcase_energy`` product."""
    run = synthetic_showcase() if run is None else run
    paths = {"showcase": tmp_path / "showcase.nc", "showcase_energy": tmp_path / "showcase_energy.nc"}
    run.to_netcdf(paths["showcase"])
    analysis.showcase_energy({"showcase": run}, {}).to_netcdf(paths["showcase_energy"])
    return paths


def write_convergence_inputs(tmp_path, sweep) -> dict:
    """``{input name: path}`` of the convergence figures: the sweep and its ``convergence`` product."""
    paths = {"convergence": tmp_path / "convergence.nc", "convergence_analysis": tmp_path / "convergence_analysis.nc"}
    sweep.to_netcdf(paths["convergence"])
    analysis.convergence({"convergence": sweep}, {}).to_netcdf(paths["convergence_analysis"])
    return paths
