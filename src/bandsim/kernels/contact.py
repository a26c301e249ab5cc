"""The paper's contact law, one place for it (particle-particle and particle-wall alike).

Normal: F_n = k delta + gamma d(delta)/dt, repulsive, clipped at zero so it never pulls, with
k = k0 Reff/R0 and gamma = gamma0 (Reff/R0)^2 (a wall: Reff = R_i, m_eff = m_i).
Tangential: |F_t| = min(mu F_n, gamma_t |v_s|), against the sliding velocity v_s. No spring history.

The viscous branch is stiff (relaxation time m_t/gamma_t ~ 1e-6 s << dt). It is integrated
implicitly (backward Euler on the sliding velocity): F_t = -gamma_t s_new with
s_new = s_pred + dt F_t / m_t, where s_pred is the sliding velocity the step would produce without
friction. Hence F_t = -gamma_t s_pred / (1 + gamma_t dt / m_t), capped by mu F_n. Its fixed point
is the paper's law exactly (steady creep s = F/gamma_t); it cannot overshoot or chatter.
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
def friction_scale(sx, sy, sz, fn, mu, gamma_t, dt, inv_mt):
    """Factor c such that F_t = -c * s (N s/m): implicit viscous branch capped by Coulomb.

    s is the predicted sliding velocity (m/s), inv_mt the inverse tangential effective mass (1/kg).
    """
    s = math.sqrt(sx * sx + sy * sy + sz * sz)
    if s == 0.0:
        return 0.0
    g_eff = gamma_t / (1.0 + gamma_t * dt * inv_mt)
    coulomb = mu * fn
    if g_eff * s <= coulomb:
        return g_eff
    return coulomb / s
