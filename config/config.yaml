# Thesis-resolution configuration (Deutz 2024, Chapter 3).  `config/smoke.yaml` is merged over
# this file for CI (Snakemake semantics: mappings merge key by key, lists are replaced whole).
# Validated against workflow/schemas/config.schema.yaml; the sweep language is documented in
# src/undulate/sweeps.py.

results_dir: results        # override with --config results_dir=/some/clean/dir
chunk_size: 256             # points per job: ~17 s of batched simulation at the default numerics vs ~0.85 s of job overhead
sim_batch: 64               # points per simulate_batch call (solver batches equal numerics); written per call
retry_failed: false         # true: re-simulate points whose cached result is a failure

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
    chunk_size: 4         # runs take minutes at thesis resolution
    dims: [dt, N, k, iterate]
    layout: points        # one dim `point`; dt, N, k, iterate, is_reference are coordinates
    attrs: {reference_dt: 1.0e-4, reference_N: 1000, reference_k: 5}
    resources: {minutes_per_point: 60, mem_mb: 4000}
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
  # ==== end Chapter 4 sweeps ====

  # ==== Chapter 5 sweeps (thesis resolution) ====
  # The characteristic point (a_c, b_c) = (1, 10^-2.5) of §5.2 sits on the regime I/II boundary
  # (thesis code; docs/CHOICES.md E24).  Frequency lines move along the diagonal
  # (a, b) = (a_c, b_c)·x with x = f/f_c (a and b are both proportional to f).
  # S2-diag (Fig 5.1): λ0 = 1, A0 = 2π along f/f_c ∈ [0.1, 10]; 21 runs.  The part with
  # b < 1e-3 lies outside the S2 grid, hence the direct line (E24).
  S2_diag:
    long_name: frequency line through (a_c, b_c) (S2-diag, Fig 5.1)
    fixed: {lam0: 1.0, A0: 6.283185307179586}
    axes:
      - {name: x, param: null, logspace: {start: -1, stop: 1, num: 21}, units: "1", long_name: "frequency f/f_c"}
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

  # S3 (Fig 5.2): shape grid λ0 [0.5:0.1:2.0] (16) x c0 [0.4:0.1:1.6] (13) at (a_c, b_c); 208 runs
  # (c0 from 0.4 as in the thesis figure, code default 0.5: E25).  The emergent λ, A, c, ψ̄ and
  # u_T,max come from the stored last-period fields (kinematics).
  S3:
    long_name: shape grid at (a_c, b_c) (S3, Fig 5.2)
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
      - {name: x, param: null, logspace: {start: 0, stop: 2.5, num: 30}, units: "1", long_name: "frequency f/f_c"}
      - {name: lam0, step: {start: 0.5, stop: 2.0, step: 0.1}}
      - {name: A0, step: {start: 1.0, stop: 15.0, step: 1.0}}
    derived:
      - {rule: frequency_diagonal, args: {a_c: 1.0, b_c: 0.0031622776601683794, x: x}}
    fields: [kappa, r2, r3, u2, u3]
    fields_window: last_period
    fields_dt: 0.02
    s_report: 65
    kinematics: true

  # S5 (Figs 5.5-5.8): the generic swimmer across µ/µ0 = logspace(0, 4, 20) with the adapted
  # frequency of the thesis code's c-λ sweep, (a0, b0) = (0.1, 0.02), θ = 2.5, α = 3 (E26),
  # x λ0 (16) x c0 [0.5:0.1:1.6] (12) = 3840 runs.  The 4 reruns of Fig 5.6 at the off-grid
  # optima are the dependent sweep S5_optima (src/undulate/pipeline/catalogue/chapter5.py).
  S5:
    long_name: shape grid across viscosity with adapted frequency (S5, Figs 5.5-5.8)
    axes:
      - {name: mu_rel, param: null, logspace: {start: 0, stop: 4, num: 20}, units: "1", long_name: "viscosity mu/mu0"}
      - {name: lam0, step: {start: 0.5, stop: 2.0, step: 0.1}}
      - {name: c0, step: {start: 0.5, stop: 1.6, step: 0.1}}
    derived:
      - {rule: frequency_adaptation, args: {a0: 0.1, b0: 0.02, theta: 2.5, alpha: 3.0, f_min: 0.1}}
    fields: [kappa, r2, r3, u2, u3]
    fields_window: last_period
    fields_dt: 0.02
    s_report: 65
    kinematics: true
  # ==== end Chapter 5 sweeps ====

  # ==== Chapter 6 sweeps (thesis resolution) ====
  # ==== end Chapter 6 sweeps ====

# per-figure options for undulate.figures.make_figure (free-form)
figures: {}

resources:
  figure_runtime: 20
  figure_mem_mb: 4000
  aggregate_runtime: 60
  aggregate_mem_mb: 8000

# per-analysis options (free-form per analysis id), by chapter
analysis:
  # ==== Chapter 3 analysis options ====
  # ==== end Chapter 3 analysis options ====
  # ==== Chapter 4 analysis options ====
  # ==== end Chapter 4 analysis options ====
  # ==== Chapter 5 analysis options ====
  # ==== end Chapter 5 analysis options ====
  # ==== Chapter 6 analysis options ====
  # ==== end Chapter 6 analysis options ====
