# Smoke configuration (docs/CHOICES.md, "Smoke grids"): reduced grids that exercise every code path in minutes.
# Used as `snakemake --cores 2 all_figures --configfile config/smoke.yaml`; it is merged over
# config/config.yaml (mappings merge, lists replace), so it restates every list it changes.

# points per simulation job: a smoke point costs 10-50 ms batched and a chunk job about 1.5 s before its
# first point (process start, imports, loading the cached compiled time step), so 64 a job (S5 in two
# chunks, still an aggregation over chunks) rather than the 18 chosen when a point cost seconds: the
# smoke run's 35 chunk jobs become 19, and its CPU 393-398 -> 358-360 s (2 runs each, 2026-12-22)
chunk_size: 64

numerics:
  N: 100
  dt: 1.0e-2
  k: 2
  iterate: false
  T: 5.0
  dt_report: 1.0e-2

sweeps:
  showcase:
    long_name: showcase run (S0, smoke)
    preset: showcase
    fixed: {N: 100, dt: 1.0e-2, k: 2}
    fields: all
    fields_dtype: float64   # one run: keep every bit (Figs 3.5-3.7 recompute from the fields)
    resources: {minutes_per_point: 1, mem_mb: 2000}

  # S1 smoke: dt x N x k x Picard, 54 runs; the reference (0.005, 200, 3) is also a grid point.
  # dt_report = 0.02 is a whole multiple of every dt on the grid.
  convergence:
    long_name: convergence and runtime (S1, smoke)
    preset: showcase
    fixed: {dt_report: 2.0e-2, retry: false}
    fields: none
    chunk_size: 18
    dims: [dt, N, k, iterate]
    layout: points        # one dim `point`; dt, N, k, iterate, is_reference are coordinates
    attrs: {reference_dt: 5.0e-3, reference_N: 200, reference_k: 3}
    resources: {minutes_per_point: 1, mem_mb: 2000}
    grids:
      - name: full
        axes:
          - {name: dt, values: [2.0e-2, 1.0e-2, 5.0e-3]}
          - {name: N, values: [50, 100, 200]}
          - {name: k, step: {start: 1, stop: 3, step: 1}}
          - {name: iterate, values: [true, false]}
      - name: reference
        fixed: {dt: 5.0e-3, N: 200, k: 3}
        axes:
          - {name: iterate, values: [true, false]}

  # ==== Chapter 4 sweeps (smoke) ====
  # S2 smoke (docs/CHOICES.md, "Smoke grids"): a = 10^{-2, -1, 0, 1, 2.5, 4} x b = 10^{-3, -2.5, -2, -1, 0}, 30 runs: all
  # regimes, sigma_A/A > 0.15, no wavelength at a = 10^4, the examples' row b = 0.01, the b = 10^-2.5
  # line of Fig 4.9C/D and the BMR scan.
  S2:
    long_name: a-b plane at lam0 = 1, c0 = 1 (S2, smoke)
    fixed: {lam0: 1.0, c0: 1.0}
    axes:
      - {name: a, values: [0.01, 0.1, 1.0, 10.0, 316.227766017, 10000.0]}
      - {name: b, values: [0.001, 0.00316227766017, 0.01, 0.1, 1.0]}
    fields: [kappa, r2, r3, u2, u3]
    fields_window: 1.0
    fields_dt: 0.02
    s_report: 65
    kinematics: true

  S2_examples:
    long_name: example runs of Figs 4.2-4.4 (S2 extras, smoke)
    fixed: {lam0: 1.0, c0: 1.0, b: 0.01}
    axes:
      - {name: a, values: [1.0, 300.0]}
    layout: points
    fields: all
    aggregate_fields: true
  # ==== end Chapter 4 sweeps ====

  # ==== Chapter 5 sweeps (smoke) ====
  # docs/CHOICES.md, "Smoke grids" grids: every shape grid is at least 4 x 4 (bicubic splines, crossing contours).
  S2_diag:
    long_name: frequency line through (a_c, b_c) (S2-diag, smoke)
    axes:
      - {name: x, param: null, logspace: {start: -1, stop: 2, num: 6}, units: "1", long_name: "diagonal coordinate x = f/f(1, 10^-2.5)"}

  S2_path:
    long_name: fixed and adapted frequency across viscosity (S2-path, smoke)
    grids:
      - name: fixed
        axes:
          - &S2_path_mu_smoke {name: mu_rel, param: null, logspace: {start: 0, stop: 4, num: 3}, units: "1", long_name: "viscosity mu/mu0"}
          - {name: adapted, param: null, values: [false], units: "1", long_name: "frequency adapted to the viscosity"}
        derived:
          - {rule: frequency_adaptation, args: {a0: 0.5, b0: 0.02, theta: 2.0, alpha: 3.0, f_min: 0.1, adapt: false}}
      - name: adapted
        axes:
          - *S2_path_mu_smoke
          - {name: adapted, param: null, values: [true], units: "1", long_name: "frequency adapted to the viscosity"}
        derived:
          - {rule: frequency_adaptation, args: {a0: 0.5, b0: 0.02, theta: 2.0, alpha: 3.0, f_min: 0.1, adapt: true}}

  S3:
    long_name: shape grid at the thesis code's (a_c, b_c) = (1, 10^-2.5) (S3, smoke)
    axes:
      - {name: lam0, values: [0.5, 1.0, 1.5, 2.0]}
      - {name: c0, values: [0.4, 0.8, 1.2, 1.6]}

  S4:
    long_name: frequency x shape grid on the diagonal (S4, smoke)
    axes:
      - {name: x, param: null, values: [1.0, 6.309573444801933, 50.11872336272722, 316.22776601683796], units: "1", long_name: "diagonal coordinate x = f/f(1, 10^-2.5)"}
      - {name: lam0, values: [0.5, 1.0, 1.5, 2.0]}
      - {name: A0, values: [1.0, 5.0, 9.0, 13.0]}

  S5:
    long_name: shape grid across viscosity with adapted frequency (S5, smoke)
    axes:
      - {name: mu_rel, param: null, logspace: {start: 0, stop: 4, num: 4}, units: "1", long_name: "viscosity mu/mu0"}
      - {name: lam0, values: [0.5, 1.0, 1.5, 2.0]}
      - {name: c0, linspace: {start: 0.4, stop: 2.4, num: 5}}
  # ==== end Chapter 5 sweeps ====

  # ==== Chapter 6 sweeps (smoke) ====
  # Chapter 6 smoke grids (docs/CHOICES.md, "Smoke grids"): S6 4 x 4 + S6-diag 4, S7 4 x 4, S8 3 x 3 x 5, S9 3 x 4 x 4,
  # S10 3 x 4 = 153 runs.  The smoke S6-diag has no x = 1 point: U_c, W_c are interpolated in log f.
  S6:
    long_name: C. elegans water waveform over the a-b plane (S6, smoke)
    preset: c_elegans
    fixed: {lam0: 1.457, A0: 2.945}
    axes:
      - {name: a, values: [0.01, 0.1, 1.0, 10.0]}
      - {name: b, values: [0.001, 0.01, 0.1, 1.0]}

  S6_diag:
    long_name: C. elegans frequency line in water (S6-diag, smoke)
    preset: c_elegans
    fixed: {xi: 1.0e-2}
    axes:
      - {name: x, param: null, values: [0.1, 0.464158883361, 2.15443469003, 10.0], paired: {f: 1.7125}, units: "1", long_name: "frequency relative to f_c, f/f_c"}

  S7:
    long_name: C. elegans shape grid in water (S7, smoke)
    preset: c_elegans
    axes:
      - {name: lam0, values: [0.5, 1.0, 1.5, 2.0]}
      - {name: c0, values: [0.4, 0.9, 1.5, 2.0]}

  S8:
    long_name: body stiffness x damping x viscosity along the fitted gait (S8, smoke)
    preset: c_elegans
    axes:
      - {name: E, logspace: {start: 4, stop: 6, num: 3}}
      - {name: xi, logspace: {start: -3, stop: -1, num: 3}}
      - {name: mu, logspace: {start: -3, stop: 1, num: 5}}
    derived: [{rule: fang_yen_gait}]

  S9:
    long_name: C. elegans shape grid across viscosity (S9, smoke)
    preset: c_elegans
    fixed: {E: 1.21e+5, xi: 1.850183e-2}
    axes:
      - {name: mu, logspace: {start: -3, stop: 1, num: 3}}
      - {name: lam0, values: [0.5, 1.0, 1.5, 2.0]}
      - {name: c0, values: [0.4, 0.9, 1.5, 2.0]}
    derived: [{rule: fang_yen_gait, args: {set: [f]}}]
    fields: [kappa, r2, r3]  # no u: u_T,max is only drawn for S3 (Fig 5.2C); saves 0.5 GB
    fields_window: last_period
    fields_dt: 0.02
    s_report: 65
    kinematics: true

  S10:
    long_name: drag ratio x viscosity along the fitted gait (S10, smoke)
    preset: c_elegans
    fixed: {xi: 1.0e-2}
    axes:
      - {name: Kc, values: [1.5, 3.25, 5.0]}
      - {name: mu, logspace: {start: -3, stop: 1, num: 4}}
    derived: [{rule: fang_yen_gait}]
  # ==== end Chapter 6 sweeps ====

# the animations with fewer frames than the full configuration draws (every few samples, the first and the
# last always; undulate.figures.frame_indices): each frame takes every path of the drawing, so fewer only
# make a shorter GIF. Video 3.1 26 of the run's 501 samples (stride 20, 101 frames otherwise), Video 4.1
# 11 of the scan's 41 BMR* (stride 4); the two jobs drew for 10 s and 23 s
figures:
  video3_1: {frames: 26}
  video4_1: {frames: 11}

# per-analysis options (free-form per analysis id), by chapter
analysis:
  # ==== Chapter 3 analysis options ====
  # ==== end Chapter 3 analysis options ====
  # ==== Chapter 4 analysis options ====
  # every ambiguity of the thesis is an option here, with its default (docs/CHOICES.md, Chapter 4)
  regimes: {upper: 0.95, lower: 0.05, homogeneity: 0.15, spread_normalisation: mean}   # E21, E14
  regime_points: {edge_is_boundary: true}
  energetics: {work_normalisation: min}         # Fig 4.8B: W/Wmin (caption) or max (text), E22
  bmr_scan: {b_line: caption, n_bmr: 41, panel_bmr: [0.1, 10.0], refine: true, line_normalisation: line}  # E23
  # the smoke grid has no row near b = 5e-3 (E23): its Video 4.1 uses the b = 10^-2.5 row
  bmr_scan_text: {b_line: caption, n_bmr: 41, panel_bmr: [0.1, 10.0], refine: true, line_normalisation: line}
  example_profiles: {s_cut: 0.7, amplitude_estimator: max}   # Fig 4.4D cutoff of the text (E15); E14
  regime_snapshots: {n_snapshots: 6}
  headline_ch3: {grid_note: "smoke grid and numerics (S1 smoke: dt ≥ 5e-3, N ≤ 200, k ≤ 3)"}
  headline_ch4: {grid_note: "smoke grid and numerics (N = 100, dt = 0.01, k = 2)"}
  # ==== end Chapter 4 analysis options ====
  # ==== Chapter 5 analysis options ====
  headline_ch5: {grid_note: "smoke grids and numerics (N = 100, dt = 0.01, k = 2)"}
  pareto:                          # a few seconds: one target, the two ends of the S5 range, a short search
    targets: [0.7]
    viscosities: [1.0, 10000.0]
    line_points: 5
    population: 5
    generations: 1
  # ==== end Chapter 5 analysis options ====
  # ==== Chapter 6 analysis options ====
  # Chapter 6 / Appendix A smoke: the analytic Fig A.1 on a 20 x 20 grid (docs/CHOICES.md, "Smoke grids")
  geometric_model: {lam: [0.5, 2.0, 20], c: [0.4, 1.6, 20], n_s: 201, n_t: 32}
  # uncertainty: 400 bootstrap samples, 4 gaits resimulated on the 3 x 3 S8 grid (45 runs, a few seconds)
  uncertainty: {samples: 400, resimulate: 4}
  # ==== end Chapter 6 analysis options ====
