"""The memory layout the kernels share: columns of the packed per-grain rows, of the
accumulators, of the constant tables and of the per-block outputs.

Per grain: ``xr[i] = (x, y, z, R)`` (m) and ``kin[i]`` (columns below); ``acc[i]`` sums one
step's contact force, torque and contact count. Tables: ``pair_const[t, c]`` with t = 2 s_i + s_j
for grain pairs (S = 0, L = 1), CYLINDER_ROW + s for the cylinder, CAP_ROW + s for the caps;
``grain_const[s, c]`` per species. ``block_out[b, c]``: one row per parallel block.
"""

# columns of kin (per grain, float64)
VEL = 0  # v_{n-1/2} (m/s), 3 columns
SPIN = 3  # w_{n-1/2} (rad/s), 3 columns
VSTAR = 6  # friction predictor v* (m/s), 3 columns
WSTAR = 9  # friction predictor w* (rad/s), 3 columns
MOBILITY = 12  # Gershgorin weight (contacts + 1)(1/m + R^2/I) at the last step (1/kg)
AT_BUILD = 13  # position at the last neighbour-list build (m), 3 columns
KIN_COLUMNS = 16

# columns of acc (per grain, float64): force (N), torque (N m), contacts
FORCE, TORQUE, CONTACTS = 0, 3, 6
ACC_COLUMNS = 8

# columns of pair_const: stiffness (N/m), damping (kg/s), friction coefficient, 1 / smaller radius (1/m)
K, GAMMA, MU, INV_RMIN = 0, 1, 2, 3
CYLINDER_ROW, CAP_ROW = 4, 6

# columns of grain_const: 1/m (1/kg), 1/I (1/(kg m^2)), m (kg)
INV_MASS, INV_INERTIA, MASS = 0, 1, 2

# columns of block_out: worst overlap ratio and its grain (contacts), the first grain found
# outside the drum (-1: none) and the largest squared displacement since the list build (kick)
WORST_OVERLAP, WORST_GRAIN, BAD_GRAIN, MAX_DISP2 = 0, 1, 2, 3
BLOCK_OUT_COLUMNS = 4
