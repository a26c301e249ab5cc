# Smoke study: the whole pipeline on tiny runs, a few minutes on 2 cores (tests/test_workflow.py).
#   snakemake --cores 2 --configfile config/smoke.yaml      (into results/smoke/)
# It stands alone (base: null: not layered on config/sweep.yaml), so every key it needs is here.
# 2 lengths x 2 contrasts x 2 seeds = 8 runs of 287 and 459 grains, 2 revolutions each
# (~25,000 steps per revolution at dt_fraction 15): ~2.2e8 particle-steps in all (2 s of settling assumed), ~40 s of
# simulation on 2 cores plus ~30 s of Numba compilation. Too small and short to segregate.

base: null
drum_lengths: [0.05, 0.08]   # m
contrasts: [0.5, 1.0]        # mu_SS / mu_LL
seeds: [1, 2]

run:
  mu_ll: 0.6
  mu_sw: 0.5
  mu_lw: 0.5
  drum_radius: 0.036         # m (15 R_S)
  fill_fraction: 0.25
  revolutions: 2
  sample_every_rev: 0.05     # 41 samples: enough for the oscillation test to run
  dt_fraction: 15
  slice_width: 0.005         # m: 10 and 16 slices
  snapshot_revolutions: [2]  # every grain's position at the end: the 3-D view of each run (rule drum_view)
  threads: 1

resources:
  throughput_per_thread: 6.0e+6
  safety_factor: 2.0
  settle_time_s: 2.0
  min_runtime_min: 5
  mem_base_mb: 1000
  mem_per_grain_kb: 4.0
