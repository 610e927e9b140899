# Sweep for benchmarks/pipeline_overhead.sh: the thesis's a-b grid S2 (61 x 31 = 1891 points,
# thesis §3.5.2) at the default numerics, scalars only -- a thesis-resolution sweep.
sweeps:
  overhead:
    long_name: a-b sweep (S2) for measuring scheduling overhead
    fixed: {lam0: 1.0, c0: 1.0}
    fields: none
    axes:
      - {name: a, logspace: {start: -2, stop: 4, num: 61}}
      - {name: b, logspace: {start: -3, stop: 0, num: 31}}
