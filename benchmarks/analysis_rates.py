"""The rates table of docs/analysis.md: oscillation and band calls on generated fields.

    python benchmarks/analysis_rates.py [--quick] [--seed N] [-o FILE]

Monte Carlo with numpy (bandsim.analysis.rates); about ten minutes on one core (--quick: 10x
fewer trials, about a minute). Prints markdown, or writes it to FILE (via a temporary name).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from bandsim.analysis.rates import all_tables


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="10x fewer trials (a smoke test, not for the docs)")
    p.add_argument("--seed", type=int, default=1, help="master seed (default 1)")
    p.add_argument("-o", "--output", help="write the markdown here instead of stdout")
    args = p.parse_args(argv)
    text = all_tables(quick=args.quick, seed=args.seed) + "\n"
    if args.output:
        out = Path(args.output)
        tmp = out.with_name(f".{out.name}.tmp")
        tmp.write_text(text)
        os.replace(tmp, out)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
