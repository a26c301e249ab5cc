"""The study's jobs: a run's config.yaml, its simulation (the engine's run_to_file), its log.

Units: SI. Exit statuses are `bandsim run`'s (bandsim.command.exit_status): 0 done, 2 bad input,
3 stopped by the engine (the samples so far in cs.partial.nc), 4 the bed did not settle,
5 checkpoint error, 75 interrupted after a checkpoint.
"""

from __future__ import annotations

import contextlib
import datetime
import os
import shutil
import socket
import sys
import traceback
from pathlib import Path

import yaml

from ..atomic import write_text
from ..params import RunConfig
from ..command import StopOnSignal, exit_status
from ..runner import run_to_file
from ..threads import slurm_threads

# A simulation's log opens with "started <UTC time>" and closes with "ended <UTC time>, exit
# status N" (bandsim.study.progress reads them).
STARTED, ENDED = "started", "ended"
STUDY_RESUME_HINT = ("raise run.max_overlap in the study file (a runtime key: it reruns nothing else) and "
                     "run Snakemake again")


def config_text(config: dict) -> str:
    """Canonical YAML text of a run config (sorted keys, one per line)."""
    return yaml.safe_dump(config, sort_keys=True, default_flow_style=False)


def write_run_config(config: dict, path) -> bool:
    """Write the run's config.yaml only when its content changes (keeps the mtime otherwise).

    Returns True when the file was (re)written; written atomically."""
    path = Path(path)
    text = config_text(config)
    if path.is_file() and path.read_text() == text:
        return False
    write_text(path, text)
    return True


def job_threads(requested: int) -> int:
    """Threads for this job: SLURM_CPUS_PER_TASK inside a SLURM job, else ``requested``."""
    inside = slurm_threads()
    return inside if inside is not None else max(1, int(requested))


def checkpoint_dir_for(config, out_path, runtime: dict | None = None) -> Path:
    """``cs.nc.checkpoint-<config hash>/`` beside the output: the hash is the one the checkpoint
    itself checks (bandsim.params.RunConfig.config_hash: every key that changes a result bit), so
    a changed run never meets an incompatible checkpoint, and a change of a bit-neutral key
    (max_overlap, checkpoint cadence) resumes from the same one. ``config``: a RunConfig, a dict
    or the path of a config.yaml."""
    if isinstance(config, (str, Path)):
        config = RunConfig.from_yaml(config)
    elif not isinstance(config, RunConfig):
        config = RunConfig.from_dict(config)
    if runtime:
        config = config.replace(**runtime)
    out = Path(out_path)
    return out.with_name(f"{out.name}.checkpoint-{config.config_hash()[:12]}")


def run_simulation(config_path, out_path, threads: int = 1, runtime: dict | None = None) -> int:
    """Run one simulation from a per-run config.yaml into a netCDF file; returns the exit status.

    ``runtime``: the run's runtime keys (max_overlap, checkpoint_every_rev). The file is written
    atomically (nothing at ``out_path`` on failure); on SIGTERM (e.g. a SLURM time limit) a
    checkpoint is written and 75 returned, and the next attempt resumes from it; when the engine
    stops the run, cs.partial.nc holds the samples so far and the log says how to go on.
    Checkpoint directories of other configurations are removed first."""
    out = Path(out_path)
    runtime = dict(runtime or {})
    runtime.pop("threads", None)
    print(f"{STARTED} {_now()}", flush=True)
    code = None
    try:
        cfg = RunConfig.from_yaml(config_path).replace(threads=int(threads), **runtime)
        ckdir = checkpoint_dir_for(cfg, out)
        for stale in out.parent.glob(f"{out.name}.checkpoint*"):
            if stale != ckdir and stale.is_dir():
                shutil.rmtree(stale)
        print(f"host {socket.gethostname()}, SLURM_JOB_ID {os.environ.get('SLURM_JOB_ID', 'none')}, "
              f"threads {int(threads)}, runtime {runtime}\nbandsim run {config_path} -o {out} "
              f"--checkpoint-dir {ckdir}", flush=True)
        with StopOnSignal() as stop:
            ds = run_to_file(cfg, out, checkpoint_dir=ckdir, should_stop=stop, resume_hint=STUDY_RESUME_HINT)
        print(f"wrote {out}: {ds.attrs['n_small']} small + {ds.attrs['n_large']} large grains", flush=True)
        code = 0
    except BaseException as exc:
        code, message = exit_status(exc)
        if code is None:
            raise
        print(f"bandsim: {message}", file=sys.stderr, flush=True)
    finally:
        print(f"{ENDED} {_now()}, exit status {'none (an error, traceback below)' if code is None else code}",
              flush=True)
    return code


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


@contextlib.contextmanager
def log_to(path):
    """Send stdout and stderr (warnings, progress, a traceback on failure) to a log file."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", buffering=1) as log:
        old = sys.stdout, sys.stderr
        sys.stdout = sys.stderr = log
        try:
            yield log
        except BaseException:
            traceback.print_exc(file=log)
            raise
        finally:
            sys.stdout, sys.stderr = old
