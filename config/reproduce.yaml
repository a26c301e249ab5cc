# Runs B and C of the paper at full size, here on 2 cores (issue 11):
#   snakemake --cores 2 --configfile config/reproduce.yaml
# The paper's drum (radius 9.6 cm, l = 40 cm, 20 % fill, same seed), 150 revolutions sampled every
# 0.1 revolution, with particle snapshots for the merging analysis. The time step is the lead's to
# fix from the full-size accuracy measurement (dt_fraction 15 for now).
#
# Cost: 13,050 grains each; 150 rev at dt_fraction 15 = 3.77e6 steps; 4.9e10 particle-steps per
# run: ~2.3 h per run at 6e6 particle-steps/s on one thread, both runs side by side (one thread
# each). The runs checkpoint every 5 revolutions; a stop keeps its samples in cs.partial.nc, and
# after raising run.max_overlap (a runtime key) Snakemake resumes the run.
base: null

run:
  drum_radius: 0.096
  drum_length: 0.40
  fill_fraction: 0.20
  dt_fraction: 15           # to be decided by the lead (full-size accuracy study)
  revolutions: 150
  sample_every_rev: 0.1
  slice_width: 0.0048       # m: R_L
  snapshot_revolutions: [0, 15, 40, 75, 110, 130, 150]
  seed: 1
  threads: 1

runs:
  B:
    mu_ss: 0.6
    mu_ll: 0.6
    mu_sl: 0.6
    mu_sw: 0.6
    mu_lw: 0.6
  C:
    mu_ss: 0.3
    mu_ll: 0.6
    mu_sl: null             # the mean, 0.45
    mu_sw: 0.5
    mu_lw: 0.5
    analysis_window: [10, 75]   # revolutions: before the S-bands merge

resources:
  min_runtime_min: 30
