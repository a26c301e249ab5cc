# The adaptive study at the paper's radius and fill (docs/study.md, "Adaptive studies"): where
# oscillation begins in mu_SS/mu_LL and in drum length, and where the band count changes, with
# rounds that add seeds where a call is undecided and cells where neighbours disagree.
#   snakemake -n --configfile config/adaptive.yaml          # round 0's runs and their cost
#   snakemake --cores 2 --configfile config/adaptive.yaml   # every round (into results/adaptive/)
# Run here once (docs/study.md, "The real adaptive study"): 28 runs in 2 rounds, stopped by the budget.
# Starting grid: 2 lengths x 4 contrasts x 2 seeds = 16 runs of 28 revolutions (the default
# study's), 3.35 estimated core-hours; the budget, 6 core-hours (~3 h on 2 cores), covers them and the rounds.
# The finest steps: 2.5 cm in length (three halvings of 20 cm) and ln 0.17 in contrast (two of ln 2).

base: null
design: adaptive
drum_lengths: [0.20, 0.40]         # m
contrasts: [0.25, 0.5, 1.0, 2.0]   # mu_SS / mu_LL (1.0: each length's equal-friction control)
seeds: [1, 2]

adaptive:
  budget: {core_hours: 6.0}        # estimated (resources below), the starting grid included
  max_rounds: 4
  call_level: 0.01                 # study-wide; a cell's j-th test calls at 0.01 / 2^j
  undecided_p_upper: 0.2
  seeds_per_look: 2
  max_seeds: 6
  min_log_contrast_step: 0.17      # ln: midpoints while neighbours are >= 0.35 apart
  min_length_step: 0.0125          # m: midpoints while neighbours are >= 2.5 cm apart

run:
  mu_ll: 0.6               # large-large friction, run C's
  mu_sw: 0.5
  mu_lw: 0.5
  drum_radius: 0.096       # m: 40 R_S, the paper's drum
  fill_fraction: 0.20      # the paper's fill
  rotation_rate: 0.5       # rev/s
  revolutions: 28          # as the default study
  sample_every_rev: 0.1
  dt_fraction: 10
  friction_solver: implicit
  slice_width: 0.0048      # m: R_L
  threads: 1

analysis:
  oscillation_measure: comparative
  band_convention: paper

resources:
  throughput_per_thread: 6.3e+6   # particle-steps/s per thread (config/sweep.yaml's)
  safety_factor: 2.0
  settle_time_s: 2.0
  min_runtime_min: 10
  mem_base_mb: 1000
  mem_per_grain_kb: 4.0
