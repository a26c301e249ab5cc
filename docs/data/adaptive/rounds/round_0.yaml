# One round of an adaptive study: the runs it adds (length m, contrast mu_SS/mu_LL, seed) and
# why. Edit it before the round runs (add, remove or change runs); stop: says why the study
# ends here. Written by the planner (bandsim.study.adaptive.plan_round).
round: 0
runs:
- run_id: L20cm_c0.25_s1
  drum_length: 0.2
  contrast: 0.25
  seed: 1
  kind: start
  reason: starting grid
- run_id: L20cm_c0.25_s2
  drum_length: 0.2
  contrast: 0.25
  seed: 2
  kind: start
  reason: starting grid
- run_id: L20cm_c0.50_s1
  drum_length: 0.2
  contrast: 0.5
  seed: 1
  kind: start
  reason: starting grid
- run_id: L20cm_c0.50_s2
  drum_length: 0.2
  contrast: 0.5
  seed: 2
  kind: start
  reason: starting grid
- run_id: L20cm_c1.00_s1
  drum_length: 0.2
  contrast: 1.0
  seed: 1
  kind: start
  reason: starting grid
- run_id: L20cm_c1.00_s2
  drum_length: 0.2
  contrast: 1.0
  seed: 2
  kind: start
  reason: starting grid
- run_id: L20cm_c2.00_s1
  drum_length: 0.2
  contrast: 2.0
  seed: 1
  kind: start
  reason: starting grid
- run_id: L20cm_c2.00_s2
  drum_length: 0.2
  contrast: 2.0
  seed: 2
  kind: start
  reason: starting grid
- run_id: L40cm_c0.25_s1
  drum_length: 0.4
  contrast: 0.25
  seed: 1
  kind: start
  reason: starting grid
- run_id: L40cm_c0.25_s2
  drum_length: 0.4
  contrast: 0.25
  seed: 2
  kind: start
  reason: starting grid
- run_id: L40cm_c0.50_s1
  drum_length: 0.4
  contrast: 0.5
  seed: 1
  kind: start
  reason: starting grid
- run_id: L40cm_c0.50_s2
  drum_length: 0.4
  contrast: 0.5
  seed: 2
  kind: start
  reason: starting grid
- run_id: L40cm_c1.00_s1
  drum_length: 0.4
  contrast: 1.0
  seed: 1
  kind: start
  reason: starting grid
- run_id: L40cm_c1.00_s2
  drum_length: 0.4
  contrast: 1.0
  seed: 2
  kind: start
  reason: starting grid
- run_id: L40cm_c2.00_s1
  drum_length: 0.4
  contrast: 2.0
  seed: 1
  kind: start
  reason: starting grid
- run_id: L40cm_c2.00_s2
  drum_length: 0.4
  contrast: 2.0
  seed: 2
  kind: start
  reason: starting grid
stop: null
