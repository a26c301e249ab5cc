"""The paper's contact law, one place for it (particle-particle and particle-wall alike).

Normal: F_n = k delta + gamma d(delta)/dt, repulsive, clipped at zero so it never pulls, with
k = k0 Reff/R0 and gamma = gamma0 (Reff/R0)^2 (a wall: Reff = R_i, m_eff = m_i).
Tangential: |F_t| = min(mu F_n, gamma_t |v_s|), against the sliding velocity v_s. No spring history.

The viscous branch is stiff: its relaxation time m_t/gamma_t ~ 1e-6 s is some 50 times shorter
than dt, so an explicit update reverses the sliding velocity every step (chatter). bandsim solves
F_t = -gamma_t s_new implicitly, s_new the sliding velocity at the end of the step's kick, which
depends on the forces of every contact of both grains. One sweep per step of Jacobi iteration,
warm-started from the contact's force of the previous step F_old:
    r = F_old + gamma_t s_pred,    F = F_old - r / (1 + gamma_t dt D),    |F| <= mu F_n,
with s_pred the sliding velocity predicted with the previous forces and D >= the largest
eigenvalue of the contact's mobility (Gershgorin bound: sum over its two grains of
(contacts + 1)(1/m + R^2/I)). At a fixed point r = 0, i.e. F = -gamma_t s: the paper's law exactly
(so a resting contact creeps at s = F/gamma_t, as in the paper's law); each sweep contracts the
error without reversing its sign, so no contact chatters or injects energy. F_old is a numerical
warm start, not a tangential spring: the converged force depends on the present sliding only.
"""

import math

from numba import njit


@njit(inline="always", cache=True)
def normal_stiffness(reff, k0_over_r0):
    """k_ij = k0 Reff / R0 (N/m)."""
    return k0_over_r0 * reff


@njit(inline="always", cache=True)
def normal_damping(reff, gamma0_over_r0sq):
    """gamma_ij = gamma0 (Reff / R0)^2 (kg/s)."""
    return gamma0_over_r0sq * reff * reff


@njit(inline="always", cache=True)
def normal_force(delta, separation_rate, k, gamma):
    """Magnitude of the repulsive normal force (N); separation_rate = -d(delta)/dt (m/s)."""
    fn = k * delta - gamma * separation_rate
    return fn if fn > 0.0 else 0.0


@njit(inline="always", cache=True)
def friction_update(sx, sy, sz, ox, oy, oz, fn, mu, gamma_t, dt, d_scale):
    """One implicit sweep of the regularized Coulomb law (see module doc).

    s: predicted tangential sliding velocity (m/s); o: last step's tangential force (N);
    d_scale: Gershgorin mobility bound D (1/kg). Returns the tangential force (N)."""
    w = 1.0 / (1.0 + gamma_t * dt * d_scale)
    fx = ox - (ox + gamma_t * sx) * w
    fy = oy - (oy + gamma_t * sy) * w
    fz = oz - (oz + gamma_t * sz) * w
    f = math.sqrt(fx * fx + fy * fy + fz * fz)
    cap = mu * fn
    if f > cap:
        if f == 0.0:
            return 0.0, 0.0, 0.0
        scale = cap / f
        return fx * scale, fy * scale, fz * scale
    return fx, fy, fz
