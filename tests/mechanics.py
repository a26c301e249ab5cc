"""Mechanical energy of a System at the synchronised time, for energy checks in the tests."""


def mechanical_energy(s):
    """Kinetic + gravitational + elastic energy (J) at time n: leapfrog's half-step velocities lead
    the positions, so v_n = v_{n+1/2} - dt F_n / 2m and x_n = x_{n+1} - dt v_{n+1/2}."""
    v_n = s.vel - 0.5 * s.dt * s.force * s.inv_mass[:, None]
    w_n = s.omega - 0.5 * s.dt * s.torque * s.inv_inertia[:, None]
    x = s.pos.copy()
    s.pos[:] = x - s.dt * s.vel
    pe = s.potential_energy()
    s.pos[:] = x
    return s.kinetic_energy(vel=v_n, omega=w_n) + pe
