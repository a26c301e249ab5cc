"""How far a study has got: simulations done and running, and the estimated time left.

Read from the study's folder only (no Snakemake state): a simulation is done when its cs.nc
exists, running when its log (results/<study>/logs/simulate/<run>.log) has a start line and no
end line yet. The time left is the runs' expected times (bandsim.study.estimate_resources)
scaled by how long the finished runs took against their own estimates, less what the running
ones have already run, scheduled longest first on the cores (Study.wall_seconds).
"""

from __future__ import annotations

import datetime
from pathlib import Path

from .design import Study, format_duration, lpt_wall_seconds
from .jobs import ENDED, STARTED


def _wall_time_s(nc_path: Path) -> float | None:
    """The engine's wall_time_s attribute of a run file (None when missing or unreadable)."""
    import xarray as xr

    try:
        with xr.open_dataset(nc_path) as ds:
            value = ds.attrs.get("wall_time_s")
    except (OSError, ValueError, RuntimeError):
        return None
    return float(value) if value is not None else None


def _started(log: Path) -> datetime.datetime | None:
    """Start time of a simulation that is still running (its log's first line), else None."""
    try:
        lines = log.read_text().splitlines()
    except OSError:
        return None
    if not lines or not lines[0].startswith(STARTED + " "):
        return None
    if any(line.startswith(ENDED + " ") for line in lines[1:]):
        return None
    try:
        return datetime.datetime.fromisoformat(lines[0].split(" ", 1)[1].strip())
    except ValueError:
        return None


def progress(study: Study, root=".", cores: int = 1, now: datetime.datetime | None = None) -> dict:
    """Progress of ``study`` in ``root``/results/<name>/ on ``cores`` cores.

    Returns total, done, running (run counts), speed_factor (measured / expected wall time of the
    finished runs; 1 before any finishes) and seconds_left (estimate)."""
    now = now or datetime.datetime.now(datetime.timezone.utc)
    results = Path(root) / study.results
    done_measured = done_expected = 0.0
    done, running, left = [], [], []
    for rid in study.longest_first():
        expected = study.estimate(rid)["seconds"]
        nc = results / "runs" / rid / "cs.nc"
        if nc.is_file():
            done.append(rid)
            wall = _wall_time_s(nc)
            if wall is not None:
                done_measured += wall
                done_expected += expected
            continue
        start = _started(results / "logs" / "simulate" / f"{rid}.log")
        if start is not None:
            running.append((rid, expected, (now - start).total_seconds()))
        else:
            left.append((rid, expected))
    factor = done_measured / done_expected if done_expected > 0 else 1.0
    jobs = [(max(0.0, factor * e - elapsed), study.runs[r].threads) for r, e, elapsed in running]
    jobs += [(factor * e, study.runs[r].threads) for r, e in left]
    return dict(total=len(study.runs), done=len(done), running=len(running), speed_factor=factor,
                seconds_left=lpt_wall_seconds(jobs, cores))


def progress_line(study: Study, root=".", cores: int = 1, now=None) -> str:
    """One line: ``study default: 5 of 18 simulations done, 2 running; about 42 min left on 2 cores``."""
    p = progress(study, root, cores, now)
    text = f"study {study.name}: {p['done']} of {p['total']} simulations done"
    if p["running"]:
        text += f", {p['running']} running"
    if p["done"] == p["total"]:
        return text
    basis = (f"the finished runs took {p['speed_factor']:.2f} x their estimate" if p["done"]
             else "from the estimate alone")
    return f"{text}; about {format_duration(p['seconds_left'])} left on {cores} core{'s' if cores != 1 else ''} ({basis})"
