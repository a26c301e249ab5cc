"""A whole run: fill, settle, rotate, sample. Composes params, fill, system, observe and store."""

from __future__ import annotations

import math
import sys
import time as _time

import numpy as np
import xarray as xr

from .fill import rain, settle
from .observe import axial_counts, radial_segregation, slice_edges
from .params import RunConfig
from .store import make_dataset
from .system import System


def as_config(config) -> RunConfig:
    if isinstance(config, RunConfig):
        return config
    return RunConfig.from_dict(config)


def prepare(cfg: RunConfig, progress=None) -> System:
    """A settled bed in the resting drum, ready to rotate."""
    rng = np.random.default_rng(cfg.seed)
    pos, radius, species = rain(cfg, rng)
    system = System.from_config(cfg, pos, radius, species)
    settle(system, cfg, progress=progress)
    system.time = 0.0  # time counts from the start of rotation
    system.steps = 0
    return system


def steps_per_sample(cfg: RunConfig) -> int:
    return max(1, int(round(cfg.sample_every_rev / cfg.rotation_rate / cfg.dt)))


def simulate(config, progress: bool | None = None) -> xr.Dataset:
    """Run one simulation and return its Dataset (docs/schema.md).

    ``config``: a RunConfig or a dict of its keys. ``progress``: show a tqdm bar (default: only
    when stderr is a terminal)."""
    from tqdm.auto import tqdm

    cfg = as_config(config)
    wall0 = _time.perf_counter()
    system = prepare(cfg)
    system.omega_drum = cfg.omega_drum
    per_sample = steps_per_sample(cfg)
    n_samples = int(math.floor(cfg.revolutions / cfg.sample_every_rev + 1e-9))
    edges = slice_edges(cfg.drum_length, cfg.slice_width_m)
    rows = []

    def sample():
        species = system.species
        cs, cl = axial_counts(system.pos[:, 2], species, edges)
        rows.append((system.time, system.time * cfg.rotation_rate, cs, cl,
                     system.kinetic_energy(), radial_segregation(system.pos, species)))

    sample()
    quiet = (not sys.stderr.isatty()) if progress is None else (not progress)
    bar = tqdm(total=round(n_samples * cfg.sample_every_rev, 6), unit="rev", disable=quiet,
               desc="rotating", bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} rev [{elapsed}<{remaining}]{postfix}")
    rot0 = _time.perf_counter()
    try:
        for _ in range(n_samples):
            system.run(per_sample)
            sample()
            bar.update(cfg.sample_every_rev)
            bar.set_postfix_str(f"t = {system.time:.2f} s")
    finally:
        bar.close()
    rot_wall = _time.perf_counter() - rot0
    t, rot, cs, cl, ke, rad = zip(*rows)
    extra = dict(
        n_small=cfg.n_small, n_large=cfg.n_large, dt=cfg.dt, collision_time=cfg.collision_time,
        steps=system.steps, wall_time_s=_time.perf_counter() - wall0,
        rotation_wall_time_s=rot_wall,
        particle_steps_per_s=system.n * system.steps / rot_wall if rot_wall > 0 else 0.0,
        worst_overlap=system.worst_overlap,
    )
    return make_dataset(t, rot, 0.5 * (edges[1:] + edges[:-1]), np.array(cs), np.array(cl),
                        ke, rad, cfg.resolved(), extra)
