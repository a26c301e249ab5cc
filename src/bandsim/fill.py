"""Filling as in the paper: grains rained in at random along the whole axis, then settled.

Grains are placed at random, without overlap (random sequential addition, large grains first),
in the lower part of the drum as a loose gas of solid fraction ``RAIN_SOLID_FRACTION``, at rest;
gravity brings them down onto the wall and each other. The short fall keeps impacts gentle
(the soft springs of the paper's model would overlap by > 10 % for falls of more than ~2 cm).
Settling ends when the total kinetic energy falls below (1/2) M settle_speed^2.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.optimize import brentq

from .params import SPECIES_LARGE, SPECIES_SMALL, RunConfig

RAIN_SOLID_FRACTION = 0.33


class FillError(RuntimeError):
    pass


def segment_height(radius: float, area: float) -> float:
    """y of a horizontal chord such that the circle's part below it has the given area."""
    total = math.pi * radius**2
    if area >= total:
        return radius

    def below(y):
        return radius**2 * math.acos(-y / radius) + y * math.sqrt(radius**2 - y * y) - area

    return brentq(below, -radius, radius)


@njit(cache=True)
def _place(cands, r_new, pos, rad, n_placed, n_target, head, nxt, lo, h, ncell, rmax_region, y_top):
    """Accept candidates that fit (inside the region, no overlap); returns the new count."""
    nx, ny, nz = ncell[0], ncell[1], ncell[2]
    for c in range(cands.shape[0]):
        if n_placed >= n_target:
            break
        x, y, z = cands[c, 0], cands[c, 1], cands[c, 2]
        if x * x + y * y > (rmax_region - r_new) ** 2 or y > y_top - r_new:
            continue
        ix = int((x - lo[0]) / h)
        iy = int((y - lo[1]) / h)
        iz = int((z - lo[2]) / h)
        ok = True
        for dz in range(-1, 2):
            for dy in range(-1, 2):
                for dx in range(-1, 2):
                    jx, jy, jz = ix + dx, iy + dy, iz + dz
                    if jx < 0 or jy < 0 or jz < 0 or jx >= nx or jy >= ny or jz >= nz:
                        continue
                    j = head[(jz * ny + jy) * nx + jx]
                    while j >= 0 and ok:
                        ddx = x - pos[j, 0]
                        ddy = y - pos[j, 1]
                        ddz = z - pos[j, 2]
                        if ddx * ddx + ddy * ddy + ddz * ddz < (r_new + rad[j]) ** 2:
                            ok = False
                        j = nxt[j]
        if not ok:
            continue
        pos[n_placed, 0] = x
        pos[n_placed, 1] = y
        pos[n_placed, 2] = z
        rad[n_placed] = r_new
        cell = (iz * ny + iy) * nx + ix
        nxt[n_placed] = head[cell]
        head[cell] = n_placed
        n_placed += 1
    return n_placed


def rain(cfg: RunConfig, rng: np.random.Generator):
    """Random non-overlapping positions (m), radii (m) and species for the config's grains."""
    n_s, n_l = cfg.n_small, cfg.n_large
    n = n_s + n_l
    solid = n_s * cfg.grain_volume_small + n_l * cfg.grain_volume_large
    r_region = cfg.R_d - 1e-9
    area = solid / (RAIN_SOLID_FRACTION * (cfg.drum_length - 2 * cfg.R_L))
    y_top = segment_height(r_region, area)
    h = 2.0 * cfg.R_L
    lo = np.array([-r_region, -r_region, 0.0])
    ncell = np.maximum(1, np.ceil(np.array([2 * r_region, 2 * r_region, cfg.drum_length]) / h)).astype(np.int64)
    head = np.full(int(ncell.prod()), -1, dtype=np.int64)
    nxt = np.full(n, -1, dtype=np.int64)
    pos = np.zeros((n, 3))
    rad = np.zeros(n)
    placed = 0
    for r_new, target in ((cfg.R_L, n_l), (cfg.r_small, n)):
        tries = 0
        while placed < target:
            tries += 1
            if tries % 50 == 0:  # near saturation: let the gas extend a little higher
                if y_top >= r_region:
                    raise FillError(
                        f"could not place {n} grains at random in the drum (placed {placed}); "
                        "lower n_grains or fill_fraction"
                    )
                y_top = min(r_region, y_top + cfg.R_L)
            m = 2 * (target - placed) + 64
            cands = np.column_stack([
                rng.uniform(-r_region, r_region, m),
                rng.uniform(-r_region, min(y_top, r_region), m),
                rng.uniform(r_new, cfg.drum_length - r_new, m),
            ])
            placed = _place(cands, r_new, pos, rad, placed, target, head, nxt, lo, h, ncell,
                            r_region, y_top)
    species = np.where(np.arange(n) < n_l, SPECIES_LARGE, SPECIES_SMALL).astype(np.int64)
    return pos, rad, species


def settle(system, cfg: RunConfig, chunk: int = 250, progress=None) -> float:
    """Run the resting drum until KE < (1/2) M settle_speed^2; returns the settling time (s)."""
    threshold = 0.5 * float(system.mass.sum()) * cfg.settle_speed**2
    t0 = system.time
    min_time = 0.05  # s: the gas must have started to fall before KE can be judged
    while True:
        system.run(chunk)
        if progress is not None:
            progress(system.time - t0)
        if system.time - t0 > min_time and system.kinetic_energy() < threshold:
            return system.time - t0
        if system.time - t0 > cfg.settle_max_time:
            raise FillError(
                f"the bed did not settle within settle_max_time = {cfg.settle_max_time} s "
                f"(kinetic energy {system.kinetic_energy():.3g} J, threshold {threshold:.3g} J); "
                "raise settle_max_time or settle_speed"
            )
