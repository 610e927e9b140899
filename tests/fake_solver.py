"""A tiny stand-in for ``undulate.model.solver.simulate_batch`` used by the pipeline tests.

It returns results instantly and deterministically from the parameters, so the tests
exercise sweeps, caching, aggregation and the Snakemake workflow without the solver.
Points with ``A0 == 0`` "diverge".  Importing it registers it as the simulator
``fake_solver:simulate_batch``; Snakemake jobs import it because the tests name it in
``$UNDULATE_PLUGINS``.  Every call is appended to the file named by
``$FAKE_SOLVER_LOG`` (one line per simulated point), so tests can count simulations
across Snakemake job processes.
"""

from __future__ import annotations

import math
import os

import numpy as np
import xarray as xr


class FakeResult:
    def __init__(self, params):
        self.params = params
        self.status = "ok"
        self.message = ""

    def scalars(self):
        p = self.params
        return {
            "U": 0.1 * p.a / (1 + p.a) + 1e-3 * p.k,
            "U_pca": 0.1,
            "W": 1.0 + p.b,
            "D_I": -0.5,
            "D_F": -0.5,
            "V_change": 0.0,
            "R_final2": 0.01 * p.N,
            "R_final3": 0.5 - 0.1 * p.dt,
            "power_balance_error": 1e-2,
            "energy_balance_error": 1e-3,
            "wall_time_s": 0.01,
            "retries": 0,
            "dt_used": p.dt,
            "N_used": p.N,
            "t_reached": p.T,
            "status": self.status,
            "message": self.message,
        }

    def to_dataset(self, fields=True):
        p = self.params
        t = np.round(np.arange(0.0, p.T + p.dt_report / 2, p.dt_report), 12)
        s = np.linspace(0.0, 1.0, p.N)
        kappa = np.sin(2 * np.pi * (s[None, :] - t[:, None])) * p.A0
        data = {
            "kappa": (("t", "s"), kappa, {"units": "1", "long_name": "curvature"}),
            "r2": (("t", "s"), 0 * kappa, {"units": "L0", "long_name": "r2"}),
            "r3": (("t", "s"), s[None, :] + 0 * kappa, {"units": "L0", "long_name": "r3"}),
            "R2": (("t",), 0 * t, {"units": "L0", "long_name": "centroid e2"}),
        }
        for key, value in self.scalars().items():
            if key not in ("status", "message"):
                data[key] = ((), float(value), {"units": "1", "long_name": key})
        ds = xr.Dataset(data, coords={"t": ("t", t), "s": ("s", s)})
        ds.attrs.update(status=self.status, message=self.message)
        return ds


class FakeFailure:
    def __init__(self, params):
        self.params = params
        self.status = "diverged"
        self.message = "fake divergence (A0 == 0)"
        self.t_reached = 0.5 * params.T

    def scalars(self):
        out = {k: math.nan for k in FakeResult(self.params).scalars() if k not in ("status", "message")}
        out.update(status=self.status, message=self.message, t_reached=self.t_reached, wall_time_s=0.01)
        return out


def simulate_batch(params_list):
    log = os.environ.get("FAKE_SOLVER_LOG")
    out = []
    for p in params_list:
        if log:
            with open(log, "a") as fh:
                fh.write(f"{p.N} {p.dt} {p.k} {p.iterate} {p.a} {p.b}\n")
        out.append(FakeFailure(p) if p.A0 == 0 else FakeResult(p))
    return out


def _register():
    from undulate.pipeline.jobs import register_simulator

    register_simulator("fake_solver:simulate_batch", simulate_batch)


_register()
