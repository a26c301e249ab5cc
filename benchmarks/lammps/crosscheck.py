"""Cross-check against LAMMPS: the same drum, the same settled beds, the same analysis.

    python benchmarks/lammps/crosscheck.py [--scenes main resolved] [--seeds 1 2 3 4] [--jobs 2]
        [--grains 3000] [--revolutions 30] [--resolved-grains 300] [--resolved-revolutions 1]
        [--out results/crosscheck]

Method (docs/crosscheck.md):
- Scenes. "main": drum radius 4.8 cm, 20 % fill, `--grains` grains (the drum length that holds
  them), `--revolutions` revolutions at dt = t_c/--dt-fraction. "resolved": the same drum
  radius and fill with few grains and a short run, where LAMMPS can also afford a time step that
  resolves its explicit friction: dt = --resolved-dt-factor * m_t/gamma_t (m_t = m_S/7 with
  spin: the S-S contact), far below the stability bound 2 m_t/gamma_t of the viscous branch.
- Per seed one bed, settled by bandsim (runner.prepare), from which every variant starts:
  bandsim (implicit friction), bandsim_explicit (`friction_solver: explicit`), lammps
  (in.drum.template), lammps_resolved (LAMMPS at the resolved dt), bandsim_resolved (bandsim at
  it) and others listed by --variants / --resolved-variants (lammps_unclipped: no limit_damping).
- Every variant writes one run file in bandsim's schema (docs/schema.md), sampled by bandsim's
  Recorder every sample (0.1 revolution); for LAMMPS from a dump of positions, velocities and spins.
- Compared, per scene, between variants, as means over seeds with 95 % confidence intervals
  (Student t), and as the difference of two means (Welch): Delta_seg(t) sample by sample and
  over the late window, c_s(z)/cbar_s in the slices next to the caps, the number share of small
  beads among those within R_L of a cap (a mixed bed: 8/9), the dynamic angle of repose, the
  radial index and the kinetic energy (window averages). Window: the last half of the run
  (--window-start).
- Output under --out: the run files, summary.csv (per variant), comparisons.csv (per pair of
  variants), delta_seg_series.csv, cap_profile.csv, per_run.csv (every run's numbers),
  crosscheck.json (all of it, with the options and versions), and the table printed.

The jobs, one file each: this command line; crosscheck_plan.py (scenes, variants, configs,
paths); crosscheck_runs.py (beds and runs in child processes); crosscheck_lammps.py (a LAMMPS run
and its dump as a run file); crosscheck_stats.py (intervals); crosscheck_analysis.py (the tables).

Runs that exist are not rerun (--force reruns them); --analyze-only reads what exists.
A tiny try (a couple of minutes): --grains 300 --revolutions 0.2 --resolved-grains 200
--resolved-revolutions 0.05 --sample-every 0.05 --seeds 1 2 --out results/crosscheck_tiny
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lmpdrum  # noqa: E402
from crosscheck_analysis import analyze, print_tables  # noqa: E402
from crosscheck_plan import VARIANTS, plan, resolved_dt, scene_config, scenes_of, uses_lammps  # noqa: E402
from crosscheck_runs import make_bed, make_run, start_check  # noqa: E402


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", nargs="+", default=["main", "resolved"], choices=["main", "resolved"])
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4])
    p.add_argument("--jobs", type=int, default=2, help="runs at a time, each on one core (default 2)")
    p.add_argument("--grains", type=int, default=3000, help="main scene: grains (default 3000)")
    p.add_argument("--revolutions", type=float, default=30.0, help="main scene (default 30)")
    p.add_argument("--variants", nargs="+", default=["bandsim", "bandsim_explicit", "lammps"],
                   choices=sorted(VARIANTS), help="main scene (default bandsim bandsim_explicit lammps)")
    p.add_argument("--resolved-grains", type=int, default=300, help="resolved scene (default 300)")
    p.add_argument("--resolved-revolutions", type=float, default=1.0, help="resolved scene (default 1)")
    p.add_argument("--resolved-variants", nargs="+", choices=sorted(VARIANTS),
                   default=["bandsim", "bandsim_explicit", "lammps", "lammps_resolved",
                            "bandsim_resolved"],
                   help="resolved scene (default: these five)")
    p.add_argument("--resolved-dt-factor", type=float, default=0.5,
                   help="resolved dt = factor * m_t/gamma_t of the S-S contact (default 0.5: 4.1e-7 s)")
    p.add_argument("--drum-radius", type=float, default=0.048, help="m (default 0.048)")
    p.add_argument("--fill", type=float, default=0.20, help="fill fraction (default 0.20)")
    p.add_argument("--dt-fraction", type=float, default=30.0, help="dt = t_c/N (default 30, the paper's)")
    p.add_argument("--mu-ss", type=float, default=0.5)
    p.add_argument("--mu-ll", type=float, default=0.5)
    p.add_argument("--mu-sw", type=float, default=0.5)
    p.add_argument("--mu-lw", type=float, default=0.5)
    p.add_argument("--sample-every", type=float, default=0.1, help="revolutions (default 0.1)")
    p.add_argument("--slice-width", type=float, default=0.005, help="m (default 0.005)")
    p.add_argument("--window-start", type=float, default=0.5,
                   help="window averages over rotation >= this fraction of the run (default 0.5)")
    p.add_argument("--cap-width", type=float, default=0.03,
                   help="c_s(z) profile over this distance from each cap, m (default 0.03)")
    p.add_argument("--out", type=Path, default=Path("results/crosscheck"))
    p.add_argument("--force", action="store_true", help="rerun runs and beds that exist")
    p.add_argument("--analyze-only", action="store_true")
    p.add_argument("--skip-start-check", action="store_true",
                   help="leave out the drum start check on each scene's first bed")
    return p.parse_args(argv)


def check_args(args) -> list[str]:
    bad = []
    for name, lo in (("jobs", 1), ("grains", 2), ("resolved_grains", 2)):
        if getattr(args, name) < lo:
            bad.append(f"--{name.replace('_', '-')} = {getattr(args, name)} must be >= {lo}")
    for name in ("revolutions", "resolved_revolutions", "resolved_dt_factor", "sample_every",
                 "slice_width", "cap_width"):
        if not getattr(args, name) > 0:
            bad.append(f"--{name.replace('_', '-')} = {getattr(args, name)} must be > 0")
    if not 0 <= args.window_start < 1:
        bad.append(f"--window-start = {args.window_start} must be in [0, 1)")
    for name in ("revolutions", "resolved_revolutions"):
        if getattr(args, name) < args.sample_every:
            bad.append(f"--{name.replace('_', '-')} = {getattr(args, name)} is shorter than one "
                       f"sample (--sample-every = {args.sample_every})")
    return bad


def describe_scenes(args, scenes) -> str | None:
    """Print each scene's drum, grains and time step; an error message when a scene cannot be built."""
    from bandsim.params import ConfigError

    for sc in scenes:
        try:
            cfg = scene_config(args, sc, args.seeds[0])
        except ConfigError as exc:
            opt = "--grains" if sc.name == "main" else "--resolved-grains"
            return f"[{sc.name}] {opt} {sc.grains} with the drum options: {exc}"
        line = (f"[{sc.name}] drum {cfg.resolved.drum_radius * 100:.1f} cm x {cfg.drum_length * 100:.1f} cm, "
                f"{cfg.n_small} S + {cfg.n_large} L grains, {sc.revolutions:g} rev, "
                f"dt = t_c/{cfg.dt_fraction:g} = {cfg.dt:.3g} s")
        if any(VARIANTS[v][2] == "resolved" for v in sc.variants):
            line += f"; resolved dt = {resolved_dt(cfg, args.resolved_dt_factor):.3g} s"
        print(line)
    return None


def run_all(args, scenes, t_start: float) -> tuple[list[dict], dict]:
    """Make the beds, the start checks (where LAMMPS runs) and the runs, --jobs at a time;
    (status of every run, start checks by scene)."""
    results, start_checks = [], {}
    if uses_lammps(scenes):
        info = lmpdrum.ensure_lammps()
        print(f"LAMMPS {info['version']} ({info['lmp']})")
    beds, runs = plan(args, scenes)
    with cf.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for f in cf.as_completed([pool.submit(make_bed, args, sc, seed) for sc, seed in beds]):
            f.result()
        print(f"{len(beds)} beds ready ({time.perf_counter() - t_start:.0f} s)", flush=True)
        if not args.skip_start_check and uses_lammps(scenes):
            for sc in scenes:
                start_checks[sc.name] = start_check(args, sc)
        for f in cf.as_completed([pool.submit(make_run, args, sc, v, seed) for sc, v, seed in runs]):
            r = f.result()
            results.append(r)
            msg = r.get("error", "").splitlines()[:1]
            print(f"[{r['scene']}] {r['variant']} seed {r['seed']}: {r['status']}"
                  + (f" in {r['wall_s']:.0f} s" if "wall_s" in r else "")
                  + (f": {msg[0]}" if msg else ""), flush=True)
    return results, start_checks


def main(argv=None) -> int:
    args = parse(sys.argv[1:] if argv is None else argv)
    bad = check_args(args)
    if bad:
        print("error: " + "; ".join(bad), file=sys.stderr)
        return 2
    scenes = scenes_of(args)
    error = describe_scenes(args, scenes)
    if error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    results, start_checks = ([], {}) if args.analyze_only else run_all(args, scenes, t_start)
    frames = analyze(args, scenes)
    print_tables(frames, scenes)
    from bandsim import __version__

    report = dict(bandsim_version=__version__, arguments={k: str(v) if isinstance(v, Path) else v
                                                          for k, v in vars(args).items()},
                  run_status=results, start_checks=start_checks, wall_s=time.perf_counter() - t_start,
                  **{k: df.to_dict(orient="records") for k, df in frames.items() if k != "warnings"},
                  warnings=frames["warnings"])
    lmpdrum.atomic_json(args.out / "crosscheck.json", report)
    print(f"\nwritten under {args.out}: run files, summary.csv, comparisons.csv, "
          f"delta_seg_series.csv, cap_profile.csv, per_run.csv, crosscheck.json")
    return 1 if any(r["status"] == "failed" for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
