"""Peer benchmark: bandsim and LAMMPS on the same settled drum, one after the other.

    python benchmarks/lammps/peer_benchmark.py [--grains 13000] [--steps 2000] [--warmup 200]
        [--cores 1 2] [--dt-fractions 30 10] [--json results/lammps/peer_benchmark.json]

1. Installs Debian's `lammps` and `openmpi-bin` with apt-get when `lmp` is missing (and says so).
2. Checks the LAMMPS deck on single contacts against bandsim's pair table (contact_check.py:
   e, t_c and gamma_t to 0.1 %) and, once the bed is settled, the whole drum (the drum start
   check: both codes from the bed, 1000 steps of 1e-7 s, every grain's change of velocity and
   spin to 1 %); --skip-contact-check leaves both out.
3. Settles the drum once with bandsim (bandsim.bench.bench_config(grains): the paper's radius
   9.6 cm, 20 % fill, the length that holds the grains: 40 cm for 13,000) and writes that bed as
   a LAMMPS data file, velocities and spins included.
4. For each dt = t_c/N_dt and core count, one after the other: bandsim (threads = cores) and
   LAMMPS (`mpirun -np cores`, `processors 1 1 cores`: the drum cut along its axis), both from
   the same bed, rotating at 0.5 rev/s: `warmup` steps, then `steps` timed steps (bandsim: wall
   clock of System.run, as `bandsim bench`; LAMMPS: the `Loop time` line of the timed run).
   Each timing runs in its own process, so that no idle thread pool competes with the other.
   Each point is timed `repeats` times (default 3), alternating the codes; the table shows the
   medians and the range (the scatter between runs on this machine is about 15 %).
5. Prints particle-steps per second of both codes and their ratio; writes every number (and the
   cores that other processes kept busy in the second before each timing, from /proc/stat:
   the machine may be shared; points above a quarter of a core are marked *) to the JSON file.

The LAMMPS deck is in.drum.template with limit_damping (the normal force clipped at zero, as in
bandsim; --no-limit-damping for LAMMPS's default) and bandsim's neighbour skin (0.4 R_S).

Sizes for a quick try: --grains 500 --steps 200 --warmup 20 (about a minute).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lmpdrum  # noqa: E402


def bench_cfg(grains: int, dt_fraction: float = 30.0, threads: int = 1, mu: float | None = None):
    from bandsim.bench import bench_config

    extra = {} if mu is None else dict(mu_ss=mu, mu_ll=mu, mu_sw=mu, mu_lw=mu)
    return bench_config(grains, threads=threads, dt_fraction=dt_fraction, **extra)


# ---- the parts that run in their own process -------------------------------------------------
def settle_main(args) -> int:
    cfg = bench_cfg(args.grains, threads=args.threads, mu=args.mu)
    t0 = time.perf_counter()
    bed = lmpdrum.settle_bed(cfg)
    wall = time.perf_counter() - t0
    lmpdrum.save_bed(args.bed, bed, cfg, settle_wall_s=wall)
    print(json.dumps(dict(settle_wall_s=wall, n_grains=len(bed["radius"]))))
    return 0


def bandsim_point_main(args) -> int:
    """Time bandsim's rotating phase from the saved bed (what `bandsim bench` times)."""
    from bandsim.params import RunConfig
    from bandsim.system import System

    bed, cfg_dict, _ = lmpdrum.load_bed(args.bed)
    cfg = RunConfig.from_dict(cfg_dict).replace(threads=args.threads, dt_fraction=args.dt_fraction)
    system = System(cfg, bed["pos"], bed["radius"], bed["species"],
                    vel=bed["vel"], omega=bed["omega"])
    system.omega_drum = cfg.omega_drum
    system.run(args.warmup)
    t0 = time.perf_counter()
    system.run(args.steps)
    wall = time.perf_counter() - t0
    print(json.dumps(dict(particle_steps_per_s=system.n * args.steps / wall, wall_s=wall,
                          steps=args.steps, n_grains=system.n, dt=cfg.dt, threads=cfg.threads)))
    return 0


def _child(extra: list[str], threads: int) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve())] + extra
    env = dict(os.environ, NUMBA_NUM_THREADS=str(max(1, threads)))
    res = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if res.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed (exit {res.returncode}):\n{res.stderr[-3000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def start_check_child(bed_path: Path, workdir: Path) -> dict:
    """contact_check.py's drum start check on the bed, in its own process (no idle thread pool
    of it stays behind in this one)."""
    out = workdir / "start_check.json"
    cmd = [sys.executable, str(Path(__file__).resolve().parent / "contact_check.py"), "--bed",
           str(bed_path), "--workdir", str(workdir), "--json", str(out)]
    res = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, NUMBA_NUM_THREADS="1"))
    if res.returncode not in (0, 1) or not out.exists():
        raise RuntimeError(f"{' '.join(cmd)} failed (exit {res.returncode}):\n{res.stderr[-3000:]}")
    return json.loads(out.read_text())


# ---- the benchmark ---------------------------------------------------------------------------
def lammps_point(cfg, data_file: Path, workdir: Path, cores: int, dt_fraction: float, warmup: int,
                 steps: int, limit_damping: bool = True, tag: str = "") -> dict:
    dt = cfg.collision_time / dt_fraction
    deck = lmpdrum.render_deck(cfg, data_file.name, lmpdrum.benchmark_output(warmup, steps),
                               nproc=cores, dt=dt, limit_damping=limit_damping)
    log = lmpdrum.run_lammps(deck, workdir, f"bench_ndt{dt_fraction:g}_np{cores}{tag}", nproc=cores)
    timed = lmpdrum.loop_times(log)[-1]
    if timed["steps"] != steps or timed["atoms"] != cfg.n_small + cfg.n_large:
        raise lmpdrum.LammpsError(f"unexpected timed run: {timed}")
    return dict(timed, dt=dt, breakdown_percent=lmpdrum.time_breakdown(log))


def wait_idle(limit_s: float) -> float:
    """Wait (up to limit_s seconds) until other processes keep less than a quarter of a core
    busy; returns the busy cores of the last second measured."""
    t0 = time.perf_counter()
    busy = lmpdrum.busy_cores()
    while busy > 0.25 and time.perf_counter() - t0 < limit_s:
        busy = lmpdrum.busy_cores()
    return busy


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--grains", type=int, default=13000, help="grains (default 13000: run B)")
    p.add_argument("--steps", type=int, default=2000, help="timed steps (default 2000)")
    p.add_argument("--warmup", type=int, default=200, help="rotating steps before timing (default 200)")
    p.add_argument("--cores", type=int, nargs="+", default=[1, 2], help="threads / MPI ranks (default 1 2)")
    p.add_argument("--dt-fractions", type=float, nargs="+", default=[30.0, 10.0],
                   help="N_dt of dt = t_c/N_dt (default 30 10)")
    p.add_argument("--mu", type=float, default=None,
                   help="every friction coefficient (default: bench_config's, as `bandsim bench`)")
    p.add_argument("--workdir", default="results/lammps/peer_benchmark",
                   help="bed, data file, decks and logs (default results/lammps/peer_benchmark)")
    p.add_argument("--json", default="results/lammps/peer_benchmark.json")
    p.add_argument("--repeats", type=int, default=3,
                   help="timings of each code per point, alternating; the table shows medians (default 3)")
    p.add_argument("--wait-idle", type=float, default=0.0,
                   help="before each timing, wait up to this many seconds for other processes to "
                        "leave the cores idle (default 0: no wait)")
    p.add_argument("--no-limit-damping", dest="limit_damping", action="store_false",
                   help="LAMMPS without limit_damping (its default law: the dashpot may pull)")
    p.add_argument("--skip-contact-check", action="store_true")
    # internal: the parts run in child processes
    p.add_argument("--_settle", dest="settle", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--_bandsim-point", dest="bandsim_point", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--_bed", dest="bed", help=argparse.SUPPRESS)
    p.add_argument("--_threads", dest="threads", type=int, default=1, help=argparse.SUPPRESS)
    p.add_argument("--_dt-fraction", dest="dt_fraction", type=float, default=30.0, help=argparse.SUPPRESS)
    args = p.parse_args(argv)

    problems = [f"--{k} = {v} must be >= {lo}" for k, v, lo in
                (("grains", args.grains, 2), ("steps", args.steps, 1), ("warmup", args.warmup, 0),
                 ("repeats", args.repeats, 1))
                if v < lo]
    problems += [f"--cores = {c} must be >= 1" for c in args.cores if c < 1]
    problems += [f"--dt-fractions = {f:g} must be >= 5 (bandsim's stability bound)"
                 for f in args.dt_fractions if f < 5]
    if problems:
        print("error: " + "; ".join(problems), file=sys.stderr)
        return 2
    if args.settle:
        return settle_main(args)
    if args.bandsim_point:
        return bandsim_point_main(args)

    from bandsim import __version__ as bandsim_version
    from bandsim.params import ConfigError

    try:
        cfg = bench_cfg(args.grains, mu=args.mu)
    except ConfigError as exc:
        print(f"error: --grains {args.grains}: {exc}", file=sys.stderr)
        return 2
    info = lmpdrum.ensure_lammps()
    print(f"LAMMPS {info['version']} ({info['lmp']}); bandsim {bandsim_version}; "
          f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}")
    workdir = Path(args.workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    report = dict(lammps=info, bandsim_version=bandsim_version, machine=platform.platform(),
                  cpus=os.cpu_count(), grains=cfg.n_small + cfg.n_large, steps=args.steps,
                  warmup=args.warmup, drum_radius=cfg.resolved.drum_radius, drum_length=cfg.drum_length,
                  collision_time=cfg.collision_time, config=cfg.resolved.to_dict(), repeats=args.repeats,
                  lammps_limit_damping=args.limit_damping, lammps_skin=cfg.resolved.skin, rows=[])

    check_ok = True
    if not args.skip_contact_check:
        import contact_check

        rows = contact_check.contact_check(cfg, workdir=workdir / "contact_check")
        contact_check.print_table(rows)
        worst = max(abs(r["rel_error"]) for r in rows)
        check_ok = worst <= contact_check.TOLERANCE
        print(f"single contacts: largest relative error {worst:.2e} "
              f"({'PASS' if check_ok else 'FAIL'}, tolerance {contact_check.TOLERANCE:.1%})\n")
        report["contact_check"] = dict(rows=rows, passed=bool(check_ok))

    bed_path = workdir / "bed.npz"
    print(f"settling {cfg.n_small + cfg.n_large} grains in a drum of {cfg.resolved.drum_radius * 100:.1f} cm x "
          f"{cfg.drum_length * 100:.1f} cm with bandsim ...", flush=True)
    settle_threads = max(args.cores)  # the bed only needs to be settled, by all cores asked for
    settled = _child(["--_settle", "--_bed", str(bed_path), "--grains", str(args.grains),
                      "--_threads", str(settle_threads)]
                     + ([] if args.mu is None else ["--mu", str(args.mu)]), settle_threads)
    report["settle_wall_s"] = settled["settle_wall_s"]
    bed, _, _ = lmpdrum.load_bed(bed_path)
    data_file = lmpdrum.write_data(workdir / "bed.data", bed, cfg,
                                   title=f"bandsim bed, {len(bed['radius'])} grains")
    print(f"settled in {settled['settle_wall_s']:.0f} s; bed written to {data_file}")
    if not args.skip_contact_check:
        start = start_check_child(bed_path, workdir / "start_check")
        import contact_check

        contact_check.print_start(start)
        report["start_check"] = start
        check_ok = check_ok and start["passed"]
    print()

    head = (f"{'N_dt':>5} {'dt (s)':>9} {'cores':>5} {'grains':>7} {'steps':>6} "
            f"{'bandsim (p-steps/s)':>20} {'LAMMPS (p-steps/s)':>19} {'bandsim/LAMMPS':>15}")
    print(head, flush=True)
    for ndt in args.dt_fractions:
        for cores in args.cores:
            bs, ls = [], []
            for rep in range(args.repeats):
                busy = wait_idle(args.wait_idle)
                bs.append(_child(["--_bandsim-point", "--_bed", str(bed_path), "--_threads", str(cores),
                                  "--_dt-fraction", str(ndt), "--steps", str(args.steps),
                                  "--warmup", str(args.warmup)], cores))
                bs[-1]["busy_cores_before"] = busy
                busy = wait_idle(args.wait_idle)
                ls.append(lammps_point(cfg, data_file, workdir, cores, ndt, args.warmup, args.steps,
                                       args.limit_damping, tag=f"_r{rep}"))
                ls[-1]["busy_cores_before"] = busy
            b_ps = statistics.median(b["particle_steps_per_s"] for b in bs)
            l_ps = statistics.median(lm["particle_steps_per_s"] for lm in ls)
            ratio = b_ps / l_ps
            report["rows"].append(dict(
                dt_fraction=ndt, dt=bs[0]["dt"], cores=cores, n_grains=bs[0]["n_grains"], steps=args.steps,
                bandsim_particle_steps_per_s=b_ps, lammps_particle_steps_per_s=l_ps, ratio=ratio,
                bandsim_repeats=bs, lammps_repeats=ls))
            spread = (f"  (bandsim {min(b['particle_steps_per_s'] for b in bs):.3g}-"
                      f"{max(b['particle_steps_per_s'] for b in bs):.3g}, LAMMPS "
                      f"{min(lm['particle_steps_per_s'] for lm in ls):.3g}-"
                      f"{max(lm['particle_steps_per_s'] for lm in ls):.3g})") if args.repeats > 1 else ""
            busy = max(x["busy_cores_before"] for x in bs + ls) > 0.25
            if busy:
                report["rows"][-1]["busy"] = True
            print(f"{ndt:>5g} {bs[0]['dt']:>9.3g} {cores:>5} {bs[0]['n_grains']:>7} {args.steps:>6} "
                  f"{b_ps:>20.3g} {l_ps:>19.3g} {ratio:>15.2f}{spread}{' *' if busy else ''}", flush=True)
    if any(r.get("busy") for r in report["rows"]):
        print("* other processes kept more than a quarter of a core busy in the second before a "
              "timing of this point: the machine was not idle, the numbers are not clean")
    lmpdrum.atomic_json(args.json, report)
    print(f"\nwritten: {args.json} (LAMMPS logs and decks in {workdir})")
    return 0 if check_ok else 1


if __name__ == "__main__":
    sys.exit(main())
