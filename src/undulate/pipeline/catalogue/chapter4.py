"""Chapter 4 outputs: dynamical regimes and energetics over the (a, b) plane (thesis §4.2–4.3).

Sweeps (config/config.yaml, Chapter 4 section): ``S2`` — the (a, b) grid with wave kinematics;
``S2_examples`` — the example runs (1, 0.01) and (300, 0.01) of Figs 4.2–4.4 with all fields.
The dependent sweep ``S2_regime_points`` reruns, with all fields, the four regime points that
the analysis ``regime_points`` picks (Fig 4.7).
"""

from __future__ import annotations

from ..options import choice, flag, integer, one_of, real, reals, text
from . import Analysis, DependentSweep, Figure, analysis, kinematics, sweep

_COMPUTE = "undulate.analysis.products.chapter4"
_DRAW = "undulate.figures.chapter4"

S2 = {"sweep": sweep("S2")}
REGIMES = {"regimes": analysis("regimes")}
EXAMPLES = {"example_profiles": analysis("example_profiles"), **REGIMES}
BMR = {"bmr_scan": analysis("bmr_scan"), **REGIMES}

ANALYSES = [
    Analysis(
        "regimes",
        "Dynamical regimes and wave-kinematics maps over (a, b)",
        f"{_COMPUTE}:regimes",
        {**S2, "kinematics": kinematics("S2")},
        chapter=4,
    ),
    Analysis(
        "regime_points",
        "One representative grid point per regime (Fig 4.7)",
        f"{_COMPUTE}:regime_points",
        REGIMES,
        chapter=4,
    ),
    Analysis(
        "energetics", "Work, dissipation and Cost of Transport over (a, b)", f"{_COMPUTE}:energetics", S2, chapter=4
    ),
    Analysis(
        "bmr_scan",
        "Cost-of-Transport optimum with a basal metabolic rate",
        f"{_COMPUTE}:bmr_scan",
        {**S2, **REGIMES},
        chapter=4,
    ),
    Analysis(
        "bmr_scan_text",
        "Cost-of-Transport optimum on the b = 5e-3 line of the text and Video 4.1",
        f"{_COMPUTE}:bmr_scan_text",
        {**S2, **REGIMES},
        chapter=4,
    ),
    Analysis(
        "example_profiles",
        "Body-wave profiles of the example runs (Figs 4.2-4.4)",
        f"{_COMPUTE}:example_profiles",
        {"examples": sweep("S2_examples")},
        chapter=4,
    ),
    Analysis(
        "regime_snapshots",
        "Centrelines at the regime points (Fig 4.7)",
        f"{_COMPUTE}:regime_snapshots",
        {"points": sweep("S2_regime_points")},
        chapter=4,
    ),
    Analysis(
        "headline_ch4",
        "Headline numbers of Chapter 4",
        "undulate.analysis.expectations.chapter4:headline",
        {
            **REGIMES,
            "energetics": analysis("energetics"),
            "bmr_scan": analysis("bmr_scan"),
            "example_profiles": analysis("example_profiles"),
            "regime_snapshots": analysis("regime_snapshots"),
        },
        chapter=4,
    ),
]

DEPENDENT_SWEEPS = [
    DependentSweep(
        "S2_regime_points",
        "Regime representatives I, IIa, IIb, III rerun with all fields",
        source="regime_points",
        fixed={"lam0": 1.0, "c0": 1.0},
        fields="all",
        # its four points are S2's: once it has stored them, S2's kinematics read S2's 65 nodes interpolated
        # from this file, which only from float64 gives S2's own float32 numbers to the bit
        # (pipeline.point_contents.fields_as_stored)
        fields_dtype="float64",
        chapter=4,
    ),
]

FIGURES = [
    Figure(
        "fig4_2",
        "4.2",
        "Phase lag between preferred and body curvature",
        f"{_DRAW}.kinematics:fig4_2",
        EXAMPLES,
        caption="Example run a = 300, b = 0.01 (green cross): κ0(0.5, t) and κ(0.5, t) over t ∈ [1, 4], their "
        "normalised cross-correlation with its peak at the time lag of the phase lag, the κ power "
        "spectrum along the body (a single line at f = 1, everywhere in the plane) and the "
        "cross-correlation map CC(s, Δt_lag); mean phase lag φ̄ and its spread σφ over log10 a, log10 b. "
        "φ̄ and σφ vanish at small a and b; φ̄ is roughly symmetric in a and b and falls again at very "
        "large a; σφ stays near zero below an a-threshold and shrinks as b grows above it.",
        chapter=4,
    ),
    Figure(
        "fig4_3",
        "4.3",
        "Amplitude of the emergent curvature",
        f"{_DRAW}.kinematics:fig4_3",
        EXAMPLES,
        caption="Curvature power spectra and amplitude profiles A(s) with Ā, ±σA and A0 for (a, b) = (1, 0.01) "
        "(cross) and (300, 0.01) (star): A ≈ A0 along the body for the first, damped and largest at head "
        "and tail for the second; maps of Ā/A0 (→ 1 at small a, b, → 0 at large a or b) and of σA/Ā.",
        chapter=4,
    ),
    Figure(
        "fig4_4",
        "4.4",
        "Wavelength of the emergent curvature wave",
        f"{_DRAW}.kinematics:fig4_4",
        EXAMPLES,
        caption="Last-period curvature kymograms with the zero-curvature points for (1, 0.01) and (300, 0.01); the "
        "aligned isolines with their B-spline fit and λ(s) = 1/(dt/ds) with λ̄, σλ, λ0 and the cutoff "
        "s_cut = 0.5 (thesis: 0.7; docs/CHOICES.md E15); maps of λ̄/λ0 and σλ/λ̄, white where no wavelength "
        "exists: a sliver at the largest a, whose points the note above E and F counts (thesis: white for "
        "a ≳ 10^3).  λ = λ0 at (1, 0.01); at (300, 0.01) λ̄ < λ0 and λ diverges towards the tail.",
        chapter=4,
    ),
    Figure(
        "fig4_5",
        "4.5",
        "Dynamical regimes, first representation",
        f"{_DRAW}.regimes:fig4_5",
        REGIMES,
        caption="φ̄, Ā/A0 and U/Umax over the (a, b) plane look alike; the contours U/Umax = 0.95 and 0.05 (blue "
        "dashed) bound the pass-through (I, U/Umax ≥ 0.95), low-pass (II) and struggle (III, "
        "U/Umax ≤ 0.05) regimes.",
        chapter=4,
    ),
    Figure(
        "fig4_6",
        "4.6",
        "Dynamical regimes, second representation",
        f"{_DRAW}.regimes:fig4_6",
        REGIMES,
        caption="Spreads σφ, σA/Ā and σλ/λ̄ and the mean wavelength λ̄/λ0 with the homogeneity boundary "
        "σA/Ā = 0.15 (green dashed); combined regimes Ia (homogeneous pass-through), IIa (homogeneous "
        "low-pass), IIb (heterogeneous low-pass) and III (struggle).",
        chapter=4,
    ),
    Figure(
        "fig4_7",
        "4.7",
        "Body shapes in the four regimes",
        f"{_DRAW}.regimes:fig4_7",
        {**REGIMES, "regime_snapshots": analysis("regime_snapshots")},
        caption="One operating point per regime (black dots) and the centreline r2 against r3 at six times of "
        "the last period (λ0 = 1, A0 = 2π): the waveform is damped in IIa and IIb, hardly moves in III, "
        "and bends more at head and tail in IIb than in IIa; same vertical range in every panel.",
        chapter=4,
    ),
    Figure(
        "fig4_8",
        "4.8",
        "Energy components over the (a, b) plane",
        f"{_DRAW}.energetics:fig4_8",
        {**REGIMES, "energetics": analysis("energetics")},
        caption="Regime boundaries (blue dashed) and the homogeneity boundary σA/Ā = 0.15 (green dashed) with "
        "the directions of decreasing bending rigidity B (a grows) and growing damping ξ (b grows); actuation "
        "work W/Wmin, internal dissipation |D_I| and fluid dissipation |D_F| on log scales whose colour bars "
        "give their spans (thesis: seven, ten and three decades); the internal share D_I/D (→ 1 at small a, "
        "large b; → 0 at large a, small b); COT*/COT*min, whose notes place its minimum on the bottom edge "
        "short of the corner, say how much more the corner costs, and show the contours bending for "
        "a > 10^3 (thesis: straight, parallel contours and the minimum in the bottom-right corner).",
        chapter=4,
    ),
    Figure(
        "fig4_9",
        "4.9",
        "Optimal operating point with a basal metabolic rate",
        f"{_DRAW}.basal_metabolism:fig4_9",
        BMR,
        caption="COT* = (W* + BMR*)/U* over (a, b) for BMR* = 0.1 and 10 with the regime boundaries, the line "
        "b = 10^-2.5 and the cheapest point on it; COT and U/Umax along that line (optimum in II with a "
        "speed–cost trade-off for BMR* = 0.1, in I for BMR* = 10); U/Umax, a_opt and MET at the optimum "
        "as BMR* grows through [Wmin, Wmax]: the optimum moves III → II → I and MET falls towards 1; panel "
        "E's note gives the fall in decades (thesis: three; docs/CHOICES.md E46).",
        chapter=4,
    ),
    Figure(
        "video4_1",
        "Video 4.1",
        "COT and MET maps as the BMR grows",
        f"{_DRAW}.basal_metabolism:video4_1",
        {"bmr_scan": analysis("bmr_scan_text"), **REGIMES},
        kind="video",
        caption="Frames of COT*/COT*min (A) and MET = 1 + W*/BMR* (B) over (a, b) as BMR* sweeps through "
        "[Wmin, Wmax], with the regime boundaries of Fig 4.5 (blue dashed: I at small a and b, III at large "
        "a), the text's line b = 5e-3 (labelled 10^-2.3; docs/CHOICES.md E23) and the cheapest point on it "
        "(red cross), which moves to smaller a, from the II/III boundary into I, as BMR* grows (thesis: from "
        "inside III); the open circle marks each frame's lowest COT* of the grid. The titles give each frame's "
        "BMR*, a_opt and MET; MET at the optimum falls less than the thesis's three decades (Fig 4.9E's note "
        "gives the decades, E46).",
        chapter=4,
    ),
]

# Options each entry's function reads (config `analysis.<id>` / `figures.<id>`), checked at config
# load (undulate.pipeline.options); the defaults stay in the functions.
_BMR_SCAN = {
    "b_line": one_of(choice("caption", "text"), real(0, open_low=True)),
    "n_bmr": integer(2),
    "panel_bmr": reals(low=0, open_low=True),
    "refine": flag(),
    "line_normalisation": choice("line", "grid"),
}
_POINT = reals(2)
ANALYSIS_OPTIONS = {
    "regimes": {
        "upper": real(0, 1),
        "lower": real(0, 1),
        "homogeneity": real(0, open_low=True),
        "spread_normalisation": choice("mean", "A0"),
    },
    "regime_points": {"edge_is_boundary": flag()},
    "energetics": {"work_normalisation": choice("min", "max")},
    "bmr_scan": _BMR_SCAN,
    "bmr_scan_text": _BMR_SCAN,
    "example_profiles": {"s_cut": real(0, 1), "amplitude_estimator": choice("max", "max_signed", "fft")},
    "regime_snapshots": {"n_snapshots": integer(1)},
    "headline_ch4": {"grid_note": text()},
}
FIGURE_OPTIONS = {
    "fig4_2": {"cross": _POINT, "t_range": reals(2), "f_max": real(0, open_low=True)},
    "fig4_3": {"cross": _POINT, "star": _POINT, "f_max": real(0, open_low=True)},
    "fig4_4": {"cross": _POINT, "star": _POINT, "lam_max": real(0, open_low=True)},
    "video4_1": {"fps": integer(1), "frames": integer(1)},
}
