"""Chapter 3 outputs: actuation, the showcase run and the convergence study (thesis §3.2–3.5)."""

from __future__ import annotations

from ..options import flag, integer, integers, mapping, real, reals, text
from . import Analysis, Figure, analysis, sweep

_DRAW = "undulate.figures.chapter3"
_COMPUTE = "undulate.analysis.products.chapter3"
#: showcase figures draw the analysis product and, for the kymograms and the video, the run's fields
SHOWCASE = {"showcase": sweep("showcase"), "showcase_energy": analysis("showcase_energy")}
#: convergence figures draw the analysis product; the sweep gives the sidecar its points and provenance
CONVERGENCE = {"convergence": sweep("convergence"), "convergence_analysis": analysis("convergence")}

ANALYSES = [
    Analysis(
        "showcase_energy",
        "Showcase run: kinematics, field maxima, power and energy balance (Figs 3.5-3.7)",
        f"{_COMPUTE}:showcase_energy",
        {"showcase": sweep("showcase")},
        chapter=3,
    ),
    Analysis(
        "convergence",
        "Convergence errors, slopes, saturation levels and runtimes (Figs 3.8-3.10)",
        f"{_COMPUTE}:convergence",
        {"convergence": sweep("convergence")},
        chapter=3,
    ),
    Analysis(
        "headline_ch3",
        "Headline numbers of Chapter 3",
        "undulate.analysis.expectations.chapter3:headline",
        {"showcase_energy": analysis("showcase_energy"), "convergence": analysis("convergence")},
        chapter=3,
    ),
]
DEPENDENT_SWEEPS: list = []
FIGURES = [
    Figure(
        "fig3_3",
        "3.3B",
        "Body waves for several shape factors c0",
        f"{_DRAW}.actuation:fig3_3",
        {},
        caption="Centrelines whose curvature is the preferred wave at t = 0 for c0 = 0.4 … 1.6 (λ0 = 1): "
        "shallow waves at small c0, Ω-like shapes at large c0.",
        chapter=3,
    ),
    Figure(
        "fig3_4",
        "3.4B",
        "Actuation mask",
        f"{_DRAW}.actuation:fig3_4",
        {},
        caption="Head and tail onset mask σH(s)σT(s) of Eq. 3.82 with s_H = 0.05, s_T = 0.95; the thesis code's "
        "width Δs = 0.01 (solid) against the text's 0.1, which leaves 38 % of the torque at the ends.",
        chapter=3,
    ),
    Figure(
        "fig3_5",
        "3.5",
        "Showcase swimmer: trajectories and velocities",
        f"{_DRAW}.showcase:fig3_5",
        SHOWCASE,
        caption="Centroid and midpoint trajectories, U(t) with mean U* ≈ 0.1, transverse body velocities and the "
        "centroid's transverse velocity (one order of magnitude below U).",
        chapter=3,
    ),
    Figure(
        "fig3_6",
        "3.6",
        "Showcase kymograms",
        f"{_DRAW}.showcase:fig3_6",
        SHOWCASE,
        caption="Kymograms of body curvature κ, preferred curvature κ0, shear σ2 and stretch σ3; the strains are "
        "orders of magnitude below κ, and κ vanishes at the masked ends.",
        chapter=3,
    ),
    Figure(
        "fig3_7",
        "3.7",
        "Showcase powers and energy balance",
        f"{_DRAW}.showcase:fig3_7",
        SHOWCASE,
        caption="Powers Ẇ, Ḋ, V̇ and the power-balance residual; energies over the last period and the "
        "energy-balance residual; ΔV(t) is back at 0 at the end of the period.  The title over each residual "
        "panel (B, D) gives its largest value against the thesis's O(1e-2) (power) and O(1e-3) (energy) and "
        "how many decades below it lies.  The residuals lie below the thesis's because the powers are "
        "evaluated in the same quadrature and BDF differences as the residual the solver zeroes, and the "
        "energies are accumulated at every time step (exact energy accounting), not recomputed from sampled "
        "fields.",
        chapter=3,
    ),
    Figure(
        "video3_1",
        "Video 3.1",
        "Showcase animation",
        f"{_DRAW}.showcase:video3_1",
        SHOWCASE,
        kind="video",
        caption="Animation of the showcase swimmer's centreline over the five simulated periods.",
        chapter=3,
    ),
    Figure(
        "fig3_8",
        "3.8",
        "Convergence with nonlinear iteration (Newton; thesis: Picard)",
        f"{_DRAW}.convergence:fig3_8",
        CONVERGENCE,
        caption="Errors in R, U and W against Δt (N = 1000) and N (Δt = 1e-4) per BDF order k, with Newton "
        "iteration and the exact Jacobian (thesis: Picard iteration).  Each fitted slope carries its r², the "
        "Δt panels' slopes in one block naming each k: first order for k = 1 and second order for k = 2 in "
        "time; in N at least second order, each quantity's slope printed on its panel (thesis: 1.00 and "
        "2.06–2.08 in time, 2.18 in space).  The N panels leave out the reference's own N (its error against "
        "itself is only the time error), as the fits do, and the fits leave out the points held at their "
        "order's Δt error (named on the panel; docs/CHOICES.md E20).  "
        "The Δt panels show no plateau at the thesis's saturation levels (thesis: 2.81e-4, 1.71e-5 and "
        "5.32e-8, its solver's tolerances, §3.5.2); the note under the panels gives them beside our smallest "
        "errors.",
        chapter=3,
    ),
    Figure(
        "fig3_9",
        "3.9",
        "Runtime of the solver",
        f"{_DRAW}.runtime:fig3_9",
        CONVERGENCE,
        caption="Runtime per run and per step against Δt, N and k, with Newton iteration (thesis: Picard) and "
        "without iteration; the axis names the clock: process CPU seconds when the runs record them "
        "(independent of other jobs sharing the cores), else wall-clock seconds.  Thesis: 218 s at N = 750, "
        "Δt = 1e-3 without Picard against 250 s at Δt = 1e-2 with Picard; the note under the panels prints "
        "our pair at the thesis's N = 750 and says whether that ranking holds.  It does not: our iteration is "
        "Newton's method with the exact Jacobian and a predictor that rebuilds r from θ, so one step already "
        "converges and iterating costs little more than not iterating; the runtime then scales with the "
        "number of steps.  A red ring marks any timing outlier (a run whose time the clock, not the solver, "
        "set); the note names it.",
        chapter=3,
    ),
    Figure(
        "fig3_10",
        "3.10",
        "Convergence without nonlinear iteration",
        f"{_DRAW}.convergence:fig3_10",
        CONVERGENCE,
        caption="As Fig 3.8 without iteration (one linearised Newton step per time step): Δt = 1e-3, N = 750 "
        "and k ≥ 2 meet the error bounds.  It is indistinguishable from Fig 3.8 because one Newton step "
        "with the exact Jacobian already converges (Fig 3.9).",
        chapter=3,
    ),
]

# Options each entry's function reads (config `analysis.<id>` / `figures.<id>`), checked at config
# load (undulate.pipeline.options); the defaults stay in the functions.
ANALYSIS_OPTIONS = {
    "headline_ch3": {"grid_note": text()},
    "showcase_energy": {"period": real(0, open_low=True)},
    "convergence": {
        "bounds": mapping({q: real(0, open_low=True) for q in ("R", "U", "W")}),
        "min_slope": real(0),
        "space_fit_min_k": integer(1, 5),
        "T_sim": real(0, open_low=True),
    },
}
FIGURE_OPTIONS = {
    "fig3_3": {"lam0": real(0, open_low=True), "c0": reals(low=0)},
    "fig3_4": {"s_head": real(0, 1), "s_tail": real(0, 1), "widths": reals(low=0, open_low=True)},
    "video3_1": {
        "frames": integer(1),
        "stride": integer(1),
        "fps": integer(1),
        "width": real(0, open_low=True),
        "height": real(0, open_low=True),
    },
    "fig3_8": {"fit_orders": integers(low=1), "iterate": flag()},
    "fig3_10": {"fit_orders": integers(low=1), "iterate": flag()},
}
