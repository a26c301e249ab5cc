# The default bandsim study: `snakemake --cores 2` (docs/study.md).
#
# A configuration given with --configfile that does not say `base:` is layered on this file
# (docs/study.md, "Partial configurations"): e.g. a file holding only `seeds: [3, 4]` runs this
# study with those seeds. This file itself stands alone:
base: null
#
# The study is the full product drum_lengths x contrasts x seeds (here 2 x 2 x 2 = 8 runs), each
# at results/runs/L<length in cm>cm_c<contrast>_s<seed>/ (e.g. L10cm_c0.50_s1). Checked against
# workflow/schemas/sweep.schema.yaml, then run by run by bandsim.params.RunConfig, before any job.
# Adding a value to a list and rerunning runs only the new runs; changing a key under run:
# reruns every run (and its analysis); changing run.threads or resources: reruns nothing.
#
# Why these values (reduced from the paper so that the study fits 60 minutes on 2 cores and still
# segregates; to be confirmed by a measured run, whose wall time the README records):
# - The paper's runs B/C (drum radius 9.6 cm, l = 40 cm, 13,000 grains, ~10^7 steps) cost
#   ~1.3e11 particle-steps each: ~6 core-hours at 6e6 particle-steps/s. Far too big.
# - Drum radius halved to 20 R_S = 4.8 cm: grains per cm of drum drop 4x; bands are about one to
#   two drum diameters wide, so 10 cm and 20 cm drums should hold ~1 and ~2-3 bands (the paper's
#   40 cm drum of radius 9.6 cm starts with 3 L-bands and 2 S-bands: the same l / R_d as 20 cm here).
# - fill_fraction 0.30 (paper: 20-50 %; a fuller drum than the 20 % default gives a thicker
#   flowing layer and a well-formed radial core, from which the bands grow).
# - dt_fraction 15 (dt = t_c/15 = 7.97e-5 s instead of the paper's t_c/30): 2x fewer steps. The
#   accuracy study (README, "Speed against error") measured at N_dt = 15: restitution within
#   0.22 %, contact time within 0.43 %, oblique impacts within 0.16 % of the impact speed, and
#   angle of repose, radial segregation and Delta_seg indistinguishable from N_dt = 60 (4 seeds).
# - 50 revolutions (~1.26e6 steps): the paper sees radial segregation after a few rotations and
#   bands "shortly after the rotation starts"; runs B/C reach their first plateau of Delta_seg
#   within a few tens of revolutions (their merging, at ~75 rev, is out of reach here).
# - slice_width 5 mm (~R_L): 20 and 40 slices, so the 2-slice minimum band width is 1 cm.
# - sample_every_rev 0.25: 161 samples; the oscillation test (first 20 % skipped) can resolve
#   periods from 0.5 to ~16 revolutions.
# Cost (bandsim.study.estimate_resources, printed by snakemake at start):
#   l = 10 cm: 1088 S + 136 L = 1224 grains; l = 20 cm: 2175 S + 272 L = 2447 grains
#   steps per run: 1.255e6 rotating + 2.5e4 settling (2 s assumed)
#   total: 4 x (1224 + 2447) x 1.28e6 = 1.88e10 particle-steps = 3130 core-seconds at
#   6e6/s/thread: ~26 minutes with two single-thread runs at a time, plus compile and analysis.
#   That leaves ~2x margin to the 60-minute budget for a lower throughput on small beds.

# Drum lengths l to sweep (m, 0 < l <= 5). The paper: 0.4 to 2.5 m.
drum_lengths: [0.10, 0.20]

# Friction contrasts mu_SS / mu_LL to sweep (0 < contrast <= 10); mu_SS = contrast x run.mu_ll,
# mu_SL = (mu_SS + mu_LL) / 2 unless run.mu_sl is set. 1.0 = equal friction (run B: no
# oscillation), 0.5 = run C (mu_SS = 0.3, mu_LL = 0.6: oscillating bands).
contrasts: [0.5, 1.0]

# Random seeds of the filling (integers >= 0); the paper: different seeds, different metastable states.
seeds: [1, 2]

# Every other run parameter: any key of bandsim.params.RunConfig (docs/parameters.md) except
# drum_length, mu_ss and seed (set by the sweep). SI units. A key left out takes the engine
# default (the paper's value), given in brackets. threads, max_overlap and checkpoint_every_rev
# change no result bit: they are runtime keys (changing them reruns nothing).
run:
  mu_ll: 0.6               # large-large friction coefficient [0.5]; run C: 0.6
  mu_sw: 0.5               # small-wall friction [0.5]; run C: 0.5
  mu_lw: 0.5               # large-wall friction [0.5]; run C: 0.5
  # mu_sl: null            # small-large friction [null -> (mu_ss + mu_ll) / 2]
  drum_radius: 0.048       # drum radius R_d, m [null -> 40 R_S = 0.096 m]; here 20 R_S
  fill_fraction: 0.30      # share of the drum volume taken by the settled bed, 0.1-0.5 [0.20]
  # n_grains: null         # total grains; when set it overrides fill_fraction [null]
  rotation_rate: 0.5       # revolutions per second [0.5]
  revolutions: 50          # revolutions simulated after the bed has settled [2]
  sample_every_rev: 0.25   # sampling interval of c_s(z, t), revolutions [0.1]
  dt_fraction: 15          # time step dt = (shortest collision time) / dt_fraction, >= 5 [30];
                           # 15: contact errors < 0.5 %, drum statistics unchanged (README, accuracy)
  slice_width: 0.005       # axial slice width, m [null -> 2 R_L = 9.6 mm]
  threads: 1               # Numba threads per run (= SLURM cpus-per-task) [1]; 2 cores here:
                           # two single-thread runs at a time beat one two-thread run.
  # Also available, with the paper's defaults: r_small (2.4e-3 m), r_large (null -> 2 R_S),
  # density (600 kg/m^3), small_volume_fraction (0.5), packing_fraction (0.58), gravity (9.81),
  # r0 (4e-3 m), k0 (400 N/m), gamma0 (0.012 kg/s), gamma_t (6 kg/s), stiffness_scale (1: softer
  # contacts, longer dt; see docs/accuracy.md), skin (null -> 0.4 R_S),
  # settle_speed (0.01 m/s), settle_max_time (10 s), mu_cap_s / mu_cap_l (null -> mu_sw / mu_lw),
  # caps_rotate (true), friction_solver (implicit), snapshot_revolutions
  # (null), max_overlap (null -> derived from the drum's fastest impact), checkpoint_every_rev
  # (null -> the study checkpoints every min(5, revolutions / 10) revolutions).

# How the workflow estimates each simulation's resources (used by the SLURM profile; changing
# them reruns nothing). runtime (min) = max(min_runtime_min, safety_factor x N x (steps +
# settle_time_s / dt) / (throughput_per_thread x threads) / 60); mem_mb = mem_base_mb +
# N x (mem_per_grain_kb + 0.1 x threads) / 1024. Both double on each retry.
resources:
  throughput_per_thread: 6.0e+6   # engine throughput, particle-steps per second per thread
  safety_factor: 2.0              # margin on the runtime estimate (>= 1)
  settle_time_s: 2.0              # simulated settling time assumed before rotation starts (s)
  min_runtime_min: 10             # floor of the runtime estimate (minutes)
  mem_base_mb: 1000               # memory of the Python + Numba process without grains (MB)
  mem_per_grain_kb: 4.0           # memory per grain (kB): neighbour lists, friction memory, state
