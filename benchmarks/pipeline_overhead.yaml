# Sweep for benchmarks/pipeline_overhead.sh: a 16 x 16 slice of the thesis's a-b grid (S2) at the
# default numerics, scalars only -- the typical cost profile of a thesis sweep (~0.1 s per point).
sweeps:
  overhead:
    long_name: a-b sweep for measuring scheduling overhead
    fixed: {lam0: 1.0, c0: 1.0}
    fields: none
    axes:
      - {name: a, logspace: {start: -2, stop: 4, num: 16}}
      - {name: b, logspace: {start: -3, stop: 0, num: 16}}
