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

  # -- design 1: the product drum_lengths x contrasts x seeds (an adaptive study's starting grid)
  drum_lengths:
    description: the drum lengths l of the product design, or of an adaptive study's starting grid (m)
    $ref: "#/$defs/values"
    items: {type: number, exclusiveMinimum: 0, maximum: 10}
  contrasts:
    description: the friction contrasts mu_SS / mu_LL of the product design (mu_SS = contrast x run.mu_ll)
    $ref: "#/$defs/values"
    items: {type: number, exclusiveMinimum: 0, maximum: 10}
  seeds: {$ref: "#/$defs/seeds"}

  # -- design 4: adaptive rounds, starting from the product drum_lengths x contrasts x seeds
  design:
    description: >-
      the design, when it is not named by its keys alone: adaptive (rounds that add seeds and cells
      near the boundaries, from the starting grid drum_lengths x contrasts x seeds; keys in adaptive:)
    enum: [adaptive]
  adaptive:
    description: the rules, thresholds and budget of an adaptive study (docs/study.md, "Adaptive studies")
    type: object
    additionalProperties: false
    required: [budget]
    properties:
      budget:
        description: >-
          what the whole study may spend, the starting grid included: runs (a number of runs) or
          core_hours (the runs' estimated core-hours, bandsim.study.estimate_resources); exactly one
        type: object
        additionalProperties: false
        minProperties: 1
        maxProperties: 1
        properties:
          runs: {type: integer, minimum: 1, maximum: 100000}
          core_hours: {type: number, exclusiveMinimum: 0, maximum: 1.0e+6}
      max_rounds:
        description: rounds after the starting grid (round 0), at most
        type: integer
        minimum: 1
        maximum: 20
        default: 4
      call_level:
        description: >-
          the study-wide level of an oscillation call (its corrected p at or below it), spent over
          a cell's looks: its j-th test calls at call_level / 2^j
        type: number
        exclusiveMinimum: 0
        maximum: 0.2
        default: 0.01
      undecided_p_upper:
        description: a cell is undecided while its corrected p lies above its look's call level and at or below this
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.2
      ratio_threshold:
        description: >-
          a cell is also undecided while the 95 % interval of its oscillation ratio contains this
          ratio (null: that rule is off)
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 1000
        default: null
      seeds_per_look:
        description: seeds added to an undecided cell (or one whose band counts differ between seeds) per round
        type: integer
        minimum: 1
        maximum: 4
        default: 2
      max_seeds:
        description: "seeds a cell may reach; a cell at it is not given more (and counts as decided)"
        type: integer
        minimum: 1
        maximum: 64
        default: 6
      min_log_contrast_step:
        description: >-
          the finest contrast step, ln(c2 / c1) between neighbouring cells: a midpoint is added
          only between cells at least twice this apart
        type: number
        exclusiveMinimum: 0
        maximum: 5
        default: 0.1
      min_length_step:
        description: "the finest length step (m): a midpoint is added only between lengths at least twice this apart"
        type: number
        exclusiveMinimum: 0
        maximum: 10
        default: 0.01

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

  synthetic_engine:
    description: >-
      a stand-in for the engine that tests the workflow: each run file is drawn from this known
      phase map instead of simulated (bandsim.study.synthetic_engine; docs/study.md)
    type: object
    additionalProperties: false
    properties:
      c_star:
        description: "c*(l): [[l_1 (m), c*_1], [l_2 (m), c*_2]], log-linear between; runs below c*(l) oscillate"
        type: array
        minItems: 2
        maxItems: 2
        items: {type: array, minItems: 2, maxItems: 2, items: {type: number, exclusiveMinimum: 0}}
      band_steps: {description: "the lengths l* (m) where the band count steps", type: array,
                   items: {type: number, exclusiveMinimum: 0}}
      band_counts: {description: "band counts (odd) below, between and above band_steps", type: array,
                    minItems: 1, items: {type: integer, minimum: 1}}
      n_small: {description: small beads per run, type: integer, minimum: 100, maximum: 1000000}
      slice_width: {description: slice width (m), type: number, exclusiveMinimum: 0, maximum: 0.1}
      revolutions: {description: revolutions recorded, type: number, minimum: 10, maximum: 2000}
      sample_every_rev: {description: sampling step (rev), type: number, exclusiveMinimum: 0, maximum: 1}
      amplitude_m: {description: amplitude of the oscillating band's edges (m), type: number, minimum: 0}
      period_rev: {description: period of the oscillation (rev), type: number, exclusiveMinimum: 0}
      fade_log_contrast: {description: "the amplitude fades as min(1, ln(c*/c) / this) to 0 at c*", type: number,
                          minimum: 0}
      width_jitter: {description: relative spread of the band widths, type: number, minimum: 0, maximum: 0.5}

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

  paper:
    description: >-
      the paper's reproduction this study makes after its runs (bandsim.paper.make, docs/reproduction.md),
      into results/<name>/paper/: claims (runs B and C against the paper's claims), experiments (the
      oscillation experiments), seeds, slice (the friction law in a thin slice) or core (the radial
      core's cross-section maps); runs the study lacks are read from the kept files of docs/data
    enum: [claims, experiments, seeds, slice, core]

  accuracy:
    description: the settings file of the accuracy target (`snakemake accuracy`), checked only when that target runs
    type: string
    default: config/accuracy.yaml
