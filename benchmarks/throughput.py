"""Throughput of the rotating drum: `bandsim bench` at N ~ 3,000, 13,000 and 50,000 grains,
with 1 and 2 threads, printed as a table (particle-steps per second of the timed rotating phase).

    python benchmarks/throughput.py [--steps 2000] [--grains 3000 13000 50000] [--threads 1 2]

Each point runs in its own process (`bandsim bench --json`), one after the other, so the timings
never overlap. Run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys


def bench_point(grains: int, threads: int, steps: int, dt_fraction: float | None) -> dict:
    cmd = [sys.executable, "-m", "bandsim.cli", "bench", "--grains", str(grains), "--steps",
           str(steps), "--threads", str(threads), "--json"]
    if dt_fraction is not None:
        cmd += ["--dt-fraction", str(dt_fraction)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True,
                         env=dict(os.environ, NUMBA_NUM_THREADS=str(max(threads, 1))))
    return json.loads(out.stdout)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--grains", type=int, nargs="+", default=[3000, 13000, 50000])
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--dt-fraction", type=float, default=None)
    p.add_argument("--json", help="also write the rows to this JSON file")
    args = p.parse_args(argv)
    rows = []
    print(f"{'grains':>8} {'threads':>7} {'steps':>6} {'dt (s)':>10} {'wall (s)':>9} {'particle-steps/s':>17} {'speed-up':>8}")
    for n in args.grains:
        base = None
        for t in args.threads:
            r = bench_point(n, t, args.steps, args.dt_fraction)
            base = base or r["particle_steps_per_s"]
            r["speedup_vs_first"] = r["particle_steps_per_s"] / base
            rows.append(r)
            print(f"{r['n_grains']:>8} {t:>7} {r['steps']:>6} {r['dt']:>10.3g} {r['wall_s']:>9.2f} "
                  f"{r['particle_steps_per_s']:>17.3g} {r['speedup_vs_first']:>8.2f}", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
