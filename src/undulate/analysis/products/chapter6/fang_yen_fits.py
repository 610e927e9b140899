"""Fig 6.1: the sigmoid fits (Eq. 6.1) of the Fang-Yen gait data (analysis ``fang_yen_fits``)."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np
import xarray as xr

from ...defaults import with_defaults
from ...experiments import load_fang_yen
from ...fang_yen import fit_fang_yen, fits_dataset
from ...inference import crossing
from ...labels import var_attrs

__all__ = ["FITS_DEFAULTS", "fits"]


FITS_DEFAULTS = {"seeds": None, "log10_mu_range": [-3.5, 1.7], "n_curve": 261}


def fits(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig 6.1: the Eq. 6.1 fits of the Fang-Yen data (input ``data``: the data file's Path).

    Options: ``seeds`` ({quantity: [a, b, c, d] or null}; default: the thesis code's, E38),
    ``log10_mu_range`` and ``n_curve`` (the µ grid of the drawn curves).
    Adds the sigmoid fractions (y − d)/a of λ and A (Fig 6.1B on axes spanning each transition)
    and the viscosity at which the two fractions meet.
    """
    opt = with_defaults(FITS_DEFAULTS, options, "fits")
    path = inputs.get("data")
    fitted = fit_fang_yen(path, opt["seeds"])
    lo, hi = opt["log10_mu_range"]
    ds = fits_dataset(load_fang_yen(path), fitted, np.linspace(lo, hi, int(opt["n_curve"])))
    x = np.log10(ds["mu_curve"].values)
    fractions = {}
    for q in ("wavelength", "amplitude"):
        fit = fitted[q]
        fractions[q] = (fit(x) - fit.d) / fit.a
        ds[f"{q}_fraction"] = (
            "mu_curve",
            fractions[q],
            var_attrs(f"{q} fit as a fraction of its transition, (y - d)/a"),
        )
    # where the transitions of λ and A meet (Fig 6.1B: "the curves cross near that line")
    log10_cross = crossing(x, fractions["wavelength"] - fractions["amplitude"], level=0.0)
    ds["log10_mu_cross"] = ((), log10_cross, var_attrs("log10(mu / Pa s) where the lambda and A fractions are equal"))
    ds["f_at_cross"] = ((), float(fitted["frequency"](log10_cross)), var_attrs("fitted frequency there", "Hz"))
    ds.attrs["seeds"] = str(opt["seeds"])
    return ds
