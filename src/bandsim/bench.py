"""Throughput of the rotating drum (particle-steps per second of the timed rotating phase only),
and where a step's time goes (``profile``: the step split into its parts, each timed alone)."""

from __future__ import annotations

import dataclasses
import math
import os
import time

import numba
import numpy as np

from .params import RunConfig
from .recorder import Recorder, steps_per_sample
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


def rotating_bed(cfg: RunConfig, warmup: int = 200):
    """A settled bed of ``cfg``, rotating for ``warmup`` steps: (System, setup wall time in s)."""
    # The untimed fill and settling use every thread Numba has (the thread count changes no
    # bit); the warm-up and the timed steps run on cfg.threads.
    t0 = time.perf_counter()
    settle_threads = max(cfg.threads, min(numba.config.NUMBA_NUM_THREADS, os.cpu_count() or 1))
    system = prepare(cfg.replace(threads=settle_threads))
    system.threads = cfg.threads
    setup = time.perf_counter() - t0
    system.omega_drum = cfg.omega_drum
    system.run(warmup)
    return system, setup


def bench(cfg: RunConfig, steps: int, warmup: int = 200, system=None) -> dict:
    """Settle a bed, start rotation, run ``warmup`` steps, then time ``steps`` steps. With
    ``system`` (a rotating bed of ``cfg``, e.g. from ``rotating_bed``) no new bed is made: it runs
    ``warmup`` steps on cfg.threads and is timed as it stands (setup_wall_s is then 0)."""
    if system is None:
        system, setup = rotating_bed(cfg, warmup)
    else:
        system.threads, setup = cfg.threads, 0.0
        system.run(warmup)
    rebuilds = system.rebuilds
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
        rebuilds=system.rebuilds - rebuilds,
        neighbour_slots=int(system.row_start[-1]),
        blocks=system.n_blocks,
        memory_bytes_per_grain=memory_per_grain(system),
    )


def memory_per_grain(system) -> float:
    """Bytes of every array the System holds (state and work), per grain."""
    total = sum(getattr(system, k).nbytes for k in system.STATE_ARRAYS + system.WORK_ARRAYS
                if isinstance(getattr(system, k), np.ndarray))
    return total / system.n


def _best(fn, calls: int, repeats: int = 5) -> float:
    """Shortest mean wall time (s) of one call over ``repeats`` rounds of ``calls`` calls."""
    fn()  # compiled and warm
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - t0) / calls)
    return best


def profile(cfg: RunConfig, steps: int = 2000, warmup: int = 200, system=None) -> dict:
    """Where a step's time goes, on a settled rotating bed.

    First ``steps`` real steps are timed (rebuilds and all) and the rebuilds counted. Then the
    engine's kernels are timed alone on the bed as it stands (dt = 0, so nothing moves between
    calls): the contact pass (pairs and walls), the same with no grain flagged near a wall (the
    difference is the wall contacts), and with the tangential force switched off as well (the
    difference is the friction solve); the kick pass (gravity, kick-drift); the three parts of a
    rebuild (cell sort, list search, the rest: friction memory carried over, blocks, wall flags);
    one sample of the observables. Costs per step are in ns per grain, rebuilds amortised over
    the measured rebuild interval and sampling over the sampling interval. ``system``: a
    rotating bed of ``cfg`` to profile instead of a new one."""
    from .kernels import neighbours as nb
    from .kernels import step as st
    from .kernels.contact import FRICTION_NONE

    if system is None:
        s, _ = rotating_bed(cfg, warmup)
    else:  # a rotating bed of cfg, as in bench()
        s = system
        s.threads = cfg.threads
        s.run(warmup)
    n = s.n
    rebuilds = s.rebuilds
    t0 = time.perf_counter()
    s.run(steps)
    measured = (time.perf_counter() - t0) / steps
    rebuilds = s.rebuilds - rebuilds
    per_rebuild = rebuilds / steps
    omega_cap = s.omega_drum if s.caps_rotate else 0.0
    calls = max(20, int(2e6 // n))
    no_wall = np.zeros_like(s.near_wall)

    def contacts(law, near_wall):
        return lambda: st.contacts(s.xr, s.kin, s.acc, s.species, near_wall, s.ft_wall, s.row_start,
                                   s.nbr, s.ft_pair, s.block_start, s.pair_const, s.gamma_t, s.dt,
                                   s.drum_radius, s.drum_length, s.omega_drum, omega_cap, law,
                                   s.block_out)

    def kick():
        st.kick_all(s.xr, s.kin, s.acc, s.species, s.block_start, s.grain_const, 0.0, *s.gravity,
                    s.drum_radius, s.drum_length, s.block_out)

    def sort():
        st.sort_grains(s.xr, s.kin, s.species, s.grain_id, s.ft_wall, s.xr2, s.kin2, s.ft_wall2,
                       s.small_tmp, s.id_tmp, s.cells, s.cell_start, s.cursor, s.order, s.grid_lo,
                       s.cell_size, s.ncell)
        s.xr, s.xr2 = s.xr2, s.xr
        s.kin, s.kin2 = s.kin2, s.kin
        s.ft_wall, s.ft_wall2 = s.ft_wall2, s.ft_wall

    def search():
        nb.build_half_list(s.xr, s.cells, s.cell_start, s.ncell, s.skin, s.row_tmp, s.old_row_start,
                           s.old_nbr)

    def build():  # search and the rest, into the spare list (the current one stays in use)
        st.build_list(s.xr, s.kin, s.cells, s.cell_start, s.order, s.row_tmp, s.old_row_start,
                      s.old_nbr, s.old_ft, s.row_start, s.nbr, s.ft_pair, s.block_start,
                      s.near_wall, s.ncell, s.skin, s.drum_radius, s.drum_length, s.sizes)

    t_all = _best(contacts(s.friction_law, s.near_wall), calls)
    t_pairs = _best(contacts(s.friction_law, no_wall), calls)
    t_bare = _best(contacts(FRICTION_NONE, no_wall), calls)
    t_kick = _best(kick, calls)  # also clears the accumulators the contact calls filled
    rb_calls = max(5, calls // 20)
    t_sort = _best(sort, rb_calls)
    t_search = _best(search, rb_calls)
    t_build = _best(build, rb_calls)
    s.need_rebuild[0] = 1  # the bed was re-sorted while timing: the next step rebuilds
    per_sample = steps_per_sample(cfg)
    recorder = Recorder(cfg)
    t_sample = _best(lambda: recorder.sample(s), max(3, calls // 50), repeats=3)
    rows = [dict(part=name, ms_per_call=1e3 * sec, ns_per_grain_step=1e9 * sec / n) for name, sec in (
        ("contact pass: pairs, normal force", t_bare),
        ("contact pass: pairs, friction solve", t_pairs - t_bare),
        ("contact pass: walls (cylinder, caps)", t_all - t_pairs),
        ("kick pass: gravity, kick-drift", t_kick))]
    for name, sec in (("rebuild: cell sort", t_sort), ("rebuild: list search", t_search),
                      ("rebuild: memory carried over, blocks, wall flags", t_build - t_search)):
        rows.append(dict(part=name, ms_per_call=1e3 * sec, ns_per_grain_step=1e9 * sec * per_rebuild / n))
    rows.append(dict(part=f"sampling (every {per_sample} steps)", ms_per_call=1e3 * t_sample,
                     ns_per_grain_step=1e9 * t_sample / per_sample / n))
    return dict(
        n_grains=n, threads=cfg.threads, dt=cfg.dt, dt_fraction=cfg.dt_fraction, steps=steps,
        measured_ns_per_grain_step=1e9 * measured / n,
        particle_steps_per_s=n / measured,
        parts_ns_per_grain_step=sum(r["ns_per_grain_step"] for r in rows),
        rebuild_interval_steps=steps / rebuilds if rebuilds else math.inf,
        neighbour_slots_per_grain=float(s.row_start[-1]) / n,
        near_wall_share=float(s.near_wall.mean()),
        blocks=s.n_blocks,
        memory_bytes_per_grain=memory_per_grain(s),
        parts=rows,
    )


def format_profile(p: dict) -> str:
    """The profile as a text table."""
    lines = [f"{p['n_grains']} grains, dt = t_c/{p['dt_fraction']:g}, {p['threads']} thread(s): "
             f"{p['measured_ns_per_grain_step']:.1f} ns per grain-step measured over {p['steps']} steps "
             f"({p['particle_steps_per_s']:.3g} particle-steps/s), a rebuild every "
             f"{p['rebuild_interval_steps']:.1f} steps, {p['neighbour_slots_per_grain']:.2f} list slots "
             f"and {p['blocks']} blocks, {p['memory_bytes_per_grain']:.0f} bytes per grain",
             f"{'part':52s} {'ms/call':>9s} {'ns/grain-step':>14s}"]
    for r in p["parts"]:
        lines.append(f"{r['part']:52s} {r['ms_per_call']:9.3f} {r['ns_per_grain_step']:14.1f}")
    lines.append(f"{'sum of the parts':52s} {'':9s} {p['parts_ns_per_grain_step']:14.1f}")
    return "\n".join(lines)
