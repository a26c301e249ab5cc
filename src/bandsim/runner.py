"""A whole run: fill, settle, rotate, sample. Composes params, fill, system, observe and store."""

from __future__ import annotations

import math
import sys
import time as _time

import numpy as np
import xarray as xr

from .fill import rain, settle
from .observe import axial_counts, radial_segregation, slice_edges, surface_angle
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


def steps_per_checkpoint(cfg: RunConfig) -> int | None:
    if cfg.checkpoint_every_rev is None:
        return None
    return max(1, int(round(cfg.checkpoint_every_rev / cfg.rotation_rate / cfg.dt)))


class Interrupted(RuntimeError):
    """The run was asked to stop (SIGTERM/SIGINT) and wrote a checkpoint to resume from."""


CHUNK_STEPS = 500  # steps between checks for a stop request


def simulate(config, progress: bool | None = None, checkpoint_dir=None, fresh: bool = False,
             should_stop=None) -> xr.Dataset:
    """Run one simulation and return its Dataset (docs/schema.md).

    ``config``: a RunConfig or a dict of its keys. ``progress``: show a tqdm bar (default: only
    when stderr is a terminal). ``checkpoint_dir``: where checkpoints go (every
    ``checkpoint_every_rev`` revolutions, and on a stop request); a checkpoint found there is
    resumed unless ``fresh``. ``should_stop()``: polled every CHUNK_STEPS steps; when it returns a
    reason, a checkpoint is written and Interrupted raised."""
    from tqdm.auto import tqdm

    from . import checkpoint

    cfg = as_config(config)
    chash = cfg.config_hash()
    wall0 = _time.perf_counter()
    per_sample = steps_per_sample(cfg)
    per_ckpt = steps_per_checkpoint(cfg)
    n_samples = int(math.floor(cfg.revolutions / cfg.sample_every_rev + 1e-9))
    edges = slice_edges(cfg.drum_length, cfg.slice_width_m)
    rows = []
    previous_wall = 0.0

    ck = None
    if checkpoint_dir is not None:
        if fresh:
            checkpoint.clear(checkpoint_dir)
        else:
            ck = checkpoint.load(checkpoint_dir, chash, warn=lambda m: print(m, file=sys.stderr))
    if ck is not None:
        xr = ck["state_xr"]
        system = System.from_config(cfg, xr[:, :3], xr[:, 3], ck["state_species"])
        checkpoint.restore(system, ck)
        for k in range(len(ck["extra_times"])):
            rows.append((ck["extra_times"][k], ck["extra_rotations"][k], ck["extra_cs"][k],
                         ck["extra_cl"][k], ck["extra_ke"][k], ck["extra_radial"][k],
                         ck["extra_angle"][k]))
        previous_wall = ck["meta"]["rotation_wall_s"]
        print(f"bandsim: resuming from {ck['path']} at revolution "
              f"{system.time * cfg.rotation_rate:.2f}", file=sys.stderr)
    else:
        system = prepare(cfg)
        system.omega_drum = cfg.omega_drum

    def sample():
        species = system.species
        cs, cl = axial_counts(system.pos[:, 2], species, edges)
        rows.append((system.time, system.time * cfg.rotation_rate, cs, cl,
                     system.kinetic_energy(), radial_segregation(system.pos, species),
                     surface_angle(system.pos, system.radius, 2.0 * cfg.R_L)))

    def save(rot_wall):
        t, rot, cs, cl, ke, rad, ang = (np.array(c) for c in zip(*rows))
        return checkpoint.save(checkpoint_dir, system, dict(
            times=t, rotations=rot, cs=cs, cl=cl, ke=ke, radial=rad, angle=ang,
            rotation_wall_s=previous_wall + rot_wall), chash)

    if not rows:
        sample()
    quiet = (not sys.stderr.isatty()) if progress is None else (not progress)
    bar = tqdm(total=round(n_samples * cfg.sample_every_rev, 6), unit="rev", disable=quiet,
               initial=round((len(rows) - 1) * cfg.sample_every_rev, 6), desc="rotating",
               bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} rev [{elapsed}<{remaining}]{postfix}")
    rot0 = _time.perf_counter()
    total_steps = n_samples * per_sample
    try:
        while system.steps < total_steps:
            to_sample = per_sample - system.steps % per_sample
            chunk = min(CHUNK_STEPS, to_sample)
            if per_ckpt is not None:
                chunk = min(chunk, per_ckpt - system.steps % per_ckpt)
            system.run(chunk)
            if system.steps % per_sample == 0:
                sample()
                bar.update(cfg.sample_every_rev)
                bar.set_postfix_str(f"t = {system.time:.2f} s")
            if per_ckpt is not None and system.steps % per_ckpt == 0 and system.steps < total_steps:
                save(_time.perf_counter() - rot0)
            reason = should_stop() if should_stop is not None else None
            if reason and system.steps < total_steps:
                if checkpoint_dir is None:
                    raise Interrupted(f"{reason} at revolution {system.time * cfg.rotation_rate:.2f}; "
                                      "no checkpoint directory was given, nothing saved")
                path = save(_time.perf_counter() - rot0)
                raise Interrupted(f"{reason} at revolution {system.time * cfg.rotation_rate:.2f}: "
                                  f"checkpoint written to {path}; run the same command again to resume")
    finally:
        bar.close()
    rot_wall = previous_wall + _time.perf_counter() - rot0
    t, rot, cs, cl, ke, rad, ang = zip(*rows)
    extra = dict(
        n_small=cfg.n_small, n_large=cfg.n_large, dt=cfg.dt, collision_time=cfg.collision_time,
        steps=system.steps, wall_time_s=_time.perf_counter() - wall0,
        rotation_wall_time_s=rot_wall,
        particle_steps_per_s=system.n * system.steps / rot_wall if rot_wall > 0 else 0.0,
        worst_overlap=system.worst_overlap, resumed=int(ck is not None),
    )
    return make_dataset(t, rot, 0.5 * (edges[1:] + edges[:-1]), np.array(cs), np.array(cl),
                        ke, rad, ang, cfg.resolved(), extra)
