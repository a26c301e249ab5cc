"""The force pass of a step, composed from the contact law, the walls and the half list.

For each contact, at positions x_n: the normal spring-dashpot force (damping with the half-step
velocities v_{n-1/2}) and the tangential force of the paper's law, solved implicitly (see
contact.py): each step makes one scaled-Jacobi sweep of the implicit equation F = -gamma_t s_new,
warm-started from the contact's force of the previous step, against the sliding velocity
predicted for the end of the kick (v*, w* = velocities plus dt times the last step's forces).
Its fixed point is the paper's law exactly; the Gershgorin scaling D makes every sweep a
contraction without sign reversal, so no contact chatters.

Threads: grains are split into contiguous index blocks (one per thread; a block is a slab of
the drum since grains are sorted by cell). A block owns the rows of its own grains; what a
pair (i in block b, j beyond block b) adds to j goes into ghost[b] and is added afterwards in a
fixed order. Sums therefore never depend on thread timing: same thread count, same bits.
"""

import math

from numba import njit, prange

from .contact import friction_update, normal_damping, normal_force, normal_stiffness
from .walls import cap_contact, cylinder_contact

# fastmath "contract" lets LLVM fuse multiply-adds (~8 % faster here); rounding stays
# deterministic for a given build, and NaN/inf semantics are untouched.
FASTMATH = {"contract"}

# ghost columns: force 0-2, torque 3-5, contact count 6
NGHOST = 7


@njit(inline="always", cache=True, fastmath=FASTMATH)
def _tangential(fn, nx, ny, nz, ux, uy, uz, ox, oy, oz, mu, gamma_t, dt, d_scale):
    """Friction force on the first body (N), given the relative surface velocity u (m/s) and the
    previous step's force o on it."""
    un = ux * nx + uy * ny + uz * nz
    on = ox * nx + oy * ny + oz * nz
    return friction_update(ux - un * nx, uy - un * ny, uz - un * nz,
                           ox - on * nx, oy - on * ny, oz - on * nz, fn, mu, gamma_t, dt, d_scale)


@njit(parallel=True, cache=True, fastmath=FASTMATH)
def contact_pass(pos, vel, vstar, wstar, radius, inv_mass, inv_inertia, species, mu, nbr, n_nbr,
                 block_start, k0_over_r0, gamma0_over_r0sq, gamma_t, dt, drum_radius,
                 drum_length, omega_drum, gx, gy, gz, ft_pair, ft_wall, mobility, ncont,
                 force, torque, ghost, ghost_hi, block_max_overlap, block_worst_grain):
    """Fill force (contacts + gravity), torque and the contact counts for
    every grain, and the friction memory ft_pair (per list slot) and ft_wall (cylinder, cap)."""
    nblocks = block_start.size - 1
    for b in prange(nblocks):
        lo = block_start[b]
        hi = block_start[b + 1]
        ghi = hi
        worst = 0.0
        worst_i = -1
        for i in range(lo, hi):
            for c in range(3):
                force[i, c] = 0.0
                torque[i, c] = 0.0
            ncont[i] = 0.0
        for i in range(lo, hi):
            xi, yi, zi, ri = pos[i, 0], pos[i, 1], pos[i, 2], radius[i]
            vxi, vyi, vzi = vel[i, 0], vel[i, 1], vel[i, 2]
            pxi, pyi, pzi = vstar[i, 0], vstar[i, 1], vstar[i, 2]
            oxi, oyi, ozi = wstar[i, 0], wstar[i, 1], wstar[i, 2]
            imi, iii, si = inv_mass[i], inv_inertia[i], species[i]
            di = mobility[i]  # Gershgorin weight of grain i: (contacts + 1) (1/m + R^2/I)
            nci = 0.0
            fx = 0.0
            fy = 0.0
            fz = 0.0
            tx = 0.0
            ty = 0.0
            tz = 0.0
            for k in range(n_nbr[i]):
                j = nbr[i, k]
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                dz = zi - pos[j, 2]
                rj = radius[j]
                rsum = ri + rj
                d2 = dx * dx + dy * dy + dz * dz
                if d2 >= rsum * rsum:
                    ft_pair[i, k, 0] = 0.0
                    ft_pair[i, k, 1] = 0.0
                    ft_pair[i, k, 2] = 0.0
                    continue
                r = math.sqrt(d2)
                inv_r = 1.0 / r
                nx = dx * inv_r
                ny = dy * inv_r
                nz = dz * inv_r
                delta = rsum - r
                reff = ri * rj / rsum
                sep = (vxi - vel[j, 0]) * nx + (vyi - vel[j, 1]) * ny + (vzi - vel[j, 2]) * nz
                fn = normal_force(delta, sep, normal_stiffness(reff, k0_over_r0),
                                  normal_damping(reff, gamma0_over_r0sq))
                ov = delta / min(ri, rj)
                if ov > worst:
                    worst = ov
                    worst_i = i
                # relative surface velocity v*_i - v*_j - (R_i w_i + R_j w_j) x n
                wx = ri * oxi + rj * wstar[j, 0]
                wy = ri * oyi + rj * wstar[j, 1]
                wz = ri * ozi + rj * wstar[j, 2]
                ux = pxi - vstar[j, 0] - (wy * nz - wz * ny)
                uy = pyi - vstar[j, 1] - (wz * nx - wx * nz)
                uz = pzi - vstar[j, 2] - (wx * ny - wy * nx)
                d_scale = di + mobility[j]
                Fx, Fy, Fz = _tangential(fn, nx, ny, nz, ux, uy, uz, ft_pair[i, k, 0],
                                         ft_pair[i, k, 1], ft_pair[i, k, 2], mu[si, species[j]],
                                         gamma_t, dt, d_scale)
                ft_pair[i, k, 0] = Fx
                ft_pair[i, k, 1] = Fy
                ft_pair[i, k, 2] = Fz
                nci += 1.0
                # n x F; the torque on i is -R_i (n x F), on j -R_j (n x F)
                cx = ny * Fz - nz * Fy
                cy = nz * Fx - nx * Fz
                cz = nx * Fy - ny * Fx
                Fx += fn * nx  # from here on: the whole contact force on i
                Fy += fn * ny
                Fz += fn * nz
                fx += Fx
                fy += Fy
                fz += Fz
                tx -= ri * cx
                ty -= ri * cy
                tz -= ri * cz
                if j < hi:
                    force[j, 0] -= Fx
                    force[j, 1] -= Fy
                    force[j, 2] -= Fz
                    torque[j, 0] -= rj * cx
                    torque[j, 1] -= rj * cy
                    torque[j, 2] -= rj * cz
                    ncont[j] += 1.0
                else:
                    ghost[b, j, 0] -= Fx
                    ghost[b, j, 1] -= Fy
                    ghost[b, j, 2] -= Fz
                    ghost[b, j, 3] -= rj * cx
                    ghost[b, j, 4] -= rj * cy
                    ghost[b, j, 5] -= rj * cz
                    ghost[b, j, 6] += 1.0
                    if j + 1 > ghi:
                        ghi = j + 1
            # walls: Reff = R_i, m_eff = m_i
            kw = normal_stiffness(ri, k0_over_r0)
            gw = normal_damping(ri, gamma0_over_r0sq)
            mu_w = mu[si, 2]
            for wall in range(2):
                if wall == 0:
                    delta, nx, ny, nz, wvx, wvy = cylinder_contact(xi, yi, ri, drum_radius, omega_drum)
                else:
                    delta, nz, wvx, wvy = cap_contact(xi, yi, zi, ri, drum_length, omega_drum)
                    nx = 0.0
                    ny = 0.0
                if delta <= 0.0:
                    ft_wall[i, wall, 0] = 0.0
                    ft_wall[i, wall, 1] = 0.0
                    ft_wall[i, wall, 2] = 0.0
                    continue
                fn = normal_force(delta, vxi * nx + vyi * ny + vzi * nz, kw, gw)
                nci += 1.0
                if delta / ri > worst:
                    worst = delta / ri
                    worst_i = i
                # grain surface velocity v*_i - R_i w_i x n, minus the wall's
                ux = pxi - ri * (oyi * nz - ozi * ny) - wvx
                uy = pyi - ri * (ozi * nx - oxi * nz) - wvy
                uz = pzi - ri * (oxi * ny - oyi * nx)
                Fx, Fy, Fz = _tangential(fn, nx, ny, nz, ux, uy, uz, ft_wall[i, wall, 0],
                                         ft_wall[i, wall, 1], ft_wall[i, wall, 2], mu_w, gamma_t,
                                         dt, di)
                ft_wall[i, wall, 0] = Fx
                ft_wall[i, wall, 1] = Fy
                ft_wall[i, wall, 2] = Fz
                tx -= ri * (ny * Fz - nz * Fy)
                ty -= ri * (nz * Fx - nx * Fz)
                tz -= ri * (nx * Fy - ny * Fx)
                fx += Fx + fn * nx
                fy += Fy + fn * ny
                fz += Fz + fn * nz
            m = 1.0 / imi
            force[i, 0] += fx + m * gx
            force[i, 1] += fy + m * gy
            force[i, 2] += fz + m * gz
            torque[i, 0] += tx
            torque[i, 1] += ty
            torque[i, 2] += tz
            ncont[i] += nci
        ghost_hi[b] = ghi
        block_max_overlap[b] = worst
        block_worst_grain[b] = worst_i


@njit(cache=True)
def add_ghosts(force, torque, ncont, ghost, ghost_hi, block_start):
    """Add each block's contributions to grains beyond it, in block order; zero what was used."""
    nblocks = block_start.size - 1
    for b in range(nblocks):
        for j in range(block_start[b + 1], ghost_hi[b]):
            for c in range(3):
                force[j, c] += ghost[b, j, c]
                torque[j, c] += ghost[b, j, 3 + c]
            ncont[j] += ghost[b, j, 6]
            for c in range(NGHOST):
                ghost[b, j, c] = 0.0
