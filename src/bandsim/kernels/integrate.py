"""Time integration: velocity Verlet in its leapfrog (kick-drift) form, as LAMMPS's nve/sphere.

State: positions x_n, half-step velocities v_{n-1/2} and spins w_{n-1/2}. A step evaluates the
forces at x_n (velocity-dependent terms with the half-step velocities), then kicks
v_{n+1/2} = v_{n-1/2} + dt F/m, w_{n+1/2} = w_{n-1/2} + dt T/I, and drifts x_{n+1} = x_n + dt v_{n+1/2}.
"""

import math

import numpy as np
from numba import njit, prange

from .forces import FASTMATH, add_ghosts, contact_pass
from .neighbours import build_half_list, cell_index, cell_starts, gather_rows, sort_order

OK = 0
ERR_NEIGHBOUR_CAPACITY = 1
ERR_OVERLAP = 2
ERR_NAN = 3
ERR_ESCAPED = 4


@njit(parallel=True, cache=True, fastmath=FASTMATH)
def kick_drift(pos, vel, omega, vstar, wstar, force, torque, inv_mass, inv_inertia,
               radius, ncont, mobility, dt, pos_at_build, block_start, drum_radius, drum_length,
               block_disp, block_bad):
    """Kick and drift, and the friction predictors v* = v_{n+1/2} + dt F/m, w* = w_{n+1/2} + dt T/I
    for the next step (F and T of this step: where the velocities head if forces persist);
    per block: largest squared displacement since the list was built and the first grain that
    is NaN or has left the drum (-1 if none)."""
    nblocks = block_start.size - 1
    for b in prange(nblocks):
        worst = 0.0
        bad = -1
        for i in range(block_start[b], block_start[b + 1]):
            im = inv_mass[i]
            ii = inv_inertia[i]
            mobility[i] = (ncont[i] + 1.0) * (im + radius[i] * radius[i] * ii)
            d2 = 0.0
            for c in range(3):
                a = dt * force[i, c] * im
                v = vel[i, c] + a
                vel[i, c] = v
                vstar[i, c] = v + a
                alpha = dt * torque[i, c] * ii
                omega[i, c] += alpha
                wstar[i, c] = omega[i, c] + alpha
                pos[i, c] += dt * v
                d = pos[i, c] - pos_at_build[i, c]
                d2 += d * d
            if not (d2 <= worst):
                worst = d2 if d2 == d2 else math.inf
            x, y, z, r = pos[i, 0], pos[i, 1], pos[i, 2], radius[i]
            if bad < 0:
                inside = x * x + y * y <= drum_radius * drum_radius and z >= -r and z <= drum_length + r
                if not inside:  # also true for NaN
                    bad = i
        block_disp[b] = worst
        block_bad[b] = bad


@njit(parallel=True, cache=True)
def remap_friction(order, nbr, n_nbr, ft_pair, old_nbr, old_n_nbr, old_ft):
    """Carry each contact's friction force (the solver's warm start) over to the new list.
    order[i] is the old index of new grain i; a pair sits in the row of its lower index."""
    for i in prange(nbr.shape[0]):
        a = order[i]
        for k in range(n_nbr[i]):
            b = order[nbr[i, k]]
            row, other, sign = (a, b, 1.0) if a < b else (b, a, -1.0)
            ft_pair[i, k, 0] = 0.0
            ft_pair[i, k, 1] = 0.0
            ft_pair[i, k, 2] = 0.0
            for kk in range(old_n_nbr[row]):
                if old_nbr[row, kk] == other:
                    for c in range(3):
                        ft_pair[i, k, c] = sign * old_ft[row, kk, c]
                    break


@njit(cache=True)
def rebuild(pos, vel, vstar, omega, wstar, radius, inv_mass, inv_inertia, species, grain_id,
            mobility, ft_wall, pos_at_build, nbr, n_nbr, ft_pair, new_nbr, new_n_nbr, new_ft,
            lo, cell_size, ncell, skin):
    """Sort the grains by cell, permuting every per-grain array, build the half list into the
    new_* buffers and carry the friction memory over from the current ones. Returns the
    neighbour count needed (> new_nbr.shape[1]: widen and call again)."""
    n_cells = ncell[0] * ncell[1] * ncell[2]
    cells = cell_index(pos, lo, cell_size, ncell)
    order = sort_order(cells, n_cells)
    for a in (pos, vel, vstar, omega, wstar):
        gather_rows(a, order)
    gather_rows(radius, order)
    gather_rows(inv_mass, order)
    gather_rows(inv_inertia, order)
    gather_rows(mobility, order)
    gather_rows(species, order)
    gather_rows(grain_id, order)
    gather_rows(ft_wall, order)
    gather_rows(cells, order)
    start = cell_starts(cells, n_cells)
    need = build_half_list(pos, radius, cells, start, ncell, skin, new_nbr, new_n_nbr)
    if need <= new_nbr.shape[1]:
        remap_friction(order, new_nbr, new_n_nbr, new_ft, nbr, n_nbr, ft_pair)
    pos_at_build[:] = pos
    return need


@njit(cache=True)
def advance(n_steps, pos, vel, vstar, omega, wstar, radius, inv_mass, inv_inertia, species,
            grain_id, mobility, ncont, ft_wall, pos_at_build, nbr, n_nbr, ft_pair, old_nbr,
            old_n_nbr, old_ft, block_start, lo, cell_size, ncell, skin, k0_over_r0,
            gamma0_over_r0sq, gamma_t, mu, dt, drum_radius, drum_length, omega_drum, gx, gy, gz,
            max_overlap, force, torque, ghost, ghost_hi, block_max_overlap,
            block_worst_grain, block_disp, block_bad, need_rebuild, status):
    """Advance up to n_steps. status (int64[4]) gets (steps done, code, grain index or count,
    list swaps);
    the worst overlap ratio is returned. need_rebuild[0] carries the rebuild flag between calls."""
    half_skin_sq = 0.25 * skin * skin
    worst_overlap = 0.0
    status[3] = 0  # number of list buffer swaps (the caller swaps its references to match)
    for step in range(n_steps):
        if need_rebuild[0]:
            need = rebuild(pos, vel, vstar, omega, wstar, radius, inv_mass, inv_inertia, species,
                           grain_id, mobility, ft_wall, pos_at_build, nbr, n_nbr, ft_pair,
                           old_nbr, old_n_nbr, old_ft, lo, cell_size, ncell, skin)
            if need > nbr.shape[1]:
                status[0] = step
                status[1] = ERR_NEIGHBOUR_CAPACITY
                status[2] = need
                return worst_overlap
            # the new list is in the old_* buffers: swap (no copy)
            nbr, old_nbr = old_nbr, nbr
            n_nbr, old_n_nbr = old_n_nbr, n_nbr
            ft_pair, old_ft = old_ft, ft_pair
            status[3] += 1
            need_rebuild[0] = 0
        contact_pass(pos, vel, vstar, wstar, radius, inv_mass, inv_inertia, species, mu, nbr,
                     n_nbr, block_start, k0_over_r0, gamma0_over_r0sq, gamma_t, dt, drum_radius,
                     drum_length, omega_drum, gx, gy, gz, ft_pair, ft_wall, mobility, ncont,
                     force, torque, ghost, ghost_hi, block_max_overlap,
                     block_worst_grain)
        add_ghosts(force, torque, ncont, ghost, ghost_hi, block_start)
        ov = block_max_overlap.max()
        if ov > worst_overlap:
            worst_overlap = ov
        if ov > max_overlap:
            status[0] = step
            status[1] = ERR_OVERLAP
            status[2] = block_worst_grain[np.argmax(block_max_overlap)]
            return worst_overlap
        kick_drift(pos, vel, omega, vstar, wstar, force, torque, inv_mass, inv_inertia,
                   radius, ncont, mobility, dt, pos_at_build, block_start, drum_radius, drum_length, block_disp,
                   block_bad)
        for b in range(block_bad.size):
            g = block_bad[b]
            if g >= 0:
                status[0] = step + 1
                status[1] = ERR_NAN if not np.isfinite(pos[g, 0] + pos[g, 1] + pos[g, 2]) else ERR_ESCAPED
                status[2] = g
                return worst_overlap
        if block_disp.max() > half_skin_sq:
            need_rebuild[0] = 1
    status[0] = n_steps
    status[1] = OK
    status[2] = 0
    return worst_overlap
