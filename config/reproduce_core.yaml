# Runs B and C of config/reproduce.yaml (bandsim's implicit friction at t_c/10) again to 40
# revolutions, for the cross-section maps of the radial core at 5, 20 and 40 rev: the kept records
# in docs/data/reproduce/ have no particle snapshots.
#   snakemake --cores 2 --configfile config/reproduce_core.yaml   (into results/reproduce_core/)
# The same drum, friction, seed, time step and sampling as config/reproduce.yaml, snapshots every
# 5 rev. The engine is this commit's, not the one that made docs/data/reproduce/ (its digest is in
# each file): the runs are not the same bits, only the same configuration.
#
# 13,050 grains each; 40 rev at dt_fraction 10. Expected cost, an ESTIMATE
# (bandsim.study.estimate_resources at resources.throughput_per_thread; `snakemake -n` prints it,
# tests/test_study.py checks this line against it):
#   2 runs, 1.79e+10 particle-steps, 0.789 core-hours at 6.3e+06 particle-steps/s per thread: ~24 min on 2 cores, longest first
base: null

# after the runs: bandsim.paper.make's core into results/<name>/paper/ (docs/reproduction.md)
paper: core

run:
  drum_radius: 0.096
  drum_length: 0.40
  fill_fraction: 0.20
  dt_fraction: 10
  revolutions: 40
  sample_every_rev: 0.1
  slice_width: 0.0048       # m: R_L
  snapshot_revolutions: [0, 5, 10, 15, 20, 25, 30, 35, 40]
  seed: 1
  threads: 1

runs:
  B_core:                   # run B: every mu = 0.6
    mu_ss: 0.6
    mu_ll: 0.6
    mu_sl: 0.6
    mu_sw: 0.6
    mu_lw: 0.6
  C_core:                   # run C: mu_SS = 0.3, mu_LL = 0.6, mu_SL the mean (0.45), walls 0.5
    mu_ss: 0.3
    mu_ll: 0.6
    mu_sl: null
    mu_sw: 0.5
    mu_lw: 0.5
    control: B_core

resources:
  throughput_per_thread: 6.3e+6
  min_runtime_min: 10
