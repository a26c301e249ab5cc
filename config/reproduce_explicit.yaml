# Runs B and C of the paper at full size with the paper's numerics: the explicit friction law
# (tangential spring-dashpot integrated step by step, as the paper's code did) at dt = t_c/30:
#   snakemake --cores 2 --configfile config/reproduce_explicit.yaml   (into results/reproduce_explicit/)
# The same drum, friction, seed and sampling as config/reproduce.yaml (radius 9.6 cm, l = 40 cm,
# 20 % fill, seed 1, sampled every 0.1 revolution), 100 revolutions, snapshots every 5 rev.
# The bed is poured and settled with each run's own law and time step, so it differs grain by
# grain from the implicit runs' bed of the same seed. The analysis window of each run is its own,
# before its bands merge; C_explicit's control in the comparative oscillation measure is
# B_explicit.
#
# 13,050 grains each; 100 rev at dt_fraction 30 = 5.0e6 steps; both runs side by side (one
# thread each), checkpointed every 5 revolutions. Expected cost, an ESTIMATE
# (bandsim.study.estimate_resources at resources.throughput_per_thread; `snakemake -n` prints it,
# tests/test_study.py checks this line against it):
#   2 runs, 1.32e+11 particle-steps, 5.83 core-hours at 6.3e+06 particle-steps/s per thread: ~2 h 55 min on 2 cores, longest first
base: null

# after the runs: bandsim.paper.make's experiments into results/<name>/paper/ (docs/reproduction.md)
paper: experiments

run:
  drum_radius: 0.096
  drum_length: 0.40
  fill_fraction: 0.20
  friction_solver: explicit
  dt_fraction: 30           # dt = t_c/30, the paper's time step
  revolutions: 100
  sample_every_rev: 0.1
  slice_width: 0.0048       # m: R_L
  snapshot_revolutions: [0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 75, 80, 85, 90,
                         95, 100]
  seed: 1
  threads: 1

runs:
  B_explicit:               # run B: every mu = 0.6
    mu_ss: 0.6
    mu_ll: 0.6
    mu_sl: 0.6
    mu_sw: 0.6
    mu_lw: 0.6
  C_explicit:               # run C: mu_SS = 0.3, mu_LL = 0.6, mu_SL the mean (0.45), walls 0.5
    mu_ss: 0.3
    mu_ll: 0.6
    mu_sl: null
    mu_sw: 0.5
    mu_lw: 0.5
    control: B_explicit

resources:
  throughput_per_thread: 6.3e+6
  min_runtime_min: 30
