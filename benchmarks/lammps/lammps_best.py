"""LAMMPS at its best beside bandsim: the study's step (dt = t_c/10) on one flowing bed of run B's drum.

    python benchmarks/lammps/lammps_best.py [--grains 13000] [--dt-fraction 10] [--cores 1 2]
        [--repeats 3] [--flow-rev 0.5] [--json results/lammps/lammps_best.json]

The peer benchmark (peer_benchmark.py) times LAMMPS with one set-up: the paper's law in
`pair_style granular`, the drum as a rotating region (`fix wall/gran/region`, end caps included)
and bandsim's skin. This script times the LAMMPS set-ups a LAMMPS user would try to go faster,
from one bed, against bandsim on the same bed and machine:

- ``region_skin<f>``: the region walls with the neighbour skin f R_S (f = 0.4, bandsim's; 0.8;
  1.2), `neigh_modify delay 0 every 1 check yes` (the check is one pass over the atoms; LAMMPS
  rebuilds only when a grain has moved half the skin, as bandsim does).
- ``wallgran``: the drum's walls as `fix wall/gran` primitives, one zcylinder and one zplane pair
  per species, at rest: timed for its Modify stage (walls and integration) only. These primitives
  cannot be the turning drum in this LAMMPS version. A zplane's `shear` is a translation, so the
  caps cannot turn. A zcylinder's `shear y v` is meant as a turning wall, but fix_wall_gran.cpp
  adds each grain's wall velocity to the one before it (`vwall[0] += vshear*x[i][1]/delxy` inside
  the loop over atoms, vwall set once per step): one grain alone is dragged as expected, a bed of
  them gains energy until it flies apart (measured: kinetic energy x7 in 200 steps, a rebuild
  every 1.4 steps). So the turning drum needs the region walls.
- ``granhooke``: `pair_style gran/hooke` (one set of constants for every pair, no history) with
  the region walls: not the paper's law, timed for its Pair stage only, LAMMPS's simplest granular
  pair loop against bandsim's pair pass on the same bed.

bandsim is timed beside them (``bandsim``, its caps turning, as the region's). Every timing
runs in its own process, `warmup` steps then `steps` timed steps; repeats interleave every
set-up and core count. The JSON holds every timing and LAMMPS's per-stage breakdown (Pair,
Neigh, Comm, Modify = walls and integration, Other) of each, also as ns per grain-step per rank;
`--profile` adds bandsim's own stage profile (bandsim.bench.profile) on the same bed, one thread;
`--side-by-side` times two single-thread bandsim runs at once beside one two-thread run (how the
study should use two cores).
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

SKINS = (0.4, 0.8, 1.2)  # R_S
STAGES = ("Pair", "Neigh", "Comm", "Output", "Modify", "Other")


# ---- the parts that run in their own process -------------------------------------------------
def flowing_bed_main(args) -> int:
    from bandsim.bench import bench_config, rotating_bed

    cfg = bench_config(args.grains, threads=1, dt_fraction=args.dt_fraction)
    t0 = time.perf_counter()
    system, _ = rotating_bed(cfg, warmup=0, flow_rev=args.flow_rev)
    lmpdrum.save_bed(args.bed, lmpdrum.bed_from_system(system), cfg, flow_rev=args.flow_rev,
                     setup_wall_s=time.perf_counter() - t0, rebuilds=int(system.rebuilds))
    print(json.dumps(dict(n_grains=system.n, wall_s=time.perf_counter() - t0)))
    return 0


def _system(args):
    from bandsim.params import RunConfig
    from bandsim.system import System

    bed, cfg_dict, _ = lmpdrum.load_bed(args.bed)
    cfg = RunConfig.from_dict(cfg_dict).replace(threads=args.threads, dt_fraction=args.dt_fraction)
    system = System(cfg, bed["pos"], bed["radius"], bed["species"], vel=bed["vel"], omega=bed["omega"])
    system.omega_drum = cfg.omega_drum
    return cfg, system


def bandsim_point_main(args) -> int:
    cfg, system = _system(args)
    system.run(args.warmup)
    r0 = system.rebuilds
    t0 = time.perf_counter()
    system.run(args.steps)
    wall = time.perf_counter() - t0
    print(json.dumps(dict(particle_steps_per_s=system.n * args.steps / wall, wall_s=wall, steps=args.steps,
                          n_grains=system.n, dt=cfg.dt, threads=cfg.threads,
                          steps_per_rebuild=args.steps / max(1, system.rebuilds - r0))))
    return 0


def bandsim_profile_main(args) -> int:
    from bandsim.bench import format_profile, profile

    cfg, system = _system(args)
    p = profile(cfg, steps=args.steps, warmup=args.warmup, system=system)
    print(format_profile(p), file=sys.stderr)
    print(json.dumps(p, default=lmpdrum._json_default))
    return 0


def _children(extras: list[list[str]], threads: int) -> list[dict]:
    """Run each of ``extras`` as a child of this script, all at once; their JSON lines."""
    env = dict(os.environ, NUMBA_NUM_THREADS=str(max(1, threads)))
    cmds = [[sys.executable, str(Path(__file__).resolve())] + e for e in extras]
    procs = [subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env) for c in cmds]
    out = []
    for cmd, proc in zip(cmds, procs, strict=True):
        stdout, stderr = proc.communicate()
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed (exit {proc.returncode}):\n{stderr[-3000:]}")
        out.append(json.loads(stdout.strip().splitlines()[-1]))
    return out


def _child(extra: list[str], threads: int) -> dict:
    return _children([extra], threads)[0]


# ---- the LAMMPS set-ups ------------------------------------------------------------------------
def _replace_line(deck: str, start: str, new_lines: list[str]) -> str:
    """``deck`` with every line that starts with ``start`` dropped and ``new_lines`` put where the
    first of them stood."""
    out, done = [], False
    for line in deck.splitlines():
        if line.startswith(start):
            if not done:
                out += new_lines
                done = True
            continue
        out.append(line)
    if not done:
        raise KeyError(f"no line of the deck starts with {start!r}")
    return "\n".join(out) + "\n"


def wallgran_deck(cfg, deck: str) -> str:
    """The deck's region walls as fix wall/gran primitives at rest (timing only): per species a
    zcylinder and the two zplanes, with the species' wall constants."""
    f = lmpdrum.law_fields(cfg)
    damping = "limit_damping" if " limit_damping" in deck else ""
    lines = []
    for group, key in (("small", "SW"), ("large", "LW")):
        law = (f"granular hooke {f['K_' + key]} {f['ETA_' + key]} tangential linear_nohistory "
               f"{f['X_' + key]} {f['MU_' + key]} damping velocity {damping}").rstrip()
        lines.append(f"fix             cyl_{group} {group} wall/gran {law} zcylinder "
                     f"{lmpdrum._num(cfg.resolved.drum_radius)}")
        lines.append(f"fix             caps_{group} {group} wall/gran {law} zplane 0.0 "
                     f"{lmpdrum._num(cfg.drum_length)}")
    deck = _replace_line(deck, "region          drum", [])
    deck = _replace_line(deck, "variable        theta", [])
    return _replace_line(deck, "fix             wall_", lines)


def granhooke_deck(cfg, deck: str) -> str:
    """pair_style gran/hooke with the S-S pair's constants for every pair (timing only)."""
    table = cfg.pair_table()["SS"]
    m_eff = 0.5 * cfg.density * 4.0 / 3.0 * 3.141592653589793 * cfg.resolved.r_small**3
    gamma_n = table["gamma"] / m_eff  # 1/s: gran/hooke's damping is m_eff gamma_n v_n
    line = (f"pair_style      gran/hooke {lmpdrum._num(table['k'])} NULL {lmpdrum._num(gamma_n)} "
            f"NULL {lmpdrum._num(cfg.mu_ss)} 1")
    deck = _replace_line(deck, "pair_coeff", ["pair_coeff      * *"])
    return _replace_line(deck, "pair_style", [line])


def setups(cfg) -> dict:
    """name -> (deck transform, skin in R_S, whether it is the drum's physics)."""
    out = {f"region_skin{s:g}": (None, s, True) for s in SKINS}
    out["wallgran"] = (wallgran_deck, 0.4, False)
    out["granhooke"] = (granhooke_deck, 0.4, False)
    return out


def lammps_point(cfg, data_file: Path, workdir: Path, name: str, transform, skin_rs: float, cores: int,
                 dt_fraction: float, warmup: int, steps: int, tag: str) -> dict:
    dt = cfg.collision_time / dt_fraction
    deck = lmpdrum.render_deck(cfg, data_file.name, lmpdrum.benchmark_output(warmup, steps), nproc=cores,
                               dt=dt, skin=skin_rs * cfg.resolved.r_small)
    if transform is not None:
        deck = transform(cfg, deck)
    log = lmpdrum.run_lammps(deck, workdir, f"{name}_np{cores}{tag}", nproc=cores)
    timed = lmpdrum.loop_times(log)[-1]
    if timed["steps"] != steps or timed["atoms"] != cfg.n_small + cfg.n_large:
        raise lmpdrum.LammpsError(f"{name}: unexpected timed run: {timed}")
    pct = lmpdrum.time_breakdown(log)
    per = timed["wall_s"] * cores / (timed["atoms"] * steps) * 1e9  # ns per grain-step per rank
    neigh = [int(x) for x in _neighbour_builds(log)]
    return dict(timed, setup=name, cores=cores, breakdown_percent=pct,
                ns_per_grain_step_per_rank={k: per * v / 100.0 for k, v in pct.items()},
                ns_per_grain_step_per_rank_total=per,
                steps_per_rebuild=steps / neigh[-1] if neigh and neigh[-1] > 0 else None)


def _neighbour_builds(log: str):
    """The `Neighbor list builds = N` of each run of the log."""
    return [line.split("=")[1].strip() for line in log.splitlines() if line.startswith("Neighbor list builds")]


# ---- the benchmark ---------------------------------------------------------------------------
def _median_row(timings: list[dict]) -> dict:
    ps = [t["particle_steps_per_s"] for t in timings]
    row = dict(median=statistics.median(ps), low=min(ps), high=max(ps), n=len(ps))
    if "ns_per_grain_step_per_rank" in timings[0]:
        row["ns_per_grain_step_per_rank"] = {
            k: statistics.median(t["ns_per_grain_step_per_rank"].get(k, 0.0) for t in timings) for k in STAGES}
        row["ns_per_grain_step_per_rank_total"] = statistics.median(
            t["ns_per_grain_step_per_rank_total"] for t in timings)
    spr = [t["steps_per_rebuild"] for t in timings if t.get("steps_per_rebuild")]
    row["steps_per_rebuild"] = statistics.median(spr) if spr else None
    return row


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--grains", type=int, default=13000, help="grains (default 13000: run B)")
    p.add_argument("--dt-fraction", type=float, default=10.0, help="N_dt of dt = t_c/N_dt (default 10)")
    p.add_argument("--steps", type=int, default=2000, help="timed steps (default 2000)")
    p.add_argument("--warmup", type=int, default=200, help="steps before timing (default 200)")
    p.add_argument("--cores", type=int, nargs="+", default=[1, 2], help="threads / MPI ranks (default 1 2)")
    p.add_argument("--repeats", type=int, default=3, help="interleaved repeats (default 3)")
    p.add_argument("--flow-rev", type=float, default=0.5,
                   help="revolutions bandsim turns the settled bed before it is written (default 0.5)")
    p.add_argument("--only", nargs="+", default=None, help="the set-ups to time (default: all)")
    p.add_argument("--profile", action="store_true", help="also bandsim's stage profile (1 thread)")
    p.add_argument("--side-by-side", action="store_true",
                   help="with 2 cores, also two single-thread bandsim runs at once (the study's default)")
    p.add_argument("--workdir", default="results/lammps/lammps_best")
    p.add_argument("--json", default="results/lammps/lammps_best.json")
    p.add_argument("--_bed", dest="bed", help=argparse.SUPPRESS)
    p.add_argument("--_flowing-bed", dest="flowing_bed", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--_bandsim-point", dest="bandsim_point", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--_bandsim-profile", dest="bandsim_profile", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--_threads", dest="threads", type=int, default=1, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    problems = [f"--{k} = {v} must be >= {lo}" for k, v, lo in
                (("grains", args.grains, 2), ("steps", args.steps, 1), ("warmup", args.warmup, 0),
                 ("repeats", args.repeats, 1), ("dt-fraction", args.dt_fraction, 5))
                if v < lo]
    problems += [f"--cores = {c} must be >= 1" for c in args.cores if c < 1]
    if problems:
        print("error: " + "; ".join(problems), file=sys.stderr)
        return 2
    if args.flowing_bed:
        return flowing_bed_main(args)
    if args.bandsim_point:
        return bandsim_point_main(args)
    if args.bandsim_profile:
        return bandsim_profile_main(args)

    from bandsim import __version__ as bandsim_version
    from bandsim.bench import bench_config

    cfg = bench_config(args.grains, dt_fraction=args.dt_fraction)
    all_setups = setups(cfg)
    chosen = args.only or list(all_setups)
    unknown = [s for s in chosen if s not in all_setups]
    if unknown:
        print(f"error: --only {' '.join(unknown)}: allowed {', '.join(all_setups)}", file=sys.stderr)
        return 2
    info = lmpdrum.ensure_lammps()
    workdir = Path(args.workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    bed_path = workdir / "bed.npz"
    print(f"LAMMPS {info['version']}; bandsim {bandsim_version}; {args.grains} grains, dt = t_c/"
          f"{args.dt_fraction:g}; the bed turned {args.flow_rev:g} rev by bandsim ...", flush=True)
    _child(["--_flowing-bed", "--_bed", str(bed_path), "--grains", str(args.grains),
            "--dt-fraction", str(args.dt_fraction), "--flow-rev", str(args.flow_rev)], max(args.cores))
    bed, _, bed_meta = lmpdrum.load_bed(bed_path)
    data_file = lmpdrum.write_data(workdir / "bed.data", bed, cfg, title=f"bandsim flowing bed, {args.grains} grains")
    def point(threads: int) -> list[str]:
        return ["--_bandsim-point", "--_bed", str(bed_path), "--_threads", str(threads), "--dt-fraction",
                str(args.dt_fraction), "--steps", str(args.steps), "--warmup", str(args.warmup)]

    timings: dict[tuple[str, int], list[dict]] = {}
    for rep in range(args.repeats):
        for cores in args.cores:
            t = _child(point(cores), cores)
            timings.setdefault(("bandsim", cores), []).append(t)
            print(f"  repeat {rep + 1}: {'bandsim':>22} {cores} core(s) {t['particle_steps_per_s']:.3g} p-steps/s",
                  flush=True)
            if args.side_by_side and cores == 2:
                # the study's way of using 2 cores: two single-thread runs at once, each timed
                pair = _children([point(1), point(1)], 1)
                both = dict(particle_steps_per_s=sum(x["particle_steps_per_s"] for x in pair), runs=pair,
                            steps_per_rebuild=statistics.mean(x["steps_per_rebuild"] for x in pair))
                timings.setdefault(("bandsim_2x1_side_by_side", 2), []).append(both)
                print(f"  repeat {rep + 1}: {'bandsim 2 x 1 thread':>22} 2 core(s) "
                      + " + ".join(f"{x['particle_steps_per_s']:.3g}" for x in pair) + " p-steps/s", flush=True)
            for name in chosen:
                transform, skin, _ = all_setups[name]
                t = lammps_point(cfg, data_file, workdir, name, transform, skin, cores, args.dt_fraction,
                                 args.warmup, args.steps, tag=f"_r{rep}")
                timings.setdefault((name, cores), []).append(t)
                print(f"  repeat {rep + 1}: {name:>22} {cores} core(s) {t['particle_steps_per_s']:.3g} p-steps/s"
                      f" (Pair {t['ns_per_grain_step_per_rank'].get('Pair', 0):.0f} ns)", flush=True)
    rows = [dict(setup=k[0], cores=k[1], **_median_row(v)) for k, v in timings.items()]
    report = dict(lammps=info, bandsim_version=bandsim_version, machine=platform.platform(),
                  cpus=os.cpu_count(), grains=args.grains, dt_fraction=args.dt_fraction, dt=cfg.collision_time / args.dt_fraction,
                  steps=args.steps, warmup=args.warmup, repeats=args.repeats, bed=bed_meta,
                  config=cfg.resolved.to_dict(), rows=rows,
                  drum_physics={k: v[2] for k, v in all_setups.items() if k in chosen},
                  timings=[dict(setup=k[0], cores=k[1], runs=v) for k, v in timings.items()])
    if args.profile:
        report["bandsim_profile"] = _child(["--_bandsim-profile", "--_bed", str(bed_path), "--_threads", "1",
                                            "--dt-fraction", str(args.dt_fraction), "--steps", str(args.steps),
                                            "--warmup", str(args.warmup)], 1)
    print(f"\n{'set-up':>26} {'cores':>5} {'p-steps/s (median, range)':>34} {'steps/rebuild':>13}  "
          "ns per grain-step per rank: Pair Neigh Modify Comm Other")
    for r in sorted(rows, key=lambda r: (r["cores"], r["setup"])):
        ns = r.get("ns_per_grain_step_per_rank")
        stages = " ".join(f"{ns[k]:5.0f}" for k in ("Pair", "Neigh", "Modify", "Comm", "Other")) if ns else ""
        spr = f"{r['steps_per_rebuild']:.1f}" if r.get("steps_per_rebuild") else "-"
        print(f"{r['setup']:>26} {r['cores']:>5} {r['median']:>12.3g} ({r['low']:.3g}-{r['high']:.3g}) "
              f"{spr:>13}  {stages}")
    lmpdrum.atomic_json(args.json, report)
    print(f"\nwritten: {args.json} (decks and logs in {workdir})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
