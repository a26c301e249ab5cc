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
    return probe.bed_volume / (base.fill_fraction * math.pi * base.resolved.drum_radius**2)


def bench_config(n_grains: int, threads: int = 1, **overrides) -> RunConfig:
    """The paper's parameters and drum radius, 20 % fill, the drum length that holds n_grains."""
    base = RunConfig(fill_fraction=0.2, threads=threads, **overrides)
    length = drum_length_for(n_grains, base)
    return base.replace(drum_length=length, n_grains=n_grains)


# Revolutions the drum turns, untimed, before a bed is timed. A bed that has just started
# turning is still at rest: its grains move so little that the list lasts ~12 steps at t_c/10,
# where the flowing layer of a study's drum forces a rebuild every ~5 steps. Half a revolution
# starts the avalanche that the study's runs spend their time in.
FLOW_REV = 0.5


def rotating_bed(cfg: RunConfig, warmup: int = 200, flow_rev: float = FLOW_REV):
    """A settled bed of ``cfg``, rotating for ``flow_rev`` revolutions (on every thread Numba has)
    and then ``warmup`` steps on cfg.threads: (System, setup wall time in s)."""
    # The untimed fill, settling and flow use every thread Numba has (the thread count changes
    # no bit); the warm-up and the timed steps run on cfg.threads.
    t0 = time.perf_counter()
    settle_threads = max(cfg.threads, min(numba.config.NUMBA_NUM_THREADS, os.cpu_count() or 1))
    system = prepare(cfg.replace(threads=settle_threads))
    system.omega_drum = cfg.omega_drum
    system.run(int(round(flow_rev / (cfg.rotation_rate * cfg.dt))))
    system.threads = cfg.threads
    setup = time.perf_counter() - t0
    system.run(warmup)
    return system, setup


def bench(cfg: RunConfig, steps: int, warmup: int = 200, system=None, flow_rev: float = FLOW_REV) -> dict:
    """Settle a bed, turn it ``flow_rev`` revolutions, run ``warmup`` steps, then time ``steps`` steps. With
    ``system`` (a rotating bed of ``cfg``, e.g. from ``rotating_bed``) no new bed is made: it runs
    ``warmup`` steps on cfg.threads and is timed as it stands (setup_wall_s is then 0)."""
    if system is None:
        system, setup = rotating_bed(cfg, warmup, flow_rev)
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
        rebuild_interval_steps=steps / max(1, system.rebuilds - rebuilds),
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


def list_statistics(system) -> dict:
    """What the pair pass meets in the half list: slots per grain, the share of slots that touch,
    and how often touching changes from one slot to the next (the flip rate: what a branch on it
    mispredicts)."""
    n_slots = int(system.row_start[-1])
    i = system.slot_row[:n_slots].astype(np.int64)
    j = system.nbr[:n_slots].astype(np.int64)
    d = system.xr[i, :3] - system.xr[j, :3]
    rsum = system.xr[i, 3] + system.xr[j, 3]
    touch = np.einsum("ij,ij->i", d, d) < rsum * rsum
    return dict(slots_per_grain=n_slots / system.n, touching_per_grain=float(touch.sum()) / system.n,
                touch_fraction=float(touch.mean()) if n_slots else 0.0,
                flip_rate=float(np.mean(touch[1:] != touch[:-1])) if n_slots > 1 else 0.0)


def profile(cfg: RunConfig, steps: int = 2000, warmup: int = 200, system=None,
            flow_rev: float = FLOW_REV) -> dict:
    """Where a step's time goes, on a settled rotating bed.

    First ``steps`` real steps are timed (rebuilds and all) and the rebuilds counted. Then each
    part is timed alone on the bed as it stands (dt = 0, so nothing moves between calls): the
    pair pass up to each of its stages (filter, gather, contact law, scatter: each row is the
    difference to the stage before), the wall contacts, the kick-drift, the whole fused step
    (contacts and kick in one parallel pass), the three parts of a rebuild (cell sort, list
    search, the rest: friction memory carried over, blocks, wall flags) and one sample of the
    observables. Costs per step are in ns per grain, rebuilds amortised over the measured rebuild
    interval and sampling over the sampling interval. Two probes say what bounds the pair pass:
    ``loads only`` (every slot reads both grains' rows, no arithmetic) and ``branchy filter``
    (the distance test with a branch on touching, as the pair loop was written before it was
    split). ``list`` holds the list statistics (list_statistics). ``system``: a rotating bed of
    ``cfg`` to profile instead of a new one."""
    from .kernels import neighbours as nb
    from .kernels import probes as pr
    from .kernels import step as st

    if system is None:
        s, _ = rotating_bed(cfg, warmup, flow_rev)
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
    in_situ = in_situ_steps(s, steps)
    calls = max(20, int(2e6 // n))
    stats = list_statistics(s)
    rows, grains, lst, blocks, still = s.rows(), s.grains(), s.neighbour_list(), s.blocks(), s.drum(dt=0.0)

    def stage(k):
        return lambda: pr.pair_stages(k, rows, grains, lst, blocks, still)

    t = {name: _best(stage(k), calls) for name, k in (
        ("loads", pr.LOADS), ("branchy", pr.BRANCHY), ("filter", pr.FILTER), ("gather", pr.GATHER),
        ("law", pr.LAW), ("scatter", pr.SCATTER))}
    t_walls = _best(lambda: pr.walls_only(rows, grains, blocks, still), calls)
    t_kick = _best(lambda: pr.kick_only(rows, grains, blocks, still), calls)  # clears the accumulators
    t_step = _best(lambda: st.step(rows, grains, lst, blocks, still), calls)
    grid = s.grid()

    def sort():
        st.sort_grains(s.rows(), s.spare_rows(), s.grains(), grid)
        s._swap_rows()

    def search():
        spare = s.spare_list()
        nb.build_half_list(s.xr, s.cells, s.cell_start, s.ncell, s.skin, s.row_tmp, spare.row_start,
                           spare.nbr, spare.slot_row)

    def build():  # search and the rest, into the spare list (the current one stays in use)
        st.build_list(s.rows(), s.grains(), grid, s.neighbour_list(), s.spare_list(), s.block_start,
                      s.drum(), s.sizes)

    rb_calls = max(5, calls // 20)
    t_sort = _best(sort, rb_calls)
    t_search = _best(search, rb_calls)
    t_build = _best(build, rb_calls)
    s.need_rebuild[0] = 1  # the bed was re-sorted while timing: the next step rebuilds
    per_sample = steps_per_sample(cfg)
    recorder = Recorder(cfg)
    t_sample = _best(lambda: recorder.sample(s), max(3, calls // 50), repeats=3)

    def row(name, sec, per=1.0):
        return dict(part=name, ms_per_call=1e3 * sec, ns_per_grain_step=1e9 * sec * per / n)

    parts = [row("pair pass: filter (branch-free distance test)", t["filter"]),
             row("pair pass: gather", t["gather"] - t["filter"]),
             row("pair pass: contact law (vectorised)", t["law"] - t["gather"]),
             row("pair pass: scatter", t["scatter"] - t["law"]),
             row("walls (cylinder, caps)", t_walls),
             row("kick-drift", t_kick),
             row("rebuild: cell sort", t_sort, per_rebuild),
             row("rebuild: list search", t_search, per_rebuild),
             row("rebuild: memory carried over, blocks, wall flags", t_build - t_search, per_rebuild),
             row(f"sampling (every {per_sample} steps)", t_sample, 1.0 / per_sample)]
    probes = [row("probe: loads only (both rows of every slot)", t["loads"]),
              row("probe: branchy filter (a branch on touching)", t["branchy"]),
              row("fused step alone (contacts, walls and kick in one pass)", t_step)]
    return dict(
        n_grains=n, threads=cfg.threads, dt=cfg.dt, dt_fraction=cfg.dt_fraction, steps=steps,
        measured_ns_per_grain_step=1e9 * measured / n,
        particle_steps_per_s=n / measured,
        parts_ns_per_grain_step=sum(r["ns_per_grain_step"] for r in parts),
        rebuild_interval_steps=steps / rebuilds if rebuilds else math.inf,
        neighbour_slots_per_grain=stats["slots_per_grain"],
        list=stats,
        near_wall_share=float(s.near_wall.mean()),
        blocks=s.n_blocks,
        memory_bytes_per_grain=memory_per_grain(s),
        parts=parts,
        probes=probes,
        in_situ=in_situ,
    )


def _call_overhead(system) -> float:
    """Wall time (s) of what System.run(1) costs beyond the step itself: the thread setting and
    one dispatch of the compiled loop with its arguments, here with no step to do."""
    from .system import set_threads

    def call():
        set_threads(system.threads)
        system._advance(0)

    return _best(call, 200)


def in_situ_steps(system, steps: int) -> dict:
    """The real steps of a rotating bed timed one by one (``system.run(1)`` each), so that the
    whole measured step is split where it runs, with the caches as the run leaves them, rather
    than part by part on a bed at rest: the steps that start with a list rebuild against those that
    do not, and the per-call overhead that timing one step at a time adds (``_call_overhead``,
    subtracted). ns per grain; ``rebuild_extra`` is per grain-step (amortised over the steps)."""
    times = np.empty(steps)
    rebuilt = np.zeros(steps, dtype=bool)
    for k in range(steps):
        r0 = system.rebuilds
        t0 = time.perf_counter()
        system.run(1)
        times[k] = time.perf_counter() - t0
        rebuilt[k] = system.rebuilds > r0
    overhead = _call_overhead(system)
    per = 1e9 / system.n
    plain = times[~rebuilt] - overhead
    with_rebuild = times[rebuilt] - overhead
    share = float(rebuilt.mean())
    plain_mean = float(plain.mean()) if plain.size else math.nan
    rebuild_mean = float(with_rebuild.mean()) if with_rebuild.size else math.nan
    return dict(
        steps=steps, rebuilds=int(rebuilt.sum()),
        step_ns_per_grain_step=per * float(times.mean() - overhead),
        call_overhead_ns_per_grain=per * overhead,
        plain_step_ns_per_grain=per * plain_mean,
        plain_step_percentiles_ns_per_grain=[per * float(q) for q in np.percentile(plain, [5, 50, 95])]
        if plain.size else [],
        rebuild_step_ns_per_grain=per * rebuild_mean,
        rebuild_extra_ns_per_grain_step=per * (rebuild_mean - plain_mean) * share if with_rebuild.size else 0.0,
    )


def format_profile(p: dict) -> str:
    """The profile as a text table."""
    lines = [f"{p['n_grains']} grains, dt = t_c/{p['dt_fraction']:g}, {p['threads']} thread(s): "
             f"{p['measured_ns_per_grain_step']:.1f} ns per grain-step measured over {p['steps']} steps "
             f"({p['particle_steps_per_s']:.3g} particle-steps/s), a rebuild every "
             f"{p['rebuild_interval_steps']:.1f} steps, {p['neighbour_slots_per_grain']:.2f} list slots "
             f"and {p['blocks']} blocks, {p['memory_bytes_per_grain']:.0f} bytes per grain",
             f"{'part':60s} {'ms/call':>9s} {'ns/grain-step':>14s}"]
    for r in p["parts"]:
        lines.append(f"{r['part']:60s} {r['ms_per_call']:9.3f} {r['ns_per_grain_step']:14.1f}")
    lines.append(f"{'sum of the parts':60s} {'':9s} {p['parts_ns_per_grain_step']:14.1f}")
    for r in p.get("probes", []):
        lines.append(f"{r['part']:60s} {r['ms_per_call']:9.3f} {r['ns_per_grain_step']:14.1f}")
    if "in_situ" in p:
        q = p["in_situ"]
        lines.append(f"in situ (each of {q['steps']} steps timed where it runs, {q['call_overhead_ns_per_grain']:.1f} ns "
                     f"per grain of call overhead subtracted): {q['step_ns_per_grain_step']:.1f} ns per grain-step = "
                     f"a step without a rebuild {q['plain_step_ns_per_grain']:.1f} + a rebuild's extra "
                     f"{q['rebuild_extra_ns_per_grain_step']:.1f} ({q['rebuilds']} rebuilds)")
    if "list" in p:
        q = p["list"]
        lines.append(f"list: {q['slots_per_grain']:.2f} slots and {q['touching_per_grain']:.2f} touching "
                     f"per grain (touch fraction {q['touch_fraction']:.2f}, flip rate {q['flip_rate']:.2f})")
    return "\n".join(lines)
