# One short run per lead on what might make the bands oscillate, in the 20 cm drum at the
# paper's radius (9.6 cm), implicit friction solve at dt = t_c/10, 30 revolutions, seed 1:
#   snakemake --cores 2 --configfile config/leads.yaml   (into results/leads/)
# Each lead changes one thing from the reference c0.50 (run C's friction: mu_SS = 0.3,
# mu_LL = 0.6, walls 0.5, 0.5 rev/s, 20 % fill) and has its equal-friction control (every mu of
# the pair's grains 0.6, walls 0.5) under the same change, for the comparative oscillation
# measure:
#   rotation rate 0.25 and 1.0 rev/s: rate0.25_c0.50 / rate0.25_c1.00, rate1.00_c0.50 / rate1.00_c1.00
#   fill 35 % (where the end-cap grid found S at the caps): fill0.35_c0.50 / fill0.35_c1.00
#   stronger contrasts 0.25 (mu_SS = 0.15) and 2.0 (mu_SS = 1.2): c0.25, c2.00, with c0.50 the
#   reference; their control is c1.00.
# mu_LL stays 0.6 in every run, so that a contrast changes mu_SS alone: mu_SS = 0.15 to 1.2 and
# mu_SL = (mu_SS + mu_LL) / 2 = 0.375 to 0.9 all lie inside the schema's range [0, 10], and no
# mu had to be lowered. Each run's analysis window is its own, before its bands merge.
#
# One thread each, two runs at a time, longest (0.25 rev/s, 35 % fill) first, checkpointed every
# 3 revolutions. Expected cost, an ESTIMATE (bandsim.study.estimate_resources at
# resources.throughput_per_thread; `snakemake -n` prints it, tests/test_study.py checks this
# line against it):
#   10 runs, 4.22e+10 particle-steps, 1.86 core-hours at 6.3e+06 particle-steps/s per thread: ~56 min on 2 cores, longest first
base: null

run:
  drum_radius: 0.096
  drum_length: 0.20
  fill_fraction: 0.20
  rotation_rate: 0.5
  mu_ll: 0.6
  mu_sl: null               # (mu_ss + mu_ll) / 2
  mu_sw: 0.5
  mu_lw: 0.5
  friction_solver: implicit
  dt_fraction: 10
  revolutions: 30
  sample_every_rev: 0.1
  slice_width: 0.0048       # m: R_L
  seed: 1
  threads: 1

runs:
  c0.50:                    # the reference: run C's friction
    mu_ss: 0.3
    control: c1.00
  c1.00:                    # equal friction: the control of c0.25, c0.50 and c2.00
    mu_ss: 0.6
  c0.25:
    mu_ss: 0.15
    control: c1.00
  c2.00:
    mu_ss: 1.2
    control: c1.00
  rate0.25_c0.50:
    rotation_rate: 0.25
    mu_ss: 0.3
    control: rate0.25_c1.00
  rate0.25_c1.00:
    rotation_rate: 0.25
    mu_ss: 0.6
  rate1.00_c0.50:
    rotation_rate: 1.0
    mu_ss: 0.3
    control: rate1.00_c1.00
  rate1.00_c1.00:
    rotation_rate: 1.0
    mu_ss: 0.6
  fill0.35_c0.50:
    fill_fraction: 0.35
    mu_ss: 0.3
    control: fill0.35_c1.00
  fill0.35_c1.00:
    fill_fraction: 0.35
    mu_ss: 0.6

resources:
  throughput_per_thread: 6.3e+6
  min_runtime_min: 30
