# An adaptive study on the synthetic engine (docs/study.md, "Adaptive studies"): the workflow end
# to end in minutes, run files drawn from a known phase map instead of simulated. Oscillation below
# c*(l) = 0.4 at l = 20 cm to 0.8 at 40 cm (log-linear in l), fading to nothing at c*; band counts
# 3, 5 and 7 stepping at l* = 27 and 34 cm.
#   snakemake --cores 2 --configfile config/adaptive_synthetic.yaml     (into results/adaptive_synthetic/)
# Starting grid 3 lengths x 3 contrasts x 2 seeds = 18 runs; the finest steps, 1.25 cm and
# ln 0.17 in contrast, are three halvings of the starting length step and two of the contrast
# step. The fixed grid of that resolution and seeds: 17 lengths x 10 contrasts x 2 seeds = 340 runs.

base: null
design: adaptive
drum_lengths: [0.20, 0.30, 0.40]   # m
contrasts: [0.25, 0.5, 1.0]        # mu_SS / mu_LL
seeds: [1, 2]

adaptive:
  budget: {runs: 120}
  max_rounds: 5
  call_level: 0.01
  undecided_p_upper: 0.2
  seeds_per_look: 2
  max_seeds: 6
  min_log_contrast_step: 0.1       # ln: midpoints while neighbours are >= 0.2 apart
  min_length_step: 0.0125          # m: midpoints while neighbours are >= 2.5 cm apart (finest 1.25 cm)

synthetic_engine:
  c_star: [[0.20, 0.4], [0.40, 0.8]]
  band_steps: [0.27, 0.34]
  band_counts: [3, 5, 7]
  n_small: 4000
  slice_width: 0.005
  revolutions: 40
  sample_every_rev: 0.25
  amplitude_m: 0.003
  period_rev: 5
  fade_log_contrast: 0.2

analysis:
  oscillation_measure: comparative

run:                               # what the run files' config says (the engine is not run)
  mu_ll: 0.6
  drum_radius: 0.036
  fill_fraction: 0.25
  revolutions: 40
  sample_every_rev: 0.25
  dt_fraction: 15
  slice_width: 0.005
  threads: 1
