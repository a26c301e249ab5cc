"""The calls of the analysis before issue 10 beside today's, on the same run files (README tables).

    python docs/data/calls_old_new.py --old-src OLD/src RUN.nc ... [--out calls.csv]

OLD/src is the `src` folder of a checkout of the analysis before issue 10, for example
    git worktree add /tmp/old-analysis 927e568     (then --old-src /tmp/old-analysis/src)
The old calls run in a subprocess with that folder first on PYTHONPATH, so that the two versions
of `bandsim.analysis` never meet in one interpreter. Each row: the run, the old and the new
oscillation call (with period and strength/threshold) and the old and new band counts (the new
ones in both conventions, with the band state).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys

import pandas as pd

OLD_CALL = """
import json, sys
from bandsim.analysis.metrics import analyze_file
out = {}
for path in sys.argv[1:]:
    m = analyze_file(path)
    out[path] = {k: m[k] for k in ("oscillating", "oscillation_period_rotations", "oscillation_strength",
                                   "oscillation_threshold", "n_s_bands", "n_l_bands", "wall_bands")}
print(json.dumps(out))
"""


def old_calls(paths: list[str], old_src: str) -> dict:
    env = dict(os.environ, PYTHONPATH=old_src)
    done = subprocess.run([sys.executable, "-c", OLD_CALL, *paths], env=env, capture_output=True, text=True)
    if done.returncode:
        raise SystemExit(f"the old analysis failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def new_calls(path: str, window=None) -> dict:
    from bandsim.analysis import analyze_file

    m = analyze_file(path, window=window)
    return {k: m.get(k) for k in ("oscillating", "oscillation_period_rotations", "oscillation_strength",
                                  "oscillation_threshold", "band_state", "n_s_bands", "n_l_bands",
                                  "n_s_bands_paper", "n_l_bands_paper", "cap_layer_left", "cap_layer_right")}


def _cut(paths: list[str], window, tmp: str) -> list[str]:
    """Copies of the run files holding only the samples inside ``window`` (rev): the old analysis
    has no window option, it analyses the whole record after its first 20 %."""
    import xarray as xr

    out = []
    for k, path in enumerate(paths):
        with xr.open_dataset(path) as ds:
            rot = ds["rotation"].values
            lo = -float("inf") if window[0] is None else window[0]
            hi = float("inf") if window[1] is None else window[1]
            part = ds.isel(time=(rot >= lo) & (rot <= hi)).load()
        dst = os.path.join(tmp, f"{k}.nc")
        part.to_netcdf(dst)
        out.append(dst)
    return out


def table(paths: list[str], old_src: str, window=None) -> pd.DataFrame:
    if window is None:
        old = old_calls(paths, old_src)
    else:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            cut = _cut(paths, window, tmp)
            by_cut = old_calls(cut, old_src)
            old = {path: by_cut[c] for path, c in zip(paths, cut)}
    rows = []
    for path in paths:
        o, n = old[path], new_calls(path, window)
        rows.append({
            "run": pathlib.Path(path).parent.name if pathlib.Path(path).name == "cs.nc" else pathlib.Path(path).stem,
            "old_oscillating": o["oscillating"], "old_period_rev": o["oscillation_period_rotations"],
            "old_strength_over_threshold": (o["oscillation_strength"] / o["oscillation_threshold"]
                                            if o["oscillation_threshold"] else None),
            "new_oscillating": n["oscillating"], "new_period_rev": n["oscillation_period_rotations"],
            "new_strength_over_threshold": (n["oscillation_strength"] / n["oscillation_threshold"]
                                            if n["oscillation_threshold"] and n["oscillation_strength"] is not None
                                            else None),
            "old_bands_S_L": f"{o['n_s_bands']} S + {o['n_l_bands']} L",
            "new_band_state": n["band_state"],
            "new_bands_S_L": f"{n['n_s_bands']} S + {n['n_l_bands']} L",
            "new_bands_paper_S_L": f"{n['n_s_bands_paper']} S + {n['n_l_bands_paper']} L",
            "new_cap_layers": f"{n['cap_layer_left']}/{n['cap_layer_right']}",
        })
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", help="run files (netCDF, docs/schema.md)")
    p.add_argument("--old-src", required=True, help="src/ of a checkout of the analysis before issue 10")
    p.add_argument("--from", dest="t0", type=float, help="window start (rev); the old analysis gets the "
                   "samples inside the window and skips its first 20 %%, as it always did")
    p.add_argument("--to", dest="t1", type=float, help="window end (rev)")
    p.add_argument("--out", help="CSV to write (else printed as markdown)")
    a = p.parse_args(argv)
    window = (a.t0, a.t1) if a.t0 is not None or a.t1 is not None else None
    df = table(a.runs, a.old_src, window)
    if a.out:
        df.to_csv(a.out, index=False, float_format="%.3g")
    print(df.to_markdown(index=False, floatfmt=".3g"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
