"""Throughput of the rotating drum: `bandsim bench` at N ~ 3,000, 13,000 and 50,000 grains,
with 1 and 2 threads, printed as a table (particle-steps per second of the timed rotating phase).

    python benchmarks/throughput.py [--steps 2000] [--grains 3000 13000 50000] [--threads 1 2] [--profile]
        [--dt-fraction N] [--repeats R] [--json FILE]

Each drum size is settled once (on every thread Numba has: untimed, and the thread count
changes no bit), then timed at each thread count in turn on that bed, so the thread counts are
compared on the same grains; the timings never overlap. --profile adds the time per kernel
(`bandsim bench --profile`) on the same beds. --repeats R times every size and thread count R
times, interleaved, and keeps the median repeat with the spread of all. Run it on an otherwise
idle machine.
"""

from __future__ import annotations

import argparse
import json
import sys

from bandsim.params import ConfigError


def _with_range(rows: list[dict], results: list[dict], field: str) -> list[dict]:
    """``rows`` (parts or probes of one profile), each with ``ns_range``: its min and max over ``results``."""
    out = []
    for row in rows:
        values = [q["ns_per_grain_step"] for r in results for q in r.get(field, []) if q["part"] == row["part"]]
        out.append(dict(row, ns_range=[min(values), max(values)]))
    return out


def _median_repeat(results: list[dict], key: str) -> dict:
    """The repeat whose ``key`` is the median (the lower of the two middle ones for an even count),
    with every repeat's ``key`` beside it (``repeats_<key>``); for profiles also each part's range
    over the repeats (``ns_range``)."""
    order = sorted(range(len(results)), key=lambda k: results[k][key])
    mid = dict(results[order[(len(order) - 1) // 2]])
    mid[f"repeats_{key}"] = [r[key] for r in results]
    if "parts" in mid:
        mid["parts"] = _with_range(mid["parts"], results, "parts")
        mid["probes"] = _with_range(mid.get("probes", []), results, "probes")
        mid["repeats_parts_ns_per_grain_step"] = [r["parts_ns_per_grain_step"] for r in results]
    if "in_situ" in mid:
        mid["in_situ_range"] = {k: [min(r["in_situ"][k] for r in results), max(r["in_situ"][k] for r in results)]
                                for k, v in mid["in_situ"].items() if isinstance(v, float)}
    return mid


def bench_size(grains: int, threads: list[int], steps: int, dt_fraction: float | None,
               with_profile: bool, repeats: int = 1) -> tuple[list[dict], list[dict]]:
    """One settled bed of ``grains``, timed (and profiled) at each thread count in turn, ``repeats``
    times over (the thread counts interleaved); each row is the median repeat (``_median_repeat``)."""
    from bandsim import bench

    extra = {} if dt_fraction is None else {"dt_fraction": dt_fraction}
    cfg = bench.bench_config(grains, threads=max(threads), **extra)
    system, setup = bench.rotating_bed(cfg)
    timed = {t: [] for t in threads}
    profiled = {t: [] for t in threads}
    for _ in range(repeats):
        for t in threads:
            c = cfg.replace(threads=t)
            timed[t].append(dict(bench.bench(c, steps, system=system), setup_wall_s=setup))
            if with_profile:
                profiled[t].append(bench.profile(c, steps, system=system))
    rows = [_median_repeat(timed[t], "particle_steps_per_s") if repeats > 1 else timed[t][0] for t in threads]
    profiles = ([_median_repeat(profiled[t], "measured_ns_per_grain_step") if repeats > 1 else profiled[t][0]
                 for t in threads] if with_profile else [])
    return rows, profiles


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--grains", type=int, nargs="+", default=[3000, 13000, 50000])
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--dt-fraction", type=float, default=None)
    p.add_argument("--profile", action="store_true",
                   help="also time each part of a step (bandsim bench --profile) on the same beds")
    p.add_argument("--repeats", type=int, default=1,
                   help="timings per size and thread count, interleaved; each row is the median (default 1)")
    p.add_argument("--json", help="also write the rows to this JSON file")
    args = p.parse_args(argv)
    if args.repeats < 1:
        print(f"throughput.py: --repeats {args.repeats}: allowed >= 1", file=sys.stderr)
        return 2
    rows = []
    print(f"{'grains':>8} {'threads':>7} {'steps':>6} {'dt (s)':>10} {'wall (s)':>9} {'particle-steps/s':>17} {'speed-up':>8}")
    profiles = []
    for n in args.grains:
        base = None
        try:
            size_rows, size_profiles = bench_size(n, args.threads, args.steps, args.dt_fraction, args.profile,
                                                  args.repeats)
        except ConfigError as exc:  # e.g. too few grains for a drum of the paper's radius
            print(f"throughput.py: --grains {n}: {exc}", file=sys.stderr)
            return 2
        profiles += size_profiles
        for t, r in zip(args.threads, size_rows):
            base = base or r["particle_steps_per_s"]
            r["speedup_vs_first"] = r["particle_steps_per_s"] / base
            rows.append(r)
            spread = r.get("repeats_particle_steps_per_s")
            spread = f"  ({min(spread):.3g}-{max(spread):.3g})" if spread else ""
            print(f"{r['n_grains']:>8} {t:>7} {r['steps']:>6} {r['dt']:>10.3g} {r['wall_s']:>9.2f} "
                  f"{r['particle_steps_per_s']:>17.3g} {r['speedup_vs_first']:>8.2f}{spread}", flush=True)
    if args.profile:
        from bandsim.bench import format_profile

        for p in profiles:
            print(format_profile(p), flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"throughput": rows, "profiles": profiles} if args.profile else rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
