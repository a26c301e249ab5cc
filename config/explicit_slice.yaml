# Is an effect of the explicit friction law physics or chatter? Run C's friction in a 10 cm slice
# of the paper's drum (radius 9.6 cm, 20 % fill: 3,263 grains), with the explicit law at
# dt = t_c/30 (the paper's step) and t_c/100 (the law converges to the implicit solve as dt
# resolves m_t/gamma_t), and the implicit solve at t_c/10 as the reference:
#   snakemake --cores 2 --configfile config/explicit_slice.yaml   (into results/explicit_slice/)
# 40 revolutions sampled every 0.1 revolution, snapshots every 5 revolutions, seed 1. Run ids:
# explicit_ndt30, explicit_ndt100, implicit_ndt10 (ndt N: dt = t_c/N). An effect that fades
# from ndt30 to ndt100 towards implicit_ndt10 is numerical. No run here is an equal-friction
# control (every run has C's friction): the comparative measure has none to compare with.
#
# One thread each, two runs at a time, longest (explicit_ndt100) first, checkpointed every
# 4 revolutions. Expected cost, an ESTIMATE (bandsim.study.estimate_resources at
# resources.throughput_per_thread; `snakemake -n` prints it, tests/test_study.py checks this
# line against it):
#   3 runs, 3.13e+10 particle-steps, 1.38 core-hours at 6.3e+06 particle-steps/s per thread: ~59 min on 2 cores, longest first
base: null

# after the runs: bandsim.paper.make's slice into results/<name>/paper/ (docs/reproduction.md)
paper: slice

run:
  drum_radius: 0.096
  drum_length: 0.10
  fill_fraction: 0.20
  mu_ss: 0.3                # run C's friction: mu_SS = 0.3, mu_LL = 0.6, mu_SL the mean, walls 0.5
  mu_ll: 0.6
  mu_sl: null
  mu_sw: 0.5
  mu_lw: 0.5
  revolutions: 40
  sample_every_rev: 0.1
  slice_width: 0.0048       # m: R_L
  snapshot_revolutions: [0, 5, 10, 15, 20, 25, 30, 35, 40]
  seed: 1
  threads: 1

runs:
  explicit_ndt30:
    friction_solver: explicit
    dt_fraction: 30
  explicit_ndt100:
    friction_solver: explicit
    dt_fraction: 100
  implicit_ndt10:
    friction_solver: implicit
    dt_fraction: 10

resources:
  throughput_per_thread: 6.3e+6
  min_runtime_min: 30
