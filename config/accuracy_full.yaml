# The speed-against-error study at the paper's drum radius: `snakemake --cores 2 accuracy
# --config accuracy=config/accuracy_full.yaml` (docs/accuracy.md), into results/accuracy/full/.
# The full drum's impacts are up to 3.4 times faster than the reduced drum's (free fall across
# 19.2 cm instead of 9.6 cm plus the wall speed): the time steps of the runs at the paper's
# radius (config/reproduce.yaml, the default study) rest on this measurement.
name: full

# The paper's radius (9.6 cm) and fill (20 %), run C's friction, in a 10 cm slice of drum
# (3,263 grains) so that 4 seeds x 5 time steps fit ~10 minutes on 2 cores.
base:
  drum_radius: 0.096
  drum_length: 0.10
  fill_fraction: 0.20
  mu_ss: 0.3
  mu_ll: 0.6
  mu_sw: 0.5
  mu_lw: 0.5
  revolutions: 2.0      # angle of repose averaged over the second revolution
  sample_every_rev: 0.1
  slice_width: 0.005

dt_fractions: [5, 10, 15, 30, 60]
reference: ndt60
seeds: [1, 2, 3, 4]
