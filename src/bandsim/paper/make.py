"""One entry point per reproduction: ``make(kind, folders, out)`` measures the runs of one kind from
their files and writes its record, its tables (``<kind>.md``) and figures to ``out``
(``bandsim paper KIND``; the Snakemake rule ``paper`` of a study with ``paper: KIND``).

``folders``: where the run files are, first match wins (``experiments.find_run``): a study's
results (``runs/<id>/cs.nc``, with particle snapshots) and kept files (``<id>.nc``, with the
maps and merging shares kept beside them: docs/data/reproduce*, explicit_slice). Kinds:

* ``claims``: runs B and C against the paper's claims (``reproduction``): claims.json, the merging
  shares merging_<run>.json (from files with snapshots), claims.md (the claims table); where a
  run file of A is found too, A's claims (``run_a``): claims_A.json, its merging events
  merging_A.json (from a file with snapshots; a kept file without them reads the kept one) and
  their rows in claims.md;
* ``experiments``: the oscillation experiments (``experiments``): experiments.json, experiments.md;
* ``seeds``: the three seeds (``seeds``; the experiments' measures first): seeds.json, seeds.md;
* ``slice``: the thin-slice test of the friction law (``explicit_slice``): slice.json, slice.md;
* ``core``: the cross-section maps of the radial core of B and C from their 40-rev reruns with
  snapshots (B_core, C_core): core_map_B.nc, core_map_C.nc.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..atomic import write_text
from ..analysis.merging import has_snapshots
from . import KINDS, experiments, explicit_slice, reproduction, run_a, seeds


def _kept(name: str, folders) -> dict | None:
    for d in map(Path, folders):
        if (d / name).exists():
            return json.loads((d / name).read_text())
    return None


def make(kind: str, folders, out, figures=None, tables: bool = True) -> dict:
    """Measure the runs of ``kind`` (module docstring) and write its files to ``out`` (the figures
    to ``figures``, default ``out``; nothing drawn when figures is False; no ``<kind>.md`` without
    ``tables``: the kept records of docs/data). Returns the record."""
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}; allowed: {', '.join(KINDS)}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figures = out if figures is None else (None if figures is False else Path(figures))
    if figures is not None:
        figures.mkdir(parents=True, exist_ok=True)
    folders = [Path(f) for f in folders]
    text = None
    if kind == "claims":
        record = reproduction.compute(folders, out, figures)
        merging = {r: _kept(f"merging_{r}.json", [out, *folders]) for r in reproduction.RUNS}
        table = (reproduction.claims_table(record, merging) if None not in merging.values()
                 else "*(no merging shares: the table needs run files with snapshots)*")
        text = "# The paper's claims, runs B and C\n\n" + table
        if experiments.find_run("A", folders) is not None:
            ds = experiments.open_run("A", folders)
            a = run_a.a_claims(ds)
            if figures is not None:
                run_a.figures_of(ds, a, figures)
            events = a.pop("merging")  # from the snapshots; a kept file without them reads merging_A.json
            if has_snapshots(ds):
                write_text(out / "merging_A.json", json.dumps(events, indent=2, default=float) + "\n")
            else:
                events = _kept("merging_A.json", [out, *folders])
            write_text(out / "claims_A.json", json.dumps(a, indent=2, default=float) + "\n")
            a = {**a, "merging": events}
            text += "\n\n# Run A\n\n" + run_a.claims_table(a)
            record = {**record, "A": a}
    elif kind == "experiments":
        record = experiments.compute(folders, out, figures)
        text = "# The oscillation experiments\n\n" + experiments.experiments_table(record)
    elif kind == "seeds":
        measured = experiments.compute(folders, out, None)
        record = seeds.compute(measured, folders, out, figures)
        text = "# Three seeds\n\n" + seeds.seeds_table(record) + "\n\n" + seeds.comparative_table(record)
    elif kind == "slice":
        record = explicit_slice.compute(folders, out, figures)
        text = "# The friction law in a thin slice\n\n" + explicit_slice.slice_table(record)
    else:
        experiments.from_snapshots(folders, out, figures, {"runs": {}}, runs=("B", "C"))
        record = {r: experiments.core_map_index(out / f"core_map_{r}.nc") for r in ("B", "C")
                  if (out / f"core_map_{r}.nc").exists()}
        if not record:
            raise FileNotFoundError(f"no run file with snapshots of B_core or C_core in {', '.join(map(str, folders))}")
    if tables and text is not None:
        write_text(out / f"{kind}.md", text + "\n")
    return record
