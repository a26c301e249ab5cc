"""The rates table of docs/analysis.md: oscillation and band calls on generated fields.

    python benchmarks/analysis_rates.py [--quick] [--seed N] [--parts oscillation,bands] [-o FILE]

Monte Carlo with numpy (bandsim.analysis.rates); about 25 minutes on one core, nearly all of it
the oscillation part (--parts bands: about 2 minutes; --quick: 10x fewer trials). Prints
markdown, or writes it to FILE (via a temporary name).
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
    p.add_argument("--parts", default="oscillation,bands",
                   help="comma-separated: oscillation (about 25 min), bands (about 2 min); default both")
    args = p.parse_args(argv)
    parts = tuple(x.strip() for x in args.parts.split(",") if x.strip())
    unknown = sorted(set(parts) - {"oscillation", "bands"})
    if unknown:
        p.error(f"--parts {args.parts!r}: unknown {unknown}; allowed: oscillation, bands")
    text = all_tables(quick=args.quick, seed=args.seed, parts=parts,
                      progress=lambda line: print(line, file=sys.stderr)) + "\n"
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
