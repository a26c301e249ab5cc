"""Neighbour list: cell sort plus a half Verlet list with a skin, apart from any force law.

Grains are reordered by cell (z slowest) at every rebuild, so that neighbours sit close in memory
and a contiguous range of indices is a slab of the drum. The list is compressed (CSR): row i,
``nbr[row_start[i]:row_start[i+1]]``, holds the grains j > i closer than R_i + R_j + skin. Cells
are one cutoff deep in y and z and a quarter of it along x, so the candidates lie within one
cell in y and z and four along x. Cells that follow each other along x are contiguous in memory,
so the search visits five contiguous index ranges (rows of nine cells along x) rather than cells
one by one: the grain's own row from the grain on, and the four rows after it in memory order (a
half stencil), so each pair is met once. Short rows matter: the setup of a range costs as much as
a dozen candidates, and the thin cells cut the candidates by a quarter against cubic ones. The
grid has empty padding cells on every side the stencil reaches, so no range needs a bounds check. The list stays valid until some grain has moved more
than skin/2 since the build. Indices in the list are unsigned 32-bit (no sign handling in the
loops that read them). All buffers are allocated by the caller: a rebuild allocates nothing.

Blocks (the unit of parallel work, see step.py) are runs of whole z layers of cells, balanced by
grain count. Their number depends on the grid only, never on the thread count, so the order of
every floating-point sum, hence every result bit, is the same for any number of threads.
"""

import numpy as np
from numba import njit, prange

from .contact import JIT

# stencil reach in cells along x (cells a quarter cutoff long) and in y and z (one cutoff deep);
# the grid is padded by as many empty cells
REACH_X = 4
REACH = 1
# the rows of cells along x after a cell's own row, in memory order (z slowest, then y): (dy, dz)
HALF_ROWS = np.array([(dy, 0) for dy in range(1, REACH + 1)]
                     + [(dy, dz) for dz in range(1, REACH + 1) for dy in range(-REACH, REACH + 1)],
                     dtype=np.int64)

OK = 0
ERR_CAPACITY = 1  # the list needs more slots than allocated: widen and rebuild
ERR_BLOCKS = 2  # a row refers beyond the next block (cannot happen with whole-layer blocks)


@njit(parallel=True, **JIT)
def cell_index(xr, lo, cell_size, ncell, cells):
    """cells[i] = linear cell of grain i, z slowest then y then x; cell_size = (along x, in y and
    z). Grains outside the grid go to its border cells inside the padding (REACH_X cells on each
    side in x, REACH in y and at the end in z)."""
    nx, ny, nz = ncell[0], ncell[1], ncell[2]
    inv_x = 1.0 / cell_size[0]
    inv = 1.0 / cell_size[1]
    for i in prange(xr.shape[0]):
        ix = min(max(int((xr[i, 0] - lo[0]) * inv_x), REACH_X), nx - 1 - REACH_X)
        iy = min(max(int((xr[i, 1] - lo[1]) * inv), REACH), ny - 1 - REACH)
        iz = min(max(int((xr[i, 2] - lo[2]) * inv), 0), nz - 1 - REACH)
        cells[i] = (iz * ny + iy) * nx + ix


@njit(**JIT)
def counting_sort(cells, cell_start, cursor, order):
    """Stable permutation ``order`` that sorts grains by cell (O(N + cells)); cell_start[c] ..
    cell_start[c+1] are then the grains of cell c."""
    cell_start[:] = 0
    for c in cells:
        cell_start[c + 1] += 1
    for c in range(cell_start.size - 1):
        cell_start[c + 1] += cell_start[c]
    cursor[:] = cell_start
    for i in range(cells.size):
        c = cells[i]
        order[cursor[c]] = i
        cursor[c] += 1


@njit(parallel=True, **JIT)
def gather(src, order, dst):
    """dst[i] = src[order[i]] (1-D arrays)."""
    for i in prange(order.size):
        dst[i] = src[order[i]]


@njit(parallel=True, **JIT)
def gather_rows(src, order, dst):
    """dst[i, :] = src[order[i], :] (2-D arrays)."""
    for i in prange(order.size):
        k = order[i]
        for c in range(src.shape[1]):
            dst[i, c] = src[k, c]


@njit(inline="always", **JIT)
def _scan_range(i, j0, j1, xr, skin, out, cnt):
    xi, yi, zi, ri = xr[i, 0], xr[i, 1], xr[i, 2], xr[i, 3]
    cap = out.size
    for j in range(j0, j1):
        dx = xi - xr[j, 0]
        dy = yi - xr[j, 1]
        dz = zi - xr[j, 2]
        cut = ri + xr[j, 3] + skin
        if dx * dx + dy * dy + dz * dz < cut * cut:
            if cnt < cap:
                out[cnt] = j
            cnt += 1
    return cnt


@njit(inline="always", **JIT)
def _scan_row(i, xr, cells, cell_start, ncell, skin, out):
    """Write the neighbours j > i of grain i into out[:] (as far as it reaches); returns their
    number (which may exceed out.size)."""
    nx, ny = ncell[0], ncell[1]
    c = cells[i]
    # own row: from the grain on to REACH_X cells beyond
    cnt = _scan_range(i, i + 1, cell_start[c + REACH_X + 1], xr, skin, out, 0)
    for q in range(HALF_ROWS.shape[0]):
        cc = c + (HALF_ROWS[q, 1] * ny + HALF_ROWS[q, 0]) * nx
        cnt = _scan_range(i, cell_start[cc - REACH_X], cell_start[cc + REACH_X + 1], xr, skin,
                          out, cnt)
    return cnt


@njit(parallel=True, **JIT)
def build_half_list(xr, cells, cell_start, ncell, skin, row_tmp, row_start, nbr, slot_row):
    """Fill the CSR half list (row_start, nbr), one scan per grain into its row of row_tmp,
    then compacted; slot_row[s] is the grain whose row holds slot s (the pair pass walks the
    slots, not the rows). Returns the number of slots needed, or -(widest row) when a row does
    not fit in row_tmp; nothing usable is written if that, or the slot count, exceeds the
    buffers."""
    n = xr.shape[0]
    for i in prange(n):
        row_start[i + 1] = _scan_row(i, xr, cells, cell_start, ncell, skin, row_tmp[i])
    widest = 0
    row_start[0] = 0
    for i in range(n):
        widest = max(widest, row_start[i + 1])
        row_start[i + 1] += row_start[i]
    if widest > row_tmp.shape[1]:
        return -widest
    need = row_start[n]
    if need > nbr.size:
        return need
    for i in prange(n):
        s0 = row_start[i]
        for k in range(row_start[i + 1] - s0):
            nbr[s0 + k] = row_tmp[i, k]
            slot_row[s0 + k] = i
    return need


@njit(parallel=True, **JIT)
def remap_pair_memory(order, inverse, row_start, nbr, ft, old_row_start, old_nbr, old_ft):
    """Carry each contact's friction force (the solver's warm start) over to the new list.
    order[i] is the old index of new grain i (``inverse`` gets the converse). Only the old slots
    that hold a force are visited (a slot that did not touch holds zero, and about three in four
    do not): each looks for its pair in the new row of the pair's lower new index. The force is
    the force on the row's grain, so it changes sign when the other grain becomes the row."""
    n = order.size
    for i in prange(n):
        inverse[order[i]] = i
    for s in prange(row_start[n]):
        ft[s, 0] = 0.0
        ft[s, 1] = 0.0
        ft[s, 2] = 0.0
    for p in prange(n):
        for q in range(old_row_start[p], old_row_start[p + 1]):
            if old_ft[q, 0] == 0.0 and old_ft[q, 1] == 0.0 and old_ft[q, 2] == 0.0:
                continue
            a = inverse[p]
            b = inverse[old_nbr[q]]
            row, other, sign = (a, b, 1.0) if a < b else (b, a, -1.0)
            for s in range(row_start[row], row_start[row + 1]):
                if nbr[s] == other:
                    ft[s, 0] = sign * old_ft[q, 0]
                    ft[s, 1] = sign * old_ft[q, 1]
                    ft[s, 2] = sign * old_ft[q, 2]
                    break


def block_count(ncell) -> int:
    """Fixed number of parallel blocks for a grid: the largest power of two up to 16 that leaves
    each block two z layers or more (a power of two, so that each colour's blocks, half of them,
    divide evenly among 1, 2, 4 or 8 threads). Depends on the grid alone, never on the thread
    count."""
    layers = int(ncell[2]) - REACH  # the last REACH layers are padding
    nb = 1
    while nb < 16 and 2 * nb * 2 * REACH <= layers:
        nb *= 2
    return nb


@njit(**JIT)
def assign_blocks(cell_start, ncell, block_start):
    """Split the sorted grains into block_start.size - 1 runs of whole z layers, each at least
    REACH layers deep (so that a row reaches into the next block at most), balanced by grain
    count."""
    nb = block_start.size - 1
    layer = ncell[0] * ncell[1]
    nz = ncell[2] - REACH  # the last REACH layers are padding
    n = cell_start[cell_start.size - 1]
    block_start[0] = 0
    lz = 0  # first layer of the current block
    for b in range(1, nb):
        target = (b * n) // nb
        lz = lz + REACH
        while lz < nz - REACH * (nb - b) and cell_start[lz * layer] < target:
            lz += 1
        block_start[b] = cell_start[lz * layer]
    block_start[nb] = n


@njit(**JIT)
def check_block_reach(block_start, row_start, nbr):
    """ERR_BLOCKS if a row refers beyond the next block (whole-layer blocks at least REACH deep
    rule that out), else OK."""
    nb = block_start.size - 1
    for b in range(nb):
        limit = block_start[min(b + 2, nb)]
        for s in range(row_start[block_start[b]], row_start[block_start[b + 1]]):
            if nbr[s] >= limit:
                return ERR_BLOCKS
    return OK
