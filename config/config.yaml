# Thesis-resolution configuration (Deutz 2024, Chapter 3).  `config/smoke.yaml` is merged over
# this file for CI (Snakemake semantics: mappings merge key by key, lists are replaced whole).
# Checked by undulate.pipeline.config and workflow/schemas/config.schema.yaml before any job; the
# sweep language is documented in src/undulate/pipeline/sweeps.py.  Every default lives in the
# schema, and this file states only what differs from it: results_dir (default results; override
# with --config results_dir=/some/clean/dir), sim_batch (points per simulate_batch call, written
# per call), retry_failed (true: re-simulate points whose cached result is a failure), max_points.

chunk_size: 1024            # points per job: ~23 s of batched simulation at the default numerics (22 ms per point) vs ~1.6 s CPU of job start-up

# numerics defaults for every sweep: the solver's default discretisation, chosen by
# benchmarks/default_discretisation.py (U and W within 1e-3 of a refined run); the showcase
# below uses the thesis's own (§3.5.2: N = 750, dt = 1e-3, k = 3, no Picard iteration).
numerics:
  N: 129
  dt: 1.0e-2
  k: 4
  iterate: true
  T: 5.0
  dt_report: 1.0e-2

sweeps:
  # S0: the showcase swimmer of Figs 3.5-3.7 and Video 3.1 (caption of Fig 3.5)
  showcase:
    long_name: showcase run (S0)
    preset: showcase
    fixed: {N: 750, dt: 1.0e-3, k: 3, iterate: false}
    fields: all
    fields_dtype: float64   # one run: keep every bit (Figs 3.5-3.7 recompute from the fields)
    resources: {minutes_per_point: 15, mem_mb: 4000}

  # S1: convergence and runtime (Figs 3.8-3.10).  Figs 3.8/3.10 need two 1-D lines per k and
  # per Picard setting: errors vs dt at N_max and vs N at dt_min (2 x 45 runs, 90 distinct).
  # The reference run (dt = 1e-4, N = 1000, k = 5) lies on both lines.  The `full` sub-grid
  # completes Fig 3.9's runtime map (250 runs in all).
  convergence:
    long_name: convergence and runtime (S1)
    preset: showcase
    fixed: {dt_report: 1.0e-2, retry: false}   # a retry would change dt behind the study's back
    fields: none          # scalars (final centroid R_final2/3, U, W, wall_time_s) suffice
    chunk_size: 16        # up to 18 s a run at thesis resolution: 16 a job amortise its ~3 s start
    dims: [dt, N, k, iterate]
    layout: points        # one dim `point`; dt, N, k, iterate, is_reference are coordinates
    attrs: {reference_dt: 1.0e-4, reference_N: 1000, reference_k: 5}
    resources: {minutes_per_point: 5, mem_mb: 4000}   # the reference run: 13 CPU-s on the 2-core machine
    grids:
      - name: vs_dt
        fixed: {N: 1000}
        axes:
          - {name: dt, values: [1.0e-2, 5.0e-3, 1.0e-3, 5.0e-4, 1.0e-4]}
          - {name: k, step: {start: 1, stop: 5, step: 1}}
          - {name: iterate, values: [true, false]}
      - name: vs_N
        fixed: {dt: 1.0e-4}
        axes:
          - {name: N, values: [125, 250, 500, 750, 1000]}
          - {name: k, step: {start: 1, stop: 5, step: 1}}
          - {name: iterate, values: [true, false]}
      - name: reference
        fixed: {dt: 1.0e-4, N: 1000, k: 5}
        axes:
          - {name: iterate, values: [true, false]}
      # Fig 3.9's runtime map over the whole grid (C:thesis.py:sweep_N_dt_k); shares the
      # points of the two lines above, adds the off-line (dt, N) pairs
      - name: full
        axes:
          - {name: dt, values: [1.0e-2, 5.0e-3, 1.0e-3, 5.0e-4, 1.0e-4]}
          - {name: N, values: [125, 250, 500, 750, 1000]}
          - {name: k, step: {start: 1, stop: 5, step: 1}}
          - {name: iterate, values: [true, false]}

  # ==== Chapter 4 sweeps (thesis resolution) ====
  # S2: the (a, b) plane of Chapter 4 at lam0 = 1, c0 = 1 (A0 = 2 pi): a = 10^[-2:0.1:4] (61) x
  # b = 10^[-3:0.1:0] (31) = 1891 runs (thesis §3.5.2; a <= 10^4 as in Fig 4.6C, not the code's 10^3:
  # docs/CHOICES.md E19).  Fields from t = 1 (frequency FFT from t >= 1, phase lag from t >= 2; E16,
  # E17) every 0.02 periods on 65 nodes feed the per-point wave kinematics.
  S2:
    long_name: a-b plane at lam0 = 1, c0 = 1 (S2)
    fixed: {lam0: 1.0, c0: 1.0}
    axes:
      - {name: a, logspace: {start: -2, stop: 4, num: 61}}
      - {name: b, logspace: {start: -3, stop: 0, num: 31}}
    fields: [kappa, r2, r3, u2, u3]
    fields_window: 1.0
    fields_dt: 0.02
    s_report: 65
    kinematics: true

  # S2 extras: the example runs of Figs 4.2-4.4, (a, b) = (1, 0.01) and (300, 0.01); a = 300 is run
  # directly rather than replaced by the grid's 10^2.5 (docs/CHOICES.md E19).  All fields, whole run.
  S2_examples:
    long_name: example runs of Figs 4.2-4.4 (S2 extras)
    fixed: {lam0: 1.0, c0: 1.0, b: 0.01}
    axes:
      - {name: a, values: [1.0, 300.0]}
    layout: points
    fields: all
    aggregate_fields: true
  # ==== end Chapter 4 sweeps ====

  # ==== Chapter 5 sweeps (thesis resolution) ====
  # The thesis code's characteristic point (a_c, b_c) = (1, 10^-2.5), which §5.2 puts on the regime I/II
  # boundary; in this model it lies deep in regime I (docs/CHOICES.md E24).  Frequency lines move along the diagonal
  # (a, b) = (a_c, b_c)·x with x = f/f_c (a and b are both proportional to f).
  # S2-diag (Fig 5.1): λ0 = 1, A0 = 2π along x ∈ 10^[-1:0.1:2], 31 runs: the 21-point line
  # x ∈ [0.1, 10] of the thesis plus 10 points up to x = 100.  In this model (1, 10^-2.5) lies
  # inside regime I and the line crosses the I/II boundary (the thesis's f_c, §5.2.1) near
  # x ≈ 8, so f_max ≈ 5 f_c needs the extension (E24).  The part with b < 1e-3 lies outside
  # the S2 grid, hence the direct line.
  S2_diag:
    long_name: frequency line through (1, 10^-2.5) (S2-diag, Fig 5.1)
    fixed: {lam0: 1.0, A0: 6.283185307179586}
    axes:
      - {name: x, param: null, logspace: {start: -1, stop: 2, num: 31}, units: "1", long_name: "diagonal coordinate x = f/f(1, 10^-2.5)"}
    derived:
      - {rule: frequency_diagonal, args: {a_c: 1.0, b_c: 0.0031622776601683794, x: x}}

  # S2-path (Fig 5.4): the observed waveform λ0 = 1, A0 = 2π across µ/µ0 ∈ [1, 1e4] (20 values),
  # at the fixed frequency f0 and with the sigmoid adaptation f/f0 = f_min + (1 - f_min)/(1 +
  # exp(α(log10 µ/µ0 - θ))).  Parameters of the Fig 5.4 caption, (a0, b0) = (0.5, 0.02), θ = 2,
  # with the code's α = 3 (E26); 2 x 20 = 40 runs.
  S2_path:
    long_name: fixed and adapted frequency across viscosity (S2-path, Fig 5.4)
    fixed: {lam0: 1.0, A0: 6.283185307179586}
    grids:
      - name: fixed
        axes:
          - &S2_path_mu {name: mu_rel, param: null, logspace: {start: 0, stop: 4, num: 20}, units: "1", long_name: "viscosity mu/mu0"}
          - {name: adapted, param: null, values: [false], units: "1", long_name: "frequency adapted to the viscosity"}
        derived:
          - {rule: frequency_adaptation, args: {a0: 0.5, b0: 0.02, theta: 2.0, alpha: 3.0, f_min: 0.1, adapt: false}}
      - name: adapted
        axes:
          - *S2_path_mu
          - {name: adapted, param: null, values: [true], units: "1", long_name: "frequency adapted to the viscosity"}
        derived:
          - {rule: frequency_adaptation, args: {a0: 0.5, b0: 0.02, theta: 2.0, alpha: 3.0, f_min: 0.1, adapt: true}}

  # S3 (Fig 5.2): shape grid λ0 [0.5:0.1:2.0] (16) x c0 [0.4:0.1:1.6] (13) at the code's (a_c, b_c); 208 runs
  # (c0 from 0.4 as in the thesis figure, code default 0.5: E25).  The emergent λ, A, c, ψ̄ and
  # u_T,max come from the stored last-period fields (kinematics).
  S3:
    long_name: shape grid at the thesis code's (a_c, b_c) = (1, 10^-2.5) (S3, Fig 5.2)
    fixed: {a: 1.0, b: 0.0031622776601683794}
    axes:
      - {name: lam0, step: {start: 0.5, stop: 2.0, step: 0.1}}
      - {name: c0, step: {start: 0.4, stop: 1.6, step: 0.1}}
    fields: [kappa, r2, r3, u2, u3]
    fields_window: last_period
    fields_dt: 0.02
    s_report: 65
    kinematics: true

  # S4 (Fig 5.3): 30 frequencies x = f/f_c ∈ logspace(0, 2.5) on the diagonal through (a_c, b_c)
  # x λ0 [0.5:0.1:2.0] (16) x A0 [1:1:15] (15) = 7200 runs: the thesis code's A-λ sweep, whose
  # A0 range holds the power limit A0 <= 12 of Fig 5.3 (E24, E25).  The code's c-λ variant is
  # the option of replacing the A0 axis by {name: c0, step: {start: 0.4, stop: 1.6, step: 0.1}}.
  S4:
    long_name: frequency x shape grid on the diagonal (S4, Fig 5.3)
    axes:
      - {name: x, param: null, logspace: {start: 0, stop: 2.5, num: 30}, units: "1", long_name: "diagonal coordinate x = f/f(1, 10^-2.5)"}
      - {name: lam0, step: {start: 0.5, stop: 2.0, step: 0.1}}
      - {name: A0, step: {start: 1.0, stop: 15.0, step: 1.0}}
    derived:
      - {rule: frequency_diagonal, args: {a_c: 1.0, b_c: 0.0031622776601683794, x: x}}
    fields: [kappa, r2, r3]  # no u: u_T,max is only drawn for S3 (Fig 5.2C); saves 0.5 GB
    fields_window: last_period
    fields_dt: 0.02
    s_report: 65
    kinematics: true

  # S5 (Figs 5.5-5.8): the generic swimmer across µ/µ0 = logspace(0, 4, 20) with the adapted
  # frequency of the thesis code's c-λ sweep, (a0, b0) = (0.1, 0.02), θ = 2.5, α = 3 (E26),
  # x λ0 (16) x c0 [0.4:0.1:2.4] (21) = 6720 runs.  c0 reaches beyond the code's 1.6: §5.3.2 reports an
  # interior c0,max = 1.75 at 10^4 µ0 "within the specified range", and §3.5.2 sweeps c0 up to 2.0; at 10^4 µ0
  # our fastest waveform sits at c0 ≈ 2.0, so 2.4 keeps it interior (docs/CHOICES.md E25).  The 4 reruns of
  # Fig 5.6 at the off-grid optima are the dependent sweep S5_optima (src/undulate/pipeline/catalogue/chapter5.py).
  S5:
    long_name: shape grid across viscosity with adapted frequency (S5, Figs 5.5-5.8)
    axes:
      - {name: mu_rel, param: null, logspace: {start: 0, stop: 4, num: 20}, units: "1", long_name: "viscosity mu/mu0"}
      - {name: lam0, step: {start: 0.5, stop: 2.0, step: 0.1}}
      - {name: c0, step: {start: 0.4, stop: 2.4, step: 0.1}}
    derived:
      - {rule: frequency_adaptation, args: {a0: 0.1, b0: 0.02, theta: 2.5, alpha: 3.0, f_min: 0.1}}
    fields: [kappa, r2, r3]  # no u: u_T,max is only drawn for S3 (Fig 5.2C); saves 0.5 GB
    fields_window: last_period
    fields_dt: 0.02
    s_report: 65
    kinematics: true
  # ==== end Chapter 5 sweeps ====

  # ==== Chapter 6 sweeps (thesis resolution) ====
  # Chapter 6 and Appendix A (C. elegans).  Preset c_elegans: Tab. 6.1 with the code's E = 1.21e5 Pa,
  # xi = 0.01 s (docs/CHOICES.md E6, E7), L0 = 1130 um, R = 32 um, so Kc, g, K_par follow from L0, R (Tab. 6.2).
  # S6: the (a, b) map at the water waveform lam0 = lam_fit(mu0) = 1.457, A0 = A_fit(mu0) = 2.945 (Fig 6.2A):
  # a = 10^[-2:0.1:3] (51) x b = 10^[-3:0.1:0] (31) = 1581 runs (the code's a-range, E19).
  S6:
    long_name: C. elegans water waveform over the a-b plane (S6)
    preset: c_elegans
    fixed: {lam0: 1.457, A0: 2.945}
    axes:
      - {name: a, logspace: {start: -2, stop: 3, num: 51}}
      - {name: b, logspace: {start: -3, stop: 0, num: 31}}

  # S6-diag: the frequency line through the characteristic point, f = f_c x with f_c = f_fit(mu0) = 1.7125 Hz
  # and x = logspace(-1, 1, 21), so (a, b) = (a_c, b_c) x (21 runs, Figs 6.2B-D).  xi is the E6 choice:
  # 0.01 s (code default, Fig A.2) here; 5.0e-3 s (Tab. 6.1) is the alternative.
  S6_diag:
    long_name: C. elegans frequency line in water (S6-diag)
    preset: c_elegans
    fixed: {xi: 1.0e-2}
    axes:
      - {name: x, param: null, logspace: {start: -1, stop: 1, num: 21}, paired: {f: 1.7125}, units: "1", long_name: "frequency relative to f_c, f/f_c"}

  # S7: shape grid in water, lam0 [0.5:0.1:2.0] (16) x c0 [0.4:0.1:2.0] (17) = 272 runs at f_c, mu0
  # (a = 0.057, b = 0.017; Fig A.2, E33).
  S7:
    long_name: C. elegans shape grid in water (S7)
    preset: c_elegans
    axes:
      - {name: lam0, step: {start: 0.5, stop: 2.0, step: 0.1}}
      - {name: c0, step: {start: 0.4, stop: 2.0, step: 0.1}}

  # S8: E 10^[4:0.2:6] (11) x xi 10^[-3:0.2:-1] (11) x mu 10^[-3:0.2:1] (21) = 2541 runs; f, lam0, A0 from
  # the Fang-Yen fits at each mu (Fig 6.3); scalars only.
  S8:
    long_name: body stiffness x damping x viscosity along the fitted gait (S8)
    preset: c_elegans
    axes:
      - {name: E, logspace: {start: 4, stop: 6, num: 11}}
      - {name: xi, logspace: {start: -3, stop: -1, num: 11}}
      - {name: mu, logspace: {start: -3, stop: 1, num: 21}}
    derived: [{rule: fang_yen_gait}]

  # S9: mu 10^[-3:0.2:1] (21; the thesis's grid, E31) x lam0 [0.5:0.1:2.0] (16) x c0 [0.4:0.1:2.0] (17)
  # = 5712 runs at E = 1.21e5 Pa, eta = 10^3.35 Pa s (xi = eta/E = 10^-1.733 s); f from the fit at each mu
  # (Fig 6.4).  Last-period fields every 0.02 periods on 65 nodes feed the angles of attack.
  S9:
    long_name: C. elegans shape grid across viscosity (S9)
    preset: c_elegans
    fixed: {E: 1.21e+5, xi: 1.850183e-2}
    axes:
      - {name: mu, logspace: {start: -3, stop: 1, num: 21}}
      - {name: lam0, step: {start: 0.5, stop: 2.0, step: 0.1}}
      - {name: c0, step: {start: 0.4, stop: 2.0, step: 0.1}}
    derived: [{rule: fang_yen_gait, args: {set: [f]}}]
    fields: [kappa, r2, r3]  # no u: u_T,max is only drawn for S3 (Fig 5.2C); saves 0.5 GB
    fields_window: last_period
    fields_dt: 0.02
    s_report: 65
    kinematics: true

  # S10: Kc [1.5:0.25:5.0] (15) x mu 10^[-3:0.2:1] (21) = 315 runs along the fitted gait (Fig A.3).  xi is
  # the E32 choice: 0.01 s (the code, which produced the thesis's Kc range); 1.850183e-2 s is the caption's
  # "optimal" eta = 10^3.35 Pa s.  Only Kc changes; K_gamma and K_par stay at their C. elegans values.
  S10:
    long_name: drag ratio x viscosity along the fitted gait (S10)
    preset: c_elegans
    fixed: {xi: 1.0e-2}
    axes:
      - {name: Kc, step: {start: 1.5, stop: 5.0, step: 0.25}}
      - {name: mu, logspace: {start: -3, stop: 1, num: 21}}
    derived: [{rule: fang_yen_gait}]
  # ==== end Chapter 6 sweeps ====

# per-figure options (config `figures.<id>`), as declared beside each registry entry
# (FIGURE_OPTIONS in src/undulate/pipeline/catalogue/chapterN.py)
figures: {}

resources:
  figure_mem_mb: 4000
  aggregate_runtime: 60
  aggregate_mem_mb: 8000

# per-analysis options, as declared beside each registry entry (ANALYSIS_OPTIONS in
# src/undulate/pipeline/catalogue/chapterN.py; unknown ids and options are refused), by chapter
analysis:
  # ==== Chapter 3 analysis options ====
  # ==== end Chapter 3 analysis options ====
  # ==== Chapter 4 analysis options ====
  # every ambiguity of the thesis is an option here, with its default (docs/CHOICES.md, Chapter 4)
  regimes: {upper: 0.95, lower: 0.05, homogeneity: 0.15, spread_normalisation: mean}   # E21, E14
  regime_points: {edge_is_boundary: true}
  energetics: {work_normalisation: min}         # Fig 4.8B: W/Wmin (caption) or max (text), E22
  bmr_scan: {b_line: caption, n_bmr: 41, panel_bmr: [0.1, 10.0], refine: true, line_normalisation: line}  # E23
  bmr_scan_text: {n_bmr: 41, panel_bmr: [0.1, 10.0], refine: true, line_normalisation: line}   # b = 5e-3 (E23)
  example_profiles: {s_cut: 0.7, amplitude_estimator: max}   # Fig 4.4D cutoff of the text (E15); E14
  regime_snapshots: {n_snapshots: 6}
  # ==== end Chapter 4 analysis options ====
  # ==== Chapter 5 analysis options ====
  # Defaults of undulate.analysis.products.chapter5 / pareto, stated here (docs/CHOICES.md, Chapter 5).
  frequency_modulation:            # Fig 5.1
    characteristic: boundary       # f_c where the line crosses U/Umax = 0.95 (thesis text) | code (x = 1) | a number (E24)
    beta: 1.0                      # BMR T_c/W_c of panels D, E (caption: BMR* = W*_c; E34)
    beta_scan: {start: -3, stop: 3, num: 61}   # log10 range of panel F (not stated in the thesis)
    cot_normalisation: reference   # COT/COT_c (text, Eq. 5.2) | minimum (caption COT/COT_min; E27)
    upper: 0.95                    # regime thresholds U/Umax (D15, E21)
    lower: 0.05
  waveform_modulation:             # Fig 5.2
    levels: [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    bmr_fraction: 0.1              # BMR = 0.1 W_max (caption of Fig 5.2E; E34)
  frequency_waveform:              # Fig 5.3
    amplitude_cap: 12.0            # power limit A0 <= 12 (§5.2.2; E25)
    optimal_f_limit: 4.0           # panels D-F for f/f_c < 4
    levels: [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    bmr_fraction: 0.1
  frequency_adaptation:            # Fig 5.4
    beta0: 0.1                     # BMR T0/W0 of panel E bottom (caption; E34)
  viscosity_waveform:              # Figs 5.5, 5.7, 5.8
    levels: [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    bmr_fraction: 0.1              # BMR*/W*max = 0.1 at each viscosity (Fig 5.5E/F; E34)
  pareto:                          # beyond the thesis (ext5_pareto); refinement ~1000 simulations
    bmr_fraction: 0.1
    fixed_waveform: observed       # frequency strategy at lam0 = 1, A0 = 2 pi | fastest
    amplitude_cap: 12.0
    targets: [0.5, 0.7, 0.9]
    viscosities: [1.0, 100.0, 10000.0]
    line_points: 11
    population: 8
    generations: 4
  # ==== end Chapter 5 analysis options ====
  # ==== Chapter 6 analysis options ====
  # Chapter 6 / Appendix A (docs/CHOICES.md, Chapter 6 entries; every value here is the default)
  fang_yen_fits: {seeds: null, log10_mu_range: [-3.5, 1.7], n_curve: 261}    # E38: scipy default seeds for lambda, f
  c_elegans_water: {beta: 0.5, beta_range: [-2.0, 1.0], n_beta: 61, observed_band: fang_yen, upper: 0.95, lower: 0.05}  # E39: fang_yen | text
  material_inference: {mu_ip_method: linear, slice_xi: 1.0e-2, slice_E: 1.0e+5, example_E: 158489.319246, example_xi: 0.0158489319246, reference_E: 1.21e+5}  # E40: linear | logistic
  gait_transition: {levels: [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9], waveform: preferred, data_levels: [0.3, 0.65]}  # preferred | emergent
  geometric_model: {lam: [0.5, 2.0, 61], c: [0.4, 1.6, 61], example_c: [0.4, 0.8, 1.2, 1.6], example_lam: 1.0, time: 0.0, integration_constant: false, n_s: 401, n_t: 64}  # E35
  c_elegans_shape_water: {beta: 0.5, refine: 100}    # E33, E34: BMR = beta W_c
  drag_ratio_fit: {level: 0.95}
  # beyond the thesis (ext6_uncertainty): bootstrap samples of the fits; gaits resimulated on the S8 (E, xi)
  # grid, 121 runs each (50 x 121 + 121 = 6171 runs, ~7 min at 64 ms a run); docs/CHOICES.md, "Uncertainty"
  uncertainty: {samples: 2000, resimulate: 50, level: 0.95, seed: 20240217, xi_alternative: 5.0e-3, thesis_E: 1.21e+5}
  # ==== end Chapter 6 analysis options ====
