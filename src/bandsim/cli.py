"""The ``bandsim`` command: run, collide, bench, analyze, merging.

Exit statuses: 0 success; 2 invalid input (config, arguments); 3 the simulation became
unphysical (NaN, grain out of the drum, overlap beyond bound); 4 the bed did not settle;
5 a checkpoint could not be written or belongs to another config; 75 interrupted by
SIGTERM/SIGINT after writing a checkpoint (run the same command again to resume).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

EXIT_INPUT = 2
EXIT_UNPHYSICAL = 3
EXIT_FILL = 4
EXIT_CHECKPOINT = 5
EXIT_INTERRUPTED = 75  # EX_TEMPFAIL: rerun to resume


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2, sort_keys=True))


def _fail(msg: str, code: int) -> int:
    print(f"bandsim: error: {msg}", file=sys.stderr)
    return code


def _slurm_threads() -> int | None:
    """Inside a SLURM job the thread count follows the job's CPU allocation."""
    import os

    value = os.environ.get("SLURM_CPUS_PER_TASK")
    if not value:
        return None
    try:
        return max(1, int(value))
    except ValueError:
        raise ValueError(f"SLURM_CPUS_PER_TASK = {value!r} is not an integer") from None


class _StopFlag:
    """Turns SIGTERM / SIGINT into a polite request: the run checkpoints and exits 75."""

    def __init__(self):
        self.reason = None

    def __call__(self):
        return self.reason

    def _handler(self, signum, frame):
        import signal

        self.reason = f"interrupted by {signal.Signals(signum).name}"

    def installed(self):
        import contextlib
        import signal

        @contextlib.contextmanager
        def cm():
            old = {s: signal.signal(s, self._handler) for s in (signal.SIGTERM, signal.SIGINT)}
            try:
                yield self
            finally:
                for s, h in old.items():
                    signal.signal(s, h)

        return cm()


def cmd_run(args) -> int:
    from .params import RunConfig
    from .runner import simulate
    from .store import write_netcdf

    cfg = RunConfig.from_yaml(args.config)
    threads = args.threads if args.threads is not None else _slurm_threads()
    if threads is not None:
        cfg = cfg.replace(threads=threads)
    out = Path(args.output)
    if out.suffix != ".nc":
        raise ValueError(f"-o {out}: the output must be a netCDF file ending in .nc")
    ckdir = Path(args.checkpoint_dir) if args.checkpoint_dir else out.with_name(out.name + ".checkpoint")
    stop = _StopFlag()
    with stop.installed():
        ds = simulate(cfg, checkpoint_dir=ckdir, fresh=args.fresh, should_stop=stop)
    write_netcdf(ds, out)
    from .checkpoint import clear

    clear(ckdir)
    try:
        ckdir.rmdir()
    except OSError:
        pass
    print(f"wrote {out}: {ds.attrs['n_small']} small + {ds.attrs['n_large']} large grains, "
          f"{float(ds.rotation[-1]):.2f} revolutions, {ds.attrs['particle_steps_per_s']:.3g} particle-steps/s",
          file=sys.stderr)
    return 0


def cmd_collide(args) -> int:
    from .collide import collide
    from .params import RunConfig

    cfg = RunConfig.from_yaml(args.config) if args.config else RunConfig()
    res = collide(args.pair, args.speed, args.angle, args.spin, args.dt_fraction, cfg)
    if args.json:
        _print_json(res)
    else:
        for k, v in res.items():
            print(f"{k:32s} {v}")
    return 0


def cmd_bench(args) -> int:
    from .bench import bench, bench_config
    from .params import RunConfig

    if args.config:
        cfg = RunConfig.from_yaml(args.config)
        if args.threads is not None:
            cfg = cfg.replace(threads=args.threads)
    else:
        extra = {} if args.dt_fraction is None else {"dt_fraction": args.dt_fraction}
        cfg = bench_config(args.grains, threads=args.threads or 1, **extra)
    res = bench(cfg, args.steps)
    if args.json:
        _print_json(res)
    else:
        print(f"{res['n_grains']} grains, {res['threads']} thread(s): "
              f"{res['particle_steps_per_s']:.3g} particle-steps/s ({res['wall_s']:.2f} s for {res['steps']} steps)")
    return 0


def cmd_analyze(args) -> int:
    from .analysis import analyze_file

    window = None if args.from_rev is None and args.to_rev is None else (args.from_rev, args.to_rev)
    res = analyze_file(args.run, window=window)
    if args.json:
        _print_json(res)
    else:
        for k, v in res.items():
            if k not in ("params", "band_motion", "radial_core_per_l_band", "bands"):
                print(f"{k:36s} {v}")
    return 0


def cmd_merging(args) -> int:
    from .analysis import merging_shares, open_run

    res = merging_shares(open_run(args.run), args.t0, args.t1)
    if args.json:
        _print_json(res)
        return 0
    print(f"bands at t0 = {res['t0_rev']:g} rev and t1 = {res['t1_rev']:g} rev (z in cm):")
    for when in ("t0", "t1"):
        print(f"  {when}: " + "  ".join(f"{b['band']}:{b['species']}[{100 * b['z_from_m']:.1f}-{100 * b['z_to_m']:.1f}]"
                                        for b in res[f"bands_{when}"]))
    for sp, grains in (("L", "large"), ("S", "small")):
        print(f"{sp}-bands at t1, share of their {grains} grains from each band at t0:")
        for f in res[sp]["final"]:
            origin = ", ".join(f"band {k}: {100 * v:.1f} %" for k, v in sorted(f["origin"].items()))
            print(f"  band {f['band']} ({f['n_grains']} grains): {origin}")
        for d in res[sp]["disappeared"]:
            print(f"  band {d['band']} at t0 disappeared ({d['n_grains']} grains): {100 * d['to_left']:.1f} % went "
                  f"left, {100 * d['to_right']:.1f} % right, {100 * d['to_other_species']:.1f} % into "
                  f"bands of the other species")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="bandsim", description=__doc__.splitlines()[0])
    from . import __version__

    p.add_argument("--version", action="version", version=f"bandsim {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run one simulation from a YAML config and write its netCDF file")
    r.add_argument("config", help="YAML run configuration (keys: see docs/config.md)")
    r.add_argument("-o", "--output", required=True, help="output netCDF file (.nc)")
    r.add_argument("--checkpoint-dir", help="where checkpoints go (default: OUTPUT.checkpoint/ beside the "
                   "output); a checkpoint there is resumed")
    r.add_argument("--fresh", action="store_true", help="discard any checkpoint and start over")
    r.add_argument("--threads", type=int,
                   help="Numba threads (overrides the config; default inside SLURM: SLURM_CPUS_PER_TASK)")
    r.set_defaults(func=cmd_run)

    c = sub.add_parser("collide", help="one binary or wall impact without gravity, against theory")
    c.add_argument("--pair", required=True, choices=["SS", "SL", "LL", "SW", "LW"])
    c.add_argument("--speed", type=float, required=True, help="approach speed (m/s)")
    c.add_argument("--angle", type=float, default=0.0, help="impact angle from the wall normal (deg)")
    c.add_argument("--spin", type=float, default=0.0, help="initial spin (rad/s), wall impacts")
    c.add_argument("--dt-fraction", type=float, default=None, help="N_dt: dt = t_c / N_dt")
    c.add_argument("--config", help="YAML config for the contact parameters (default: the paper's)")
    c.add_argument("--json", action="store_true", help="print JSON")
    c.set_defaults(func=cmd_collide)

    b = sub.add_parser("bench", help="time the rotating drum (particle-steps per second)")
    b.add_argument("--grains", type=int, default=13000)
    b.add_argument("--steps", type=int, default=2000)
    b.add_argument("--threads", type=int, default=None)
    b.add_argument("--dt-fraction", type=float, default=None)
    b.add_argument("--config", help="time this run config instead")
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=cmd_bench)

    a = sub.add_parser("analyze", help="segregation, bands and oscillations of a run file (docs/analysis.md)")
    a.add_argument("run", help="run netCDF file")
    a.add_argument("--from", dest="from_rev", type=float, default=None, metavar="REV",
                   help="start of the window of the oscillation tests (revolutions; default: after the first "
                        "20 %% of the record)")
    a.add_argument("--to", dest="to_rev", type=float, default=None, metavar="REV",
                   help="end of that window (revolutions; default: the end of the record)")
    a.add_argument("--json", action="store_true", help="print JSON")
    a.set_defaults(func=cmd_analyze)

    m = sub.add_parser("merging", help="where the grains of each band at t0 went (particle snapshots; paper Fig. 5)")
    m.add_argument("run", help="run netCDF file with particle snapshots (snapshot_revolutions)")
    m.add_argument("--t0", type=float, required=True, metavar="REV", help="revolution of the initial bands")
    m.add_argument("--t1", type=float, default=None, metavar="REV", help="revolution of the final bands "
                   "(default: the last snapshot)")
    m.add_argument("--json", action="store_true", help="print JSON")
    m.set_defaults(func=cmd_merging)
    return p


def main(argv=None) -> int:
    from .checkpoint import CheckpointError
    from .fill import FillError
    from .params import ConfigError
    from .runner import Interrupted
    from .system import SimulationError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, ValueError, FileNotFoundError) as exc:
        return _fail(str(exc), EXIT_INPUT)
    except SimulationError as exc:
        return _fail(f"simulation stopped: {exc}; no output was written", EXIT_UNPHYSICAL)
    except FillError as exc:
        return _fail(f"filling failed: {exc}; no output was written", EXIT_FILL)
    except CheckpointError as exc:
        return _fail(f"{exc}; no output was written", EXIT_CHECKPOINT)
    except Interrupted as exc:
        print(f"bandsim: {exc}", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
