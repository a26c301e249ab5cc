"""The profile of the engine as it was before issue 9 (commit 402d5dc), for the README's "before"
table: the same parts as `bandsim bench --profile`, measured on that engine's own kernels.

    git worktree add /tmp/bandsim-402d5dc 402d5dc
    PYTHONPATH=/tmp/bandsim-402d5dc/src python benchmarks/profile_before.py --grains 13000

That engine fused pair and wall contacts in one kernel; to split them, this script compiles two
variants of its contact kernel from its own source: without the wall loop, and with the friction
call replaced by a zero force (the differences are the walls and the friction solve). Its
rebuild is timed whole and split into the cell sort with the permutation of every array (what
precedes the list build in its ``rebuild``) and the rest.
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import sys
import time

import numpy as np


def _best(fn, calls, repeats=5):
    fn()
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - t0) / calls)
    return best


def _variant(src: str, name: str, no_walls: bool, no_friction: bool, namespace: dict):
    """The old contact kernel's source, without its wall loop and/or its friction call."""
    from numba import njit

    src = "\n".join(line for line in src.splitlines() if not line.lstrip().startswith("@njit"))
    if no_walls:
        src = src.replace("for wall in range(2):", "for wall in range(0):")
    if no_friction:
        src = src.replace("Fx, Fy, Fz = _tangential(", "Fx, Fy, Fz = _zero3(")
    src = src.replace("def contact_pass(", f"def {name}(")
    ns = dict(namespace)
    exec(src, ns)
    return njit(parallel=True, cache=False, fastmath={"contract"})(ns[name])


def profile_old(n_grains: int, steps: int = 2000, threads: int = 1) -> dict:
    import numba
    from numba import njit

    from bandsim import bench
    from bandsim.kernels import forces as F
    from bandsim.kernels import integrate as I
    from bandsim.kernels import neighbours as NB
    from bandsim.runner import prepare

    cfg = bench.bench_config(n_grains, threads=threads)
    s = prepare(cfg)
    s.omega_drum = cfg.omega_drum
    s.run(200)
    t0 = time.perf_counter()
    s.run(steps)
    measured = (time.perf_counter() - t0) / steps
    builds = int(s.status[3])  # that engine's advance counts its list swaps, one per rebuild
    numba.set_num_threads(threads)

    @njit(inline="always")
    def _zero3(fn, nx, ny, nz, ux, uy, uz, ox, oy, oz, mu, gamma_t, dt, d_scale):
        return 0.0, 0.0, 0.0

    src = inspect.getsource(F.contact_pass.py_func)
    namespace = dict(F.__dict__, _zero3=_zero3)
    kernels = {
        "all": F.contact_pass,
        "pairs": _variant(src, "pairs_only", True, False, namespace),
        "bare": _variant(src, "pairs_bare", True, True, namespace),
    }
    n = s.n
    calls = max(20, int(2e6 // n))

    def contact(k):
        def f():
            kernels[k](s.pos, s.vel, s.vstar, s.wstar, s.radius, s.inv_mass, s.inv_inertia, s.species,
                       s.mu, s.nbr, s.n_nbr, s.block_start, s.k0_over_r0, s.gamma0_over_r0sq, s.gamma_t,
                       s.dt, s.drum_radius, s.drum_length, s.omega_drum, *s.gravity, s.ft_pair, s.ft_wall,
                       s.mobility, s.ncont, s.force, s.torque, s.ghost, s.ghost_hi, s.block_max_overlap,
                       s.block_worst_grain)
            F.add_ghosts(s.force, s.torque, s.ncont, s.ghost, s.ghost_hi, s.block_start)
        return f

    def kick():
        I.kick_drift(s.pos, s.vel, s.omega, s.vstar, s.wstar, s.force, s.torque, s.inv_mass,
                     s.inv_inertia, s.radius, s.ncont, s.mobility, 0.0, s.pos_at_build, s.block_start,
                     s.drum_radius, s.drum_length, s.block_disp, s.block_bad)

    def rebuild():
        I.rebuild(s.pos, s.vel, s.vstar, s.omega, s.wstar, s.radius, s.inv_mass, s.inv_inertia,
                  s.species, s.grain_id, s.mobility, s.ft_wall, s.pos_at_build, s.nbr, s.n_nbr,
                  s.ft_pair, s.old_nbr, s.old_n_nbr, s.old_ft, s.grid_lo, s.cell_size, s.ncell, s.skin)

    def sort():  # the first half of the old rebuild: cells, order, every array permuted
        n_cells = s.ncell[0] * s.ncell[1] * s.ncell[2]
        cells = NB.cell_index(s.pos, s.grid_lo, s.cell_size, s.ncell)
        order = NB.sort_order(cells, n_cells)
        for a in (s.pos, s.vel, s.vstar, s.omega, s.wstar, s.radius, s.inv_mass, s.inv_inertia,
                  s.mobility, s.species, s.grain_id, s.ft_wall, cells):
            NB.gather_rows(a, order)

    t_all = _best(contact("all"), calls)
    t_pairs = _best(contact("pairs"), calls)
    t_bare = _best(contact("bare"), calls)
    t_kick = _best(kick, calls)
    t_rebuild = _best(rebuild, max(5, calls // 20))
    t_sort = _best(sort, max(5, calls // 20))
    per_rebuild = builds / steps
    rows = [dict(part=p, ms_per_call=1e3 * t, ns_per_grain_step=1e9 * t / n) for p, t in (
        ("contact pass: pairs, normal force", t_bare),
        ("contact pass: pairs, friction solve", t_pairs - t_bare),
        ("contact pass: walls (cylinder, caps)", t_all - t_pairs),
        ("kick pass: gravity, kick-drift", t_kick))]
    rows += [dict(part=p, ms_per_call=1e3 * t, ns_per_grain_step=1e9 * t * per_rebuild / n) for p, t in (
        ("rebuild: cell sort (every array permuted)", t_sort),
        ("rebuild: list search, memory carried over", t_rebuild - t_sort))]
    return dict(n_grains=n, threads=threads, steps=steps, measured_ns_per_grain_step=1e9 * measured / n,
                particle_steps_per_s=n / measured, rebuild_interval_steps=steps / max(builds, 1),
                parts_ns_per_grain_step=sum(r["ns_per_grain_step"] for r in rows), parts=rows)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--grains", type=int, default=13000)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    res = profile_old(args.grains, args.steps, args.threads)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"{res['n_grains']} grains, {res['threads']} thread(s), engine before issue 9: "
          f"{res['measured_ns_per_grain_step']:.1f} ns per grain-step measured ({res['particle_steps_per_s']:.3g} "
          f"particle-steps/s), a rebuild every {res['rebuild_interval_steps']:.1f} steps")
    for r in res["parts"]:
        print(f"{r['part']:52s} {r['ms_per_call']:9.3f} {r['ns_per_grain_step']:14.1f}")
    print(f"{'sum of the parts':52s} {'':9s} {res['parts_ns_per_grain_step']:14.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
