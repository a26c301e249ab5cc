"""One time step in two passes over the grains, composed from the contact law, the walls, the
half list and the integrator; and ``advance``, the loop of steps with its list rebuilds and checks.

Pass one (``contacts``): for every grain i in memory order, its pair contacts with the grains
j > i of its row (the reaction on j is added to j's accumulator) and its wall contacts.
Pass two (``kick_all``): gravity and the kick-drift of every grain from its accumulator.
(Doing both in one pass per grain, possible since no later row reads grain i, measured 9 %
slower here: the one large loop body compiles worse than two small ones.)

Parallel work runs on fixed blocks of whole z layers (neighbours.block_count), in two colours:
first the even blocks, then the odd ones. A block's rows reach into its own grains and the head
of the next block only, so two blocks of one colour never touch the same accumulator. The order
of every sum is fixed by the blocks, not by the threads: the same bits for any thread count.

Tables: ``pair_const[t, c]`` with t = 2 s_i + s_j for grain pairs (S = 0, L = 1), 4 + s for the
cylinder, 6 + s for the caps; c: K (N/m), GAMMA (kg/s), MU, INV_RMIN (1/m, over the smaller
radius, to express overlaps as its fraction). ``grain_const[s, c]``: INV_MASS, INV_INERTIA, MASS.
"""

import math

import numpy as np
from numba import njit, prange

from . import neighbours as nb
from .contact import FRICTION_EXPLICIT, JIT, normal_force, tangential_force
from .integrate import AT_BUILD, MOBILITY, SPIN, VEL, VSTAR, WSTAR, inside_drum, kick_drift
from .walls import cap_contact, cylinder_contact, near_walls

K, GAMMA, MU, INV_RMIN = 0, 1, 2, 3
INV_MASS, INV_INERTIA, MASS = 0, 1, 2
CYLINDER_ROW, CAP_ROW = 4, 6

OK = 0
ERR_BUFFERS = 1  # a list buffer is too small: widen and rebuild
ERR_OVERLAP = 2
ERR_NAN = 3
ERR_ESCAPED = 4
ERR_BLOCKS = 5

# per-block reductions (columns of ``block_out``)
WORST_OVERLAP, WORST_GRAIN, BAD_GRAIN, MAX_DISP2 = 0, 1, 2, 3


@njit(inline="always", **JIT)
def _subtract(acc, k, fx, fy, fz, tx, ty, tz):
    """acc[k] gets the reaction of a contact: force -F, torque -T, one more contact."""
    acc[k, 0] -= fx
    acc[k, 1] -= fy
    acc[k, 2] -= fz
    acc[k, 3] -= tx
    acc[k, 4] -= ty
    acc[k, 5] -= tz
    acc[k, 6] += 1.0


@njit(inline="always", **JIT)
def _pairs(i, xr, kin, acc, species, row_start, nbr, ft_pair, pair_const, gamma_t, dt, law, out):
    """Forces of row i's pair contacts (with j > i): the reaction on j goes to acc[j]. Returns
    the force, torque and contact count on i; the worst overlap goes into out."""
    # the explicit law reads the half-step velocities, the implicit solve the predictors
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
    for s in range(row_start[i], row_start[i + 1]):
        j = nbr[s]
        dx = xi - xr[j, 0]
        dy = yi - xr[j, 1]
        dz = zi - xr[j, 2]
        rj = xr[j, 3]
        rsum = ri + rj
        d2 = dx * dx + dy * dy + dz * dz
        if d2 >= rsum * rsum:
            ft_pair[s, 0] = 0.0
            ft_pair[s, 1] = 0.0
            ft_pair[s, 2] = 0.0
            continue
        r = math.sqrt(d2)
        inv_r = 1.0 / r
        nx = dx * inv_r
        ny = dy * inv_r
        nz = dz * inv_r
        delta = rsum - r
        t = 2 * si + species[j]
        sep = (vxi - kin[j, VEL]) * nx + (vyi - kin[j, VEL + 1]) * ny + (vzi - kin[j, VEL + 2]) * nz
        fn = normal_force(delta, sep, pair_const[t, K], pair_const[t, GAMMA])
        ov = delta * pair_const[t, INV_RMIN]
        if ov > worst:
            worst = ov
            out[WORST_GRAIN] = i
        # relative surface velocity v_i - v_j - (R_i w_i + R_j w_j) x n
        wx = wxi + rj * kin[j, wo]
        wy = wyi + rj * kin[j, wo + 1]
        wz = wzi + rj * kin[j, wo + 2]
        ux = pxi - kin[j, vo] - (wy * nz - wz * ny)
        uy = pyi - kin[j, vo + 1] - (wz * nx - wx * nz)
        uz = pzi - kin[j, vo + 2] - (wx * ny - wy * nx)
        Fx, Fy, Fz = tangential_force(nx, ny, nz, ux, uy, uz, ft_pair[s, 0], ft_pair[s, 1],
                                      ft_pair[s, 2], fn, pair_const[t, MU], gamma_t, gamma_t_dt,
                                      di + kin[j, MOBILITY], law)
        ft_pair[s, 0] = Fx
        ft_pair[s, 1] = Fy
        ft_pair[s, 2] = Fz
        nc += 1.0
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
        _subtract(acc, j, Fx, Fy, Fz, rj * cx, rj * cy, rj * cz)
    out[WORST_OVERLAP] = worst
    return fx, fy, fz, tx, ty, tz, nc


@njit(inline="always", **JIT)
def _walls(i, xr, kin, species, ft_wall, pair_const, gamma_t, dt, drum_radius, drum_length,
           omega_drum, omega_cap, law, out):
    """Forces of grain i's contacts with the cylinder and the nearer cap (their friction memory
    in ft_wall[i]). Returns the force, torque and contact count on i; the worst overlap goes
    into out."""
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
        if wall == 0:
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


@njit(inline="always", **JIT)
def _add(acc, i, fx, fy, fz, tx, ty, tz, nc):
    acc[i, 0] += fx
    acc[i, 1] += fy
    acc[i, 2] += fz
    acc[i, 3] += tx
    acc[i, 4] += ty
    acc[i, 5] += tz
    acc[i, 6] += nc


@njit(inline="always", **JIT)
def _kick(i, xr, kin, species, grain_const, dt, drum_radius, drum_length, fx, fy, fz, tx, ty, tz,
          nc, out):
    """Kick-drift grain i, and note its displacement and whether it left the drum."""
    si = species[i]
    d2 = kick_drift(i, xr, kin, fx, fy, fz, tx, ty, tz, nc, grain_const[si, INV_MASS],
                    grain_const[si, INV_INERTIA], dt)
    if not (d2 <= out[MAX_DISP2]):  # NaN counts as a huge displacement
        out[MAX_DISP2] = d2 if d2 == d2 else math.inf
    if out[BAD_GRAIN] < 0 and not inside_drum(xr, i, drum_radius, drum_length):
        out[BAD_GRAIN] = i


@njit(parallel=True, **JIT)
def contacts(xr, kin, acc, species, near_wall, ft_wall, row_start, nbr, ft_pair, block_start,
             pair_const, gamma_t, dt, drum_radius, drum_length, omega_drum, omega_cap, law,
             block_out):
    """Pass one: every pair and wall contact's force, torque and count into acc (zero before).
    block_out[b] gets the block's worst overlap ratio and its grain."""
    nblocks = block_start.size - 1
    for b in range(nblocks):
        block_out[b, WORST_OVERLAP] = 0.0
        block_out[b, WORST_GRAIN] = -1.0
    for colour in range(2):
        for h in prange((nblocks + 1 - colour) // 2):
            b = 2 * h + colour
            out = block_out[b]
            for i in range(block_start[b], block_start[b + 1]):
                fx, fy, fz, tx, ty, tz, nc = _pairs(i, xr, kin, acc, species, row_start, nbr,
                                                    ft_pair, pair_const, gamma_t, dt, law, out)
                _add(acc, i, fx, fy, fz, tx, ty, tz, nc)
                if near_wall[i]:
                    fx, fy, fz, tx, ty, tz, nc = _walls(i, xr, kin, species, ft_wall, pair_const,
                                                        gamma_t, dt, drum_radius, drum_length,
                                                        omega_drum, omega_cap, law, out)
                    _add(acc, i, fx, fy, fz, tx, ty, tz, nc)


@njit(parallel=True, **JIT)
def kick_all(xr, kin, acc, species, block_start, grain_const, dt, gx, gy, gz, drum_radius,
             drum_length, block_out):
    """Pass two: gravity and the kick-drift of every grain, its accumulator cleared after.
    block_out[b] gets the first grain of block b found outside the drum (-1: none) and the
    largest squared displacement since the list build."""
    for b in prange(block_start.size - 1):
        out = block_out[b]
        out[BAD_GRAIN] = -1.0
        out[MAX_DISP2] = 0.0
        for i in range(block_start[b], block_start[b + 1]):
            m = grain_const[species[i], MASS]
            _kick(i, xr, kin, species, grain_const, dt, drum_radius, drum_length,
                  acc[i, 0] + m * gx, acc[i, 1] + m * gy, acc[i, 2] + m * gz, acc[i, 3], acc[i, 4],
                  acc[i, 5], acc[i, 6], out)
            for c in range(7):
                acc[i, c] = 0.0


@njit(**JIT)
def sort_grains(xr, kin, species, grain_id, ft_wall, xr2, kin2, ft_wall2, small_tmp, id_tmp,
                cells, cell_start, cursor, order, lo, cell_size, ncell):
    """Sort the grains by cell: xr, kin and ft_wall are permuted into their *2 buffers (the caller
    swaps them), species, grain_id and cells in place. ``order[i]`` is then the old index of the
    grain now at i, and cell_start the start of each cell."""
    nb.cell_index(xr, lo, cell_size, ncell, cells)
    nb.counting_sort(cells, cell_start, cursor, order)
    nb.gather_rows(xr, order, xr2)
    nb.gather_rows(kin, order, kin2)
    nb.gather_rows(ft_wall, order, ft_wall2)
    nb.gather(species, order, small_tmp)
    species[:] = small_tmp
    nb.gather(cells, order, id_tmp)
    cells[:] = id_tmp
    nb.gather(grain_id, order, id_tmp)
    grain_id[:] = id_tmp


@njit(**JIT)
def build_list(xr, kin, cells, cell_start, order, row_tmp, row_start, nbr, ft_pair,
               old_row_start, old_nbr, old_ft, block_start, near_wall, ncell, skin, drum_radius,
               drum_length, sizes):
    """For freshly sorted grains: build the half list into (row_start, nbr), assign blocks,
    carry the pair friction memory over from (old_row_start, old_nbr, old_ft), flag the grains
    near a wall and note every position. sizes gets (slots, widest row) needed; the status is
    ERR_BUFFERS when one exceeds what is allocated."""
    need = nb.build_half_list(xr, cells, cell_start, ncell, skin, row_tmp, row_start, nbr)
    sizes[0] = abs(need)
    sizes[1] = -need if need < 0 else 0
    if need < 0 or need > nbr.size:
        return ERR_BUFFERS
    nb.assign_blocks(cell_start, ncell, block_start)
    if nb.check_block_reach(block_start, row_start, nbr) != nb.OK:
        return ERR_BLOCKS
    nb.remap_pair_memory(order, row_start, nbr, ft_pair, old_row_start, old_nbr, old_ft)
    _mark_near_walls(xr, kin, near_wall, 0.5 * skin, drum_radius, drum_length)
    return OK


@njit(parallel=True, **JIT)
def _mark_near_walls(xr, kin, near_wall, margin, drum_radius, drum_length):
    """Flag the grains that can touch a wall before the next rebuild (they move < skin/2), and
    note every position at the build."""
    for i in prange(xr.shape[0]):
        near_wall[i] = near_walls(xr[i, 0], xr[i, 1], xr[i, 2], xr[i, 3], drum_radius,
                                  drum_length, margin)
        for c in range(3):
            kin[i, AT_BUILD + c] = xr[i, c]


@njit(**JIT)
def advance(n_steps, xr, kin, acc, species, grain_id, near_wall, ft_wall, xr2, kin2, ft_wall2,
            small_tmp, id_tmp, cells, cell_start, cursor, order, row_tmp, row_start, nbr, ft_pair,
            old_row_start, old_nbr, old_ft, block_start, pair_const, grain_const, lo, cell_size,
            ncell, skin, gamma_t, dt, gx, gy, gz, drum_radius, drum_length, omega_drum,
            omega_cap, law, max_overlap, block_out, need_rebuild, status, sizes):
    """Advance up to n_steps. status (int64[5]) gets (steps done, code, grain index, grain-buffer
    swaps, list swaps), sizes (int64[4]) what build_list needed; the worst overlap ratio is
    returned. A sort swaps
    the pairs (xr, xr2), (kin, kin2), (ft_wall, ft_wall2), a list build the two lists: after an
    odd number of swaps the caller swaps its references. need_rebuild[0] carries the flag
    between calls (a failed list build leaves it set)."""
    half_skin_sq = 0.25 * skin * skin
    worst_overlap = 0.0
    status[3] = 0
    status[4] = 0
    for k in range(n_steps):
        if need_rebuild[0]:
            sort_grains(xr, kin, species, grain_id, ft_wall, xr2, kin2, ft_wall2, small_tmp,
                        id_tmp, cells, cell_start, cursor, order, lo, cell_size, ncell)
            xr, xr2 = xr2, xr
            kin, kin2 = kin2, kin
            ft_wall, ft_wall2 = ft_wall2, ft_wall
            status[3] += 1
            # the new list goes into the spare buffers, from the current one's memory
            code = build_list(xr, kin, cells, cell_start, order, row_tmp, old_row_start, old_nbr,
                              old_ft, row_start, nbr, ft_pair, block_start, near_wall, ncell,
                              skin, drum_radius, drum_length, sizes)
            if code != OK:
                status[0] = k
                status[1] = code
                status[2] = 0
                return worst_overlap
            row_start, old_row_start = old_row_start, row_start
            nbr, old_nbr = old_nbr, nbr
            ft_pair, old_ft = old_ft, ft_pair
            status[4] += 1
            need_rebuild[0] = 0
        contacts(xr, kin, acc, species, near_wall, ft_wall, row_start, nbr, ft_pair, block_start,
                 pair_const, gamma_t, dt, drum_radius, drum_length, omega_drum, omega_cap, law,
                 block_out)
        kick_all(xr, kin, acc, species, block_start, grain_const, dt, gx, gy, gz, drum_radius,
                 drum_length, block_out)
        worst = 0.0
        worst_b = 0
        disp = 0.0
        bad = -1
        for b in range(block_out.shape[0]):
            if block_out[b, WORST_OVERLAP] > worst:
                worst = block_out[b, WORST_OVERLAP]
                worst_b = b
            disp = max(disp, block_out[b, MAX_DISP2])
            if bad < 0 and block_out[b, BAD_GRAIN] >= 0:
                bad = int(block_out[b, BAD_GRAIN])
        worst_overlap = max(worst_overlap, worst)
        if worst > max_overlap:
            status[0] = k + 1
            status[1] = ERR_OVERLAP
            status[2] = int(block_out[worst_b, WORST_GRAIN])
            return worst_overlap
        if bad >= 0:
            status[0] = k + 1
            status[1] = ERR_NAN if not np.isfinite(xr[bad, 0] + xr[bad, 1] + xr[bad, 2]) else ERR_ESCAPED
            status[2] = bad
            return worst_overlap
        if disp > half_skin_sq:
            need_rebuild[0] = 1
    status[0] = n_steps
    status[1] = OK
    status[2] = 0
    return worst_overlap
