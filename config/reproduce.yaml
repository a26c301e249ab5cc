# Runs B and C of the paper at full size, here on 2 cores:
#   snakemake --cores 2 --configfile config/reproduce.yaml      (into results/reproduce/)
# The paper's drum (radius 9.6 cm, l = 40 cm, 20 % fill, same seed), 150 revolutions sampled every
# 0.1 revolution, with particle snapshots every 5 revolutions for the merging analysis.
# The time step is t_c/10: the full-size accuracy study (config/accuracy_full.yaml, docs/accuracy.md) found
# no difference from t_c/60 in the angle of repose, the radial index or Delta_seg at 9.6 cm
# (4 seeds, 95 % intervals of +-1.8 deg, +-0.05, +-0.03) and contact errors of 0.35 % in e and
# 0.8 % in t_c; every time step from t_c/5 to t_c/60 ran without a stop.
#
# The analysis window of each run is its own, before its bands merge (bandsim.analysis finds it
# from the run's band counts); C's control in the comparative oscillation measure is B.
#
# Cost: 13,050 grains each; 150 rev at dt_fraction 10 = 2.51e6 steps; 3.3e10 particle-steps per
# run, both runs side by side (one thread each); `snakemake -n` prints the estimate. The runs
# checkpoint every 5 revolutions; a stop keeps its samples in cs.partial.nc, and after raising
# run.max_overlap (a runtime key) Snakemake resumes the run.
base: null

# after the runs: bandsim.paper.make's claims into results/<name>/paper/ (docs/reproduction.md)
paper: claims

run:
  drum_radius: 0.096
  drum_length: 0.40
  fill_fraction: 0.20
  dt_fraction: 10           # the full-size accuracy study (header)
  revolutions: 150
  sample_every_rev: 0.1
  slice_width: 0.0048       # m: R_L
  snapshot_revolutions: [0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 75, 80, 85, 90,
                         95, 100, 105, 110, 115, 120, 125, 130, 135, 140, 145, 150]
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
    control: B

resources:
  min_runtime_min: 30
