"""Beyond the thesis: error bars on the C. elegans conclusions of Chapter 6 (fits, inference, regime, Kc).

Chapter 6 draws its biological conclusions from eight digitised points per gait quantity
(Fang-Yen et al. 2010) fitted by the four-parameter sigmoid of Eq. 6.1, and states them without
uncertainty.  This module attaches an interval to each (docs/CHOICES.md, "Uncertainty of the
Chapter 6 conclusions"):

1. **Fits.**  Each Eq. 6.1 fit gets two answers: the covariance of the least-squares fit with a
   Student-t quantile on ν = n − 4 = 4 degrees of freedom (Wald-t), and a *parametric bootstrap
   with the noise level redrawn*: synthetic data y* = sigmoid(x; θ̂) + σ̃ ε with ε standard normal
   and σ̃² = s² ν / χ²_ν (s² = RSS/ν), refitted by a batched Levenberg–Marquardt
   (:func:`fit_sigmoid_batch`).  For a model linear in θ its percentile interval is exactly the
   t-interval, which a plain parametric bootstrap (σ̃ = s, normal quantiles) undercovers with
   four residual degrees of freedom; for the sigmoid it also carries the curvature of the model.
   The samples θ* are carried to the inflection points b, to log10 µ̄_ip (the mean of the three b,
   §6.2) and to f_c, λ_c, A_c (the fits at µ0).
2. **Propagation through the model.**  First order: the S8 map log10 µ_ip(E, ξ) of the nominal
   gait is held fixed and each sample's log10 µ̄_ip is solved on it for E at ξ = 10^-2 s, ξ at
   E = 10^5 Pa and log10 η of the constant-η line (the functions of
   :mod:`undulate.analysis.inference`).  Second order: the fitted gait enters S8 itself, so for a
   subset of the samples the bodies of the S8 (E, ξ) grid are resimulated at µ = µ̄_ip* with the
   sample's gait at that µ.  µ_ip(E, ξ) = µ̄_ip is the same condition as D_I/D(E, ξ; µ̄_ip) = ½, so
   the zero-error set is found along E and ξ at that one viscosity, instead of along µ for every
   body.  The runs are not made here: :func:`resimulation_points` lists them (the product
   ``uncertainty_resim_points``), the pipeline simulates them through its point store as the
   dependent sweep ``S8_resim`` (cached by point identity, so a rebuild reuses them), and
   :func:`uncertainty` reads that sweep back, checking that it holds exactly its cases.
3. **Regime.**  (a_c, b_c) = (τ f_c, ξ f_c) (Eq. 3.57) of each sample on the S6 regime map:
   P(regime I) and the signed distance (decades, > 0 inside regime I) to the I|II line, for ξ = 0.01 s
   with the inferred E (main row), the thesis's fixed body, ξ = 0.005 s (E6) and the other slenderness
   reading of the drag coefficients (E1) as separate rows.
4. **Kc and the gait transition.**  Kc: the same parametric bootstrap of the pooled speed data around
   the least-squares model, with the model speed U = U* f L0 scaled by each frequency sample;
   U/Umax range of the measured amplitude inside the Fig 6.4 band for each amplitude sample.

:func:`uncertainty` and :func:`resimulation_points` (:mod:`undulate.analysis.uncertainty.product`) are
the registry-facing products (``undulate.pipeline.catalogue.chapter6``);
:func:`table_rows` (:mod:`undulate.analysis.uncertainty.table`) turns it into
``results/tables/uncertainty.{csv,md}``.

One module per role: ``bootstrap`` (batched Eq. 6.1 fits and their bootstrap), ``intervals``, then one
per step (``gait_fits`` 1, ``propagation`` and ``resimulation`` 2, ``regime`` 3, ``transition`` 4),
``dataset`` (the product assembled), ``product`` and ``table``.  This package re-exports their public
names.
"""

from __future__ import annotations

from .bootstrap import N_PARAMETERS, bootstrap_fit, covariance_batch, fit_sigmoid_batch, sigmoid_gradient, sigmoid_rows
from .intervals import beyond, censored_crossing, percentile_interval, wald_interval, welch_dof
from .product import UNCERTAINTY_DEFAULTS, resimulation_points, uncertainty
from .propagation import log10_E_at_xi, propagate_map
from .regime import characteristic_ab, regime_probability, signed_distance
from .resimulation import CHECK_LABEL, POINT_PARAMETERS
from .table import format_interval, render_table, table_rows

__all__ = [
    "N_PARAMETERS",
    "sigmoid_rows",
    "fit_sigmoid_batch",
    "covariance_batch",
    "bootstrap_fit",
    "wald_interval",
    "percentile_interval",
    "censored_crossing",
    "beyond",
    "sigmoid_gradient",
    "welch_dof",
    "propagate_map",
    "log10_E_at_xi",
    "regime_probability",
    "signed_distance",
    "characteristic_ab",
    "resimulation_points",
    "POINT_PARAMETERS",
    "CHECK_LABEL",
    "uncertainty",
    "table_rows",
    "render_table",
    "format_interval",
    "UNCERTAINTY_DEFAULTS",
]
