"""One time step, composed from the pair pass, the walls and the integrator, and ``advance``, the
loop of steps with its list rebuilds and checks.

A step is one parallel pass over fixed blocks of whole z layers (neighbours.block_count), in two
colours: first the even blocks, then the odd ones. A block's task computes its grains' pair
contacts (kernels/pairs.py: with the grains j > i of their rows, the reaction going to j) and wall
contacts into the accumulators. A block's rows reach into its own grains and the head of the next
block only, so two blocks of one colour never touch the same accumulator, and once odd block b is
done, every grain of blocks b and b + 1 (and of block 0) has its final force: that task then
kicks them (kernels/integrate.py). The order of every sum is fixed by the blocks, not by the
threads: the same bits for any thread count.

The arrays travel in named groups (``Rows``, ``Grains``, ``NeighbourList``, ``Grid``, ``Blocks``,
``Drum``) built by bandsim.system; the grain rows and the lists are double-buffered: a cell sort
permutes the rows into the spare ``Rows``, a rebuild fills the spare ``NeighbourList`` from the
current one's friction memory, and the two are swapped.
"""

from collections import namedtuple

import numpy as np
from numba import njit, prange

from . import neighbours as nb
from .contact import JIT
from .integrate import kick_grains
from .layout import (AT_BUILD, BAD_GRAIN, CONTACTS, FORCE, MAX_DISP2, TORQUE, WORST_GRAIN,
                     WORST_OVERLAP)
from .pairs import pair_contacts
from .walls import near_walls, wall_contacts

# per-grain float rows permuted at each cell sort (positions and radii, kinematics, wall friction memory)
Rows = namedtuple("Rows", ("xr", "kin", "ft_wall"))
# per-grain rows permuted in place: species (int8), identity, near-wall flag, cell
Grains = namedtuple("Grains", ("species", "grain_id", "near_wall", "cells"))
# the half list (CSR), the row of each slot, and each slot's friction memory (float32)
NeighbourList = namedtuple("NeighbourList", ("row_start", "nbr", "slot_row", "ft_pair"))
# the cell grid and the work arrays of a rebuild
Grid = namedtuple("Grid", ("lo", "cell_size", "ncell", "skin", "cell_start", "cursor", "order",
                           "small_tmp", "id_tmp", "row_tmp"))
# the blocks, their per-block outputs, the accumulators and the pair pass's buffers (one per task)
Blocks = namedtuple("Blocks", ("block_start", "block_out", "acc", "index", "buf"))
# the drum, the law and the constant tables
Drum = namedtuple("Drum", ("pair_const", "grain_const", "gamma_t", "dt", "gx", "gy", "gz",
                           "drum_radius", "drum_length", "omega_drum", "omega_cap", "law",
                           "max_overlap"))

OK = 0
ERR_BUFFERS = 1  # a list buffer is too small: widen and rebuild
ERR_OVERLAP = 2
ERR_NAN = 3
ERR_ESCAPED = 4
ERR_BLOCKS = 5

# entries of advance's status array
STEPS_DONE, CODE, GRAIN, GRAIN_SWAPS, LIST_SWAPS = 0, 1, 2, 3, 4
STATUS_SIZE = 5
# entries of the sizes array (what a list build needs)
SLOTS_NEEDED, WIDEST_ROW = 0, 1


@njit(**JIT)
def _block_task(b, colour, rows, grains, lst, blocks, drum):
    """The contacts of block b's grains; for an odd block, then the kick of every grain whose
    force is final (blocks b, b + 1, and 0 with block 1). Not inlined: a call from the parallel
    loop compiles better than its body pasted into it."""
    xr, kin, ft_wall = rows.xr, rows.kin, rows.ft_wall
    acc, block_start, block_out = blocks.acc, blocks.block_start, blocks.block_out
    out = block_out[b]
    i0, i1 = block_start[b], block_start[b + 1]
    pair_contacts(lst.row_start[i0], lst.row_start[i1], xr, kin, acc, grains.species,
                  lst.slot_row, lst.nbr, lst.ft_pair, drum.pair_const, drum.gamma_t, drum.dt,
                  drum.law, blocks.index[b // 2], blocks.buf[b // 2], out)
    for i in range(i0, i1):
        if grains.near_wall[i]:
            fx, fy, fz, tx, ty, tz, nc = wall_contacts(
                i, xr, kin, grains.species, ft_wall, drum.pair_const, drum.gamma_t, drum.dt,
                drum.drum_radius, drum.drum_length, drum.omega_drum, drum.omega_cap, drum.law, out)
            acc[i, FORCE] += fx
            acc[i, FORCE + 1] += fy
            acc[i, FORCE + 2] += fz
            acc[i, TORQUE] += tx
            acc[i, TORQUE + 1] += ty
            acc[i, TORQUE + 2] += tz
            acc[i, CONTACTS] += nc
    if colour == 1:
        nblocks = block_start.size - 1
        for k in (b, b + 1, 0):
            if k < nblocks and (k != 0 or b == 1):
                _kick_block(k, rows, grains, blocks, drum)


@njit(inline="always", **JIT)
def _kick_block(k, rows, grains, blocks, drum):
    kick_grains(blocks.block_start[k], blocks.block_start[k + 1], rows.xr, rows.kin, blocks.acc,
                grains.species, drum.grain_const, drum.dt, drum.gx, drum.gy, drum.gz,
                drum.drum_radius, drum.drum_length, blocks.block_out[k])


@njit(parallel=True, **JIT)
def step(rows, grains, lst, blocks, drum):
    """One time step of every grain: contacts, then kick-drift. Each block's row of block_out
    gets its worst overlap ratio and grain, its first grain outside the drum and its largest
    squared displacement since the list build."""
    block_out = blocks.block_out
    nblocks = block_out.shape[0]
    for b in range(nblocks):
        block_out[b, WORST_OVERLAP] = 0.0
        block_out[b, WORST_GRAIN] = -1.0
    for colour in range(2):
        for h in prange((nblocks + 1 - colour) // 2):
            _block_task(2 * h + colour, colour, rows, grains, lst, blocks, drum)
    if nblocks == 1:  # no odd block to kick block 0
        _kick_block(0, rows, grains, blocks, drum)


@njit(**JIT)
def sort_grains(rows, spare, grains, grid):
    """Sort the grains by cell: the rows are permuted into ``spare`` (the caller swaps the two),
    species, grain_id and cells in place. ``grid.order[i]`` is then the old index of the grain now
    at i, and grid.cell_start the start of each cell."""
    cells, order = grains.cells, grid.order
    nb.cell_index(rows.xr, grid.lo, grid.cell_size, grid.ncell, cells)
    nb.counting_sort(cells, grid.cell_start, grid.cursor, order)
    nb.gather_rows(rows.xr, order, spare.xr)
    nb.gather_rows(rows.kin, order, spare.kin)
    nb.gather_rows(rows.ft_wall, order, spare.ft_wall)
    nb.gather(grains.species, order, grid.small_tmp)
    grains.species[:] = grid.small_tmp
    nb.gather(cells, order, grid.id_tmp)
    cells[:] = grid.id_tmp
    nb.gather(grains.grain_id, order, grid.id_tmp)
    grains.grain_id[:] = grid.id_tmp


@njit(**JIT)
def build_list(rows, grains, grid, old, new, block_start, drum, sizes):
    """For freshly sorted grains: build the half list into ``new``, assign blocks, carry the pair
    friction memory over from ``old``, flag the grains near a wall and note every position. sizes
    gets (slots, widest row) needed; the status is ERR_BUFFERS when one exceeds what is
    allocated."""
    need = nb.build_half_list(rows.xr, grains.cells, grid.cell_start, grid.ncell, grid.skin,
                              grid.row_tmp, new.row_start, new.nbr, new.slot_row)
    sizes[SLOTS_NEEDED] = abs(need)
    sizes[WIDEST_ROW] = -need if need < 0 else 0
    if need < 0 or need > new.nbr.size:
        return ERR_BUFFERS
    nb.assign_blocks(grid.cell_start, grid.ncell, block_start)
    if nb.check_block_reach(block_start, new.row_start, new.nbr) != nb.OK:
        return ERR_BLOCKS
    nb.remap_pair_memory(grid.order, grid.id_tmp, new.row_start, new.nbr, new.ft_pair, old.row_start, old.nbr,
                         old.ft_pair)
    _mark_near_walls(rows.xr, rows.kin, grains.near_wall, 0.5 * grid.skin, drum.drum_radius,
                     drum.drum_length)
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
def advance(n_steps, rows, spare_rows, grains, lst, spare_list, grid, blocks, drum, need_rebuild,
            status, sizes):
    """Advance up to n_steps; returns the worst overlap ratio met. status (STATUS_SIZE entries)
    gets the steps done, the code (OK or ERR_*), the grain concerned, and how many times the
    rows and the lists were swapped with their spares: after an odd number of swaps the caller
    swaps its references. sizes gets what a list build needed. need_rebuild[0] carries the flag
    between calls (a failed list build leaves it set)."""
    half_skin_sq = 0.25 * grid.skin * grid.skin
    block_out = blocks.block_out
    worst_overlap = 0.0
    status[GRAIN_SWAPS] = 0
    status[LIST_SWAPS] = 0
    for k in range(n_steps):
        if need_rebuild[0]:
            sort_grains(rows, spare_rows, grains, grid)
            rows, spare_rows = spare_rows, rows
            status[GRAIN_SWAPS] += 1
            code = build_list(rows, grains, grid, lst, spare_list, blocks.block_start, drum, sizes)
            if code != OK:
                status[STEPS_DONE] = k
                status[CODE] = code
                status[GRAIN] = 0
                return worst_overlap
            lst, spare_list = spare_list, lst
            status[LIST_SWAPS] += 1
            need_rebuild[0] = 0
        step(rows, grains, lst, blocks, drum)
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
        if worst > drum.max_overlap:
            status[STEPS_DONE] = k + 1
            status[CODE] = ERR_OVERLAP
            status[GRAIN] = int(block_out[worst_b, WORST_GRAIN])
            return worst_overlap
        if bad >= 0:
            xr = rows.xr
            status[STEPS_DONE] = k + 1
            status[CODE] = ERR_NAN if not np.isfinite(xr[bad, 0] + xr[bad, 1] + xr[bad, 2]) else ERR_ESCAPED
            status[GRAIN] = bad
            return worst_overlap
        if disp > half_skin_sq:
            need_rebuild[0] = 1
    status[STEPS_DONE] = n_steps
    status[CODE] = OK
    status[GRAIN] = 0
    return worst_overlap
