"""The paper's contact law, one place for it (particle-particle and particle-wall alike).

Normal: F_n = k delta + gamma d(delta)/dt, repulsive, clipped at zero so it never pulls. The
constants k = k0 Reff/R0 and gamma = gamma0 (Reff/R0)^2 come per pair type from
``RunConfig.pair_table`` (a wall: Reff = R_i, m_eff = m_i); the kernels only look them up.
Tangential: |F_t| = min(mu F_n, gamma_t |v_s|), against the sliding velocity v_s. No spring history.

The viscous branch is stiff: its relaxation time m_t/gamma_t ~ 1e-6 s is some 50 times shorter
than dt, so an explicit update reverses the sliding velocity every step (chatter). bandsim solves
F_t = -gamma_t s_new implicitly, s_new the sliding velocity at the end of the step's kick, which
depends on the forces of every contact of both grains. One sweep per step of Jacobi iteration,
warm-started from the contact's force of the previous step F_old:
    r = F_old + gamma_t s_pred,    F = F_old - r / (1 + gamma_t dt D),    |F| <= mu F_n,
with s_pred the sliding velocity predicted with the previous forces and D >= the largest
eigenvalue of the contact's mobility (Gershgorin bound: sum over its two grains of
(contacts + 1)(1/m + R^2/I), see ``gershgorin_mobility``). At a fixed point r = 0, i.e.
F = -gamma_t s: the paper's law exactly (so a resting contact creeps at s = F/gamma_t, as in the
paper's law); each sweep contracts the error without reversing its sign, so no contact chatters
or injects energy. F_old is a numerical warm start, not a tangential spring: the converged force
depends on the present sliding only.

``FRICTION_EXPLICIT`` evaluates the law as LAMMPS's ``linear_nohistory`` and LIGGGHTS do, from the
sliding velocity of the half-step velocities, F = -min(mu F_n, gamma_t |s|) s/|s|. It chatters at
the paper's dt and exists only to compare with those codes.
"""

import math

from numba import njit

FRICTION_IMPLICIT = 0
FRICTION_EXPLICIT = 1

# Numba's default error model checks every float division for zero (Python semantics), which
# costs a branch per division; "numpy" gives IEEE results (inf/NaN), caught by the NaN check.
JIT = dict(cache=True, fastmath={"contract"}, error_model="numpy")


@njit(inline="always", **JIT)
def normal_force(delta, separation_rate, k, gamma):
    """Magnitude of the repulsive normal force (N); separation_rate = -d(delta)/dt (m/s)."""
    return max(k * delta - gamma * separation_rate, 0.0)


@njit(inline="always", **JIT)
def gershgorin_mobility(contacts, inv_mass, inv_inertia, radius):
    """(contacts + 1)(1/m + R^2/I) (1/kg): a grain's share of the bound D on the largest
    eigenvalue of a contact's mobility (how much the contact's sliding velocity changes per unit
    tangential impulse, summed over everything that pushes the grain)."""
    return (contacts + 1.0) * (inv_mass + radius * radius * inv_inertia)


@njit(inline="always", **JIT)
def tangential_force(nx, ny, nz, ux, uy, uz, ox, oy, oz, fn, mu, gamma_t, gamma_t_dt, d_scale,
                     law):
    """Friction force on the first body (N).

    n: unit normal; u: relative surface velocity (m/s), for the implicit law predicted for the
    end of the kick, for the explicit law that of the half-step velocities; o: last step's
    friction force (N); d_scale: the mobility bound D (1/kg); gamma_t_dt = gamma_t dt (kg).
    Tangential parts are taken here, so u and o may have normal components. Straight-line code
    (``law`` is a constant where the pair pass inlines it), so that a loop over contacts
    vectorises."""
    un = ux * nx + uy * ny + uz * nz
    if law == FRICTION_EXPLICIT:
        fx = -gamma_t * (ux - un * nx)
        fy = -gamma_t * (uy - un * ny)
        fz = -gamma_t * (uz - un * nz)
    else:
        on = ox * nx + oy * ny + oz * nz
        ox -= on * nx
        oy -= on * ny
        oz -= on * nz
        w = 1.0 / (1.0 + gamma_t_dt * d_scale)
        fx = ox - (ox + gamma_t * (ux - un * nx)) * w
        fy = oy - (oy + gamma_t * (uy - un * ny)) * w
        fz = oz - (oz + gamma_t * (uz - un * nz)) * w
    # Coulomb: slide at the cap mu F_n. Branch-free (scale 1 below the cap): whether a contact
    # slides changes unpredictably from one contact to the next, and a mispredicted branch cost
    # more than the square root and division done every time. f2 = 0 gives scale 1 (or 0 when
    # the cap is 0), never NaN.
    f = math.sqrt(fx * fx + fy * fy + fz * fz)
    cap = mu * fn
    scale = cap / max(f, cap, 1e-300)
    return fx * scale, fy * scale, fz * scale
