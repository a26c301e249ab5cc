# JSON schema (draft 2020-12, written in YAML) of a sweep file such as config/sweep.yaml.
# The Snakefile checks the config against it with snakemake.utils.validate before any job starts;
# bandsim.study.validate_sweep applies the same file with jsonschema (defaults filled in).
# Keys and units: docs/study.md. Ranges of the run keys are checked once more, run by run, by
# bandsim.params.RunConfig.from_dict (which knows the engine's limits).
$schema: "https://json-schema.org/draft/2020-12/schema"
title: bandsim parameter study (sweep file)
type: object
additionalProperties: false
required: [drum_lengths, contrasts, seeds]

$defs:
  number: {type: number}
  number_or_null: {type: [number, "null"]}
  positive: {type: number, exclusiveMinimum: 0}
  positive_or_null: {type: [number, "null"], exclusiveMinimum: 0}
  friction: {type: number, minimum: 0, maximum: 10}

properties:
  drum_lengths:
    description: drum lengths l to sweep (m); 0 < l <= 5 m (paper 0.4-2.5 m)
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: number, exclusiveMinimum: 0, maximum: 5}
  contrasts:
    description: friction contrasts mu_SS / mu_LL to sweep (mu_SS = contrast x run.mu_ll); 0 < c <= 10
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: number, exclusiveMinimum: 0, maximum: 10}
  seeds:
    description: random seeds (filling) to sweep, integers >= 0
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: integer, minimum: 0}

  run:
    description: every other run parameter (bandsim.params.RunConfig keys, SI units); absent -> engine default
    type: object
    default: {}
    additionalProperties: false
    properties:
      r_small: {$ref: "#/$defs/positive"}
      r_large: {$ref: "#/$defs/positive_or_null"}
      density: {$ref: "#/$defs/positive"}
      small_volume_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      n_grains: {type: [integer, "null"], minimum: 2}
      fill_fraction: {type: number, minimum: 0.1, maximum: 0.5}
      packing_fraction: {type: number, minimum: 0.3, maximum: 0.74}
      drum_radius: {$ref: "#/$defs/positive_or_null"}
      rotation_rate: {type: number, exclusiveMinimum: 0, maximum: 10}
      gravity: {type: number, minimum: 0, maximum: 1000}
      r0: {$ref: "#/$defs/positive"}
      k0: {$ref: "#/$defs/positive"}
      stiffness_scale: {type: number, minimum: 0.01, maximum: 100}
      gamma0: {type: number, minimum: 0}
      gamma_t: {type: number, minimum: 0}
      mu_ll: {$ref: "#/$defs/friction"}
      mu_sl: {type: [number, "null"], minimum: 0, maximum: 10}
      mu_sw: {$ref: "#/$defs/friction"}
      mu_lw: {$ref: "#/$defs/friction"}
      dt_fraction: {type: number, minimum: 5}
      skin: {$ref: "#/$defs/positive_or_null"}
      revolutions: {type: number, exclusiveMinimum: 0, maximum: 1000000}
      sample_every_rev: {$ref: "#/$defs/positive"}
      slice_width: {$ref: "#/$defs/positive_or_null"}
      settle_speed: {$ref: "#/$defs/positive"}
      settle_max_time: {$ref: "#/$defs/positive"}
      max_overlap: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      threads: {type: integer, minimum: 1, maximum: 1024}
      checkpoint_every_rev: {$ref: "#/$defs/positive_or_null"}

  resources:
    description: how the workflow estimates each simulation's runtime and memory (docs/study.md)
    type: object
    default: {}
    additionalProperties: false
    properties:
      throughput_per_thread:
        description: engine throughput assumed, particle-steps per second per thread
        type: number
        exclusiveMinimum: 0
        default: 6.0e+6
      safety_factor:
        description: runtime = safety_factor x estimated seconds (>= 1)
        type: number
        minimum: 1
        default: 2.0
      settle_time_s:
        description: simulated settling time assumed before rotation (s)
        type: number
        minimum: 0
        default: 2.0
      min_runtime_min:
        description: floor of the runtime estimate (minutes)
        type: integer
        minimum: 1
        default: 10
      mem_base_mb:
        description: memory of the Python process without grains (MB)
        type: integer
        minimum: 100
        default: 1000
      mem_per_grain_kb:
        description: memory per grain (kB)
        type: number
        exclusiveMinimum: 0
        default: 4.0
