# The default bandsim study: `make study` (or `snakemake --cores 2`), into results/default/
# (docs/study.md). `make study` ends with results/default/report.html (every figure with its
# caption) and results/default/summary/summary.md (one row per cell).
#
# A configuration given with --configfile that does not say `base:` is layered on this file
# (docs/study.md, "Partial configurations"): e.g. a file holding only `seeds: [3, 4]` runs this
# study with those seeds, in results/<that file's name>/. This file itself stands alone:
base: null
name: default               # results/default/; a file layered on this one takes its own file name
#
# The study is the full product drum_lengths x contrasts x seeds (here 3 x 3 x 2 = 18 runs), each
# at results/default/runs/L<length in cm>cm_c<contrast>_s<seed>/ (e.g. L20cm_c0.50_s1). Checked
# against src/bandsim/schemas/study.schema.yaml, then run by run by bandsim.params.RunConfig,
# before any job. Adding a value to a list and rerunning runs only the new runs; changing a key
# under run: reruns every run (and its analysis); changing run.threads or resources: reruns
# nothing.
#
# Why these values:
# - The paper's radius (9.6 cm) and fill (20 %): at half the radius only end-wall segregation
#   appeared. At full size the paper's runs B and C (config/reproduce.yaml) form 3 L-bands and
#   2 S-bands within 10 revolutions.
# - Drum lengths 10, 20 and 40 cm: 3,263, 6,525 and 13,050 grains. The 40 cm drum is runs B and
#   C's (3 L + 2 S by revolution 10); the 20 cm drum held 2 L + 1 S in every run of the earlier
#   2 x 2 study (docs/data/study_2x2/); the 10 cm drum has room for one interior band at most,
#   so the three lengths span the pattern's growth from one band to the paper's first pattern.
# - Contrasts mu_SS/mu_LL = 0.5, 1.0 and 1.5 with mu_LL = 0.6: mu_SS = 0.3 (run C's), 0.6 (equal
#   friction: the control every comparison needs) and 0.9 (mu_SS above mu_LL by as much as run C
#   is below it), mu_SL = 0.45, 0.6 and 0.75, all inside the schema's range [0, 10] and the
#   range of glass beads. The walls are run C's for every contrast (mu_SW = mu_LW = 0.5), so the
#   contrast is the only difference between the rows.
# - dt_fraction 10 (dt = t_c/10): the full-size accuracy study (config/accuracy_full.yaml) found
#   no difference from t_c/60 in the angle of repose, radial index or Delta_seg at 9.6 cm, with
#   contact errors of 0.35 % in e and 0.8 % in t_c.
# - 28 revolutions: enough for the first band pattern (reached by ~10 rev in runs B and C). The
#   oscillation test uses each run's own window before its bands merge (bandsim.analysis), else
#   the record after its first 20 %; in 28 rev that covers periods up to ~5.5 revolutions.
# - slice_width R_L = 4.8 mm (21, 42 and 83 slices), sampled every 0.1 revolution: the
#   analysis's detection rates (docs/analysis.md) are best at that sampling.
# - The simulations start longest first (the workflow's priority), so that no 40 cm run is left
#   to run alone at the end.
# Expected cost, an ESTIMATE (bandsim.study.estimate_resources at resources.throughput_per_thread
# below; `snakemake -n` prints it, tests/test_study.py checks this line against it; the README
# states the measured wall time):
#   18 runs, 6.65e+10 particle-steps, 2.93 core-hours at 6.3e+06 particle-steps/s per thread: ~1 h 28 min on 2 cores, longest first
# plus the Numba compilation (~1-2 min) and the analyses.

# Drum lengths l of the product (m, 0 < l <= 10). The paper: 0.4 to 2.5 m.
drum_lengths: [0.10, 0.20, 0.40]

# Friction contrasts mu_SS / mu_LL of the product (0 < contrast <= 10); mu_SS = contrast x
# run.mu_ll, mu_SL = (mu_SS + mu_LL) / 2 unless run.mu_sl is set. 1.0 = equal friction (the
# control), 0.5 = run C's friction (mu_SS = 0.3, mu_LL = 0.6: the paper's oscillating case).
contrasts: [0.5, 1.0, 1.5]

# Random seeds of the filling (integers >= 0); the paper: different seeds, different metastable states.
seeds: [1, 2]

# Every other run parameter: any key of bandsim.params.RunConfig (docs/parameters.md) except
# drum_length, mu_ss and seed (set by the design). SI units. A key left out takes the engine
# default (the paper's value), given in brackets. threads, max_overlap and checkpoint_every_rev
# change no result bit: they are runtime keys (changing them reruns nothing).
run:
  mu_ll: 0.6               # large-large friction coefficient [0.5]; run C: 0.6
  mu_sw: 0.5               # small-wall friction [0.5]; run C: 0.5
  mu_lw: 0.5               # large-wall friction [0.5]; run C: 0.5
  # mu_sl: null            # small-large friction [null -> (mu_ss + mu_ll) / 2]
  drum_radius: 0.096       # drum radius R_d, m [null -> 40 R_S = 0.096 m]: the paper's
  fill_fraction: 0.20      # share of the drum volume taken by the settled bed, 0.1-0.5 [0.20]
  # n_grains: null         # total grains; when set it overrides fill_fraction [null]
  rotation_rate: 0.5       # revolutions per second [0.5]
  revolutions: 28          # revolutions simulated after the bed has settled [2]
  sample_every_rev: 0.1    # sampling interval of c_s(z, t), revolutions [0.1]
  dt_fraction: 10          # time step dt = (shortest collision time) / dt_fraction, >= 5 [30];
                           # 10: contact errors < 1 %, drum statistics unchanged at 9.6 cm
  friction_solver: implicit  # tangential friction law: implicit (bandsim's solve) or explicit [implicit]
  slice_width: 0.0048      # axial slice width, m [null -> 2 R_L = 9.6 mm]: R_L
  threads: 1               # Numba threads per run (= SLURM cpus-per-task) [1]; 2 cores here:
                           # two single-thread runs at a time beat one two-thread run.
  # Also available, with the paper's defaults: r_small (2.4e-3 m), r_large (null -> 2 R_S),
  # density (600 kg/m^3), small_volume_fraction (0.5), packing_fraction (0.58), gravity (9.81),
  # r0 (4e-3 m), k0 (400 N/m), gamma0 (0.012 kg/s), gamma_t (6 kg/s), stiffness_scale (1: softer
  # contacts, longer dt; see docs/accuracy.md), skin (null -> 0.4 R_S),
  # settle_speed (0.01 m/s), settle_max_time (10 s), mu_cap_s / mu_cap_l (null -> mu_sw / mu_lw),
  # caps_rotate (true), snapshot_revolutions (null), max_overlap (null -> derived from the drum's
  # fastest impact), checkpoint_every_rev (null -> the study checkpoints every min(5,
  # revolutions / 10) revolutions).

# What the diagrams and summary.md show (docs/study.md): the oscillation measure over its
# threshold (strength: the 2-D Fourier test of each run, its strength / its 1 % threshold;
# comparative: each cell's spectrum against its equal-friction control's) and the band-counting
# convention (paper: S-bands at the end caps not counted; full: every band). The default is the
# comparative measure, the paper's own test ("a neat peak for run C and none for run B"): at full
# size the 1 % test calls neither run C nor B oscillating, while C's c_s(z, t) power at periods of
# 2-10 rev is 4.6x B's, 2.5x the comparison's 1 % threshold (docs/analysis.md). The cells at
# contrast 1 are the controls and have no value of their own.
analysis:
  oscillation_measure: comparative
  band_convention: paper

# How the workflow estimates each simulation's resources (used by the SLURM profile and the
# cost above; changing them reruns nothing). runtime (min) = max(min_runtime_min, safety_factor
# x N x (steps + settle_time_s / dt) / (throughput_per_thread x threads) / 60); mem_mb =
# mem_base_mb + N x (mem_per_grain_kb + 0.1 x threads) / 1024. Both double on each retry.
resources:
  throughput_per_thread: 6.3e+6   # particle-steps/s per thread: the median of the 2 x 2 study's runs
                                  # (5.2-7.0e6, two single-thread runs side by side,
                                  # docs/data/study_2x2/runs.csv), an estimate for this engine
  safety_factor: 2.0              # margin on the runtime estimate (>= 1)
  settle_time_s: 2.0              # simulated settling time assumed before rotation starts (s)
  min_runtime_min: 10             # floor of the runtime estimate (minutes)
  mem_base_mb: 1000               # memory of the Python + Numba process without grains (MB)
  mem_per_grain_kb: 4.0           # memory per grain (kB): neighbour lists, friction memory, state
