"""Time integration: velocity Verlet in its leapfrog (kick-drift) form, as LAMMPS's nve/sphere.

State: positions x_n, half-step velocities v_{n-1/2} and spins w_{n-1/2}. A step evaluates the
forces at x_n (velocity-dependent terms with the half-step velocities), then kicks
v_{n+1/2} = v_{n-1/2} + dt F/m, w_{n+1/2} = w_{n-1/2} + dt T/I, and drifts x_{n+1} = x_n + dt v_{n+1/2}.
The same kick also sets the friction predictors v* = v_{n+1/2} + dt F/m and w* = w_{n+1/2} + dt T/I
(where the velocities head if the forces persist), read by the next step's friction solve.

Per-grain rows: ``xr[i] = (x, y, z, R)`` (m) and ``kin[i]`` with the columns below.
"""

from numba import njit

from .contact import JIT, gershgorin_mobility

# columns of kin (per grain, float64)
VEL = 0  # v_{n-1/2} (m/s), 3 columns
SPIN = 3  # w_{n-1/2} (rad/s), 3 columns
VSTAR = 6  # friction predictor v* (m/s), 3 columns
WSTAR = 9  # friction predictor w* (rad/s), 3 columns
MOBILITY = 12  # Gershgorin weight (contacts + 1)(1/m + R^2/I) at the last step (1/kg)
AT_BUILD = 13  # position at the last neighbour-list build (m), 3 columns
KIN_COLUMNS = 16


@njit(inline="always", **JIT)
def kick_drift(i, xr, kin, fx, fy, fz, tx, ty, tz, contacts, inv_mass, inv_inertia, dt):
    """Advance grain i by one step under force F (N) and torque T (N m); returns its squared
    displacement since the last list build (m^2)."""
    r = xr[i, 3]
    kin[i, MOBILITY] = gershgorin_mobility(contacts, inv_mass, inv_inertia, r)
    d2 = 0.0
    a = dt * fx * inv_mass
    v = kin[i, VEL] + a
    kin[i, VEL] = v
    kin[i, VSTAR] = v + a
    x = xr[i, 0] + dt * v
    xr[i, 0] = x
    d = x - kin[i, AT_BUILD]
    d2 += d * d
    a = dt * fy * inv_mass
    v = kin[i, VEL + 1] + a
    kin[i, VEL + 1] = v
    kin[i, VSTAR + 1] = v + a
    x = xr[i, 1] + dt * v
    xr[i, 1] = x
    d = x - kin[i, AT_BUILD + 1]
    d2 += d * d
    a = dt * fz * inv_mass
    v = kin[i, VEL + 2] + a
    kin[i, VEL + 2] = v
    kin[i, VSTAR + 2] = v + a
    x = xr[i, 2] + dt * v
    xr[i, 2] = x
    d = x - kin[i, AT_BUILD + 2]
    d2 += d * d
    a = dt * tx * inv_inertia
    w = kin[i, SPIN] + a
    kin[i, SPIN] = w
    kin[i, WSTAR] = w + a
    a = dt * ty * inv_inertia
    w = kin[i, SPIN + 1] + a
    kin[i, SPIN + 1] = w
    kin[i, WSTAR + 1] = w + a
    a = dt * tz * inv_inertia
    w = kin[i, SPIN + 2] + a
    kin[i, SPIN + 2] = w
    kin[i, WSTAR + 2] = w + a
    return d2


@njit(inline="always", **JIT)
def inside_drum(xr, i, drum_radius, drum_length):
    """False when grain i has left the drum, or its position is NaN."""
    x, y, z, r = xr[i, 0], xr[i, 1], xr[i, 2], xr[i, 3]
    return x * x + y * y <= drum_radius * drum_radius and z >= -r and z <= drum_length + r
