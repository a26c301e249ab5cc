"""Smallest band-edge oscillation the oscillation call finds 95 % of the time, at a given size.

    python benchmarks/detectable_amplitude.py --small 5800 --slices 42 --revolutions 28 \
        [--step 0.1] [--periods 2 3 5] [--kinds position width] [--trials 100]

Generated fields (bandsim.analysis.rates: Poisson counts of a band pattern whose edges move
sinusoidally, by position or by width) analysed with the criterion in use; bisection on a log
scale of the amplitude, fresh trials at every step. Slices are the rates module's 5 mm. Prints
one markdown row per (kind, period).
"""

from __future__ import annotations

import argparse
import sys

from bandsim.analysis.rates import Size, min_detectable_amplitude


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--small", type=int, required=True, help="small beads in the drum")
    p.add_argument("--slices", type=int, required=True, help="5 mm slices (drum length / 5 mm)")
    p.add_argument("--revolutions", type=float, required=True)
    p.add_argument("--step", type=float, default=0.1, help="sampling interval (rev)")
    p.add_argument("--periods", type=float, nargs="+", default=[2.0, 3.0, 5.0])
    p.add_argument("--kinds", nargs="+", default=["position", "width"], choices=["position", "width"])
    p.add_argument("--trials", type=int, default=100)
    a = p.parse_args(argv)
    size = Size("custom", a.small, a.slices, a.revolutions, a.step)
    print(f"size: {size.label()}, {a.trials} trials per bisection step")
    print("| kind | period (rev) | smallest amplitude found 95 % of the time (mm) |")
    print("| --- | --- | --- |")
    for kind in a.kinds:
        for period in a.periods:
            r = min_detectable_amplitude(size, period, kind, n_trials=a.trials)
            amp = "not found at 5 mm" if r["amplitude_mm"] is None else f"{r['amplitude_mm']:.2f}"
            print(f"| {kind} | {period:g} | {amp} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
