"""The pair contacts of one block of grains, in four stages: filter, gather, law, scatter.

Only ~40 % of the half list's slots touch, and whether one does changes from one slot to the
next about half the time, so a loop that branches on it mispredicts at every other slot, and a
loop that computes the contact law inline cannot be vectorised. So the pass is split:

1. ``filter_touching``: for a range of list slots, a branch-free distance test that compacts the
   touching slots (slot, row grain i, neighbour j, their separation and radii) into the front of
   small buffers. Each slot is written unconditionally at the front and the count advanced by the
   test's 0 or 1 as an integer (written as a select, LLVM turns it back into a branch).
2. ``gather_contacts``: what the law needs of each touching pair (separation, relative velocities,
   mobility, the pair type's constants, the friction memory) copied into a buffer of columns
   (``COLUMNS`` rows of ``CHUNK`` contacts: one array with a stride known at compile time, so
   that LLVM vectorises the next loop; separate 2-D arrays stay scalar).
3. ``contact_law``: one straight-line loop over the buffer, the law of kernels/contact.py for
   every contact, without a branch: LLVM emits it 4-wide (sqrt, divide and all).
4. ``scatter_contacts``: forces and torques added to both grains' accumulators in slot order, the
   new friction memory stored (the non-touching slots' memory zeroed first, over the whole
   range), the worst overlap noted. The order of every sum is fixed by the list, never by the
   threads.

A block is processed in chunks of at most CHUNK slots, so the buffers stay in the L1 cache.
Tables and columns: kernels/layout.py.
"""

import math

import numpy as np
from numba import njit

from .contact import FRICTION_EXPLICIT, FRICTION_IMPLICIT, JIT, normal_force, tangential_force
from .layout import GAMMA, INV_RMIN, K, MOBILITY, MU, SPIN, VEL, VSTAR, WORST_GRAIN, WORST_OVERLAP, WSTAR

CHUNK = 128  # list slots per chunk: the most contacts the buffers hold at once

# index buffer (uint32): three sections of CHUNK entries
SLOT, ROW, NEIGHBOUR = 0, 1, 2
INDEX_SECTIONS = 3

# contact buffer (float64): columns of CHUNK entries. Inputs (gather) ...
(DX, DY, DZ, RSUM, RI, RJ, DVX, DVY, DVZ, UX, UY, UZ, WX, WY, WZ, MOB, KN, GN, MUC, IRM,
 OLDX, OLDY, OLDZ,
 # ... and outputs (law): force on i, torques on i and on j, new friction memory, overlap ratio
 FX, FY, FZ, TIX, TIY, TIZ, TJX, TJY, TJZ, FTX, FTY, FTZ, OVERLAP) = range(36)
COLUMNS = 36


@njit(inline="always", **JIT)
def filter_touching(s0, s1, slot_row, nbr, xr, index, buf):
    """Compact the touching slots of s0..s1 (at most CHUNK) into ``index``, with their separation
    and radii into buf (computed here anyway); returns their number."""
    m = 0
    for s in range(s0, s1):
        i = np.uint64(slot_row[s])
        j = np.uint64(nbr[s])
        ri = xr[i, 3]
        rj = xr[j, 3]
        dx = xr[i, 0] - xr[j, 0]
        dy = xr[i, 1] - xr[j, 1]
        dz = xr[i, 2] - xr[j, 2]
        rsum = ri + rj
        index[SLOT * CHUNK + m] = np.uint32(s)
        index[ROW * CHUNK + m] = np.uint32(i)
        index[NEIGHBOUR * CHUNK + m] = np.uint32(j)
        buf[DX * CHUNK + m] = dx
        buf[DY * CHUNK + m] = dy
        buf[DZ * CHUNK + m] = dz
        buf[RSUM * CHUNK + m] = rsum
        buf[RI * CHUNK + m] = ri
        buf[RJ * CHUNK + m] = rj
        m += np.int64(dx * dx + dy * dy + dz * dz < rsum * rsum)
    return m


@njit(inline="always", **JIT)
def gather_contacts(m, index, kin, species, ft_pair, pair_const, vo, wo, buf):
    """Copy the rest of what the law needs of the m touching pairs into buf (the filter wrote the
    separation and radii). vo, wo: the kin columns of the velocities and spins the friction law
    reads (predictors for the implicit solve, half-step values for the explicit law)."""
    for k in range(m):
        s = np.uint64(index[SLOT * CHUNK + k])
        i = np.uint64(index[ROW * CHUNK + k])
        j = np.uint64(index[NEIGHBOUR * CHUNK + k])
        ri = buf[RI * CHUNK + k]
        rj = buf[RJ * CHUNK + k]
        buf[DVX * CHUNK + k] = kin[i, VEL] - kin[j, VEL]
        buf[DVY * CHUNK + k] = kin[i, VEL + 1] - kin[j, VEL + 1]
        buf[DVZ * CHUNK + k] = kin[i, VEL + 2] - kin[j, VEL + 2]
        buf[UX * CHUNK + k] = kin[i, vo] - kin[j, vo]
        buf[UY * CHUNK + k] = kin[i, vo + 1] - kin[j, vo + 1]
        buf[UZ * CHUNK + k] = kin[i, vo + 2] - kin[j, vo + 2]
        buf[WX * CHUNK + k] = ri * kin[i, wo] + rj * kin[j, wo]
        buf[WY * CHUNK + k] = ri * kin[i, wo + 1] + rj * kin[j, wo + 1]
        buf[WZ * CHUNK + k] = ri * kin[i, wo + 2] + rj * kin[j, wo + 2]
        buf[MOB * CHUNK + k] = kin[i, MOBILITY] + kin[j, MOBILITY]
        t = 2 * species[i] + species[j]
        buf[KN * CHUNK + k] = pair_const[t, K]
        buf[GN * CHUNK + k] = pair_const[t, GAMMA]
        buf[MUC * CHUNK + k] = pair_const[t, MU]
        buf[IRM * CHUNK + k] = pair_const[t, INV_RMIN]
        buf[OLDX * CHUNK + k] = ft_pair[s, 0]
        buf[OLDY * CHUNK + k] = ft_pair[s, 1]
        buf[OLDZ * CHUNK + k] = ft_pair[s, 2]


@njit(inline="always", **JIT)
def contact_law(m, buf, gamma_t, gamma_t_dt, law):
    """The contact law of every gathered pair, without a branch (``law`` is a constant here)."""
    for k in range(m):
        dx = buf[DX * CHUNK + k]
        dy = buf[DY * CHUNK + k]
        dz = buf[DZ * CHUNK + k]
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        inv_r = 1.0 / r
        nx = dx * inv_r
        ny = dy * inv_r
        nz = dz * inv_r
        delta = buf[RSUM * CHUNK + k] - r
        sep = buf[DVX * CHUNK + k] * nx + buf[DVY * CHUNK + k] * ny + buf[DVZ * CHUNK + k] * nz
        fn = normal_force(delta, sep, buf[KN * CHUNK + k], buf[GN * CHUNK + k])
        # relative surface velocity v_i - v_j - (R_i w_i + R_j w_j) x n
        wx = buf[WX * CHUNK + k]
        wy = buf[WY * CHUNK + k]
        wz = buf[WZ * CHUNK + k]
        ux = buf[UX * CHUNK + k] - (wy * nz - wz * ny)
        uy = buf[UY * CHUNK + k] - (wz * nx - wx * nz)
        uz = buf[UZ * CHUNK + k] - (wx * ny - wy * nx)
        fx, fy, fz = tangential_force(nx, ny, nz, ux, uy, uz, buf[OLDX * CHUNK + k],
                                      buf[OLDY * CHUNK + k], buf[OLDZ * CHUNK + k], fn,
                                      buf[MUC * CHUNK + k], gamma_t, gamma_t_dt,
                                      buf[MOB * CHUNK + k], law)
        buf[FTX * CHUNK + k] = fx
        buf[FTY * CHUNK + k] = fy
        buf[FTZ * CHUNK + k] = fz
        # n x F; the torque on i is -R_i (n x F), on j -R_j (n x F)
        cx = ny * fz - nz * fy
        cy = nz * fx - nx * fz
        cz = nx * fy - ny * fx
        ri = buf[RI * CHUNK + k]
        rj = buf[RJ * CHUNK + k]
        buf[TIX * CHUNK + k] = -ri * cx
        buf[TIY * CHUNK + k] = -ri * cy
        buf[TIZ * CHUNK + k] = -ri * cz
        buf[TJX * CHUNK + k] = -rj * cx
        buf[TJY * CHUNK + k] = -rj * cy
        buf[TJZ * CHUNK + k] = -rj * cz
        buf[FX * CHUNK + k] = fx + fn * nx
        buf[FY * CHUNK + k] = fy + fn * ny
        buf[FZ * CHUNK + k] = fz + fn * nz
        buf[OVERLAP * CHUNK + k] = delta * buf[IRM * CHUNK + k]


@njit(inline="always", **JIT)
def scatter_contacts(m, index, acc, ft_pair, buf, out):
    """Add the m contacts' forces, torques and counts to acc (reaction on j), store their friction
    memory, and note the block's worst overlap ratio and its grain in out."""
    worst = out[WORST_OVERLAP]
    for k in range(m):
        s = np.uint64(index[SLOT * CHUNK + k])
        i = np.uint64(index[ROW * CHUNK + k])
        j = np.uint64(index[NEIGHBOUR * CHUNK + k])
        fx = buf[FX * CHUNK + k]
        fy = buf[FY * CHUNK + k]
        fz = buf[FZ * CHUNK + k]
        acc[i, 0] += fx
        acc[i, 1] += fy
        acc[i, 2] += fz
        acc[i, 3] += buf[TIX * CHUNK + k]
        acc[i, 4] += buf[TIY * CHUNK + k]
        acc[i, 5] += buf[TIZ * CHUNK + k]
        acc[i, 6] += 1.0
        acc[j, 0] -= fx
        acc[j, 1] -= fy
        acc[j, 2] -= fz
        acc[j, 3] += buf[TJX * CHUNK + k]
        acc[j, 4] += buf[TJY * CHUNK + k]
        acc[j, 5] += buf[TJZ * CHUNK + k]
        acc[j, 6] += 1.0
        ft_pair[s, 0] = buf[FTX * CHUNK + k]
        ft_pair[s, 1] = buf[FTY * CHUNK + k]
        ft_pair[s, 2] = buf[FTZ * CHUNK + k]
        ov = buf[OVERLAP * CHUNK + k]
        if ov > worst:  # rare: predicted
            worst = ov
            out[WORST_GRAIN] = i
    out[WORST_OVERLAP] = worst


@njit(inline="always", **JIT)
def _slots(s0, s1, xr, kin, acc, species, slot_row, nbr, ft_pair, pair_const, gamma_t, gamma_t_dt,
           vo, wo, law, index, buf, out):
    """The four stages over the list slots s0..s1, chunk by chunk."""
    while s0 < s1:
        s_end = min(s0 + CHUNK, s1)
        m = filter_touching(s0, s_end, slot_row, nbr, xr, index, buf)
        gather_contacts(m, index, kin, species, ft_pair, pair_const, vo, wo, buf)
        contact_law(m, buf, gamma_t, gamma_t_dt, law)
        for s in range(s0, s_end):  # the memory of slots that no longer touch is zero
            ft_pair[s, 0] = 0.0
            ft_pair[s, 1] = 0.0
            ft_pair[s, 2] = 0.0
        scatter_contacts(m, index, acc, ft_pair, buf, out)
        s0 = s_end


@njit(**JIT)
def pair_contacts(s0, s1, xr, kin, acc, species, slot_row, nbr, ft_pair, pair_const, gamma_t, dt,
                  law, index, buf, out):
    """Every pair contact of list slots s0..s1 into acc (both grains), ft_pair and out. ``law``
    picks the friction law (kernels/contact.py); each gets its own compiled copy of the stages,
    with its velocity columns and its law fixed. Not inlined into the step: compiled alone, its
    loops keep their registers."""
    gamma_t_dt = gamma_t * dt
    if law == FRICTION_EXPLICIT:  # the law reads the half-step velocities
        _slots(s0, s1, xr, kin, acc, species, slot_row, nbr, ft_pair, pair_const, gamma_t,
               gamma_t_dt, VEL, SPIN, FRICTION_EXPLICIT, index, buf, out)
    else:  # the implicit solve reads the predictors
        _slots(s0, s1, xr, kin, acc, species, slot_row, nbr, ft_pair, pair_const, gamma_t,
               gamma_t_dt, VSTAR, WSTAR, FRICTION_IMPLICIT, index, buf, out)
