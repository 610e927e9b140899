"""Chapter 5 outputs: gait modulation over frequency, waveform and viscosity (thesis §5).

Sweeps (config/config.yaml, Chapter 5 section): ``S2_diag`` (the frequency line of Fig 5.1),
``S2_path`` (fixed and adapted frequency across viscosity, Fig 5.4), ``S3`` (shape grid at the
characteristic point, Fig 5.2), ``S4`` (frequency × shape, Fig 5.3), ``S5`` (viscosity × shape,
Figs 5.5–5.8); Chapter 4's ``S2`` supplies the (a, b) maps.  The dependent sweep ``S5_optima``
reruns the fastest and the most cost-effective preferred waveform at µ0 and 10⁴ µ0 (Fig 5.6).
"""

from __future__ import annotations

from ..options import choice, flag, integer, mapping, one_of, real, reals, text, texts
from . import Analysis, DependentSweep, Figure, analysis, kinematics, sweep

_COMPUTE = "undulate.analysis.products.chapter5"
_DRAW = "undulate.figures.chapter5"

FREQUENCY = {"frequency_modulation": analysis("frequency_modulation")}
WAVEFORM = {"waveform_modulation": analysis("waveform_modulation")}
FREQUENCY_SHAPE = {"frequency_waveform": analysis("frequency_waveform")}
ADAPTATION = {"frequency_adaptation": analysis("frequency_adaptation")}
VISCOSITY = {"viscosity_waveform": analysis("viscosity_waveform")}

ANALYSES = [
    Analysis(
        "frequency_modulation",
        "Frequency modulation at a fixed waveform: f_max, f_min, COT(f) (Fig 5.1)",
        f"{_COMPUTE}:frequency_modulation",
        {"S2": sweep("S2"), "S2_diag": sweep("S2_diag")},
        chapter=5,
    ),
    Analysis(
        "waveform_modulation",
        "Fastest, optimal and most cost-effective waveform at the thesis code's (a_c, b_c) = (1, 10^-2.5) (Fig 5.2)",
        f"{_COMPUTE}:waveform_modulation",
        {"S3": sweep("S3"), "kin_S3": kinematics("S3")},
        chapter=5,
    ),
    Analysis(
        "frequency_waveform",
        "Fastest and optimal waveform against frequency, power limit (Fig 5.3)",
        f"{_COMPUTE}:frequency_waveform",
        {"S4": sweep("S4"), "kin_S4": kinematics("S4"), **FREQUENCY},
        chapter=5,
    ),
    Analysis(
        "frequency_adaptation",
        "Fixed against adapted frequency across viscosity (Fig 5.4)",
        f"{_COMPUTE}:frequency_adaptation",
        {"S2": sweep("S2"), "S2_path": sweep("S2_path")},
        chapter=5,
    ),
    Analysis(
        "viscosity_waveform",
        "Fastest and optimal waveform across viscosity (Figs 5.5, 5.7, 5.8)",
        f"{_COMPUTE}:viscosity_waveform",
        {"S5": sweep("S5"), "kin_S5": kinematics("S5")},
        chapter=5,
    ),
    Analysis(
        "s5_optima_points",
        "Fastest and most cost-effective preferred waveforms at µ0 and 1e4 µ0 (Fig 5.6)",
        f"{_COMPUTE}:s5_optima_points",
        VISCOSITY,
        chapter=5,
    ),
    Analysis(
        "pareto",
        "Speed-COT Pareto fronts of frequency, waveform and joint modulation (beyond the thesis)",
        "undulate.analysis.pareto:pareto",
        {"S4": sweep("S4"), "S5": sweep("S5"), **FREQUENCY},
        chapter=5,
        resources={"runtime": 10},
    ),
    Analysis(
        "headline_ch5",
        "Headline numbers of Chapter 5",
        "undulate.analysis.expectations.chapter5:headline",
        {**FREQUENCY, **WAVEFORM, **FREQUENCY_SHAPE, **ADAPTATION, **VISCOSITY},
        chapter=5,
    ),
]

DEPENDENT_SWEEPS = [
    DependentSweep(
        "S5_optima",
        "Fastest and most efficient waveforms at µ0 and 1e4 µ0, rerun with centrelines",
        source="s5_optima_points",
        fields=["r2", "r3"],
        chapter=5,
    ),
]

FIGURES = [
    Figure(
        "fig5_1",
        "5.1",
        "Frequency modulation in a static environment",
        f"{_DRAW}.frequency:fig5_1",
        FREQUENCY,
        caption="Frequency modulation at the fixed waveform λ0 = 1, A0 = 2π: U*/U*max over (a, b) with the regime "
        "lines and the operating points f/f_c ∈ [0.1, 10] along the diagonal through (a_c, b_c) (large "
        "marker, on the I/II boundary); U*/U*max and the physical speed U/U_c against f/f_c, linear in "
        "regime I and sublinear in II, peaking at f_max with U_max (both in panel B's legend; thesis: "
        "f_max ≈ 5 f_c, U_max ≈ 2.4 U_c); COT*/COT*min maps "
        "without and with BMR* = W*_c; the normalised COT (Eq. 5.2), ∝ f without BMR and minimal at f_min "
        "with it; f_min/f_max, U/U_max and MET at f_min against BMR/W_c (MET ≈ 2 for a small BMR, → 1 "
        "and f_min → f_max for a large one).",
        chapter=5,
    ),
    Figure(
        "fig5_2",
        "5.2",
        "Waveform modulation at a fixed (a, b), the thesis code's point",
        f"{_DRAW}.shape_maps:fig5_2",
        {**WAVEFORM, **FREQUENCY},  # Fig 5.1's product: where on its line the point lies
        caption="Waveform modulation at (a, b) = (1, 10^-2.5), the thesis code's characteristic point, which "
        "lies deep in regime I here, on Fig 5.1's diagonal below its f_c on the I/II boundary (docs/CHOICES.md "
        "E24; thesis: at the (a_c, b_c) of Fig 5.1A).  U/Umax over (λ0, c0) with its unique interior maximum "
        "(black cross, on B's 50° line), the angle of attack ψ̄ (the 40-50° band spans every λ0), u_T,max "
        "(largest on the top edge), COT/COT_max without BMR (lowest at the bottom edge) and with "
        "BMR = 0.1 W_max (interior minimum, red cross), with the constant-speed contours and the "
        "optimal waveform on each (red), and COT_opt/COT_max against U/Umax: the first speed cut saves "
        "most, the next ones less (thesis: a 10 % speed cut saves ≈35 % of the COT, the next 10 % only "
        "≈10 %).",
        chapter=5,
    ),
    Figure(
        "fig5_3",
        "5.3",
        "Fastest and optimal waveform against frequency",
        f"{_DRAW}.optimal_waveforms:fig5_3",
        FREQUENCY_SHAPE,
        caption="Fastest preferred and emergent amplitude, shape factor and wavelength against f/f_c, ~constant "
        "where the swimmer is not power-limited (green) and changing fast once A0 ≤ 12 binds (red band; "
        "thesis: from f/f_c ≈ 4); U_max/U_max,c (∝ f until the limit, peak at f_max) and ψ̄ of the fastest "
        "waveform (≈ 50° until the limit); optimal amplitude (~constant in f, equal gaps), wavelength "
        "(falling with f in a narrow band; the note above E says where it turns) and COT_opt/COT_max per "
        "speed level for f/f_c < 4, the thesis's range without the power limit: the first speed cut saves "
        "most, the next one less (thesis: a 20 % speed cut saves ≈40 %, the next 20 % ≈10 %).",
        chapter=5,
    ),
    Figure(
        "fig5_4",
        "5.4",
        "Frequency adaptation across viscosity",
        f"{_DRAW}.viscosity:fig5_4",
        ADAPTATION,
        caption="f/f0 against µ/µ0 without (dots) and with (triangles) the sigmoid adaptation; both paths over "
        "the U map from (a0, b0) = (0.5, 0.02) in regime I; U/U0 (constant while in I, then falling); "
        "the COT* map; COT/COT0 (Eq. 5.8) without and with BMR/W0 = 0.1, rising far more steeply "
        "without than with adaptation (thesis: ~100× and ~10×); COT_adapt/COT falling from 1 towards 0.1.",
        chapter=5,
    ),
    Figure(
        "fig5_5",
        "5.5",
        "Waveform modulation at low and high viscosity",
        f"{_DRAW}.shape_maps:fig5_5",
        VISCOSITY,
        caption="U/Umax over (λ0, c0) at µ0 and 1e4 µ0 with the fastest waveform (black cross; the note below "
        "the panels gives it at both viscosities beside the thesis's (1.13, 1.40) and (1.04, 1.75)), on a c0 "
        "axis up to 2.4 so that it is interior at both (docs/CHOICES.md E25); COT/COT_max without BMR with "
        "the constant-speed contours and optimal waveforms (a long λ0,opt at low and a short one at high µ; "
        "thesis: → 1.6 and → 0.6); with BMR*/W*max = 0.1 the most cost-effective waveform (red cross).",
        chapter=5,
    ),
    Figure(
        "fig5_6",
        "5.6",
        "Fastest and most efficient body shapes at low and high viscosity",
        f"{_DRAW}.viscosity:fig5_6",
        {"S5_optima": sweep("S5_optima"), "s5_optima_points": analysis("s5_optima_points")},
        caption="Centrelines at six times of the last period for the fastest (top) and the most cost-effective "
        "(bottom) preferred waveform at µ0 (left) and 1e4 µ0 (right), same ranges: the fastest shapes "
        "look alike, the most efficient one swims with a long wave at low µ and crawls with a short one "
        "at high µ.",
        chapter=5,
    ),
    Figure(
        "fig5_7",
        "5.7",
        "Fastest and optimal waveform against viscosity",
        f"{_DRAW}.optimal_waveforms:fig5_7",
        VISCOSITY,
        caption="Fastest preferred and emergent amplitude and shape factor, wavelength, U_max/U_0,max and ψ̄ "
        "against µ/µ0: the heading gives how much A_max varies across µ (thesis: A_max ≈10 %, λ_max ≈20 %; "
        "docs/CHOICES.md E47), ψ̄ stays near 50°, and U_max falls as µ grows and the frequency is lowered; "
        "optimal amplitude (rising), wavelength (falling) and COT_opt/COT_max per speed level, whose change "
        "across µ the heading gives, with a hump at intermediate µ (thesis: ~flat in µ; a 10 % speed cut "
        "saves ≈35 %, the next 10 % ≈10 %, negligible below U/Umax = 0.3).  A broken "
        "line marks where the optimum of a level jumps to another local minimum of W on its contour, "
        "an open marker where a second minimum lies within 2 % of the optimal work.",
        chapter=5,
    ),
    Figure(
        "fig5_8",
        "5.8",
        "Internal against external dissipation of the optimal waveforms",
        f"{_DRAW}.optimal_waveforms:fig5_8",
        VISCOSITY,
        caption="D_I/D of the optimal waveform of each speed level against µ/µ0: a sigmoid from 1 (internal "
        "friction dominates) at low to 0 (fluid friction dominates) at high viscosity; broken lines "
        "and open markers as in Fig 5.7.",
        chapter=5,
    ),
    Figure(
        "ext5_pareto",
        "Ext. 5",
        "Pareto fronts of speed and COT for three modulation strategies",
        f"{_DRAW}.pareto:ext5_pareto",
        {"pareto": analysis("pareto"), "frequency_modulation": analysis("frequency_modulation")},
        in_thesis=False,
        caption="Beyond the thesis (§5.4's open question: frequency or waveform modulation?). Per site (the "
        "characteristic point of Fig 5.1 and three viscosities), the cheapest COT at a required speed "
        "when only the frequency (waveform held fixed) or only the waveform (frequency held at the "
        "site's) is modulated, over the cheapest COT when both are, against U/U_top (U_top: the "
        "fastest waveform at the site's frequency), with (solid) and without (dashed) a BMR of 0.1 "
        "W_top; 1 is the joint optimum of the grids, stars the joint optima at 50, 70 and 90 % of "
        "U_top refined by direct simulation, over the same grid front (their distance from 1 is the "
        "grid's interpolation error plus the refinement's gain). The ratio axis is logarithmic, fitted to "
        "U/U_top ≥ the lowest target − 0.2 (what is slower and dearer leaves it, named in the note); the curves "
        "are flat at small U/U_top where both fronts are: below a strategy's cheapest gait its front keeps that "
        "gait's COT. "
        "The figure's headline states the answer, from the grid fronts at the target speeds.",
        chapter=5,
    ),
]

# Options each entry's function reads (config `analysis.<id>` / `figures.<id>`), checked at config
# load (undulate.pipeline.options); the defaults stay in the functions.
_LEVELS = reals(low=0, high=1, open_low=True)
_FRACTION = real(0)
_REFINE = integer(1)
ANALYSIS_OPTIONS = {
    "headline_ch5": {"grid_note": text()},
    "frequency_modulation": {
        "characteristic": one_of(choice("boundary", "code"), real(0, open_low=True)),
        "beta": real(0),
        "beta_scan": mapping({"start": real(), "stop": real(), "num": integer(1)}),
        "cot_normalisation": choice("reference", "minimum"),
        "upper": real(0, 1),
        "lower": real(0, 1),
    },
    "waveform_modulation": {"levels": _LEVELS, "bmr_fraction": _FRACTION, "refine": _REFINE},
    "frequency_waveform": {
        "x_c": real(0, open_low=True),
        "amplitude_cap": real(0, open_low=True),
        "optimal_f_limit": real(0, open_low=True),
        "levels": _LEVELS,
        "bmr_fraction": _FRACTION,
        "refine": _REFINE,
    },
    "frequency_adaptation": {"beta0": real(0), "upper": real(0, 1), "lower": real(0, 1)},
    "viscosity_waveform": {"levels": _LEVELS, "bmr_fraction": _FRACTION, "refine": _REFINE},
    "pareto": {
        "bmr_fraction": _FRACTION,
        "targets": _LEVELS,
        "amplitude_cap": real(0, open_low=True),
        "front_levels": _LEVELS,
        "fixed_waveform": choice("observed", "fastest"),
        "refine": _REFINE,
        "viscosities": reals(low=0, open_low=True),
        "line_decades": reals(2),
        "line_points": integer(2),
        "simulate": flag(),
        "refine_cases": texts("no BMR", "BMR"),
        "box": reals(3, low=0, open_low=True),
        "generations": integer(1),
        "penalty": real(0),
        "population": integer(1),
    },
}
FIGURE_OPTIONS = {
    "fig5_1": {"f_range": reals(2, low=0, open_low=True)},
    "fig5_2": {"cot_max": real(0, open_low=True)},
    "fig5_5": {"cot_max": real(0, open_low=True)},
    "fig5_6": {"n_snapshots": integer(1)},
}
