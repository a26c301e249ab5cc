# The paper's runs A, B and C at full size (Taberlet, Losert & Richard 2004), for a cluster:
#   snakemake -n --configfile config/paper.yaml                          # lists A, B, C with runtime and mem_mb
#   snakemake --executor slurm --profile profiles/slurm --configfile config/paper.yaml
# Named runs (design `runs:`): each run is run: below plus its own keys. Its folder is
# results/paper/runs/<name>/. The engine's defaults are the paper's values (radii, density, k0, gamma0,
# gamma_t, rotation 0.5 rev/s); what the paper states is repeated here to be explicit.
#
# Cost (bandsim.study.estimate_resources at 6e6 particle-steps/s per thread, safety factor 2):
#   A: 46,400 S + 5,800 L = 52,200 grains, 200 rev = 3.35e6 steps at dt = t_c/10 = 1.2e-4 s:
#      1.75e11 particle-steps, ~1 h on 8 threads (runtime asked: 122 min), 1245 MB
#   B, C: 11,600 S + 1,450 L = 13,050 grains, 1.97e11 particle-steps each, ~2.3 h on 4 threads
#      (runtime asked: 274 min), 1057 MB
# The overlap bound is derived from the drum (max_overlap: null -> 0.62 of R_S here).
# Every run checkpoints every 5 revolutions (the study's default), so a stop or a time limit
# loses at most 5 revolutions: rerun and it resumes.
base: null

# after the runs: bandsim.paper.make's claims into results/<name>/paper/ (docs/reproduction.md)
paper: claims

run:
  drum_radius: 0.096        # m: 40 R_S, the paper's drum
  fill_fraction: 0.20       # 20 % of the drum volume (A: ~52,000 grains in 160 cm; B, C: ~13,000 in 40 cm)
  rotation_rate: 0.5        # rev/s
  dt_fraction: 30           # dt = t_c / 30, the paper's time step
  revolutions: 300          # "a few hundred revolutions" (~1e7 steps per 200 revolutions)
  sample_every_rev: 0.1     # c_s(z, t) every 0.1 revolution
  slice_width: 0.0048       # m: R_L, fine enough for the thin layers at the end caps
  snapshot_revolutions: [0, 40, 75, 110, 150, 200, 300]   # particle positions, for band merging
  seed: 1                   # B and C share the filling (the paper: "the same random seed")
  threads: 4                # = SLURM cpus-per-task (runtime key: changing it reruns nothing)

runs:
  A:                        # ~52,000 grains, l = 160 cm, every mu = 0.5
    # at the study's dt, t_c/10 (docs/accuracy.md: contact errors < 1 %, the drum's statistics
    # unchanged at this radius), 3x cheaper than the paper's t_c/30; 200 rev, the length of the
    # paper's Fig. 1a; snapshots every 25 rev for the merging events (bandsim.paper.run_a)
    dt_fraction: 10
    revolutions: 200
    snapshot_revolutions: [0, 25, 50, 75, 100, 125, 150, 175, 200]
    drum_length: 1.60
    mu_ss: 0.5
    mu_ll: 0.5
    mu_sl: 0.5
    mu_sw: 0.5
    mu_lw: 0.5
    threads: 8
  B:                        # 13,000 grains, l = 40 cm, every mu = 0.6: bands from size alone, no oscillation
    drum_length: 0.40
    mu_ss: 0.6
    mu_ll: 0.6
    mu_sl: 0.6
    mu_sw: 0.6
    mu_lw: 0.6
  C:                        # as B, mu_SS = 0.3, mu_LL = 0.6, walls 0.5, mu_SL the mean: the paper's oscillating case
    drum_length: 0.40
    mu_ss: 0.3
    mu_ll: 0.6
    mu_sl: null             # (mu_ss + mu_ll) / 2 = 0.45
    mu_sw: 0.5
    mu_lw: 0.5
    control: B              # the equal-friction control of the comparative oscillation measure
    # no analysis_window: each run's own window before its bands merge (bandsim.analysis)

resources:
  throughput_per_thread: 6.0e+6
  safety_factor: 2.0
  settle_time_s: 2.0
  min_runtime_min: 30
  mem_base_mb: 1000
  mem_per_grain_kb: 4.0
