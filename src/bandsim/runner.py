"""A whole run: fill, settle, rotate, sample, write. Composes params, fill, system, recorder, store.

``simulate(config)`` returns the run's Dataset (docs/schema.md); ``run_to_file(config, out)`` is
what `bandsim run` and the study's simulate rule both call: it writes the file atomically,
resumes from a checkpoint, and when the engine stops the run (SimulationError) keeps what was
computed (OUT.partial.nc, complete = 0, beside the output; the last periodic checkpoint stays) and
says how to go on. The rotation loop (``rotate``) only steps and samples (the Recorder, in
bandsim.recorder); progress (a bar or log lines), checkpoints and stop requests are hooks called
after each chunk of steps. Exit statuses and signals belong to the commands (bandsim.command).
"""

from __future__ import annotations

import math
import sys
import time as _time
from pathlib import Path

import numpy as np
import xarray as xr

from .fill import pour
from .params import ArgumentError, RunConfig
from .recorder import Recorder, n_sampling_intervals, steps_per_sample
from .store import write_netcdf
from .system import SimulationError, System
from .threads import check_threads

CHUNK_STEPS = 500  # steps between hook calls (stop requests are polled this often)


class Interrupted(RuntimeError):
    """The run was asked to stop (SIGTERM/SIGINT) and wrote a checkpoint to resume from."""


class RunStopped(SimulationError):
    """The engine stopped the rotating run. ``cause`` is the engine's (SimulationError.Cause),
    ``engine_message`` its message; ``partial`` is the Dataset of the samples up to the stop
    (complete = 0); ``checkpoint`` (path or None) and ``checkpoint_revolution`` the last checkpoint,
    from which the same command resumes once the cause is relaxed."""

    def __init__(self, stop: SimulationError, partial: xr.Dataset, checkpoint=None, checkpoint_revolution=None,
                 worst_overlap: float = 0.0, bound: float = 0.0):
        super().__init__(str(stop), stop.cause)
        self.engine_message, self.partial = str(stop), partial
        self.checkpoint, self.checkpoint_revolution = checkpoint, checkpoint_revolution
        self.worst_overlap, self.bound = worst_overlap, bound
        self.partial_path = None

    @property
    def overlap(self) -> bool:
        """Whether the stop was an overlap beyond max_overlap (a bound that changes no result bit)."""
        return self.cause is SimulationError.Cause.OVERLAP

    @property
    def stopped_at_revolution(self) -> float:
        return float(self.partial.rotation[-1])

    def suggested_bound(self) -> float | None:
        """A max_overlap that lets the run pass this stop (25 % above the overlap met), if below 1."""
        value = math.ceil(100 * 1.25 * max(self.worst_overlap, self.bound)) / 100
        return value if value < 1.0 else None


def as_config(config) -> RunConfig:
    if isinstance(config, RunConfig):
        return config
    return RunConfig.from_dict(config)


def prepare(cfg: RunConfig, progress=None) -> System:
    """A settled bed in the resting drum, ready to rotate."""
    rng = np.random.default_rng(cfg.seed)
    system = pour(cfg, rng, lambda pos, radius, species: System(cfg, pos, radius, species),
                  progress=progress)
    system.time = 0.0  # time counts from the start of rotation
    system.steps = 0
    return system


def steps_per_checkpoint(cfg: RunConfig) -> int | None:
    """Steps between periodic checkpoints: a whole number of sampling intervals (the nearest to
    checkpoint_every_rev). Checkpoints then fall on samples, which end a chunk of steps anyway, so
    the cadence changes no bit (the engine's clock sums the steps of each chunk)."""
    if cfg.checkpoint_every_rev is None:
        return None
    return steps_per_sample(cfg) * max(1, int(round(cfg.checkpoint_every_rev / cfg.sample_every_rev)))


# ---- hooks around the loop -----------------------------------------------------------------------
class Hook:
    """Called after every chunk of steps; ``every`` (steps, or None) makes the loop stop exactly on
    multiples of it, so that the hook sees them."""

    every: int | None = None

    def after_chunk(self, system: System, recorder: Recorder, total_steps: int) -> None:
        pass

    def close(self) -> None:
        pass


class ProgressBar(Hook):
    """A tqdm bar in revolutions, for a terminal."""

    def __init__(self, cfg: RunConfig, recorder: Recorder):
        from tqdm.auto import tqdm

        self.cfg, self.seen = cfg, recorder.n
        self.bar = tqdm(total=round(n_sampling_intervals(cfg) * cfg.sample_every_rev, 6), unit="rev",
                        initial=round(max(0, recorder.n - 1) * cfg.sample_every_rev, 6), desc="rotating",
                        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} rev [{elapsed}<{remaining}]{postfix}")

    def after_chunk(self, system, recorder, total_steps):
        if recorder.n > self.seen:
            self.bar.update((recorder.n - self.seen) * self.cfg.sample_every_rev)
            self.bar.set_postfix_str(f"t = {system.time:.2f} s")
            self.seen = recorder.n

    def close(self):
        self.bar.close()


# A log (stderr not a terminal) gets a progress line every PROGRESS_EVERY_REV revolutions or every
# PROGRESS_EVERY_S seconds, whichever is rarer: a line a minute at most, and none that says nothing new.
PROGRESS_EVERY_REV = 1.0
PROGRESS_EVERY_S = 60.0


class ProgressLines(Hook):
    """Progress lines on stderr for a log file: revolution done/total, particle-steps/s of this
    process, and the time left at that rate. ``clock``: wall time in seconds."""

    def __init__(self, cfg: RunConfig, system: System, total_steps: int, clock=_time.perf_counter):
        self.total_rev = n_sampling_intervals(cfg) * cfg.sample_every_rev
        self.total_steps, self.n_grains, self.clock = total_steps, len(system.radius), clock
        self.steps0, self.t0 = system.steps, clock()
        self.last_rev, self.last_t = self.revolution(system.steps), self.t0

    def revolution(self, steps: int) -> float:
        """Revolutions done, as the samples count them (the last sample is at total_rev)."""
        return self.total_rev * steps / self.total_steps if self.total_steps else self.total_rev

    def after_chunk(self, system, recorder, total_steps):
        now, rev = self.clock(), self.revolution(system.steps)
        if rev < self.last_rev + PROGRESS_EVERY_REV - 1e-9 or now - self.last_t < PROGRESS_EVERY_S:
            return
        elapsed = now - self.t0
        rate = self.n_grains * (system.steps - self.steps0) / elapsed if elapsed > 0 else 0.0  # particle-steps/s
        left = self.n_grains * (self.total_steps - system.steps) / rate if rate > 0 else float("inf")
        print(f"bandsim: revolution {rev:.1f}/{self.total_rev:.1f}, {rate:.3g} particle-steps/s, "
              f"ETA {_duration(left)}", file=sys.stderr, flush=True)
        self.last_rev, self.last_t = rev, now


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "unknown"
    if seconds < 90:
        return f"{seconds:.0f} s"
    return f"{seconds / 60:.1f} min" if seconds < 5400 else f"{seconds / 3600:.1f} h"


def progress_hooks(cfg: RunConfig, system: System, recorder: Recorder, total_steps: int,
                   show: bool | None) -> list[Hook]:
    """What the user sees of the rotation: ``show`` True a tqdm bar, False nothing; None (the
    default) a bar on a terminal, progress lines (ProgressLines) in a log."""
    if show is None:
        if not sys.stderr.isatty():
            return [ProgressLines(cfg, system, total_steps)]
        show = True
    return [ProgressBar(cfg, recorder)] if show else []


class Checkpoints(Hook):
    """Periodic checkpoints (every checkpoint_every_rev) and, on a stop request (``should_stop()``
    returns a reason), one more checkpoint and Interrupted."""

    def __init__(self, cfg: RunConfig, directory, should_stop=None, wall_before: float = 0.0,
                 last=None):
        self.cfg, self.directory, self.should_stop = cfg, directory, should_stop
        self.every = steps_per_checkpoint(cfg) if directory is not None else None
        self.chash = cfg.config_hash()
        self.wall_before, self.t0 = wall_before, _time.perf_counter()
        self.last = last  # (path, revolution) of the newest checkpoint of this run

    def rotation_wall(self) -> float:
        return self.wall_before + _time.perf_counter() - self.t0

    def save(self, system, recorder) -> Path:
        from . import checkpoint

        path = checkpoint.save(self.directory, system, dict(recorder.to_extra(), rotation_wall_s=self.rotation_wall()),
                               self.chash)
        self.last = (path, system.time * self.cfg.rotation_rate)
        return path

    def after_chunk(self, system, recorder, total_steps):
        if system.steps >= total_steps:
            return
        if self.every is not None and system.steps % self.every == 0:
            self.save(system, recorder)
        reason = self.should_stop() if self.should_stop is not None else None
        if reason:
            at = f"{reason} at revolution {system.time * self.cfg.rotation_rate:.2f}"
            if self.directory is None:
                raise Interrupted(f"{at}; no checkpoint directory was given, nothing saved")
            path = self.save(system, recorder)
            raise Interrupted(f"{at}: checkpoint written to {path}; run the same command again to resume")


def rotate(system: System, recorder: Recorder, total_steps: int, hooks=()) -> None:
    """Advance the rotating drum to ``total_steps``, sampling every recorder.per_sample steps and
    calling the hooks after each chunk (at most CHUNK_STEPS, ending on every cadence)."""
    cadences = [recorder.per_sample] + [h.every for h in hooks if h.every]
    while system.steps < total_steps:
        chunk = min([CHUNK_STEPS, total_steps - system.steps] + [c - system.steps % c for c in cadences])
        system.run(chunk)
        if system.steps % recorder.per_sample == 0:
            recorder.sample(system)
        for hook in hooks:
            hook.after_chunk(system, recorder, total_steps)


# ---- a run ------------------------------------------------------------------------------------------
def simulate(config, progress: bool | None = None, checkpoint_dir=None, fresh: bool = False,
             should_stop=None) -> xr.Dataset:
    """Run one simulation and return its Dataset (docs/schema.md).

    ``config``: a RunConfig or a dict of its keys. ``progress``: True a tqdm bar, False nothing,
    None (default) a bar when stderr is a terminal and a progress line every revolution or minute,
    whichever is rarer, when it is not (a log). ``checkpoint_dir``: where checkpoints go (every
    ``checkpoint_every_rev`` revolutions, and on a stop request); a checkpoint found there is
    resumed unless ``fresh``. ``should_stop()``: polled every CHUNK_STEPS steps; when it returns a
    reason, a checkpoint is written and Interrupted raised. When the engine stops the rotating run
    RunStopped is raised, carrying the samples so far (``partial``, complete = 0)."""
    from . import checkpoint

    cfg = as_config(config)
    wall0 = _time.perf_counter()
    ck = None
    if checkpoint_dir is not None:
        if fresh:
            checkpoint.clear(checkpoint_dir)
        else:
            ck = checkpoint.load(checkpoint_dir, cfg.config_hash(), warn=lambda m: print(m, file=sys.stderr))
    if ck is not None:
        system = checkpoint.restore(cfg, ck)
        recorder = Recorder.from_extra(cfg, ck)
        wall_before = ck["meta"]["rotation_wall_s"]
        last = (ck["path"], system.time * cfg.rotation_rate)
        print(f"bandsim: resuming from {ck['path']} at revolution {last[1]:.2f}", file=sys.stderr)
    else:
        system = prepare(cfg)
        system.omega_drum = cfg.omega_drum
        recorder, wall_before, last = Recorder(cfg), 0.0, None
        recorder.sample(system)

    ckpts = Checkpoints(cfg, checkpoint_dir, should_stop, wall_before, last)
    total_steps = n_sampling_intervals(cfg) * recorder.per_sample
    shown = progress_hooks(cfg, system, recorder, total_steps, progress)

    def attrs():
        rot_wall = ckpts.rotation_wall()
        return dict(n_small=cfg.n_small, n_large=cfg.n_large, dt=cfg.dt, collision_time=cfg.collision_time,
                    steps=system.steps, wall_time_s=_time.perf_counter() - wall0, rotation_wall_time_s=rot_wall,
                    particle_steps_per_s=len(system.radius) * system.steps / rot_wall if rot_wall > 0 else 0.0,
                    worst_overlap=system.worst_overlap, impact_speed=cfg.impact_speed, resumed=int(ck is not None))

    try:
        rotate(system, recorder, total_steps, hooks=(*shown, ckpts))
    except SimulationError as exc:
        partial = recorder.dataset(system, attrs(), complete=False, stop_reason=str(exc))
        path, rev = ckpts.last if ckpts.last else (None, None)
        raise RunStopped(exc, partial, path, rev, worst_overlap=system.worst_overlap,
                         bound=cfg.max_overlap) from exc
    finally:
        for hook in shown:
            hook.close()
    return recorder.dataset(system, attrs())


def partial_path(out) -> Path:
    """Where a stopped run's samples go: OUTPUT.partial.nc beside OUTPUT.nc (never the output itself)."""
    out = Path(out)
    return out.with_name(f"{out.stem}.partial.nc")


CLI_RESUME_HINT = ("raise max_overlap (the config key, or --max-overlap; it changes no result bit) and run "
                   "the same command again")


def run_to_file(config, out, threads: int | None = None, checkpoint_dir=None, fresh: bool = False,
                should_stop=None, progress: bool | None = None, runtime: dict | None = None,
                resume_hint: str = CLI_RESUME_HINT) -> xr.Dataset:
    """Run one simulation into the netCDF file ``out`` (written atomically); returns its Dataset.

    ``threads`` and ``runtime`` (keys that change no result bit: max_overlap, checkpoint_every_rev)
    override the config. Checkpoints go to ``checkpoint_dir`` (default OUT.checkpoint/) and are
    removed once the file is written. When the engine stops the run, the samples so far go to
    OUT.partial.nc (complete = 0), the last checkpoint is kept, and RunStopped is raised with a
    message that says how to go on (``resume_hint``: what to change, e.g. for the CLI)."""
    from . import checkpoint

    out = Path(out)
    if out.suffix != ".nc":
        raise ArgumentError(f"-o {out}: the output must be a netCDF file ending in .nc")
    cfg = as_config(config)
    changes = dict(runtime or {})
    if threads is not None:
        changes["threads"] = int(threads)
    if changes:
        cfg = cfg.replace(**changes)
    check_threads(cfg.threads)
    ckdir = Path(checkpoint_dir) if checkpoint_dir else out.with_name(out.name + ".checkpoint")
    partial = partial_path(out)
    if fresh:
        partial.unlink(missing_ok=True)
    try:
        ds = simulate(cfg, progress=progress, checkpoint_dir=ckdir, fresh=fresh, should_stop=should_stop)
    except RunStopped as stop:
        write_netcdf(stop.partial, partial)
        stop.partial_path = partial
        stop.args = (describe_stop(stop, resume_hint),)
        raise
    write_netcdf(ds, out)
    partial.unlink(missing_ok=True)  # an earlier stop's samples: superseded
    checkpoint.clear(ckdir)
    try:
        ckdir.rmdir()
    except OSError:
        pass
    return ds


def describe_stop(stop: RunStopped, resume_hint: str = CLI_RESUME_HINT) -> str:
    """The stop, what was kept and how to go on, in one message."""
    n = stop.partial.sizes["time"]
    text = (f"{stop.engine_message}. Nothing computed is lost: the {n} samples up to revolution "
            f"{stop.stopped_at_revolution:.2f} are in {stop.partial_path} (complete = 0)")
    if stop.checkpoint is not None:
        where = f"it resumes from the checkpoint at revolution {stop.checkpoint_revolution:.2f} ({stop.checkpoint})"
    else:
        where = ("no checkpoint was written (set checkpoint_every_rev, which changes no result bit), so the "
                 "run starts over")
    if stop.overlap:
        bound = stop.suggested_bound()
        hint = resume_hint + (f" (e.g. max_overlap: {bound:g})" if bound else "")
        return f"{text}. To go on, {hint}: {where}"
    return (f"{text}. A NaN or a grain out of the drum means the time step is too large for this run: lower "
            f"dt (raise dt_fraction), which changes the results, and start over (the checkpoint belongs to "
            f"the old dt)")
