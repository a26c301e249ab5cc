"""Filling as in the paper: grains rained in at random along the whole axis, then settled.

Grains are placed at random, without overlap (random sequential addition, large grains first),
in the lower part of the drum as a loose gas of solid fraction ``RAIN_SOLID_FRACTION``, at rest;
gravity brings them down onto the wall and each other. The short fall keeps impacts gentle
(the soft springs of the paper's model would overlap by > 10 % for falls of more than ~2 cm).
Settling ends when the total kinetic energy falls below (1/2) M settle_speed^2.

When the gas would not fit in the drum (a short drum, where the caps leave large grains little
room, or a full one), ``pour`` rains in stages: each stage a share of both species that fits in
the room above the bed settled so far, as a gas on top of it, then settles; the next stage is
placed around the grains already there.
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
def _place(cands, r_new, pos, rad, n_placed, n_target, head, nxt, lo, h, ncell, rmax_region, y_top,
           as_is):
    """Accept candidates that fit (inside the region, no overlap); returns the new count. With
    ``as_is`` the candidates are grains already placed (pos, rad filled): only enter them in the
    cell lists."""
    nx, ny, nz = ncell[0], ncell[1], ncell[2]
    for c in range(cands.shape[0]):
        if n_placed >= n_target:
            break
        x, y, z = cands[c, 0], cands[c, 1], cands[c, 2]
        ix = min(max(int((x - lo[0]) / h), 0), nx - 1)
        iy = min(max(int((y - lo[1]) / h), 0), ny - 1)
        iz = min(max(int((z - lo[2]) / h), 0), nz - 1)
        if as_is:
            cell = (iz * ny + iy) * nx + ix
            nxt[n_placed] = head[cell]
            head[cell] = n_placed
            n_placed += 1
            continue
        if x * x + y * y > (rmax_region - r_new) ** 2 or y > y_top - r_new:
            continue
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


def rain(cfg: RunConfig, rng: np.random.Generator, n_small: int | None = None,
         n_large: int | None = None, existing=None, y_floor: float | None = None,
         partial: bool = False):
    """Random non-overlapping positions (m), radii (m) and species: n_large large grains, then
    n_small small ones (default: the config's counts), as a gas of solid fraction
    RAIN_SOLID_FRACTION above ``y_floor`` (m; default: the bottom of the drum), around the
    grains ``existing`` = (pos, radius) already in the drum. With ``partial``, a gas that does
    not fit returns the grains placed (large first); otherwise that is a FillError."""
    n_s = cfg.n_small if n_small is None else int(n_small)
    n_l = cfg.n_large if n_large is None else int(n_large)
    old_pos, old_rad = (np.zeros((0, 3)), np.zeros(0)) if existing is None else existing
    n_old = len(old_rad)
    n = n_s + n_l
    solid = n_s * cfg.grain_volume_small + n_l * cfg.grain_volume_large
    r_region = cfg.resolved.drum_radius - 1e-9
    floor = -r_region if y_floor is None else max(-r_region, float(y_floor))
    below = segment_area(r_region, floor)
    area = below + solid / (RAIN_SOLID_FRACTION * (cfg.drum_length - 2 * cfg.resolved.r_large))
    y_top = segment_height(r_region, area)
    h = 2.0 * cfg.resolved.r_large
    lo = np.array([-r_region, -r_region, 0.0])
    ncell = np.maximum(1, np.ceil(np.array([2 * r_region, 2 * r_region, cfg.drum_length]) / h)).astype(np.int64)
    head = np.full(int(ncell.prod()), -1, dtype=np.int64)
    nxt = np.full(n_old + n, -1, dtype=np.int64)
    pos = np.zeros((n_old + n, 3))
    rad = np.zeros(n_old + n)
    # the grains already in the drum: obstacles in the cell lists, not moved
    pos[:n_old], rad[:n_old] = old_pos, old_rad
    placed = _place(old_pos, 0.0, pos, rad, 0, n_old, head, nxt, lo, h, ncell, np.inf, np.inf, True)
    for r_new, target in ((cfg.resolved.r_large, n_old + n_l), (cfg.r_small, n_old + n)):
        tries = 0
        while placed < target:
            tries += 1
            if tries % 50 == 0:  # near saturation: let the gas extend a little higher
                if y_top >= r_region:
                    if partial:
                        break
                    raise FillError(
                        f"could not place {n} grains at random in the drum (placed {placed - n_old}); "
                        "lower n_grains or fill_fraction"
                    )
                y_top = min(r_region, y_top + cfg.resolved.r_large)
            m = 2 * (target - placed) + 64
            cands = np.column_stack([
                rng.uniform(-r_region, r_region, m),
                rng.uniform(floor, min(y_top, r_region), m),
                rng.uniform(r_new, cfg.drum_length - r_new, m),
            ])
            placed = _place(cands, r_new, pos, rad, placed, target, head, nxt, lo, h, ncell,
                            r_region, y_top, False)
        n_large_placed = placed - n_old if r_new == cfg.resolved.r_large else n_large_placed
    species = np.where(np.arange(placed - n_old) < n_large_placed, SPECIES_LARGE, SPECIES_SMALL).astype(np.int64)
    return pos[n_old:placed], rad[n_old:placed], species


def segment_area(radius: float, y: float) -> float:
    """Area of the part of a circle below the horizontal chord at height y."""
    y = min(max(y, -radius), radius)
    return radius**2 * math.acos(-y / radius) + y * math.sqrt(radius**2 - y * y)


def pour(cfg: RunConfig, rng: np.random.Generator, make_system, progress=None):
    """Rain the config's grains in and settle them, in as many stages as the drum needs (module
    doc); ``make_system(pos, radius, species)`` builds the System of the grains so far. Returns
    the settled System; its grain ids follow the order of pouring."""
    n_s, n_l = cfg.n_small, cfg.n_large
    total = n_s * cfg.grain_volume_small + n_l * cfg.grain_volume_large
    room = cfg.drum_volume * (cfg.drum_length - 2 * cfg.resolved.r_large) / cfg.drum_length
    if total <= 0.9 * RAIN_SOLID_FRACTION * room:  # the one gas fits: the paper's pour
        pos, radius, species = rain(cfg, rng)
        system = make_system(pos, radius, species)
        settle(system, cfg, progress=progress)
        return system
    pos, radius, species = np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=np.int64)
    left_s, left_l = n_s, n_l
    system = None
    for stage in range(100):
        floor = -cfg.resolved.drum_radius if system is None else float(np.percentile(pos[:, 1] + radius, 90))
        r_d = cfg.resolved.drum_radius
        free = (math.pi * r_d**2 - segment_area(r_d, floor)) * (cfg.drum_length - 2 * cfg.resolved.r_large)
        share = min(1.0, 0.8 * RAIN_SOLID_FRACTION * free / (left_s * cfg.grain_volume_small
                                                            + left_l * cfg.grain_volume_large))
        want_l, want_s = int(math.ceil(share * left_l)), int(math.ceil(share * left_s))
        p, r, sp = rain(cfg, rng, n_small=want_s, n_large=want_l, existing=(pos, radius),
                        y_floor=floor, partial=True)
        if len(r) == 0:
            break
        pos, radius, species = np.vstack([pos, p]), np.concatenate([radius, r]), np.concatenate([species, sp])
        left_l -= int(np.sum(sp == SPECIES_LARGE))
        left_s -= int(np.sum(sp == SPECIES_SMALL))
        system = make_system(pos, radius, species)
        settle(system, cfg, progress=progress)
        pos, radius = system.by_id(system.pos).copy(), system.by_id(system.radius).copy()
        species = system.by_id(system.species).astype(np.int64)
        if left_s == 0 and left_l == 0:
            return system
    raise FillError(f"could not pour {n_s + n_l} grains into the drum ({left_s} small and {left_l} large "
                    "left over after the bed filled it); lower n_grains or fill_fraction")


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
