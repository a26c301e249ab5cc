"""Smallest band-edge oscillation the 1 % oscillation test finds 95 % of the time, at a given size.

    python benchmarks/detectable_amplitude.py --small 11600 --slices 83 --length 0.40 --revolutions 40 \
        [--step 0.1] [--periods 2 3 5] [--kinds position width] [--quality Q] [--trials 100]

Generated fields (``bandsim.synthetic.oscillating_field``: Poisson counts of a band pattern one
of whose interior bands moves, by position or by width, as a sinusoid or, with --quality Q, as a
narrow-band random process of the same mean power) analysed over the whole record; bisection on
a log scale of the amplitude, fresh trials at every step. Prints one markdown row per (kind,
period).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from bandsim import synthetic as syn
from bandsim.analysis import detect_oscillation


def min_detectable_amplitude(size: syn.Size, period_rev: float, kind: str = "position", quality=None,
                             target: float = 0.95, n_trials: int = 100, seed: int = 3, lo_m: float = 2e-5,
                             hi_m: float = 5e-3, n_steps: int = 9) -> dict:
    """Smallest edge amplitude (m) called oscillating in >= ``target`` of the trials, by bisection
    on a log scale (``n_steps`` halvings between lo_m and hi_m), each step with fresh trials."""

    def rate(amp, k):
        hits = 0
        for ss in np.random.SeedSequence([seed, k, int(1e6 * amp), size.n_slices]).spawn(n_trials):
            cs, rot = syn.oscillating_field(np.random.default_rng(ss), size, amp, period_rev, kind, quality=quality)
            hits += detect_oscillation(cs, rot, size.z, window=(0.0, None)).oscillating
        return hits / n_trials

    lo, hi = np.log(lo_m), np.log(hi_m)
    rate_hi = rate(hi_m, n_steps + 1)
    if rate_hi < target:
        return dict(kind=kind, period_rev=period_rev, amplitude_mm=None, rate_at=rate_hi)
    last = rate_hi
    for k in range(n_steps):
        mid = 0.5 * (lo + hi)
        r = rate(float(np.exp(mid)), k)
        if r >= target:
            hi, last = mid, r
        else:
            lo = mid
    return dict(kind=kind, period_rev=period_rev, amplitude_mm=1e3 * float(np.exp(hi)), rate_at=last)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--small", type=int, required=True, help="small beads in the drum")
    p.add_argument("--slices", type=int, required=True, help="slices over the drum length")
    p.add_argument("--length", type=float, default=0.40, help="drum length (m; default 0.40)")
    p.add_argument("--revolutions", type=float, required=True, help="length of the analysed record (rev)")
    p.add_argument("--step", type=float, default=0.1, help="sampling interval (rev)")
    p.add_argument("--periods", type=float, nargs="+", default=[2.0, 3.0, 5.0])
    p.add_argument("--kinds", nargs="+", default=["position", "width"], choices=["position", "width"])
    p.add_argument("--quality", type=float, default=None,
                   help="quality factor Q of a narrow-band random motion (default: a sinusoid)")
    p.add_argument("--trials", type=int, default=100)
    a = p.parse_args(argv)
    size = syn.Size("custom", a.small, a.slices, a.revolutions, a.step, a.length)
    motion = "sinusoid" if a.quality is None else f"narrow-band random process, Q = {a.quality:g}"
    print(f"size: {size.label()}; motion: {motion}; {a.trials} trials per bisection step")
    print("| kind | period (rev) | smallest amplitude found 95 % of the time (mm) |")
    print("| --- | --- | --- |")
    for kind in a.kinds:
        for period in a.periods:
            r = min_detectable_amplitude(size, period, kind, a.quality, n_trials=a.trials)
            amp = "not found at 5 mm" if r["amplitude_mm"] is None else f"{r['amplitude_mm']:.2f}"
            print(f"| {kind} | {period:g} | {amp} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
