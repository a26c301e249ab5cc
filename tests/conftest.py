"""Fixtures shared by test files: the smoke study, built once per test process.

tests/test_workflow.py checks its files and tests/test_browser.py opens its report; run together
in one process (``pytest -n 0 -m 'not slow and not slurm or browser' tests/test_workflow.py
tests/test_browser.py``) they share one build.
"""

from __future__ import annotations

import pytest
from wfhelpers import SMOKE_CORES, SMOKE_TIMEOUT_S, copy_workflow, snakemake

from bandsim import study


@pytest.fixture(scope="session")
def smoke(tmp_path_factory):
    """The smoke study (config/smoke.yaml), run once with its report, as `make study` runs the
    default one: (directory, Study, snakemake output)."""
    root = copy_workflow(tmp_path_factory.mktemp("smoke"))
    rc, out = snakemake(["--cores", SMOKE_CORES, "--configfile", "config/smoke.yaml",
                         "--report", "results/smoke/report.html", "--report-after-run"], root, SMOKE_TIMEOUT_S)
    assert rc == 0, f"smoke study failed (rc {rc}):\n{out[-6000:]}"
    return root, study.Study.from_file(root / "config" / "smoke.yaml"), out
