#!/usr/bin/env python
"""Seed a study's runs with kept run files whose every parameter equals the planned run's.

    python scripts/reuse_kept_runs.py results/adaptive docs/data/study

For each run folder results/<study>/runs/<run_id>/ that has its config.yaml (make it first:
``snakemake results/<study>/runs/<id>/config.yaml --configfile ...``) and no cs.nc, and for
which KEPT/<run_id>.nc exists: the kept file's stored parameters (its attributes) are compared
with the planned run's resolved RunConfig, key by key; only if every key agrees is the file
copied in as cs.nc (newer than config.yaml, so Snakemake counts the run as done). A run whose
parameters differ in any key is left to be simulated, with the keys that differ printed.

Why: the adaptive study's starting grid shares 8 runs with the default study (20 and 40 cm at
contrasts 0.5 and 1); rerunning them would cost about 70 min on this machine for the same bits
(docs/verification.md: kept study runs rerun bit for bit). The reused files keep their own
engine_digest, so the study's summary says which runs came from which engine.
"""
import math
import shutil
import sys
from pathlib import Path

import xarray as xr

from bandsim.params import RunConfig

# runtime keys: they do not change a run's result bits (threads: same bits on any thread count)
RUNTIME_KEYS = {"threads", "max_overlap", "checkpoint_every_rev"}


def differing_keys(config_yaml: Path, kept_nc: Path) -> list[str]:
    """The RunConfig keys whose resolved value differs from the kept file's attribute."""
    planned = RunConfig.from_yaml(config_yaml).resolved.to_dict()
    with xr.open_dataset(kept_nc) as ds:
        attrs = dict(ds.attrs)
    out = []
    for key, value in planned.items():
        if key in RUNTIME_KEYS:
            continue
        if key not in attrs:
            if value is not None:  # netCDF stores no None: an unset key is an absent attribute
                out.append(f"{key} (not stored)")
            continue
        stored = attrs[key]
        if isinstance(value, bool):
            same = bool(stored) == value
        elif isinstance(value, (int, float)):
            same = math.isclose(float(stored), float(value), rel_tol=1e-12, abs_tol=0.0)
        else:
            same = str(stored) == str(value)
        if not same:
            out.append(f"{key} (planned {value!r}, kept {stored!r})")
    if int(attrs.get("complete", 0)) != 1:
        out.append("complete (the kept run did not finish)")
    return out


def main(results: str, kept: str) -> int:
    runs = sorted(Path(results, "runs").glob("*/config.yaml"))
    if not runs:
        print(f"error: no run folder with a config.yaml under {results}/runs; make the configs first",
              file=sys.stderr)
        return 2
    for cfg in runs:
        run_id = cfg.parent.name
        target, source = cfg.parent / "cs.nc", Path(kept, f"{run_id}.nc")
        if target.exists() or not source.exists():
            continue
        diff = differing_keys(cfg, source)
        if diff:
            print(f"{run_id}: not reused, differs in " + "; ".join(diff))
            continue
        tmp = target.with_suffix(".nc.tmp")
        shutil.copyfile(source, tmp)
        tmp.replace(target)  # a fresh mtime: newer than config.yaml
        print(f"{run_id}: reused {source} (every parameter equal)")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1], sys.argv[2]))
