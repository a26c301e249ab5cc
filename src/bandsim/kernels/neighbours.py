"""Neighbour list: cell sort plus a half Verlet list with a skin, apart from any force law.

Grains are reordered by cell (z slowest) at every rebuild, so that neighbours sit close in memory
and a contiguous block of indices is a slab of the drum (what the force passes' thread blocks use).
The list holds, for each grain i, the grains j > i closer than R_i + R_j + skin. It stays valid
until some grain has moved more than skin/2 since the build.
"""


import numpy as np
from numba import njit, prange


@njit(parallel=True, cache=True)
def cell_index(pos, lo, cell_size, ncell):
    """Linear cell index per grain, z slowest then y then x (ncell = (nx, ny, nz))."""
    n = pos.shape[0]
    out = np.empty(n, dtype=np.int64)
    nx, ny, nz = ncell[0], ncell[1], ncell[2]
    for i in prange(n):
        ix = min(max(int((pos[i, 0] - lo[0]) / cell_size), 0), nx - 1)
        iy = min(max(int((pos[i, 1] - lo[1]) / cell_size), 0), ny - 1)
        iz = min(max(int((pos[i, 2] - lo[2]) / cell_size), 0), nz - 1)
        out[i] = (iz * ny + iy) * nx + ix
    return out


@njit(cache=True)
def cell_starts(cells, n_cells):
    """start[c] .. start[c+1] are the grains of cell c once sorted (counts need no sorting)."""
    start = np.zeros(n_cells + 1, dtype=np.int64)
    for c in cells:
        start[c + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
    return start


@njit(cache=True)
def sort_order(cells, n_cells):
    """Stable permutation that sorts grains by cell (a counting sort, O(N + cells))."""
    start = cell_starts(cells, n_cells)
    order = np.empty(cells.size, dtype=np.int64)
    for i in range(cells.size):
        c = cells[i]
        order[start[c]] = i
        start[c] += 1
    return order


@njit(parallel=True, cache=True)
def gather_rows(a, order):
    """a[:] = a[order] for a 1-, 2- or 3-D array, in parallel."""
    tmp = a.copy()
    for i in prange(a.shape[0]):
        a[i] = tmp[order[i]]


@njit(parallel=True, cache=True)
def build_half_list(pos, radius, sorted_cells, start, ncell, skin, nbr, n_nbr):
    """Fill nbr[i, :n_nbr[i]] with j > i within R_i + R_j + skin. Returns the largest count
    needed; if it exceeds nbr.shape[1] the list is incomplete and must be rebuilt wider."""
    n = pos.shape[0]
    cap = nbr.shape[1]
    nx, ny, nz = ncell[0], ncell[1], ncell[2]
    need = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        c = sorted_cells[i]
        ix = c % nx
        iy = (c // nx) % ny
        iz = c // (nx * ny)
        cnt = 0
        xi, yi, zi, ri = pos[i, 0], pos[i, 1], pos[i, 2], radius[i]
        for dz in range(-1, 2):
            jz = iz + dz
            if jz < 0 or jz >= nz:
                continue
            for dy in range(-1, 2):
                jy = iy + dy
                if jy < 0 or jy >= ny:
                    continue
                for dx in range(-1, 2):
                    jx = ix + dx
                    if jx < 0 or jx >= nx:
                        continue
                    cc = (jz * ny + jy) * nx + jx
                    if cc < c:
                        continue  # only cells at or after ours: their grains have larger indices
                    j0 = start[cc]
                    if cc == c:
                        j0 = i + 1
                    for j in range(j0, start[cc + 1]):
                        ddx = xi - pos[j, 0]
                        ddy = yi - pos[j, 1]
                        ddz = zi - pos[j, 2]
                        cut = ri + radius[j] + skin
                        if ddx * ddx + ddy * ddy + ddz * ddz < cut * cut:
                            if cnt < cap:
                                nbr[i, cnt] = j
                            cnt += 1
        n_nbr[i] = min(cnt, cap)
        need[i] = cnt
    return need.max() if n > 0 else 0
