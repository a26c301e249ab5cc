"""Helpers for the tests that drive Snakemake in temporary copies of the workflow.

No Snakemake import here: a module that uses these helpers without Snakemake (e.g. the accuracy
logic tests) is not skipped with the ones that need it (those mark themselves with NEEDS_SNAKEMAKE).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
from importlib.util import find_spec
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).with_name("snakemake")
WORKFLOW_PARTS = ("Snakefile", "config", "workflow", "profiles")
DRY_TIMEOUT_S = 120
SMOKE_TIMEOUT_S = int(os.environ.get("BANDSIM_SMOKE_TIMEOUT_S", "420"))  # ~1.5 min here when idle; a hang must fail
SMOKE_CORES = os.environ.get("BANDSIM_SMOKE_CORES", "2")  # 1 on a machine that is busy
NEEDS_SNAKEMAKE = pytest.mark.skipif(find_spec("snakemake") is None, reason="snakemake is not installed")


def copy_workflow(dst: Path) -> Path:
    """Copy Snakefile, config/, workflow/ and profiles/ into ``dst`` (no results/, no .snakemake/)."""
    dst.mkdir(parents=True, exist_ok=True)
    for name in WORKFLOW_PARTS:
        src = REPO / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, dst / name)
    return dst


def _env() -> dict:
    env = dict(os.environ)
    env.pop("NUMBA_CACHE_DIR", None)  # each copy compiles into its own results/.numba_cache
    env.pop("SLURM_CPUS_PER_TASK", None)
    return env


def start(args, cwd) -> subprocess.Popen:
    """Start snakemake in its own process group (so that a timeout can kill all of it)."""
    return subprocess.Popen([str(SNAKEMAKE), *args], cwd=cwd, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


def finish(proc: subprocess.Popen, timeout: float) -> tuple[int, str]:
    """Wait for ``proc`` (hard timeout: the process group is killed and the test fails)."""
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        pytest.fail(f"snakemake {proc.args[1:]} did not finish within {timeout} s:\n{out[-4000:]}")
    return proc.returncode, out


def snakemake(args, cwd, timeout=DRY_TIMEOUT_S) -> tuple[int, str]:
    return finish(start(args, cwd), timeout)


def run_all(calls: dict, cwd, timeout=DRY_TIMEOUT_S) -> dict:
    """Run several snakemake calls concurrently: {name: args} -> {name: (rc, output)}."""
    procs = {name: start(args, cwd) for name, args in calls.items()}
    return {name: finish(proc, timeout) for name, proc in procs.items()}


def job_counts(output: str) -> dict:
    """Job counts from the 'Job stats' table of a snakemake run or dry run."""
    counts = {}
    for name, n in re.findall(r"^([a-z_]+)\s+(\d+)\s*$", output, flags=re.M):
        counts.setdefault(name, int(n))
    return counts


def jobs_of(output: str, rule: str) -> set[str]:
    """Run ids (wildcard ``run``) of the jobs of ``rule`` listed by a dry run."""
    ids = set()
    for block in re.split(r"\n(?=\[.*\d{4}\]\n)", output):
        if re.search(rf"^(local)?rule {rule}:", block, flags=re.M):
            ids.update(re.findall(r"wildcards: run=(\S+)", block))
    return ids


def job_priorities(output: str, rule: str) -> dict[str, int]:
    """{run id: priority} of the jobs of ``rule`` listed by a dry run (its ``priority:`` lines)."""
    out = {}
    for block in re.split(r"\n(?=\[.*\d{4}\]\n)", output):
        if re.search(rf"^(local)?rule {rule}:", block, flags=re.M):
            run = re.search(r"wildcards: run=(\S+)", block)
            priority = re.search(r"^\s+priority: (\d+)", block, flags=re.M)
            if run:
                out[run.group(1)] = int(priority.group(1)) if priority else 0
    return out


def write_yaml(data: dict, path: Path) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def file_tree(root):
    """Every file and folder under root with its size and mtime (Snakemake's own .snakemake/ aside)."""
    return {str(p.relative_to(root)): (p.is_dir(), p.stat().st_size if p.is_file() else 0, p.stat().st_mtime_ns)
            for p in sorted(root.rglob("*")) if ".snakemake" not in p.relative_to(root).parts}
