"""Sigmoid fits of the C. elegans gait against viscosity (Fang-Yen et al. 2010; thesis §6.1, Eq. 6.1).

Each gait quantity y ∈ {λ/L0, f [Hz], A·L0} is fitted as a function of x = log10(µ / Pa s) by
y = a / (1 + exp(−c (x − b))) + d, so that the inflection point is µ_ip = 10^b Pa s.  The
amplitude fit is seeded with (3.95, 0.12, 2.13, 2.94) as in the thesis code; λ and f start from
scipy's default (all ones).  FIGURES.md §2 (Fig 6.1) lists the parameters this reproduces.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import curve_fit

__all__ = ["SigmoidFit", "load_fang_yen", "fit_fang_yen", "gait_at_viscosity", "sigmoid", "data_path"]

_SEEDS = {"wavelength": None, "frequency_Hz": None, "amplitude": (3.95, 0.12, 2.13, 2.94)}


def sigmoid(x, a, b, c, d):
    """a / (1 + exp(−c (x − b))) + d (Eq. 6.1 with α = −c and µ_ip = 10^b)."""
    return a / (1.0 + np.exp(-c * (np.asarray(x, dtype=float) - b))) + d


@dataclass(frozen=True)
class SigmoidFit:
    quantity: str
    a: float
    b: float
    c: float
    d: float

    def __call__(self, log10_mu):
        return sigmoid(log10_mu, self.a, self.b, self.c, self.d)

    @property
    def log10_mu_inflection(self) -> float:
        return self.b


def data_path(name: str = "fang_yen_2010.csv") -> Path:
    """The project's ``data/`` file (override the folder with $UNDULATE_DATA)."""
    folder = Path(os.environ.get("UNDULATE_DATA", Path(__file__).resolve().parents[3] / "data"))
    path = folder / name
    if not path.exists():
        raise FileNotFoundError(f"{path} not found; set UNDULATE_DATA to the project's data/ folder")
    return path


def load_fang_yen(path: str | os.PathLike | None = None) -> dict[str, np.ndarray]:
    """Columns of the digitised Fang-Yen table (comment lines carry its provenance)."""
    path = Path(path) if path is not None else data_path()
    rows = [line.strip() for line in path.read_text(encoding="utf-8").splitlines()]
    rows = [line for line in rows if line and not line.startswith("#")]
    header = rows[0].split(",")
    values = np.array([[float(x) for x in line.split(",")] for line in rows[1:]])
    return {name: values[:, i] for i, name in enumerate(header)}


@functools.lru_cache(maxsize=4)
def fit_fang_yen(path: str | None = None) -> dict[str, SigmoidFit]:
    """Least-squares sigmoid fits of wavelength, frequency and amplitude against log10 µ [Pa s]."""
    data = load_fang_yen(path)
    x = data["log10_mu_mPas"] - 3.0
    fits = {}
    for quantity, seed in _SEEDS.items():
        params, _ = curve_fit(sigmoid, x, data[quantity], p0=seed, maxfev=20000)
        fits[quantity] = SigmoidFit(quantity, *map(float, params))
    return fits


def gait_at_viscosity(mu: float) -> dict[str, float]:
    """f [Hz], λ0 [L0] and A0 [1/L0] of the fitted C. elegans gait at viscosity ``mu`` [Pa s]."""
    if not mu > 0:
        raise ValueError(f"viscosity must be > 0 Pa s, got {mu!r}")
    fits = fit_fang_yen()
    x = float(np.log10(mu))
    return {"f": float(fits["frequency_Hz"](x)), "lam0": float(fits["wavelength"](x)), "A0": float(fits["amplitude"](x))}
