# Smoke configuration (FIGURES.md §6): reduced grids that exercise every code path in minutes.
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
