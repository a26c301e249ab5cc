"""The adaptive study on the synthetic engine (docs/study.md, "Adaptive studies"): its boundaries
against the known map, its runs against the fixed grid, and the false-call rate of its repeated looks.

    python benchmarks/adaptive_synthetic.py [--replicates N] [--no-main] [--no-null] [--plot-only] [--study-wide]
    (writes docs/data/adaptive_synthetic/; the main study ~2 min of one core, 60 null replicates ~10 min)

1. config/adaptive_synthetic.yaml run round by round in this process (bandsim.study.synthetic_engine.
   run_adaptive: the workflow's planner and cell table), each run analysed in full
   (bandsim.analysis.analyze_dataset): assessment.json, cells.csv (the last cell table with the
   planner's states), rounds.csv, phase_rounds.png. With --study-wide: the same study with the
   study-wide test the workflow's cell table uses (it reads the run files), each run's metrics
   those the planner reads: assessment_study_wide.json, cells_study_wide.csv, rounds_study_wide.csv.
2. The same study on a null map (c* far below every contrast: nothing oscillates), REPLICATES
   times with other seeds (each run's metrics: the band power and the map's band counts,
   synthetic_engine.light_metrics): the share of studies that call any cell, and of the cells
   called, with the spending rule (a cell's j-th test at call_level / 2^j) and without it (every
   test at call_level): null.json.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd
import yaml

from bandsim import study
from bandsim.study import adaptive as ad
from bandsim.study import synthetic_engine as se

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
OUT = ROOT / "docs" / "data" / "adaptive_synthetic"  # its kept outputs
REPLICATES = 60
NULL_MAP = {"c_star": [[0.2, 0.01], [0.4, 0.01]],  # below every contrast of the study: no cell oscillates
            "band_steps": [1.0, 2.0]}  # and 3 bands at every length: only the looks' seeds are added


def load(**over) -> study.Study:
    spec = yaml.safe_load((ROOT / "config" / "adaptive_synthetic.yaml").read_text())
    for key, value in over.items():
        spec[key] = {**spec[key], **value} if isinstance(value, dict) and isinstance(spec.get(key), dict) else value
    return study.Study.from_config(spec, ROOT)


def main_study(study_wide: bool = False) -> dict:
    """The study with each run analysed in full and the band-power test (files without suffix),
    or (``study_wide``) with the study-wide test of the workflow's cell table on the run files
    and the planner's metrics only (files ``*_study_wide``)."""
    import tempfile

    st = load()
    suffix = "_study_wide" if study_wide else ""
    if study_wide:
        m = se.phase_map(st.spec["synthetic_engine"])
        with tempfile.TemporaryDirectory() as tmp:
            res = se.run_adaptive(st, lambda ds: se.light_metrics(ds, m), run_dir=tmp)
    else:
        res = se.run_adaptive(st)
    a = se.assess(res, st)
    OUT.mkdir(exist_ok=True)
    res["table"].to_csv(OUT / f"cells{suffix}.csv", index=False, float_format="%.6g")
    _, core_hours = ad.run_cost(st)
    rounds = ad.rounds_table(res["plans"], core_hours)
    rounds.to_csv(OUT / f"rounds{suffix}.csv", index=False, float_format="%.6g")
    if study_wide:
        a["stop_text"] = ad.stop_text(res["plans"])
        a["runs_per_round"] = [len(p["runs"]) for p in res["plans"] if p["runs"]]
        (OUT / "assessment_study_wide.json").write_text(json.dumps(a, indent=1) + "\n")
        return a
    a["stop_text"] = ad.stop_text(res["plans"])
    a["runs_per_round"] = [len(p["runs"]) for p in res["plans"] if p["runs"]]
    (OUT / "assessment.json").write_text(json.dumps(a, indent=1) + "\n")
    plot(res["table"], rounds, a)
    return a


def plot(cells, rounds, a) -> None:
    """phase_rounds.png with the map's c*(l) and l* in grey."""
    m = se.phase_map(load().spec["synthetic_engine"])
    lengths = [0.2 + 0.01 * i for i in range(21)]
    ad.plot_rounds(cells, rounds, OUT / "phase_rounds.png",
                   title=f"synthetic map: {a['runs']} runs in {a['rounds']} rounds; {a['stop_text']}",
                   reference={"c_star": (lengths, [se.c_star(x, m) for x in lengths]), "l_star": m["band_steps"]})


def null_rates(spending: bool, replicates: int = REPLICATES) -> dict:
    """False calls on the null map over REPLICATES studies (seeds 2r+1, 2r+2 to start)."""
    original = ad.look_level
    if not spending:
        ad.look_level = lambda s, look=1: float(s["call_level"])  # every test at the call level
    try:
        studies_with_false_call, cells, called, runs = 0, 0, 0, 0
        for r in range(replicates):
            st = load(seeds=[1000 + 2 * r, 1001 + 2 * r], synthetic_engine=NULL_MAP)
            m = se.phase_map(st.spec["synthetic_engine"])
            res = se.run_adaptive(st, lambda ds: se.light_metrics(ds, m))
            t = res["table"]
            n_called = int((t["state"] == "called").sum())
            studies_with_false_call += n_called > 0
            cells += int((~t["is_control"]).sum())
            called += n_called
            runs += sum(len(p["runs"]) for p in res["plans"])
    finally:
        ad.look_level = original
    return dict(spending=spending, replicates=replicates, studies_with_a_false_call=studies_with_false_call,
                study_false_call_rate=studies_with_false_call / replicates, cells_tested=cells, cells_called=called,
                cell_false_call_rate=called / cells, mean_runs=runs / replicates)


if __name__ == "__main__":
    if "--plot-only" in sys.argv:  # the figure again from the tables kept here
        plot(pd.read_csv(OUT / "cells.csv"), pd.read_csv(OUT / "rounds.csv"),
             json.loads((OUT / "assessment.json").read_text()))
        sys.exit(0)
    if "--study-wide" in sys.argv:
        print(json.dumps(main_study(study_wide=True), indent=1))
        sys.exit(0)
    if "--no-main" not in sys.argv:
        a = main_study()
        print(json.dumps({k: v for k, v in a.items() if k not in ("oscillation", "bands")}, indent=1))
        print(json.dumps(a["oscillation"], indent=1), json.dumps(a["bands"], indent=1))
    if "--no-null" not in sys.argv:
        n = int(sys.argv[sys.argv.index("--replicates") + 1]) if "--replicates" in sys.argv else REPLICATES
        OUT.mkdir(exist_ok=True)
        null = [null_rates(True, n), null_rates(False, n)]
        (OUT / "null.json").write_text(json.dumps(null, indent=1) + "\n")
        print(json.dumps(null, indent=1))
