"""The study on a real (one-node) SLURM cluster through Snakemake's SLURM executor.

Marked `slurm` (not in the default suite): `make test-slurm` or `pytest -m slurm`; `.ci/run`
runs it. It starts the cluster with scripts/slurm-up.sh (installing Debian's slurm-wlm and munge
when missing), runs the smoke study through profiles/slurm-local, checks that every simulation
ran as its own SLURM job and that results/smoke/summary/runs.csv equals a local `--cores 2` run of the
same config, checks that a failing rule makes Snakemake exit non-zero naming the job, and stops
every daemon it started (scripts/slurm-down.sh). Every step has a hard timeout.
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pandas as pd
import pytest
import yaml

from wfhelpers import REPO, copy_workflow, snakemake, write_yaml

pytestmark = pytest.mark.slurm

UP_TIMEOUT_S = 600  # includes apt-get on a fresh machine
LOCAL_STUDY_TIMEOUT_S = int(os.environ.get("BANDSIM_SMOKE_TIMEOUT_S", "600"))  # more on a loaded machine
SLURM_STUDY_TIMEOUT_S = max(1200, LOCAL_STUDY_TIMEOUT_S)
# columns that measure the machine, not the physics
TIMING = ["wall_time_s", "particle_steps_per_s"]


@pytest.fixture(scope="module")
def cluster():
    up = subprocess.run(["bash", str(REPO / "scripts" / "slurm-up.sh")], capture_output=True,
                        text=True, timeout=UP_TIMEOUT_S)
    assert up.returncode == 0, f"slurm-up.sh failed:\n{up.stdout[-3000:]}\n{up.stderr[-3000:]}"
    try:
        yield
    finally:
        subprocess.run(["scancel", "-u", "root"], capture_output=True, timeout=30)
        down = subprocess.run(["bash", str(REPO / "scripts" / "slurm-down.sh")], capture_output=True,
                              text=True, timeout=120)
        assert down.returncode == 0, down.stderr


def _job_ids(root: Path, rule: str) -> dict[str, str]:
    """{run id: SLURM job id} from the engine's per-run logs (study.run_simulation writes it)."""
    ids = {}
    for log in (root / "results" / "smoke" / "logs" / rule).glob("*.log"):
        m = re.search(r"SLURM_JOB_ID (\S+?),", log.read_text())
        ids[log.stem] = m.group(1) if m else "none"
    return ids


def test_smoke_study_on_slurm_equals_local_run(cluster, tmp_path):
    local = copy_workflow(tmp_path / "local")
    rc, out = snakemake(["--cores", "2", "--configfile", "config/smoke.yaml"], local, LOCAL_STUDY_TIMEOUT_S)
    assert rc == 0, out[-4000:]
    remote = copy_workflow(tmp_path / "slurm")
    rc, out = snakemake(["--profile", "profiles/slurm-local", "--configfile", "config/smoke.yaml"],
                        remote, SLURM_STUDY_TIMEOUT_S)
    assert rc == 0, out[-6000:]
    runs_local = pd.read_csv(local / "results" / "smoke" / "summary" / "runs.csv")
    runs_slurm = pd.read_csv(remote / "results" / "smoke" / "summary" / "runs.csv")
    # every simulation ran as its own SLURM job
    ids = _job_ids(remote, "simulate")
    assert set(ids) == set(runs_slurm.run_id)
    assert "none" not in ids.values() and len(set(ids.values())) == len(ids), ids
    assert "Submitted job" in out or "SLURM" in out
    # same seeds, same numbers: every column but the machine's timings is identical
    a = runs_local.drop(columns=TIMING).sort_values("run_id").reset_index(drop=True)
    b = runs_slurm.drop(columns=TIMING).sort_values("run_id").reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_failing_rule_fails_snakemake_and_names_the_job(cluster, tmp_path):
    root = copy_workflow(tmp_path / "fail")
    smoke = yaml.safe_load((root / "config" / "smoke.yaml").read_text())
    # k0 100 times softer: valid input, but the settling bed overlaps beyond max_overlap and the
    # engine stops the simulation with exit status 3
    smoke.update(drum_lengths=[0.05], contrasts=[1.0], seeds=[1])
    smoke["run"]["k0"] = 4.0
    write_yaml(smoke, root / "config" / "fail.yaml")
    rc, out = snakemake(["--profile", "profiles/slurm-local", "--configfile", "config/fail.yaml"],
                        root, SLURM_STUDY_TIMEOUT_S)
    assert rc != 0
    assert "Error in rule simulate" in out and "L5cm_c1.00_s1" in out
    assert not (root / "results" / "fail" / "runs" / "L5cm_c1.00_s1" / "cs.nc").exists()
