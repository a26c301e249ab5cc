"""An adaptive study through Snakemake on the synthetic engine: every round in one command, the round
files and rounds table, why it stopped, and an interrupted study resumed without rerunning anything.

Slow (some 40 Snakemake jobs, a few minutes on one core): pytest -m slow tests/test_workflow_adaptive.py
"""

from __future__ import annotations

import pandas as pd
import pytest
import yaml
from wfhelpers import NEEDS_SNAKEMAKE, copy_workflow, job_counts, snakemake, write_yaml

from bandsim import study

pytestmark = [NEEDS_SNAKEMAKE, pytest.mark.slow]
RUN_TIMEOUT_S = 1500


def test_adaptive_study_runs_every_round_and_resumes(tmp_path):
    root = copy_workflow(tmp_path / "wf")
    spec = yaml.safe_load((root / "config" / "adaptive_synthetic.yaml").read_text())
    spec.update(name="tiny", drum_lengths=[0.2, 0.4], contrasts=[0.25, 1.0])
    spec["adaptive"].update(budget={"runs": 14}, max_rounds=2, min_log_contrast_step=0.3, min_length_step=0.05)
    write_yaml(spec, root / "config" / "tiny.yaml")
    res = root / "results" / "tiny"
    # stop after planning round 1 (as an interrupted study would be): round 0's runs are done
    rc, out = snakemake(["--cores", "1", "--configfile", "config/tiny.yaml", "results/tiny/rounds/round_1.yaml"],
                        root, timeout=RUN_TIMEOUT_S)
    assert rc == 0, out[-4000:]
    first = study.read_round(res / "rounds" / "round_1.yaml")
    assert first["runs"] and all(r["reason"] for r in first["runs"])
    done = {p: p.stat().st_mtime_ns for p in (res / "runs").glob("*/cs.nc")}
    assert len(done) == 8
    # the one command: goes on from there, reruns none of round 0, plans until it stops
    rc, out = snakemake(["--cores", "1", "--configfile", "config/tiny.yaml"], root, timeout=RUN_TIMEOUT_S)
    assert rc == 0, out[-4000:]
    assert all(p.stat().st_mtime_ns == t for p, t in done.items())
    assert "bandsim adaptive: stopped before round" in out
    rounds = pd.read_csv(res / "summary" / "rounds.csv")
    plans = [study.read_round(p) for p in study.round_files(res)]
    assert plans[-1]["stop"]["reason"] in ("budget", "max_rounds", "decided")
    assert len(rounds) == sum(len(p["runs"]) for p in plans) <= 14
    assert set(rounds.loc[rounds["round"] == 0, "reason"]) == {"starting grid"}
    assert (rounds["round"] > 0).any()
    runs = pd.read_csv(res / "summary" / "runs.csv")
    assert set(runs["run_id"]) == set(rounds["run_id"])
    assert plans[-1]["stop"]["text"] in (res / "summary" / "summary.md").read_text()
    assert (res / "summary" / "phase_rounds.png").stat().st_size > 10_000
    # and again: nothing to do
    rc, out = snakemake(["--cores", "1", "--configfile", "config/tiny.yaml"], root, timeout=RUN_TIMEOUT_S)
    assert rc == 0 and "Nothing to be done" in out and not job_counts(out), out[-3000:]
