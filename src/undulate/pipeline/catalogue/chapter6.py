"""Chapter 6 and Appendix A outputs: C. elegans (thesis §6.2, App. A.3–A.4).

Sweeps (config/config.yaml, Chapter 6 section): ``S6`` — the (a, b) map at the water waveform;
``S6_diag`` — the frequency line f = f_c·x through the characteristic point; ``S7`` — the shape
grid in water; ``S8`` — E × ξ × µ along the fitted gait; ``S9`` — µ × shape grid with wave
kinematics; ``S10`` — Kc × µ along the fitted gait.  Data: the three digitised files of data/.
The dependent sweep ``S8_resim`` runs the S8 bodies at the bootstrap gaits of ``uncertainty``.
"""

from __future__ import annotations

from ..options import choice, flag, integer, mapping, real, reals, text
from . import Analysis, DependentSweep, Figure, analysis, data, kinematics, sweep

_COMPUTE = "undulate.analysis.products.chapter6"
_DRAW = "undulate.figures.chapter6"

FITS = {"fits": analysis("fang_yen_fits")}

ANALYSES = [
    Analysis(
        "fang_yen_fits",
        "Sigmoid fits (Eq. 6.1) of the Fang-Yen gait data",
        f"{_COMPUTE}.fang_yen_fits:fits",
        {"data": data("fang_yen_2010.csv")},
        chapter=6,
    ),
    Analysis(
        "c_elegans_water",
        "C. elegans frequency modulation in water: f_max, f_min(beta), beta_max",
        f"{_COMPUTE}.c_elegans_water:water",
        {"S6": sweep("S6"), "S6_diag": sweep("S6_diag")},
        chapter=6,
    ),
    Analysis(
        "material_inference",
        "E and xi from the internal/fluid dissipation transition",
        f"{_COMPUTE}.material_inference:inference",
        {"S8": sweep("S8"), **FITS},
        chapter=6,
    ),
    Analysis(
        "gait_transition",
        "Fastest and optimal waveforms of C. elegans against viscosity",
        f"{_COMPUTE}.gait:gait_transition",
        {"S9": sweep("S9"), "S9_kin": kinematics("S9"), **FITS},
        chapter=6,
    ),
    Analysis(
        "geometric_model",
        "Geometric model of the angle of attack and transverse velocity",
        f"{_COMPUTE}.appendix:geometric",
        {},
        chapter=6,
    ),
    Analysis(
        "c_elegans_shape_water",
        "Fastest and most cost-effective waveform of C. elegans in water",
        f"{_COMPUTE}.appendix:shape_water",
        {"S7": sweep("S7"), **FITS},
        chapter=6,
    ),
    Analysis(
        "drag_ratio_fit",
        "Least-squares drag ratio Kc against measured swimming speeds",
        f"{_COMPUTE}.appendix:drag_fit",
        {"S10": sweep("S10"), "sznitman": data("sznitman_2010.csv"), "gagnon": data("gagnon.csv")},
        chapter=6,
    ),
    # the second order's runs, chosen from the fits alone (no kinematics), simulated as S8_resim below
    Analysis(
        "uncertainty_resim_points",
        "Beyond the thesis: S8 bodies at the bootstrap gaits, the runs of the uncertainty's second order",
        "undulate.analysis.uncertainty.product:resimulation_points",
        {**FITS, "inference": analysis("material_inference"), "S8": sweep("S8")},
        chapter=6,
        options_from="uncertainty",
    ),
    Analysis(
        "uncertainty",
        "Beyond the thesis: uncertainty of the C. elegans conclusions (E, xi, eta, regime, Kc)",
        "undulate.analysis.uncertainty.product:uncertainty",
        {
            **FITS,
            "inference": analysis("material_inference"),
            "water": analysis("c_elegans_water"),
            "drag_fit": analysis("drag_ratio_fit"),
            "gait": analysis("gait_transition"),
            "S8": sweep("S8"),
            "S8_resim": sweep("S8_resim"),
        },
        chapter=6,
    ),
    Analysis(
        "headline_ch6",
        "Headline numbers of Chapter 6",
        "undulate.analysis.expectations.chapter6:headline",
        {
            **FITS,
            "water": analysis("c_elegans_water"),
            "inference": analysis("material_inference"),
            "gait": analysis("gait_transition"),
        },
        chapter=6,
    ),
    Analysis(
        "headline_appendix",
        "Headline numbers of Appendix A",
        "undulate.analysis.expectations.appendix:headline",
        {
            "geometric": analysis("geometric_model"),
            "shape_water": analysis("c_elegans_shape_water"),
            "drag_fit": analysis("drag_ratio_fit"),
        },
        chapter=6,
    ),
]

DEPENDENT_SWEEPS = [
    # S8's preset, fixed parameters and numerics; the analysis's float64 gaits simulated unrounded, so the
    # runs are those the uncertainty product made itself before they went through the point store
    DependentSweep(
        "S8_resim",
        "S8 (E, xi) bodies at the bootstrap gaits and their mu_ip_bar (uncertainty, second order)",
        source="uncertainty_resim_points",
        base="S8",
        exact=True,
        fields="none",
        chapter=6,
        # 6,172 runs (about 125 CPU-s) that wait for the material inference and the bootstrap: the
        # last simulation of a whole run, with nothing else left to run beside it
        threads=2,
    ),
]

FIGURES = [
    Figure(
        "fig6_1",
        "6.1",
        "Fang-Yen gait data and sigmoid fits",
        f"{_DRAW}.gaits:fig6_1",
        FITS,
        caption="Measured undulation frequency f, wavelength λ and curvature amplitude A of C. elegans against "
        "viscosity (Fang-Yen et al. 2010) with the sigmoid fits of Eq. 6.1 (λ: a = 0.651, b = −0.324, "
        "c = −2.552, d = 0.807; f: −1.633, −0.229, 1.812, 1.723; A: 3.949, 0.125, 2.134, 2.940) and the "
        "mean inflection point log10 µ̄_ip = −0.143 (dashed); fitted A and λ against fitted f, meeting "
        "near f(µ̄_ip); the measured peak angle of attack ψ_max. In water f_c = 1.71 Hz, λ_c = 1.46, "
        "A_c = 2.94.",
        chapter=6,
    ),
    Figure(
        "fig6_2",
        "6.2",
        "C. elegans frequency modulation in water",
        f"{_DRAW}.water:fig6_2",
        {"water": analysis("c_elegans_water")},
        caption="U*/U*max over (a, b) at the water waveform (λ0 = 1.46, A0 = 2.94) with the regime lines; the "
        "characteristic point (a_c, b_c) = (0.0575, 0.0171) lies in regime I near regime II, and the "
        "frequency line f/f_c ∈ [0.1, 10]; along it U*/U*max and the physical speed U* f, far above the "
        "observed band (thesis: peak at f_max ≈ 11 Hz; panel B names what our line has, a maximum, a spline "
        "peak in its last interval or none, and where, E45); COT/COT_c with BMR/W_c = 0.5, minimal at "
        "f_min ≈ 1.20 Hz; f_min against BMR/W_c with the upper bound β_max where f_min = f_c and MET_min "
        "there, ours on panel D beside the thesis's 1.44 and 1.70, which contradict its own f_min (E43). "
        "f_max is labelled only where the speed has a maximum inside the line (dotted: the line ends while "
        "U f still rises).",
        chapter=6,
    ),
    Figure(
        "fig6_3",
        "6.3",
        "Internal against fluid dissipation: E/ξ inference",
        f"{_DRAW}.inference:fig6_3",
        {"inference": analysis("material_inference")},
        caption="D_I/D against µ along the fitted gait for several E at ξ = 1e-2 s and several ξ at E = 1e5 Pa, "
        "with the transition points µ_ip (dots) and the experimental µ̄_ip (dashed); E and ξ against "
        "µ_ip, giving E at ξ = 1e-2 s (printed in panel C) and ξ at E = 1e5 Pa (panel D) (thesis: 10^5.42 Pa and "
        "10^−1.7 s; the S8 grid steps 0.2 decades); the log error log µ_ip − log µ̄_ip over (E, ξ) with its "
        "zero line of constant η (thesis: 10^3.35 Pa s) and the free fit's slope (thesis: −1, E44); D_I/D for "
        "the grid body nearest to E = 10^5.2 Pa, ξ = 10^−1.8 s, whose µ_ip falls on µ̄_ip.",
        chapter=6,
    ),
    Figure(
        "fig6_4",
        "6.4",
        "C. elegans gait transition against optimality",
        f"{_DRAW}.gaits:fig6_4",
        {"gait": analysis("gait_transition")},
        caption="Against µ (E = 1.21e5 Pa, η = 10^3.35 Pa s): fastest waveform (black) and optimal waveforms "
        "for U/Umax ∈ [0.3, 0.9] (red band, coloured lines) against the experimental fits (dashed) for "
        "λ and A (the model's lines are the preferred λ0 and A0, the fits the emergent λ and A; the "
        "axes name both), the peak angle of attack ψ_max with the measurements (squares), the mean angle ψ̄ and "
        "COT_opt/COT_max. The narrow λ_opt band follows the fit while λ_max sits below it; the measured "
        "A and ψ_max correspond to U/Umax ≈ 0.3–0.65, except the ψ_max at µ ≈ 0.01 Pa s, a few degrees below the "
        "0.3 level (thesis: every measurement inside the band); ψ_max of the fastest waveform exceeds 90°, its "
        "ψ̄ ≈ 50°, the optimal ψ̄ lower (thesis: 20–35°; the sidecar gives ours).",
        chapter=6,
    ),
    Figure(
        "figA_1",
        "A.1",
        "Geometric model of the angle of attack",
        f"{_DRAW}.appendix:figA_1",
        {"geometric": analysis("geometric_model")},
        caption="Head-fixed centrelines and angle of attack ψ(s) for several shape factors c at λ = 1 (dashed: "
        "body mean of |ψ|); the mean angle ψ̄ over (λ, c), in horizontal bands (ψ̄ = (2/π)c at λ = 1/n, "
        "51° for c = 1.4) modulated by λ; the maximum transverse velocity u2,max ∝ cλ, largest at the "
        "top-right corner.",
        chapter=6,
    ),
    Figure(
        "figA_2",
        "A.2",
        "C. elegans shape space in water",
        f"{_DRAW}.appendix:figA_2",
        {"shape_water": analysis("c_elegans_shape_water")},
        caption="U/Umax over (λ0, c0) at a = 0.057, b = 0.017 with the fastest waveform (black cross; thesis: "
        "λ0 = 1.13, A0 = 7.84); COT/COT_max with BMR/W_c = 0.5 and the most cost-effective waveform beside "
        "the C. elegans waveform (λ = 1.46, A = 2.94); the panels print ours. Thesis: λ0,min = 1.61, "
        "A0,min = 3.8; the COT valley runs along λ0 at nearly constant COT, so our minimum sits at a "
        "smaller λ0 on it, and the caption's waveform costs only slightly more (the panel prints the excess, E33).",
        chapter=6,
    ),
    Figure(
        "figA_3",
        "A.3",
        "C. elegans swimming speed against viscosity for several Kc",
        f"{_DRAW}.appendix:figA_3",
        {"drag_fit": analysis("drag_ratio_fit")},
        caption="Physical speed U = U* f L0 against µ along the fitted gait, one line per drag ratio Kc ∈ [1.5, "
        "5.0], with the Sznitman (dots) and Gagnon (rectangles) measurements, which fit Kc ∈ [3.25, 4.0], "
        "far above the unconfined value 1.51; added panels: the least-squares profile S(Kc) with its "
        "confidence range and the residuals at the best Kc. The runs use ξ = 0.01 s, the thesis code's "
        'value (docs/CHOICES.md E32), not the caption\'s "optimal" η = 10^3.35 Pa s; the panel says so.',
        chapter=6,
    ),
    Figure(
        "ext6_uncertainty",
        "Ext. 6",
        "Uncertainty of the C. elegans conclusions",
        "undulate.figures.extensions:ext6_uncertainty",
        {"uncertainty": analysis("uncertainty")},
        in_thesis=False,
        caption="Beyond the thesis: error bars on Chapter 6. The Fang-Yen data with the Eq. 6.1 fits and their "
        "95 % bands (parametric bootstrap, noise level redrawn); the distribution of log10 µ̄_ip; the "
        "E–ξ plane with the zero-error manifold of the nominal gait, the 95 % band of the constant-η "
        "line, the resimulated manifolds and the thesis's two points (E = 10^5.42 Pa at ξ = 1e-2 s, "
        "ξ = 10^-1.7 s at E = 1e5 Pa) with their intervals; the (a_c, b_c) samples on the S6 regime "
        "map, with P(regime I).",
        chapter=6,
    ),
]

# Options each entry's function reads (config `analysis.<id>` / `figures.<id>`), checked at config
# load (undulate.pipeline.options); the defaults stay in the functions (analysis/products/chapter6/*.py, *_DEFAULTS).
_LEVELS = reals(low=0, high=1, open_low=True)
_POSITIVE = real(0, open_low=True)
_GRID = reals(3)  # [start, stop, num]
ANALYSIS_OPTIONS = {
    "headline_ch6": {"grid_note": text()},
    "headline_appendix": {"grid_note": text()},
    "fang_yen_fits": {
        "seeds": mapping({q: reals(4, nullable=True) for q in ("wavelength", "frequency", "amplitude")}, nullable=True),
        "log10_mu_range": reals(2),
        "n_curve": integer(2),
    },
    "c_elegans_water": {
        "beta": real(0),
        "beta_range": reals(2),
        "n_beta": integer(2),
        "observed_band": choice("fang_yen", "text"),
        "upper": real(0, 1),
        "lower": real(0, 1),
    },
    "material_inference": {
        "mu_ip_method": choice("linear", "logistic"),
        "slice_xi": _POSITIVE,
        "slice_E": _POSITIVE,
        "example_E": _POSITIVE,
        "example_xi": _POSITIVE,
        "reference_E": _POSITIVE,
    },
    "gait_transition": {"levels": _LEVELS, "waveform": choice("preferred", "emergent"), "data_levels": _LEVELS},
    "geometric_model": {
        "lam": _GRID,
        "c": _GRID,
        "example_c": reals(low=0),
        "example_lam": _POSITIVE,
        "time": real(),
        "integration_constant": flag(),
        "n_s": integer(2),
        "n_t": integer(1),
    },
    "c_elegans_shape_water": {"beta": real(0), "refine": integer(1)},
    "drag_ratio_fit": {"level": real(0, 1)},
    "uncertainty": {
        "samples": integer(10),
        "resimulate": integer(0),
        "level": real(0, 1),
        "seed": integer(0),
        "xi_alternative": _POSITIVE,
        "thesis_E": _POSITIVE,
    },
}
FIGURE_OPTIONS = {
    "figA_2": {"cot_ceiling": _POSITIVE},
}
