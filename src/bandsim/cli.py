"""The ``bandsim`` command: run, record, collide, bench, params, analyze, merging, coremap, export, paper, docs, keep.

Exit statuses: 0 success; 2 invalid input (a configuration or argument error, and only those);
3 the engine stopped the simulation (NaN, grain out of the drum, overlap beyond the bound; the
samples so far are in OUTPUT.partial.nc and the message says how to go on); 4 the bed did not
settle; 5 a checkpoint could not be written or belongs to another config; 75 interrupted by
SIGTERM/SIGINT after writing a checkpoint (run the same command again to resume). Any other
error is a bug: it ends with a traceback (exit 1).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys

# The engine is imported inside each command, so that `bandsim --help` and `bandsim analyze`
# start without Numba. Exit statuses: bandsim.command.exit_status.


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2, sort_keys=True))


def cmd_run(args) -> int:
    from .command import StopOnSignal
    from .params import RunConfig
    from .runner import run_to_file
    from .threads import slurm_threads

    cfg = RunConfig.from_yaml(args.config)
    threads = args.threads if args.threads is not None else slurm_threads()
    runtime = {k: v for k, v in (("max_overlap", args.max_overlap),
                                 ("checkpoint_every_rev", args.checkpoint_every_rev)) if v is not None}
    with StopOnSignal() as stop:
        ds = run_to_file(cfg, args.output, threads=threads, checkpoint_dir=args.checkpoint_dir,
                         fresh=args.fresh, should_stop=stop, runtime=runtime)
    print(f"wrote {args.output}: {ds.attrs['n_small']} small + {ds.attrs['n_large']} large grains, "
          f"{float(ds.rotation[-1]):.2f} revolutions, {ds.attrs['particle_steps_per_s']:.3g} particle-steps/s",
          file=sys.stderr)
    return 0


def cmd_record(args) -> int:
    from .params import RunConfig
    from .record import record_of_checkpoint
    from .store import write_netcdf

    ds = record_of_checkpoint(RunConfig.from_yaml(args.config), args.checkpoint_dir, snapshots=not args.no_snapshots)
    write_netcdf(ds, args.output)
    print(f"wrote {args.output}: {ds.attrs['stop_reason']} ({ds.sizes['time']} samples, complete = 0)", file=sys.stderr)
    return 0


def cmd_collide(args) -> int:
    from .collide import collide
    from .params import ArgumentError, RunConfig

    cfg = RunConfig.from_yaml(args.config) if args.config else RunConfig()
    try:
        res = collide(args.pair, args.speed, args.angle, args.spin, args.dt_fraction, cfg)
    except ValueError as exc:  # collide checks its arguments before it computes anything
        raise ArgumentError(str(exc)) from None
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
    from .threads import check_threads

    check_threads(cfg.threads)
    if args.profile:
        from .bench import format_profile, profile

        res = profile(cfg, args.steps, flow_rev=args.flow_rev)
        if args.json:
            _print_json(res)
        else:
            print(format_profile(res))
        return 0
    res = bench(cfg, args.steps, flow_rev=args.flow_rev)
    if args.json:
        _print_json(res)
    else:
        print(f"{res['n_grains']} grains, {res['threads']} thread(s): "
              f"{res['particle_steps_per_s']:.3g} particle-steps/s ({res['wall_s']:.2f} s for {res['steps']} steps)")
    return 0


def cmd_params(args) -> int:
    from .params import PARAMETERS, json_schema_properties, markdown_table

    if args.format == "markdown":
        print(markdown_table(), end="")
    elif args.format == "schema":
        _print_json({"type": "object", "additionalProperties": False, "properties": json_schema_properties()})
    else:
        for p in PARAMETERS.values():
            print(f"{p.name:22s} {p.default_text():28s} {p.unit or '-':8s} {p.doc}")
    return 0


def _input_errors(fn, *a, **kw):
    """Run an analysis call; an unreadable run file or a bad window is input (exit 2)."""
    from .analysis import RunFileError
    from .params import ArgumentError

    try:
        return fn(*a, **kw)
    except (RunFileError, ValueError) as exc:  # the analysis checks its input before computing
        raise ArgumentError(str(exc)) from None


def cmd_analyze(args) -> int:
    from .analysis import analyze_file

    window = None if args.from_rev is None and args.to_rev is None else (args.from_rev, args.to_rev)
    res = _input_errors(analyze_file, args.run, window=window)
    if args.control:
        res["comparative"] = _input_errors(_comparative, args.run, args.control, window)
    if args.json:
        _print_json(res)
    else:
        for k, v in res.items():
            if k not in ("params", "band_motion", "radial_core_per_l_band", "bands", "band_fluctuations",
                         "neighbour_fluctuations"):
                print(f"{k:36s} {v}")
    return 0


def _comparative(run, controls, window) -> dict:
    """The comparative oscillation test of ``run`` against its equal-friction control runs
    (``bandsim.analysis.comparative_test``): the halves, the band positions and the band widths
    at periods of 2-5 rev, each run over its own window before merging (or ``window`` for all),
    each component's call and the combined call (Holm over the components), 1 %."""
    from .analysis import open_run
    from .analysis.comparative import COMPONENTS, comparative_test

    runs = [open_run(run)] + [open_run(c) for c in controls]
    windows = None if window is None else [window] * len(runs)
    res = comparative_test(runs[:1], runs[1:], windows=windows)
    out = {c: {k: res[c].get(k) for k in ("ratio", "ci_low", "ci_high", "p_value", "p_holm", "significant",
                                            "tau2")} for c in COMPONENTS}
    out["combined"] = res["combined"]
    out.update(periods_rev=res["periods_rev"], windows_rev=res["windows_rev"], level=0.01)
    return out


def cmd_merging(args) -> int:
    from .analysis import merging_shares, open_run

    res = _input_errors(lambda: merging_shares(open_run(args.run), args.t0, args.t1))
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


def cmd_coremap(args) -> int:
    from .analysis import core_map, open_run
    from .plots import plot_core_map

    maps = _input_errors(lambda: core_map(open_run(args.run), args.at, span_rev=args.span))
    plot_core_map(maps, args.output, title=f"{args.run}: small beads' share over the cross-section, by kind of band")
    print(f"wrote {args.output}; index 1 - <r>_S/<r>_L pooled over each kind of band's slices "
          f"(bed's S volume share {maps.attrs['bed_s_share']:.3f}):")
    for t in maps["time"].values:
        m = maps.sel(time=t)
        cells = "  ".join(f"{b}-bands ({int(m['n_slices'].sel(band=b))} slices): {float(m['core_index'].sel(band=b)):+.3f}"
                          for b in maps["band"].values)
        print(f"  {t:g} rev (snapshots {float(m['snapshot_rev_from']):g}-{float(m['snapshot_rev_to']):g}): {cells}"
              + ("" if bool(m["banded"]) else "  (bed called mixed)"))
    return 0


def cmd_export(args) -> int:
    from .analysis import open_run
    from .export import FORMATS, export_snapshots

    ds = _input_errors(open_run, args.run)
    written = _input_errors(export_snapshots, ds, args.output, snapshot=args.snapshot, all_snapshots=args.all,
                            bands=args.bands, name=args.run)
    kind = FORMATS[written[0].suffix.lower()]
    n = int(ds.sizes["grain"])
    print(f"wrote {written[0]} ({kind}): {n} grains" + (f", {len(written) - 1} snapshot files beside it"
                                                        if len(written) > 1 else ""), file=sys.stderr)
    return 0


def cmd_paper(args) -> int:
    from .paper.make import make

    from .params import ArgumentError

    try:
        record = _input_errors(lambda: make(args.kind, args.runs, args.out, args.figures, tables=not args.records_only))
    except FileNotFoundError as exc:  # a run the kind needs is in none of the folders: bad input
        raise ArgumentError(str(exc)) from None
    print(f"bandsim paper {args.kind}: {len(record)} records written to {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="bandsim", description=__doc__.splitlines()[0])
    from . import __version__

    p.add_argument("--version", action="version", version=f"bandsim {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run one simulation from a YAML config and write its netCDF file")
    r.add_argument("config", help="YAML run configuration (keys: docs/parameters.md, `bandsim params`)")
    r.add_argument("-o", "--output", required=True, help="output netCDF file (.nc)")
    r.add_argument("--checkpoint-dir", help="where checkpoints go (default: OUTPUT.checkpoint/ beside the "
                   "output); a checkpoint there is resumed")
    r.add_argument("--fresh", action="store_true", help="discard any checkpoint and start over")
    r.add_argument("--threads", type=int,
                   help="Numba threads (overrides the config; default inside SLURM: SLURM_CPUS_PER_TASK)")
    r.add_argument("--max-overlap", type=float, metavar="FRACTION",
                   help="overlap bound, a fraction of the smaller radius (overrides the config; changes no "
                   "result bit, so a stopped run resumes with it)")
    r.add_argument("--checkpoint-every-rev", type=float, metavar="REV",
                   help="checkpoint interval in revolutions (overrides the config; changes no result bit)")
    r.set_defaults(func=cmd_run)

    rec = sub.add_parser("record", help="the record so far of a running or stopped run, from its newest "
                         "checkpoint (complete = 0)")
    rec.add_argument("config", help="the run's YAML configuration")
    rec.add_argument("checkpoint_dir", help="the run's checkpoint folder (bandsim run: OUTPUT.checkpoint/)")
    rec.add_argument("-o", "--output", required=True, help="netCDF file to write (.nc)")
    rec.add_argument("--no-snapshots", action="store_true", help="leave the particle snapshots out")
    rec.set_defaults(func=cmd_record)

    q = sub.add_parser("params", help="the run parameters: key, default, unit, meaning (docs/parameters.md)")
    q.add_argument("--format", choices=["text", "markdown", "schema"], default="text",
                   help="text (default), the markdown table of docs/parameters.md, or the JSON schema")
    q.set_defaults(func=cmd_params)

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
    b.add_argument("--flow-rev", type=float, default=0.5,
                   help="revolutions turned, untimed, before timing, so that the bed flows as in a "
                        "study's run (default 0.5; 0: a bed that has just started turning)")
    b.add_argument("--profile", action="store_true",
                   help="time each part of a step (pairs, friction, walls, kick-drift, rebuild, sampling)")
    b.add_argument("--config", help="time this run config instead")
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=cmd_bench)

    a = sub.add_parser("analyze", help="segregation, bands and oscillations of a run file (docs/analysis.md)")
    a.add_argument("run", help="run netCDF file")
    a.add_argument("--from", dest="from_rev", type=float, default=None, metavar="REV",
                   help="start of the window of the time-resolved tests (revolutions; default, with --to "
                        "unset too: the run's window before its first merging, from where its band pattern forms)")
    a.add_argument("--to", dest="to_rev", type=float, default=None, metavar="REV",
                   help="end of that window (revolutions; default: the end of the record, or with --from unset "
                        "too the last band-count window before the first merging)")
    a.add_argument("--control", nargs="+", metavar="RUN", default=None,
                   help="equal-friction control run file(s) of the same drum: adds the comparative "
                        "oscillation test (the run's halves, band positions and band widths against the "
                        "controls', docs/analysis.md)")
    a.add_argument("--json", action="store_true", help="print JSON")
    a.set_defaults(func=cmd_analyze)

    m = sub.add_parser("merging", help="where the grains of each band at t0 went (particle snapshots; paper Fig. 5)")
    m.add_argument("run", help="run netCDF file with particle snapshots (snapshot_revolutions)")
    m.add_argument("--t0", type=float, required=True, metavar="REV", help="revolution of the initial bands")
    m.add_argument("--t1", type=float, default=None, metavar="REV", help="revolution of the final bands "
                   "(default: the last snapshot)")
    m.add_argument("--json", action="store_true", help="print JSON")
    m.set_defaults(func=cmd_merging)

    k = sub.add_parser("coremap", help="small beads' share over the cross-section in the L- and S-band slices "
                       "(particle snapshots): the radial core")
    k.add_argument("run", help="run netCDF file with particle snapshots (snapshot_revolutions)")
    k.add_argument("--at", type=float, nargs="+", default=[5.0, 20.0, 40.0], metavar="REV",
                   help="revolutions of the maps (default 5 20 40)")
    k.add_argument("--span", type=float, default=2.5, metavar="REV",
                   help="average the snapshots within this many revolutions of each (default 2.5)")
    k.add_argument("-o", "--output", required=True, help="figure to write (PNG)")
    k.set_defaults(func=cmd_coremap)

    from .paper import KINDS

    pp = sub.add_parser("paper", help="the paper's reproduction of one kind from its run files: records, tables "
                        "and figures (docs/reproduction.md)")
    pp.add_argument("kind", choices=KINDS, help="which reproduction (bandsim.paper.make)")
    pp.add_argument("--runs", nargs="+", required=True, metavar="FOLDER",
                    help="folders with the run files, first match wins: a study's results (runs/<id>/cs.nc) "
                         "or kept files (<id>.nc)")
    pp.add_argument("--out", required=True, help="folder of the records and tables")
    pp.add_argument("--figures", help="folder of the figures (default: --out)")
    pp.add_argument("--records-only", action="store_true",
                    help="write the records (JSON, maps) but not the tables (<kind>.md): the kept records of docs/data")
    pp.set_defaults(func=cmd_paper)

    x = sub.add_parser("export", help="particle snapshots for OVITO (.dump) or ParaView (.vtu, .pvd): id, "
                       "species, radius (and band) of every grain")
    x.add_argument("run", help="run netCDF file with particle snapshots (snapshot_revolutions)")
    x.add_argument("-o", "--output", required=True,
                   help="file to write; its suffix gives the format: .vtu (one snapshot, ParaView), .pvd "
                        "(ParaView time series: one NAME_0000.vtu per snapshot beside it), .dump (LAMMPS "
                        "text dump, one frame per snapshot: OVITO)")
    which = x.add_mutually_exclusive_group()
    which.add_argument("--snapshot", type=int, default=None, metavar="K",
                       help="snapshot index, 0 the first, -1 the last (default: the last; a .pvd: all)")
    which.add_argument("--all", action="store_true", help="every snapshot (.pvd or .dump)")
    x.add_argument("--bands", action="store_true",
                   help="add each grain's band at the snapshot (index from the left cap, -1 none: the analysis's "
                        "bands of that snapshot; its test's calibration costs seconds to minutes, once)")
    x.set_defaults(func=cmd_export)

    for name, text in PASSED_ON.items():  # their own parsers (main() passes the arguments on)
        sub.add_parser(name, help=text, add_help=False)
    return p


# commands whose arguments bandsim.paper.<name>.main parses
PASSED_ON = {"docs": "check (--check) or rewrite (--write) every docs table from the kept files (make docs)",
             "keep": "keep a study's run files without snapshots under docs/data/"}


def main(argv=None) -> int:
    from .command import exit_status

    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in PASSED_ON:
        return importlib.import_module(f"bandsim.paper.{argv[0]}").main(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except Exception as exc:
        code, message = exit_status(exc)
        if code is None:
            raise
        print(f"bandsim: {message}", file=sys.stderr)
        return code


if __name__ == "__main__":
    sys.exit(main())
