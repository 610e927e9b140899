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

# per-figure options for undulate.figures.make_figure (free-form)
figures: {}

resources:
  figure_runtime: 20
  figure_mem_mb: 4000
  aggregate_runtime: 60
  aggregate_mem_mb: 8000
