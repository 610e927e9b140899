$schema: "https://json-schema.org/draft/2020-12/schema"
title: undulate pipeline configuration
description: >
  Validated by the Snakefile before any job is scheduled. The checks JSON schema cannot express
  (repeated YAML keys, YAML 1.1 exponent strings, inverted or empty ranges, axis lengths, two axes
  setting one parameter, derived rules, stored fields, the options declared beside every registry
  entry, point sizes against job resources) are made by undulate.pipeline.config.prepare_config
  with errors that name the offending config key. Every default of the configuration is written
  here, and only here (undulate.pipeline.schema.schema_default reads them).
type: object
additionalProperties: false
properties:
  results_dir:
    type: string
    minLength: 1
    default: results
    description: where every pipeline output goes (points/, chunks/, sweeps/, figures/, logs/)
  chunk_size:
    type: integer
    minimum: 1
    default: 20
    description: target number of points per simulation job (per-sweep override possible)
  sim_batch:
    type: integer
    minimum: 1
    default: 64
    description: >
      points per simulate_batch call inside a job (the solver advances points with equal numerics
      together); each call's results are written before the next call starts
  max_points:
    type: integer
    minimum: 1
    default: 50000
    description: refuse any sweep with more points than this, before expanding it
  simulator:
    type: string
    pattern: "^[A-Za-z_][A-Za-z0-9_.]*:[A-Za-z_][A-Za-z0-9_]*$"
    default: "undulate.model.solver:simulate_batch"
    description: the simulate_batch function (module:function); tests substitute a fake
  analysis:
    type: [object, "null"]
    description: per-analysis options, as declared beside each entry of undulate.pipeline.catalogue (ANALYSIS_OPTIONS)
    additionalProperties:
      type: [object, "null"]
  retry_failed:
    type: boolean
    default: false
    description: re-simulate points whose cached result recorded a failure
  numerics:
    description: numerics defaults applied to every sweep (a sweep's fixed/axes override them)
    $ref: "#/$defs/parameters"
  sweeps:
    type: object
    minProperties: 1
    propertyNames:
      pattern: "^[A-Za-z][A-Za-z0-9_]*$"
    additionalProperties:
      $ref: "#/$defs/sweep"
  figures:
    type: object
    description: per-figure options handed to undulate.figures.render_figure, as declared beside each entry of undulate.pipeline.catalogue (FIGURE_OPTIONS)
    propertyNames:
      pattern: "^(fig|video|ext)[0-9A]+_[0-9a-z_]+$"
    additionalProperties:
      type: object
  resources:
    type: object
    additionalProperties: false
    description: memory (MB) and wall time (minutes) requested by figure, analysis and aggregate jobs
    properties:
      figure_mem_mb: {type: integer, minimum: 1, default: 2000}
      analysis_mem_mb: {type: integer, minimum: 1, default: 2000}
      analysis_runtime: {type: integer, minimum: 1, default: 30}
      figure_runtime: {type: integer, minimum: 1, default: 20}
      aggregate_mem_mb: {type: integer, minimum: 1, default: 2000}
      aggregate_runtime: {type: integer, minimum: 1, default: 30}
required: [sweeps]

$defs:
  number: {type: number}
  positive_int:
    type: integer
    exclusiveMinimum: 0
  parameters:
    type: object
    additionalProperties: false
    properties:
      a: {type: number, exclusiveMinimum: 0}
      b: {type: number, minimum: 0}
      p: {type: number, exclusiveMinimum: 0, maximum: 1}
      g: {type: number, exclusiveMinimum: 0}
      Kc: {type: number, exclusiveMinimum: 0}
      Kgamma: {type: number, exclusiveMinimum: 0}
      Kpar: {type: number, minimum: 0}
      A0: {type: number, minimum: 0}
      c0: {type: number, minimum: 0}
      lam0: {type: number, exclusiveMinimum: 0}
      s_head: {type: number, minimum: 0, maximum: 1}
      s_tail: {type: number, minimum: 0, maximum: 1}
      mask_width: {type: number, exclusiveMinimum: 0}
      ramp: {type: boolean}
      ramp_time: {type: number}
      ramp_width: {type: number, exclusiveMinimum: 0}
      phi: {type: string, enum: [uniform, spheroid]}
      mesh: {type: string, enum: [uniform, graded]}
      N: {$ref: "#/$defs/positive_int", description: number of nodes (must be > 0; the solver needs >= 3)}
      dt: {type: number, exclusiveMinimum: 0}
      k: {type: integer, minimum: 1, maximum: 5}
      T: {type: number, exclusiveMinimum: 0}
      iterate: {type: boolean}
      newton_tol: {type: number, exclusiveMinimum: 0}
      max_newton: {$ref: "#/$defs/positive_int"}
      dt_report: {type: number, exclusiveMinimum: 0}
      retry: {type: boolean}
      E: {type: number, exclusiveMinimum: 0}
      xi: {type: number, minimum: 0}
      mu: {type: number, exclusiveMinimum: 0}
      f: {type: number, exclusiveMinimum: 0}
      L0: {type: number, exclusiveMinimum: 0}
      R: {type: number, exclusiveMinimum: 0}
      poisson: {type: number, exclusiveMinimum: -1, maximum: 0.5}
  range:
    type: object
    additionalProperties: false
    required: [start, stop, num]
    properties:
      start: {type: number}
      stop: {type: number}
      num: {type: integer, minimum: 1}
  step_range:
    type: object
    additionalProperties: false
    required: [start, stop, step]
    properties:
      start: {type: number}
      stop: {type: number}
      step: {type: number, exclusiveMinimum: 0}
  axis:
    type: object
    additionalProperties: false
    required: [name]
    properties:
      name: {type: string, pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
      values:
        type: array
        minItems: 1
        items: {type: [number, boolean, string]}
      linspace: {$ref: "#/$defs/range"}
      logspace: {$ref: "#/$defs/range", description: start and stop are log10 exponents}
      step: {$ref: "#/$defs/step_range"}
      param: {type: [string, "null"], description: parameter set by this axis (default its name; null = coordinate only)}
      paired:
        type: object
        minProperties: 1
        description: parameters moving together along this axis, each a factor on the axis value or a list of values
        additionalProperties:
          anyOf:
            - {type: number}
            - {type: array, minItems: 1, items: {type: [number, boolean, string]}}
      units: {type: string}
      long_name: {type: string}
    allOf:
      - if: {properties: {name: {const: N}}, required: [values]}
        then: {properties: {values: {items: {$ref: "#/$defs/positive_int"}}}}
  derived:
    type: array
    items:
      type: object
      additionalProperties: false
      required: [rule]
      properties:
        rule: {type: string}
        args: {type: object}
  grid:
    type: object
    additionalProperties: false
    properties:
      name: {type: string}
      preset: {type: string}
      fixed: {$ref: "#/$defs/parameters"}
      axes: {type: array, items: {$ref: "#/$defs/axis"}}
      derived: {$ref: "#/$defs/derived"}
  sweep:
    type: object
    additionalProperties: false
    properties:
      long_name: {type: string}
      description: {type: string}
      preset: {type: string}
      fixed: {$ref: "#/$defs/parameters"}
      axes: {type: array, items: {$ref: "#/$defs/axis"}}
      grids: {type: array, minItems: 1, items: {$ref: "#/$defs/grid"}}
      derived: {$ref: "#/$defs/derived"}
      dims: {type: array, items: {type: string}}
      fields:
        description: "'none', 'all' or a list of single-run dataset variable names"
        anyOf:
          - {type: string, enum: [none, all]}
          - {type: array, items: {type: string}}
      fields_window:
        description: "'all', 'last_period' or a time t_min (keep t >= t_min)"
        anyOf:
          - {type: string, enum: [all, last_period]}
          - {type: number, minimum: 0}
      fields_dt: {type: number, exclusiveMinimum: 0, description: sub-sample stored fields to this time step}
      fields_dtype: {type: string, enum: [float32, float64], description: storage precision of the 2-d fields}
      kinematics:
        description: per-point wave kinematics of the stored fields (true, or options for point_kinematics)
        anyOf:
          - {type: boolean}
          - {type: object}
      aggregate_fields: {type: boolean, description: copy stored fields into the aggregate (small sweeps only)}
      max_points: {$ref: "#/$defs/positive_int"}
      layout: {type: string, enum: [grid, points], description: "aggregate as the axes' outer product (grid) or along one dim 'point'"}
      s_report: {type: integer, minimum: 2}
      chunk_size: {$ref: "#/$defs/positive_int"}
      n_chunks: {$ref: "#/$defs/positive_int"}
      attrs: {type: object}
      resources:
        type: object
        additionalProperties: false
        properties:
          minutes_per_point:
            type: number
            exclusiveMinimum: 0
            default: 0.01
            description: wall time estimate per simulation (ten times a default-numerics point)
          mem_mb: {type: integer, exclusiveMinimum: 0, default: 2000, description: memory of a chunk job}
