"""Throughput of the rotating drum: particle-steps per second of the timed rotating phase only."""

from __future__ import annotations

import dataclasses
import math
import time

from .params import RunConfig
from .runner import prepare


def drum_length_for(n_grains: int, base: RunConfig) -> float:
    """Drum length (m) whose fill_fraction share, at packing_fraction, holds n_grains."""
    probe = dataclasses.replace(base, n_grains=n_grains)  # counts only: not validated
    return probe.bed_volume / (base.fill_fraction * math.pi * base.R_d**2)


def bench_config(n_grains: int, threads: int = 1, **overrides) -> RunConfig:
    """The paper's parameters and drum radius, 20 % fill, the drum length that holds n_grains."""
    base = RunConfig(fill_fraction=0.2, threads=threads, **overrides)
    length = drum_length_for(n_grains, base)
    return base.replace(drum_length=length, n_grains=n_grains)


def bench(cfg: RunConfig, steps: int, warmup: int = 200) -> dict:
    """Settle a bed, start rotation, run ``warmup`` steps, then time ``steps`` steps."""
    t0 = time.perf_counter()
    system = prepare(cfg)
    setup = time.perf_counter() - t0
    system.omega_drum = cfg.omega_drum
    system.run(warmup)
    t0 = time.perf_counter()
    system.run(steps)
    wall = time.perf_counter() - t0
    return dict(
        particle_steps_per_s=system.n * steps / wall,
        n_grains=system.n,
        steps=steps,
        dt=cfg.dt,
        threads=cfg.threads,
        wall_s=wall,
        setup_wall_s=setup,
        drum_length=cfg.drum_length,
        dt_fraction=cfg.dt_fraction,
        neighbour_slots=int(system.row_start[-1]),
        blocks=system.n_blocks,
    )
