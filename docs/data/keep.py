"""Keep a study's small run files under docs/data/ (the data behind the docs' figures and tables).

    python docs/data/keep.py NAME [--results results] [--runs RUN ...] [--no-summary]

Copies into docs/data/NAME/: the study summary (results/summary/*.csv), and for each run its
metrics.json and its run file without the particle snapshots (the `snapshot` dimension), the
rest compressed (zlib): c_s and c_l counts, the per-slice radial means, the cap profiles and the
time series. Every figure and table of the study can be redrawn from these with bandsim.analysis and
bandsim.plots. Files are written to a temporary name and renamed.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

import xarray as xr

HERE = Path(__file__).resolve().parent


def strip_snapshots(src: Path, dst: Path) -> int:
    """Write ``src`` without its snapshot variables to ``dst`` (zlib level 4); return its size in bytes."""
    with xr.open_dataset(src) as ds:
        ds = ds.load()
    drop = [v for v in ds.variables if "snapshot" in ds[v].dims or v.startswith("snapshot")]
    ds = ds.drop_vars(drop)
    ds.attrs["kept_without"] = ", ".join(sorted(drop)) or "nothing"
    encoding = {v: {"zlib": True, "complevel": 4} for v in ds.data_vars}
    tmp = dst.with_name(dst.name + ".tmp")
    ds.to_netcdf(tmp, encoding=encoding)
    tmp.replace(dst)
    return dst.stat().st_size


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("name", help="folder under docs/data/")
    p.add_argument("--results", default="results", help="the study's results folder")
    p.add_argument("--runs", nargs="*", help="run ids (default: every results/runs/<run>/cs.nc)")
    p.add_argument("--no-summary", action="store_true", help="do not copy results/summary/*.csv")
    a = p.parse_args(argv)
    results, out = Path(a.results), HERE / a.name
    out.mkdir(parents=True, exist_ok=True)
    runs = a.runs or sorted(d.name for d in (results / "runs").iterdir() if (d / "cs.nc").exists())
    total = 0
    for run in runs:
        src = results / "runs" / run
        if not (src / "cs.nc").exists():
            raise SystemExit(f"{src / 'cs.nc'} does not exist: run the study first")
        total += strip_snapshots(src / "cs.nc", out / f"{run}.nc")
        if (src / "metrics.json").exists():
            shutil.copyfile(src / "metrics.json", out / f"{run}.metrics.json")
    if not a.no_summary:
        for csv in sorted((results / "summary").glob("*.csv")):
            shutil.copyfile(csv, out / csv.name)
    print(f"{len(runs)} runs kept in {out} ({total / 1e6:.1f} MB of run files)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
