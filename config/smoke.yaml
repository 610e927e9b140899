# Smoke configuration (docs/CHOICES.md, "Smoke grids"): reduced grids that exercise every code path in minutes.
# Used as `snakemake --cores 2 all_figures --configfile config/smoke.yaml`; it is merged over
# config/config.yaml (mappings merge, lists replace), so it restates every list it changes.

chunk_size: 18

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
  # ==== end Chapter 4 sweeps ====

  # ==== Chapter 5 sweeps (smoke) ====
  # docs/CHOICES.md, "Smoke grids" grids: every shape grid is at least 4 x 4 (bicubic splines, crossing contours).
  S2_diag:
    long_name: frequency line through (a_c, b_c) (S2-diag, smoke)
    axes:
      - {name: x, param: null, logspace: {start: -1, stop: 1, num: 4}, units: "1", long_name: "frequency f/f_c"}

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
    long_name: shape grid at (a_c, b_c) (S3, smoke)
    axes:
      - {name: lam0, values: [0.5, 1.0, 1.5, 2.0]}
      - {name: c0, values: [0.4, 0.8, 1.2, 1.6]}

  S4:
    long_name: frequency x shape grid on the diagonal (S4, smoke)
    axes:
      - {name: x, param: null, values: [1.0, 6.309573444801933, 50.11872336272722, 316.22776601683796], units: "1", long_name: "frequency f/f_c"}
      - {name: lam0, values: [0.5, 1.0, 1.5, 2.0]}
      - {name: A0, values: [1.0, 5.0, 9.0, 13.0]}

  S5:
    long_name: shape grid across viscosity with adapted frequency (S5, smoke)
    axes:
      - {name: mu_rel, param: null, logspace: {start: 0, stop: 4, num: 4}, units: "1", long_name: "viscosity mu/mu0"}
      - {name: lam0, values: [0.5, 1.0, 1.5, 2.0]}
      - {name: c0, linspace: {start: 0.5, stop: 1.6, num: 4}}
  # ==== end Chapter 5 sweeps ====

  # ==== Chapter 6 sweeps (smoke) ====
  # ==== end Chapter 6 sweeps ====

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
