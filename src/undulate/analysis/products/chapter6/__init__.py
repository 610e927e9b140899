"""Chapter 6 and Appendix A analysis products: C. elegans (thesis §6.2, App. A.3–A.4).

Registry-facing compute functions, ``compute(inputs, options) -> xr.Dataset`` (see
``undulate.pipeline.catalogue.chapter6`` for their ids and inputs), one module per product of the
chapter (``fang_yen_fits``, ``c_elegans_water``, ``material_inference``, ``gait``) and one for the
appendix (``appendix``), over ``shared``; this package re-exports them:

* :func:`fits` — Fig 6.1: the sigmoid fits of Eq. 6.1 with standard errors and µ̄_ip;
* :func:`water` — Fig 6.2: the water map (S6) with its regime lines, the characteristic
  operating point from the physical parameters, f_max, f_min(β), the β upper bound and the
  MET lower bound along the frequency line (S6_diag);
* :func:`inference` — Fig 6.3: D_I/D(µ) per body (S8), µ_ip, the log-error map and the
  constant-η manifold;
* :func:`gait_transition` — Fig 6.4: fastest and optimal waveforms against µ (S9) with the
  angles of attack at them and the experimental fits;
* :func:`geometric` — Fig A.1 (analytic);
* :func:`shape_water` — Fig A.2: fastest and most cost-effective waveform in water (S7);
* :func:`drag_fit` — Fig A.3: speed against µ per Kc (S10) and the least-squares Kc.

Their headline rows: :mod:`undulate.analysis.expectations.chapter6` and ``.appendix``.

Options are documented per function with their defaults (docs/CHOICES.md, Chapter 6 lists the
choices and the thesis passages behind them); unknown options are an error.
"""

from __future__ import annotations

from .appendix import DRAG_DEFAULTS, GEOMETRIC_DEFAULTS, SHAPE_DEFAULTS, drag_fit, geometric, shape_water
from .c_elegans_water import OBSERVED_BANDS, WATER_DEFAULTS, characteristic_point, water
from .fang_yen_fits import FITS_DEFAULTS, fits
from .gait import GAIT_DEFAULTS, gait_transition
from .material_inference import INFERENCE_DEFAULTS, inference

__all__ = [
    "fits",
    "water",
    "inference",
    "gait_transition",
    "geometric",
    "shape_water",
    "drag_fit",
    "OBSERVED_BANDS",
    "characteristic_point",
    "FITS_DEFAULTS",
    "WATER_DEFAULTS",
    "INFERENCE_DEFAULTS",
    "GAIT_DEFAULTS",
    "GEOMETRIC_DEFAULTS",
    "SHAPE_DEFAULTS",
    "DRAG_DEFAULTS",
]
