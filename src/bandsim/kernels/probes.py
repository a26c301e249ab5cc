"""Probes of the step for the profile (bandsim.bench.profile): each part of a step alone, over the
same blocks and colours as kernels/step.py, and two probes that say what bounds the pair pass.

``pair_stages(stage, ...)`` runs the pair pass up to a stage (FILTER, GATHER, LAW, SCATTER), so
that the differences between stages are each stage's cost. ``LOADS`` reads both grains' rows of
every list slot and nothing else (the memory traffic of the distance test, no arithmetic, no
branch); ``BRANCHY`` is the distance test written with a branch on whether the slot touches (the
shape of the pair loop before the pass was split). The probes write only work arrays and the
friction memory of touching slots (as the pass itself does).
"""

import numpy as np
from numba import njit, prange

from .contact import FRICTION_EXPLICIT, FRICTION_IMPLICIT, JIT
from .integrate import kick_grains
from .layout import CONTACTS, FORCE, SPIN, TORQUE, VEL, VSTAR, WSTAR
from .pairs import (CHUNK, NEIGHBOUR, ROW, SLOT, contact_law, filter_touching, gather_contacts,
                    scatter_contacts)
from .walls import wall_contacts

LOADS, BRANCHY, FILTER, GATHER, LAW, SCATTER = 0, 1, 2, 3, 4, 5


@njit(inline="always", **JIT)
def _loads(s0, s1, slot_row, nbr, xr):
    total = 0.0
    for s in range(s0, s1):
        i = np.uint64(slot_row[s])
        j = np.uint64(nbr[s])
        total += xr[i, 0] + xr[i, 1] + xr[i, 2] + xr[i, 3] + xr[j, 0] + xr[j, 1] + xr[j, 2] + xr[j, 3]
    return total


@njit(inline="always", **JIT)
def _branchy(s0, s1, slot_row, nbr, xr, index):
    m = 0
    for s in range(s0, s1):
        i = np.uint64(slot_row[s])
        j = np.uint64(nbr[s])
        dx = xr[i, 0] - xr[j, 0]
        dy = xr[i, 1] - xr[j, 1]
        dz = xr[i, 2] - xr[j, 2]
        rsum = xr[i, 3] + xr[j, 3]
        if dx * dx + dy * dy + dz * dz < rsum * rsum:
            index[SLOT * CHUNK + (m % CHUNK)] = np.uint32(s)
            m += 1
    return m


@njit(**JIT)
def _stage_block(b, stage, rows, grains, lst, blocks, drum):
    xr, kin = rows.xr, rows.kin
    bs = blocks.block_start
    s0, s1 = lst.row_start[bs[b]], lst.row_start[bs[b + 1]]
    index, buf, out = blocks.index[b // 2], blocks.buf[b // 2], blocks.block_out[b]
    explicit = drum.law == FRICTION_EXPLICIT
    vo = VEL if explicit else VSTAR
    wo = SPIN if explicit else WSTAR
    if stage == LOADS:
        out[0] = _loads(s0, s1, lst.slot_row, lst.nbr, xr)
        return
    if stage == BRANCHY:
        out[0] = _branchy(s0, s1, lst.slot_row, lst.nbr, xr, index)
        return
    gamma_t_dt = drum.gamma_t * drum.dt
    while s0 < s1:
        s_end = min(s0 + CHUNK, s1)
        m = filter_touching(s0, s_end, lst.slot_row, lst.nbr, xr, index, buf)
        if stage >= GATHER:
            gather_contacts(m, index, kin, grains.species, lst.ft_pair, drum.pair_const, vo, wo,
                            buf)
        if stage >= LAW:
            if explicit:
                contact_law(m, buf, drum.gamma_t, gamma_t_dt, FRICTION_EXPLICIT)
            else:
                contact_law(m, buf, drum.gamma_t, gamma_t_dt, FRICTION_IMPLICIT)
        if stage >= SCATTER:
            for s in range(s0, s_end):
                lst.ft_pair[s, 0] = 0.0
                lst.ft_pair[s, 1] = 0.0
                lst.ft_pair[s, 2] = 0.0
            scatter_contacts(m, index, blocks.acc, lst.ft_pair, buf, out)
        s0 = s_end


@njit(parallel=True, **JIT)
def pair_stages(stage, rows, grains, lst, blocks, drum):
    """The pair pass of every block up to ``stage`` (or a probe), in the step's two colours."""
    nblocks = blocks.block_out.shape[0]
    for colour in range(2):
        for h in prange((nblocks + 1 - colour) // 2):
            _stage_block(2 * h + colour, stage, rows, grains, lst, blocks, drum)


@njit(**JIT)
def _walls_block(b, rows, grains, blocks, drum):
    acc = blocks.acc
    for i in range(blocks.block_start[b], blocks.block_start[b + 1]):
        if grains.near_wall[i]:
            fx, fy, fz, tx, ty, tz, nc = wall_contacts(
                i, rows.xr, rows.kin, grains.species, rows.ft_wall, drum.pair_const, drum.gamma_t,
                drum.dt, drum.drum_radius, drum.drum_length, drum.omega_drum, drum.omega_cap,
                drum.law, blocks.block_out[b])
            acc[i, FORCE] += fx
            acc[i, FORCE + 1] += fy
            acc[i, FORCE + 2] += fz
            acc[i, TORQUE] += tx
            acc[i, TORQUE + 1] += ty
            acc[i, TORQUE + 2] += tz
            acc[i, CONTACTS] += nc


@njit(parallel=True, **JIT)
def walls_only(rows, grains, blocks, drum):
    """The wall contacts of every grain flagged near a wall."""
    for h in prange(blocks.block_out.shape[0]):
        _walls_block(h, rows, grains, blocks, drum)


@njit(parallel=True, **JIT)
def kick_only(rows, grains, blocks, drum):
    """The kick-drift of every grain (with drum.dt = 0 nothing moves)."""
    for b in prange(blocks.block_out.shape[0]):
        kick_grains(blocks.block_start[b], blocks.block_start[b + 1], rows.xr, rows.kin,
                    blocks.acc, grains.species, drum.grain_const, drum.dt, drum.gx, drum.gy,
                    drum.gz, drum.drum_radius, drum.drum_length, blocks.block_out[b])
