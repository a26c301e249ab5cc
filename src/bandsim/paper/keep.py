"""Keep a study's small run files under docs/data/ (the data behind the docs' figures and tables).

    bandsim keep NAME [--study STUDY | --results FOLDER] [--runs RUN ...] [--no-summary]

Copies the study results/STUDY/ (default: results/NAME/) into docs/data/NAME/: its summary
(summary/*.csv, summary.md and the phase diagrams, summary/*.png), an adaptive study's rounds
(rounds/round_<k>.yaml and rounds/summary_<k>.csv, into NAME/rounds/), and for each run its
metrics.json and its run file without the particle snapshots (the `snapshot` dimension), the
rest compressed (zlib): c_s and c_l counts, the per-slice radial means, the cap profiles and the
time series. Every figure and table of the study can be redrawn from these with bandsim.analysis and
bandsim.plots. Files are written to a temporary name and renamed. E.g. the default study:

    bandsim keep study --study default
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import xarray as xr


def strip_snapshots(src: Path, dst: Path) -> int:
    """Write ``src`` without its snapshot variables to ``dst`` (zlib level 4); return its size in bytes."""
    with xr.open_dataset(src) as ds:
        ds = ds.load()
    drop = [v for v in ds.variables if "snapshot" in ds[v].dims or v.startswith("snapshot")]
    ds = ds.drop_vars(drop)
    ds.attrs["kept_without"] = ", ".join(sorted(drop)) or "nothing"
    encoding = {v: {"zlib": True, "complevel": 4} for v in ds.data_vars}
    tmp = dst.with_name(f".{dst.name}.tmp")
    ds.to_netcdf(tmp, encoding=encoding)
    tmp.replace(dst)
    return dst.stat().st_size


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="bandsim keep", description=__doc__.splitlines()[0])
    p.add_argument("name", help="folder under docs/data/")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--study", help="the study's name: its folder results/STUDY/ (default: NAME)")
    where.add_argument("--results", help="the study's results folder (default: results/STUDY/)")
    p.add_argument("--runs", nargs="*", help="run ids (default: every results/runs/<run>/cs.nc)")
    p.add_argument("--no-summary", action="store_true", help="do not copy results/summary/*.csv")
    p.add_argument("--data", default="docs/data", help="the kept data's folder (default docs/data)")
    a = p.parse_args(argv)
    results = Path(a.results) if a.results else Path("results") / (a.study or a.name)
    out = Path(a.data) / a.name
    if not (results / "runs").is_dir():
        raise SystemExit(f"{results / 'runs'} does not exist: run the study first (or give --study / --results)")
    out.mkdir(parents=True, exist_ok=True)
    runs = a.runs or sorted(d.name for d in (results / "runs").iterdir() if (d / "cs.nc").exists())
    total = 0
    for run in runs:
        src = results / "runs" / run
        if not (src / "cs.nc").exists():
            raise SystemExit(f"{src / 'cs.nc'} does not exist: run the study first")
        total += strip_snapshots(src / "cs.nc", out / f"{run}.nc")
        if (src / "metrics.json").exists():
            tmp = out / f".{run}.metrics.json.tmp"
            shutil.copyfile(src / "metrics.json", tmp)
            tmp.replace(out / f"{run}.metrics.json")
    if not a.no_summary:
        summary = results / "summary"
        for path in sorted([*summary.glob("*.csv"), *summary.glob("*.png"), *summary.glob("*.md")]):
            tmp = out / f".{path.name}.tmp"
            shutil.copyfile(path, tmp)
            tmp.replace(out / path.name)
    # an adaptive study's rounds: each round's plan and the cell table after it
    rounds = results / "rounds"
    for path in sorted([*rounds.glob("round_*.yaml"), *rounds.glob("summary_*.csv")]):
        (out / "rounds").mkdir(exist_ok=True)
        tmp = out / "rounds" / f".{path.name}.tmp"
        shutil.copyfile(path, tmp)
        tmp.replace(out / "rounds" / path.name)
    print(f"{len(runs)} runs kept in {out} ({total / 1e6:.1f} MB of run files)")
    return 0
