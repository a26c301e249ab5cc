# End caps: which species sits at the caps, as a function of cap friction and fill.
#   snakemake --cores 2 --configfile config/endwalls.yaml      (into results/endwalls/)
# A grid design: the product of the axes below x seeds. mu_cap sets both mu_cap_s and mu_cap_l
# (the caps' friction with small and large beads); fill_fraction is the run key. The phase
# diagrams are drawn over phase_axes. Run ids: mu_cap0.10_fill_fraction0.20_s1, ...
#
# At the paper's radius (9.6 cm) in a short drum (10 cm: room for one band between the caps),
# 25 revolutions, dt = t_c/10 (the full-size accuracy study, docs/accuracy.md). Cost: 3,263
# grains at 20 % fill, 5,709 at 35 %; 25 rev at dt_fraction 10 = 4.2e5 steps; 6 runs per seed,
# 1.1e10 particle-steps per seed (`snakemake -n` prints the estimate at the default study's
# throughput). Each run calls both caps (two measurements per cell); add seeds (seeds: [1, 2])
# for more.
base: null

grid:
  mu_cap: [0.1, 0.5, 1.0]        # cap friction (both species)
  fill_fraction: [0.20, 0.35]
phase_axes: [mu_cap, fill_fraction]
seeds: [1]

run:
  drum_radius: 0.096
  drum_length: 0.10
  mu_ss: 0.5
  mu_ll: 0.5
  mu_sw: 0.5
  mu_lw: 0.5
  caps_rotate: true              # false: caps at rest while the cylinder turns
  dt_fraction: 10
  revolutions: 25
  sample_every_rev: 0.1
  slice_width: 0.0048            # m: R_L
  threads: 1
