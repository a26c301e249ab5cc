"""Time integration: velocity Verlet in its leapfrog (kick-drift) form, as LAMMPS's nve/sphere.

State: positions x_n, half-step velocities v_{n-1/2} and spins w_{n-1/2}. A step evaluates the
forces at x_n (velocity-dependent terms with the half-step velocities), then kicks
v_{n+1/2} = v_{n-1/2} + dt F/m, w_{n+1/2} = w_{n-1/2} + dt T/I, and drifts x_{n+1} = x_n + dt v_{n+1/2}.
The same kick also sets the friction predictors v* = v_{n+1/2} + dt F/m and w* = w_{n+1/2} + dt T/I
(where the velocities head if the forces persist), read by the next step's friction solve.
Columns of the per-grain rows: kernels/layout.py.
"""

import math

from numba import njit

from .contact import JIT, gershgorin_mobility
from .layout import (ACC_COLUMNS, AT_BUILD, BAD_GRAIN, CONTACTS, INV_INERTIA, INV_MASS, MASS, MAX_DISP2,
                     MOBILITY, SPIN, VEL, VSTAR, WSTAR)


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


@njit(inline="always", **JIT)
def kick_grains(i0, i1, xr, kin, acc, species, grain_const, dt, gx, gy, gz, drum_radius,
                drum_length, out):
    """Gravity and the kick-drift of grains i0..i1 from their accumulators, which are cleared
    after. out gets the first of them found outside the drum (-1: none) and their largest squared
    displacement since the list build."""
    out[BAD_GRAIN] = -1.0
    out[MAX_DISP2] = 0.0
    for i in range(i0, i1):
        si = species[i]
        m = grain_const[si, MASS]
        d2 = kick_drift(i, xr, kin, acc[i, 0] + m * gx, acc[i, 1] + m * gy, acc[i, 2] + m * gz,
                        acc[i, 3], acc[i, 4], acc[i, 5], acc[i, CONTACTS],
                        grain_const[si, INV_MASS], grain_const[si, INV_INERTIA], dt)
        if not (d2 <= out[MAX_DISP2]):  # NaN counts as a huge displacement
            out[MAX_DISP2] = d2 if d2 == d2 else math.inf
        if out[BAD_GRAIN] < 0 and not inside_drum(xr, i, drum_radius, drum_length):
            out[BAD_GRAIN] = i
        for c in range(ACC_COLUMNS):  # a constant trip count: unrolled, not a call to memset
            acc[i, c] = 0.0
