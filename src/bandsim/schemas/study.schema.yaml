# JSON schema (draft 2020-12, written in YAML) of a study file such as config/sweep.yaml.
# Shipped in the package (bandsim/schemas/); bandsim.study.schema loads it and fills in two parts
# that are generated, never written here: `run` (and each named run) from the parameter table of
# bandsim.params, and `resources` from bandsim.study.resources. Keys and units: docs/study.md.
$schema: "https://json-schema.org/draft/2020-12/schema"
title: bandsim study (Snakemake workflow configuration)
type: object
additionalProperties: false

$defs:
  seeds:
    description: random seeds of the filling, integers >= 0
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: integer, minimum: 0}
  window:
    description: analysis window [first, last] in revolutions (null for an open end); null for the analysis default
    type: [array, "null"]
    minItems: 2
    maxItems: 2
    items: {type: [number, "null"], minimum: 0}
  values:
    type: array
    minItems: 1
    uniqueItems: true

properties:
  name:
    description: >-
      the study's name: its results go to results/<name>/ (default: the stem of the --configfile,
      e.g. endwalls for config/endwalls.yaml; config/sweep.yaml names itself default). Letters,
      digits, _ and -; `accuracy` is reserved for results/accuracy/<name>/
    type: string
    pattern: "^[A-Za-z0-9][A-Za-z0-9_-]*$"

  base:
    description: >-
      the study file this one is layered on (path relative to the workflow folder), or null for
      none (the engine's defaults only). A configuration given with --configfile/--config layers on
      config/sweep.yaml unless it says otherwise.
    type: [string, "null"]

  # -- design 1: the product drum_lengths x contrasts x seeds
  drum_lengths:
    description: the drum lengths l of the product design (m)
    $ref: "#/$defs/values"
    items: {type: number, exclusiveMinimum: 0, maximum: 10}
  contrasts:
    description: the friction contrasts mu_SS / mu_LL of the product design (mu_SS = contrast x run.mu_ll)
    $ref: "#/$defs/values"
    items: {type: number, exclusiveMinimum: 0, maximum: 10}
  seeds: {$ref: "#/$defs/seeds"}

  # -- design 2: a grid, the product of any axes x seeds
  grid:
    description: >-
      the grid's axes: a run key that changes results (e.g. fill_fraction, friction_solver,
      dt_fraction) or a derived axis (contrast: mu_ss = value x mu_ll; mu_cap: mu_cap_s = mu_cap_l
      = value) -> list of values
    type: object
    minProperties: 1
    additionalProperties: {$ref: "#/$defs/values"}
  phase_axes:
    description: the two axes of the phase diagrams (x, y); default the first two axes of grid
    type: array
    minItems: 2
    maxItems: 2
    uniqueItems: true
    items: {type: string}

  # -- design 3: named runs, each with its own keys (seeds optional: then name_s<seed>)
  runs:
    description: named runs -> their run keys (over run:), plus analysis_window and control
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_.-]*$"}
    additionalProperties: {type: object}  # each checked against the run parameters (generated)

  run:
    description: every run's parameters (bandsim.params.RunConfig keys, SI units); absent -> engine default
    type: object
    default: {}
    additionalProperties: false
    properties: {}  # generated from bandsim.params

  resources:
    description: how the workflow estimates each simulation's runtime and memory (docs/study.md)
    type: object
    default: {}
    additionalProperties: false
    properties: {}  # generated from bandsim.study.resources

  analysis:
    description: options of the per-run analysis
    type: object
    default: {}
    additionalProperties: false
    properties:
      window: {$ref: "#/$defs/window"}
      oscillation_measure:
        description: >-
          what the oscillation diagram and summary.md show per cell, over its threshold (1 = the
          threshold): strength (the 2-D Fourier test's peak strength / its 1 % threshold, per run),
          comparative (the halves, band positions and band widths of the contrast runs against their
          equal-friction control's, between-seed variance pooled over the study, Holm over the
          contrast cells) or comparative_seeds (the older per-cell two-seed test of the halves)
        enum: [strength, comparative, comparative_seeds]
        default: strength
      band_convention:
        description: >-
          which band counts the band diagram and summary.md show: paper (the paper's convention:
          S-bands at the end caps not counted) or full (every band)
        enum: [paper, full]
        default: paper

  accuracy:
    description: the settings file of the accuracy target (`snakemake accuracy`), checked only when that target runs
    type: string
    default: config/accuracy.yaml
