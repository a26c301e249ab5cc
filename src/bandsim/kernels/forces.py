"""The two force passes of a step, composed from the contact law, the walls and the half list.

Pass 1 (normal): spring-dashpot forces of every contact plus gravity, at positions x_n and
half-step velocities v_{n-1/2}. Pass 2 (friction): the tangential force of every contact found in
pass 1, against the sliding velocity predicted from v_{n-1/2} + dt F_1/m (see contact.py).

Threads: grains are split into contiguous index blocks (one per thread; a block is a slab of
the drum since grains are sorted by cell). A block owns the force rows of its own grains; what a
pair (i in block b, j beyond block b) adds to j goes into ghost[b] and is added afterwards in a
fixed order. Sums therefore never depend on thread timing: same thread count, same bits.
"""

import math

import numpy as np
from numba import njit, prange

from .contact import friction_scale, normal_damping, normal_force, normal_stiffness
from .walls import cap_contact, cylinder_contact


@njit(parallel=True, cache=True)
def normal_pass(pos, vel, radius, inv_mass, nbr, n_nbr, block_start,
                k0_over_r0, gamma0_over_r0sq, drum_radius, drum_length, gx, gy, gz,
                force, ghost, ghost_hi, fn_pair, fn_wall, block_max_overlap, block_worst_grain):
    nblocks = block_start.size - 1
    for b in prange(nblocks):
        lo = block_start[b]
        hi = block_start[b + 1]
        ghi = hi
        worst = 0.0
        worst_i = -1
        for i in range(lo, hi):
            force[i, 0] = 0.0
            force[i, 1] = 0.0
            force[i, 2] = 0.0
        for i in range(lo, hi):
            xi, yi, zi, ri = pos[i, 0], pos[i, 1], pos[i, 2], radius[i]
            vxi, vyi, vzi = vel[i, 0], vel[i, 1], vel[i, 2]
            fx = 0.0
            fy = 0.0
            fz = 0.0
            for k in range(n_nbr[i]):
                j = nbr[i, k]
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                dz = zi - pos[j, 2]
                rj = radius[j]
                rsum = ri + rj
                d2 = dx * dx + dy * dy + dz * dz
                if d2 >= rsum * rsum:
                    fn_pair[i, k] = 0.0
                    continue
                r = math.sqrt(d2)
                nx = dx / r
                ny = dy / r
                nz = dz / r
                delta = rsum - r
                reff = ri * rj / rsum
                sep = (vxi - vel[j, 0]) * nx + (vyi - vel[j, 1]) * ny + (vzi - vel[j, 2]) * nz
                fn = normal_force(delta, sep, normal_stiffness(reff, k0_over_r0),
                                  normal_damping(reff, gamma0_over_r0sq))
                fn_pair[i, k] = fn
                ov = delta / min(ri, rj)
                if ov > worst:
                    worst = ov
                    worst_i = i
                fx += fn * nx
                fy += fn * ny
                fz += fn * nz
                if j < hi:
                    force[j, 0] -= fn * nx
                    force[j, 1] -= fn * ny
                    force[j, 2] -= fn * nz
                else:
                    ghost[b, j, 0] -= fn * nx
                    ghost[b, j, 1] -= fn * ny
                    ghost[b, j, 2] -= fn * nz
                    if j + 1 > ghi:
                        ghi = j + 1
            # walls: Reff = R_i
            kw = normal_stiffness(ri, k0_over_r0)
            gw = normal_damping(ri, gamma0_over_r0sq)
            delta, nx, ny, nz, wvx, wvy = cylinder_contact(xi, yi, ri, drum_radius, 0.0)
            fn = 0.0
            if delta > 0.0:
                fn = normal_force(delta, vxi * nx + vyi * ny, kw, gw)
                fx += fn * nx
                fy += fn * ny
                if delta / ri > worst:
                    worst = delta / ri
                    worst_i = i
            fn_wall[i, 0] = fn
            delta, nz, wvx, wvy = cap_contact(xi, yi, zi, ri, drum_length, 0.0)
            fn = 0.0
            if delta > 0.0:
                fn = normal_force(delta, vzi * nz, kw, gw)
                fz += fn * nz
                if delta / ri > worst:
                    worst = delta / ri
                    worst_i = i
            fn_wall[i, 1] = fn
            m = 1.0 / inv_mass[i]
            force[i, 0] += fx + m * gx
            force[i, 1] += fy + m * gy
            force[i, 2] += fz + m * gz
        ghost_hi[b] = ghi
        block_max_overlap[b] = worst
        block_worst_grain[b] = worst_i


@njit(parallel=True, cache=True)
def friction_pass(pos, vstar, omega, radius, inv_mass, inv_inertia, species, mu, nbr, n_nbr,
                  block_start, fn_pair, fn_wall, gamma_t, dt, drum_radius, drum_length,
                  omega_drum, force, torque, ghost, ghost_hi):
    nblocks = block_start.size - 1
    for b in prange(nblocks):
        lo = block_start[b]
        hi = block_start[b + 1]
        ghi = hi
        for i in range(lo, hi):
            for c in range(3):
                force[i, c] = 0.0
                torque[i, c] = 0.0
        for i in range(lo, hi):
            xi, yi, zi, ri = pos[i, 0], pos[i, 1], pos[i, 2], radius[i]
            vxi, vyi, vzi = vstar[i, 0], vstar[i, 1], vstar[i, 2]
            oxi, oyi, ozi = omega[i, 0], omega[i, 1], omega[i, 2]
            imi, iii, si = inv_mass[i], inv_inertia[i], species[i]
            fx = 0.0
            fy = 0.0
            fz = 0.0
            tx = 0.0
            ty = 0.0
            tz = 0.0
            for k in range(n_nbr[i]):
                fn = fn_pair[i, k]
                if fn <= 0.0:
                    continue
                j = nbr[i, k]
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                dz = zi - pos[j, 2]
                r = math.sqrt(dx * dx + dy * dy + dz * dz)
                nx = dx / r
                ny = dy / r
                nz = dz / r
                rj = radius[j]
                wx = ri * oxi + rj * omega[j, 0]
                wy = ri * oyi + rj * omega[j, 1]
                wz = ri * ozi + rj * omega[j, 2]
                # relative surface velocity v_i - v_j - (R_i w_i + R_j w_j) x n
                ux = vxi - vstar[j, 0] - (wy * nz - wz * ny)
                uy = vyi - vstar[j, 1] - (wz * nx - wx * nz)
                uz = vzi - vstar[j, 2] - (wx * ny - wy * nx)
                un = ux * nx + uy * ny + uz * nz
                sx = ux - un * nx
                sy = uy - un * ny
                sz = uz - un * nz
                inv_mt = imi + inv_mass[j] + ri * ri * iii + rj * rj * inv_inertia[j]
                cf = friction_scale(sx, sy, sz, fn, mu[si, species[j]], gamma_t, dt, inv_mt)
                if cf == 0.0:
                    continue
                Fx = -cf * sx
                Fy = -cf * sy
                Fz = -cf * sz
                # n x F; torque on i is -R_i (n x F), on j -R_j (n x F)
                cx = ny * Fz - nz * Fy
                cy = nz * Fx - nx * Fz
                cz = nx * Fy - ny * Fx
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
                else:
                    ghost[b, j, 0] -= Fx
                    ghost[b, j, 1] -= Fy
                    ghost[b, j, 2] -= Fz
                    ghost[b, j, 3] -= rj * cx
                    ghost[b, j, 4] -= rj * cy
                    ghost[b, j, 5] -= rj * cz
                    if j + 1 > ghi:
                        ghi = j + 1
            inv_mt = imi + ri * ri * iii
            for wall in range(2):
                fn = fn_wall[i, wall]
                if fn <= 0.0:
                    continue
                if wall == 0:
                    delta, nx, ny, nz, wvx, wvy = cylinder_contact(xi, yi, ri, drum_radius, omega_drum)
                    mu_w = mu[si, 2]
                else:
                    delta, nz, wvx, wvy = cap_contact(xi, yi, zi, ri, drum_length, omega_drum)
                    nx = 0.0
                    ny = 0.0
                    mu_w = mu[si, 2]
                # grain surface velocity v_i - R_i w_i x n, minus the wall's
                ux = vxi - ri * (oyi * nz - ozi * ny) - wvx
                uy = vyi - ri * (ozi * nx - oxi * nz) - wvy
                uz = vzi - ri * (oxi * ny - oyi * nx)
                un = ux * nx + uy * ny + uz * nz
                sx = ux - un * nx
                sy = uy - un * ny
                sz = uz - un * nz
                cf = friction_scale(sx, sy, sz, fn, mu_w, gamma_t, dt, inv_mt)
                Fx = -cf * sx
                Fy = -cf * sy
                Fz = -cf * sz
                fx += Fx
                fy += Fy
                fz += Fz
                tx -= ri * (ny * Fz - nz * Fy)
                ty -= ri * (nz * Fx - nx * Fz)
                tz -= ri * (nx * Fy - ny * Fx)
            force[i, 0] += fx
            force[i, 1] += fy
            force[i, 2] += fz
            torque[i, 0] += tx
            torque[i, 1] += ty
            torque[i, 2] += tz
        ghost_hi[b] = ghi


@njit(cache=True)
def add_ghosts(force, torque, ghost, ghost_hi, block_start, with_torque):
    """Add each block's contributions to grains beyond it, in block order; zero what was used."""
    nblocks = block_start.size - 1
    for b in range(nblocks):
        for j in range(block_start[b + 1], ghost_hi[b]):
            for c in range(3):
                force[j, c] += ghost[b, j, c]
                ghost[b, j, c] = 0.0
            if with_torque:
                for c in range(3):
                    torque[j, c] += ghost[b, j, 3 + c]
                    ghost[b, j, 3 + c] = 0.0
