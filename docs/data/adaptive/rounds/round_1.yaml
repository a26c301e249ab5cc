# One round of an adaptive study: the runs it adds (length m, contrast mu_SS/mu_LL, seed) and
# why. Edit it before the round runs (add, remove or change runs); stop: says why the study
# ends here. Written by the planner (bandsim.study.adaptive.plan_round).
round: 1
spent:
  core_hours: 3.3501628571428568
budget:
  core_hours: 6.0
called:
- - 0.4
  - 0.25
- - 0.4
  - 0.5
runs:
- run_id: L40cm_c0.707_s1
  drum_length: 0.4
  contrast: 0.707
  seed: 1
  kind: boundary
  reason: 'boundary: oscillation called at L40cm_c0.50, not at L40cm_c1.00'
- run_id: L40cm_c0.707_s2
  drum_length: 0.4
  contrast: 0.707
  seed: 2
  kind: boundary
  reason: 'boundary: oscillation called at L40cm_c0.50, not at L40cm_c1.00'
- run_id: L30cm_c1.00_s1
  drum_length: 0.3
  contrast: 1.0
  seed: 1
  kind: control
  reason: 'boundary: bands 3 at L20cm_c0.25, 5 at L40cm_c0.25'
- run_id: L30cm_c1.00_s2
  drum_length: 0.3
  contrast: 1.0
  seed: 2
  kind: control
  reason: 'boundary: bands 3 at L20cm_c0.25, 5 at L40cm_c0.25'
- run_id: L20cm_c0.25_s3
  drum_length: 0.2
  contrast: 0.25
  seed: 3
  kind: seeds
  reason: 'undecided: p_adjusted 0.0229 in (0.005, 0.2] at look 1'
- run_id: L20cm_c0.25_s4
  drum_length: 0.2
  contrast: 0.25
  seed: 4
  kind: seeds
  reason: 'undecided: p_adjusted 0.0229 in (0.005, 0.2] at look 1'
- run_id: L20cm_c1.00_s3
  drum_length: 0.2
  contrast: 1.0
  seed: 3
  kind: control seeds
  reason: control of undecided cell L20cm_c0.25
- run_id: L20cm_c1.00_s4
  drum_length: 0.2
  contrast: 1.0
  seed: 4
  kind: control seeds
  reason: control of undecided cell L20cm_c0.25
- run_id: L20cm_c0.50_s3
  drum_length: 0.2
  contrast: 0.5
  seed: 3
  kind: seeds
  reason: 'undecided: p_adjusted 0.0521 in (0.005, 0.2] at look 1'
- run_id: L20cm_c0.50_s4
  drum_length: 0.2
  contrast: 0.5
  seed: 4
  kind: seeds
  reason: 'undecided: p_adjusted 0.0521 in (0.005, 0.2] at look 1'
- run_id: L40cm_c0.50_s3
  drum_length: 0.4
  contrast: 0.5
  seed: 3
  kind: seeds
  reason: band counts differ between seeds (3-5)
- run_id: L40cm_c0.50_s4
  drum_length: 0.4
  contrast: 0.5
  seed: 4
  kind: seeds
  reason: band counts differ between seeds (3-5)
left_out: 0
stop: null
