# The speed-against-error study: `snakemake --cores 2 accuracy` (docs/accuracy.md), into
# results/accuracy/reduced/ (the full-size study: config/accuracy_full.yaml).
# Every setting runs the base drum for every seed; errors are measured against the reference.
name: reduced

# The drum every setting runs (any bandsim.params.RunConfig key; SI units). Reduced like the
# default study (drum radius 20 R_S, fill 30 %) so that 4 seeds x 10 settings fit ~15 minutes.
base:
  n_grains: 1000
  drum_radius: 0.048
  drum_length: 0.08
  fill_fraction: 0.30
  mu_ss: 0.3            # run C's friction: the harder, oscillating case
  mu_ll: 0.6
  revolutions: 2.0      # angle of repose averaged over the second revolution
  sample_every_rev: 0.1
  slice_width: 0.005

# Time steps dt = t_c / N_dt to compare; the largest N_dt is the reference.
dt_fractions: [5, 10, 15, 20, 30, 60]
reference: ndt60

# Shortcuts, each at shortcut_dt_fraction: neighbour-list skins (units of R_S; engine default
# 0.4) and stiffness scales s (k0 -> s k0, gamma0 -> sqrt(s) gamma0: e unchanged, t_c ~ 1/sqrt(s)).
shortcut_dt_fraction: 30
skins_rs: [0.2, 0.8]
stiffness_scales: [0.25, 4.0]

# Seeds of the filling. Chaos makes single runs diverge: only means over seeds are compared.
seeds: [1, 2, 3, 4]
