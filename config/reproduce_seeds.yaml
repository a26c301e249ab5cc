# Runs B and C of the paper at full size with two more seeds (2 and 3), as config/reproduce.yaml
# (seed 1): the implicit friction solve at dt = t_c/10, radius 9.6 cm, l = 40 cm, 20 % fill,
# sampled every 0.1 revolution, snapshots every 5 revolutions:
#   snakemake --cores 2 --configfile config/reproduce_seeds.yaml   (into results/reproduce_seeds/)
# C to 80 revolutions: more states before the S-bands merge (C merged at 47-49 rev with seed 1),
# and perhaps a seed whose merging comes later. B to 60 revolutions: the equal-friction control
# of the comparative oscillation test needs seeds too (C's control is B, seed for seed). Each
# run's analysis window is its own, before its bands merge. Run ids: B_s2, B_s3, C_s2, C_s3.
#
# 13,050 grains each, one thread each, two runs at a time, longest (C) first, checkpointed every
# 5 revolutions. Expected cost, an ESTIMATE (bandsim.study.estimate_resources at
# resources.throughput_per_thread; `snakemake -n` prints it, tests/test_study.py checks this
# line against it):
#   4 runs, 6.2e+10 particle-steps, 2.73 core-hours at 6.3e+06 particle-steps/s per thread: ~1 h 22 min on 2 cores, longest first
base: null

# after the runs: bandsim.paper.make's seeds into results/<name>/paper/ (docs/reproduction.md)
paper: seeds

seeds: [2, 3]

run:
  drum_radius: 0.096
  drum_length: 0.40
  fill_fraction: 0.20
  friction_solver: implicit
  dt_fraction: 10           # the full-size accuracy study (config/reproduce.yaml)
  sample_every_rev: 0.1
  slice_width: 0.0048       # m: R_L
  threads: 1

runs:
  B:                        # every mu = 0.6
    mu_ss: 0.6
    mu_ll: 0.6
    mu_sl: 0.6
    mu_sw: 0.6
    mu_lw: 0.6
    revolutions: 60
    snapshot_revolutions: [0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60]
  C:                        # mu_SS = 0.3, mu_LL = 0.6, mu_SL the mean (0.45), walls 0.5
    mu_ss: 0.3
    mu_ll: 0.6
    mu_sl: null
    mu_sw: 0.5
    mu_lw: 0.5
    revolutions: 80
    snapshot_revolutions: [0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 75, 80]
    control: B

resources:
  throughput_per_thread: 6.3e+6
  min_runtime_min: 30
