# JSON schema (draft 2020-12, YAML) of the accuracy study's settings (config/accuracy.yaml),
# checked by bandsim.accuracy.load_config when the accuracy target runs (docs/accuracy.md).
# `base` is checked again as a run configuration by bandsim.params.RunConfig.
$schema: "https://json-schema.org/draft/2020-12/schema"
title: bandsim accuracy study
type: object
additionalProperties: false
required: [base, dt_fractions, reference, seeds]
properties:
  name:
    description: the study's folder under results/accuracy/ (letters, digits, - and _)
    type: string
    pattern: "^[A-Za-z0-9_-]+$"
    default: reduced
  base:
    description: the drum every setting runs (bandsim.params.RunConfig keys, SI units)
    type: object
  dt_fractions:
    description: time steps dt = t_c / N_dt to compare (N_dt >= 5)
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: number, minimum: 5}
  reference:
    description: the setting the drum-level metrics are compared with (e.g. ndt60)
    type: string
  shortcut_dt_fraction:
    description: N_dt of the shortcut settings (skins, stiffness scales)
    type: number
    minimum: 5
    default: 30
  skins_rs:
    description: neighbour-list skins to compare, in units of R_S
    type: array
    uniqueItems: true
    items: {type: number, exclusiveMinimum: 0}
    default: []
  stiffness_scales:
    description: stiffness shortcuts s to compare (k0 -> s k0, gamma0 -> sqrt(s) gamma0)
    type: array
    uniqueItems: true
    items: {type: number, minimum: 0.01, maximum: 100}
    default: []
  seeds:
    description: seeds of the filling, integers >= 0
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: integer, minimum: 0}
