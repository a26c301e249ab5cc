"""The drum: a cylinder of radius R_d about the z axis and flat end caps at z = 0 and z = l, and
a grain's contacts with them.

Walls are particles of infinite mass and radius. Each function returns the overlap (m, > 0 in
contact), the unit normal pointing from the wall into the grain, and the wall's velocity at the
contact point for a wall spinning at omega (rad/s) about +z (the caps may be held at rest:
their omega is then 0 while the cylinder turns). A grain in the corner touches the cylinder and
one cap: two independent contacts.
"""

import math

from numba import njit

from .contact import FRICTION_EXPLICIT, JIT, normal_force, tangential_force
from .layout import CAP_ROW, CYLINDER_ROW, GAMMA, INV_RMIN, K, MOBILITY, MU, SPIN, VEL, VSTAR, WORST_GRAIN, WORST_OVERLAP, WSTAR

CYLINDER = 0
CAP = 1


@njit(inline="always", **JIT)
def near_walls(x, y, z, radius, drum_radius, drum_length, margin):
    """True when the grain's surface is within ``margin`` (m) of the cylinder or a cap."""
    inner = drum_radius - radius - margin
    return (x * x + y * y > inner * inner or z < radius + margin
            or z > drum_length - radius - margin)


@njit(inline="always", **JIT)
def cylinder_contact(x, y, radius, drum_radius, omega):
    rho2 = x * x + y * y
    inner = drum_radius - radius
    if rho2 <= inner * inner:  # far from the wall: skip the square root
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    rho = math.sqrt(rho2)
    delta = rho + radius - drum_radius
    inv = 1.0 / rho
    nx = -x * inv
    ny = -y * inv
    # contact point on the wall: (x, y) * R_d / rho; wall velocity omega z x p
    px = x * drum_radius * inv
    py = y * drum_radius * inv
    return delta, nx, ny, 0.0, -omega * py, omega * px


@njit(inline="always", **JIT)
def cap_contact(x, y, z, radius, drum_length, omega):
    """Contact with the nearer end cap; returns (delta, nz, wvx, wvy) with the normal along +-z.
    The wall velocity is that of the cap's point under the grain's centre."""
    if z < 0.5 * drum_length:
        delta = radius - z
        nz = 1.0
    else:
        delta = z + radius - drum_length
        nz = -1.0
    if delta <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    return delta, nz, -omega * y, omega * x


@njit(inline="always", **JIT)
def wall_contacts(i, xr, kin, species, ft_wall, pair_const, gamma_t, dt, drum_radius, drum_length,
                  omega_drum, omega_cap, law, out):
    """Forces of grain i's contacts with the cylinder and the nearer cap (their friction memory
    in ft_wall[i]: cylinder 0:3, cap 3:6). Returns the force, torque and contact count on i; the
    worst overlap ratio and its grain go into out."""
    vo = VEL if law == FRICTION_EXPLICIT else VSTAR
    wo = SPIN if law == FRICTION_EXPLICIT else WSTAR
    gamma_t_dt = gamma_t * dt
    xi, yi, zi, ri = xr[i, 0], xr[i, 1], xr[i, 2], xr[i, 3]
    vxi, vyi, vzi = kin[i, VEL], kin[i, VEL + 1], kin[i, VEL + 2]
    pxi, pyi, pzi = kin[i, vo], kin[i, vo + 1], kin[i, vo + 2]
    wxi, wyi, wzi = ri * kin[i, wo], ri * kin[i, wo + 1], ri * kin[i, wo + 2]
    di = kin[i, MOBILITY]
    si = species[i]
    fx = fy = fz = tx = ty = tz = nc = 0.0
    worst = out[WORST_OVERLAP]
    for wall in range(2):
        if wall == CYLINDER:
            delta, nx, ny, nz, wvx, wvy = cylinder_contact(xi, yi, ri, drum_radius, omega_drum)
            t = CYLINDER_ROW + si
        else:
            delta, nz, wvx, wvy = cap_contact(xi, yi, zi, ri, drum_length, omega_cap)
            nx = 0.0
            ny = 0.0
            t = CAP_ROW + si
        if delta <= 0.0:
            ft_wall[i, 3 * wall] = 0.0
            ft_wall[i, 3 * wall + 1] = 0.0
            ft_wall[i, 3 * wall + 2] = 0.0
            continue
        fn = normal_force(delta, vxi * nx + vyi * ny + vzi * nz, pair_const[t, K],
                          pair_const[t, GAMMA])
        nc += 1.0
        ov = delta * pair_const[t, INV_RMIN]
        if ov > worst:
            worst = ov
            out[WORST_GRAIN] = i
        # grain surface velocity v_i - R_i w_i x n, minus the wall's
        ux = pxi - (wyi * nz - wzi * ny) - wvx
        uy = pyi - (wzi * nx - wxi * nz) - wvy
        uz = pzi - (wxi * ny - wyi * nx)
        Fx, Fy, Fz = tangential_force(nx, ny, nz, ux, uy, uz, ft_wall[i, 3 * wall],
                                      ft_wall[i, 3 * wall + 1], ft_wall[i, 3 * wall + 2], fn,
                                      pair_const[t, MU], gamma_t, gamma_t_dt, di, law)
        ft_wall[i, 3 * wall] = Fx
        ft_wall[i, 3 * wall + 1] = Fy
        ft_wall[i, 3 * wall + 2] = Fz
        tx -= ri * (ny * Fz - nz * Fy)
        ty -= ri * (nz * Fx - nx * Fz)
        tz -= ri * (nx * Fy - ny * Fx)
        fx += Fx + fn * nx
        fy += Fy + fn * ny
        fz += Fz + fn * nz
    out[WORST_OVERLAP] = worst
    return fx, fy, fz, tx, ty, tz, nc
