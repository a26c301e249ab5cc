"""A whole run: fill, settle, rotate, sample, write. Composes params, fill, system, observe, store.

``simulate(config)`` returns the run's Dataset (docs/schema.md); ``run_to_file(config, out)`` is
what `bandsim run` and the study's simulate rule both call: it writes the file atomically,
resumes from a checkpoint, and when the engine stops the run (SimulationError) keeps what was
computed (OUT.partial.nc, complete = 0, beside the output; the last periodic checkpoint stays) and
says how to go on. The rotation loop (``rotate``) only steps and samples; progress bar,
checkpoints and stop requests are hooks called after each chunk of steps.
"""

from __future__ import annotations

import math
import os
import sys
import time as _time
from pathlib import Path

import numpy as np
import xarray as xr

from .fill import pour
from .observe import axial_counts, cap_gap_counts, radial_segregation, slice_radial_means, surface_angle
from .params import RunConfig
from .provenance import engine_digest
from .store import make_dataset, write_netcdf
from .system import SimulationError, System

CHUNK_STEPS = 500  # steps between hook calls (stop requests are polled this often)


class Interrupted(RuntimeError):
    """The run was asked to stop (SIGTERM/SIGINT) and wrote a checkpoint to resume from."""


class ArgumentError(ValueError):
    """A bad argument to a run (not a parameter): an output name, a thread count; exit status 2."""


class RunStopped(SimulationError):
    """The engine stopped the rotating run. ``partial`` is the Dataset of the samples up to the stop
    (complete = 0); ``checkpoint`` (path or None) and ``checkpoint_revolution`` the last checkpoint,
    from which the same command resumes once the cause is relaxed; ``cause`` the engine's message."""

    def __init__(self, cause: str, partial: xr.Dataset, checkpoint=None, checkpoint_revolution=None,
                 overlap: bool = False, worst_overlap: float = 0.0, bound: float = 0.0):
        super().__init__(cause)
        self.cause, self.partial = cause, partial
        self.checkpoint, self.checkpoint_revolution = checkpoint, checkpoint_revolution
        self.overlap, self.worst_overlap, self.bound = overlap, worst_overlap, bound
        self.partial_path = None

    @property
    def stopped_at_revolution(self) -> float:
        return float(self.partial.rotation[-1])

    def suggested_bound(self) -> float | None:
        """A max_overlap that lets the run pass this stop (25 % above the overlap met), if below 1."""
        value = math.ceil(100 * 1.25 * max(self.worst_overlap, self.bound)) / 100
        return value if value < 1.0 else None


# Exit statuses of a run (the `bandsim run` command and the study's simulate jobs).
EXIT_INPUT = 2
EXIT_UNPHYSICAL = 3
EXIT_FILL = 4
EXIT_CHECKPOINT = 5
EXIT_INTERRUPTED = 75  # EX_TEMPFAIL: run again to resume


def exit_status(exc: BaseException) -> tuple[int | None, str]:
    """(exit status, message) of a run that raised ``exc``; (None, "") for an error that is a bug
    (it should end with its traceback). Only configuration and argument errors are status 2."""
    from .checkpoint import CheckpointError
    from .fill import FillError
    from .params import ConfigError

    if isinstance(exc, (ConfigError, ArgumentError)):
        return EXIT_INPUT, f"error: {exc}"
    if isinstance(exc, FileNotFoundError):  # a path argument that does not exist
        return EXIT_INPUT, f"error: {exc.strerror or exc}: {exc.filename}"
    if isinstance(exc, RunStopped):
        return EXIT_UNPHYSICAL, f"error: simulation stopped: {exc}"
    if isinstance(exc, SimulationError):
        return EXIT_UNPHYSICAL, (f"error: simulation stopped while the bed settled: {exc}; no output was "
                                 "written (nothing was computed beyond the fill)")
    if isinstance(exc, FillError):
        return EXIT_FILL, f"error: filling failed: {exc}; no output was written"
    if isinstance(exc, CheckpointError):
        return EXIT_CHECKPOINT, f"error: {exc}; no output was written"
    if isinstance(exc, Interrupted):
        return EXIT_INTERRUPTED, str(exc)
    return None, ""


class StopOnSignal:
    """``with StopOnSignal() as stop:`` turns SIGTERM / SIGINT into a polite request: ``stop()``
    returns the reason, the run checkpoints and raises Interrupted (exit 75)."""

    def __init__(self):
        self.reason = None
        self._old = {}

    def __call__(self):
        return self.reason

    def _handler(self, signum, frame):
        import signal

        self.reason = f"interrupted by {signal.Signals(signum).name}"

    def __enter__(self):
        import signal

        self._old = {s: signal.signal(s, self._handler) for s in (signal.SIGTERM, signal.SIGINT)}
        return self

    def __exit__(self, *exc):
        import signal

        for s, h in self._old.items():
            signal.signal(s, h)
        return False


def as_config(config) -> RunConfig:
    if isinstance(config, RunConfig):
        return config
    return RunConfig.from_dict(config)


def slurm_threads() -> int | None:
    """Inside a SLURM job the thread count follows the job's CPU allocation (SLURM_CPUS_PER_TASK)."""
    value = os.environ.get("SLURM_CPUS_PER_TASK")
    if not value:
        return None
    try:
        return max(1, int(value))
    except ValueError:
        raise ArgumentError(f"SLURM_CPUS_PER_TASK = {value!r} is not an integer") from None


def check_threads(threads: int) -> None:
    """ArgumentError when more threads are asked than Numba can use on this machine."""
    import numba

    available = numba.config.NUMBA_NUM_THREADS
    if not 1 <= int(threads) <= available:
        raise ArgumentError(f"threads = {threads} is not available on this machine; allowed: 1 to "
                            f"{available} (NUMBA_NUM_THREADS)")


def prepare(cfg: RunConfig, progress=None) -> System:
    """A settled bed in the resting drum, ready to rotate."""
    rng = np.random.default_rng(cfg.seed)
    system = pour(cfg, rng, lambda pos, radius, species: System.from_config(cfg, pos, radius, species),
                  progress=progress)
    system.time = 0.0  # time counts from the start of rotation
    system.steps = 0
    return system


def steps_per_sample(cfg: RunConfig) -> int:
    return max(1, int(round(cfg.sample_every_rev / cfg.rotation_rate / cfg.dt)))


def steps_per_checkpoint(cfg: RunConfig) -> int | None:
    """Steps between periodic checkpoints: a whole number of sampling intervals (the nearest to
    checkpoint_every_rev). Checkpoints then fall on samples, which end a chunk of steps anyway, so
    the cadence changes no bit (the engine's clock sums the steps of each chunk)."""
    if cfg.checkpoint_every_rev is None:
        return None
    return steps_per_sample(cfg) * max(1, int(round(cfg.checkpoint_every_rev / cfg.sample_every_rev)))


def n_samples(cfg: RunConfig) -> int:
    """Sampling intervals in the run (the samples are one more: the first at rotation start)."""
    return int(math.floor(cfg.revolutions / cfg.sample_every_rev + 1e-9))


# ---- the samples of a run -----------------------------------------------------------------------
class Recorder:
    """Samples (every sample_every_rev) and snapshots (at snapshot_revolutions) of one run: taken
    from a System, kept through checkpoints (to_extra/from_extra), assembled into the Dataset."""

    FIELDS = ("time", "rotation", "cs", "cl", "r_mean_s", "r_mean_l", "cap_cs", "cap_cl",
              "kinetic_energy", "radial_segregation", "surface_angle")

    def __init__(self, cfg: RunConfig):
        self.cfg = cfg
        self.edges = cfg.slice_edges()
        self.gap_edges = cfg.cap_gap_edges()
        self.per_sample = steps_per_sample(cfg)
        self.rows = {k: [] for k in self.FIELDS}
        # sample index of each snapshot: the sample nearest the requested revolution
        rev_per_sample = self.per_sample * cfg.dt * cfg.rotation_rate
        wanted = [min(n_samples(cfg), int(round(r / rev_per_sample))) for r in cfg.snapshot_revolutions or ()]
        self.snapshot_at = sorted(set(wanted))
        self.snapshots = {"index": [], "time": [], "rotation": [], "position": []}

    @property
    def n(self) -> int:
        return len(self.rows["time"])

    def sample(self, system: System) -> None:
        cfg, pos, species, radius = self.cfg, system.pos, system.species, system.radius
        cs, cl = axial_counts(pos[:, 2], species, self.edges)
        rs, rl = slice_radial_means(pos, species, self.edges)
        ccs, ccl = cap_gap_counts(pos[:, 2], radius, species, cfg.drum_length, self.gap_edges)
        index = self.n
        row = dict(time=system.time, rotation=system.time * cfg.rotation_rate, cs=cs, cl=cl,
                   r_mean_s=rs, r_mean_l=rl, cap_cs=ccs, cap_cl=ccl,
                   kinetic_energy=system.kinetic_energy(),
                   radial_segregation=radial_segregation(pos, species),
                   surface_angle=surface_angle(pos, radius, 2.0 * cfg.R_L))
        for k, v in row.items():
            self.rows[k].append(v)
        if index in self.snapshot_at:
            self.snapshots["index"].append(index)
            self.snapshots["time"].append(system.time)
            self.snapshots["rotation"].append(row["rotation"])
            self.snapshots["position"].append(system.by_id(pos).astype(np.float32))

    def to_extra(self) -> dict:
        """Arrays for a checkpoint (checkpoint.save's ``extra``)."""
        out = {f"sample_{k}": np.array(v) for k, v in self.rows.items()}
        pos = self.snapshots["position"]
        out.update(snapshot_index=np.array(self.snapshots["index"], dtype=np.int64),
                   snapshot_time=np.array(self.snapshots["time"], dtype=np.float64),
                   snapshot_rotation=np.array(self.snapshots["rotation"], dtype=np.float64),
                   snapshot_position=np.array(pos, dtype=np.float32) if pos else np.zeros((0, 0, 3), np.float32))
        return out

    @classmethod
    def from_extra(cls, cfg: RunConfig, ck: dict) -> "Recorder":
        from .checkpoint import CheckpointError

        rec = cls(cfg)
        missing = [k for k in rec.FIELDS if f"extra_sample_{k}" not in ck] + \
                  [k for k in ("index", "time", "rotation", "position") if f"extra_snapshot_{k}" not in ck]
        if missing:
            raise CheckpointError(f"the checkpoint {ck.get('path', '')} was written by an older bandsim "
                                  f"(it lacks {', '.join(missing)}); run with --fresh to start over")
        for k in rec.FIELDS:
            rec.rows[k] = list(ck[f"extra_sample_{k}"])
        for k in ("index", "time", "rotation", "position"):
            rec.snapshots[k] = list(ck[f"extra_snapshot_{k}"])
        return rec

    def dataset(self, system: System, extra_attrs: dict, complete: bool = True,
                stop_reason: str = "") -> xr.Dataset:
        cfg = self.cfg
        samples = {k: np.array(v) for k, v in self.rows.items()}
        snaps = None
        if cfg.snapshot_revolutions is not None:
            pos = self.snapshots["position"]
            snaps = dict(time=np.array(self.snapshots["time"]), rotation=np.array(self.snapshots["rotation"]),
                         position=np.array(pos) if pos else np.zeros((0, len(system.radius), 3), np.float32),
                         species=system.by_id(system.species), radius=system.by_id(system.radius))
        return make_dataset(samples, 0.5 * (self.edges[1:] + self.edges[:-1]),
                            0.5 * (self.gap_edges[1:] + self.gap_edges[:-1]), cfg.resolved(), extra_attrs,
                            snapshots=snaps, complete=complete, stop_reason=stop_reason,
                            engine_digest=engine_digest(), z_edges=self.edges)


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
    """A tqdm bar in revolutions (only when asked, or when stderr is a terminal)."""

    def __init__(self, cfg: RunConfig, recorder: Recorder, show: bool | None):
        from tqdm.auto import tqdm

        self.cfg, self.seen = cfg, recorder.n
        quiet = (not sys.stderr.isatty()) if show is None else (not show)
        self.bar = tqdm(total=round(n_samples(cfg) * cfg.sample_every_rev, 6), unit="rev", disable=quiet,
                        initial=round((recorder.n - 1) * cfg.sample_every_rev, 6), desc="rotating",
                        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} rev [{elapsed}<{remaining}]{postfix}")

    def after_chunk(self, system, recorder, total_steps):
        if recorder.n > self.seen:
            self.bar.update((recorder.n - self.seen) * self.cfg.sample_every_rev)
            self.bar.set_postfix_str(f"t = {system.time:.2f} s")
            self.seen = recorder.n

    def close(self):
        self.bar.close()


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

    ``config``: a RunConfig or a dict of its keys. ``progress``: show a tqdm bar (default: only
    when stderr is a terminal). ``checkpoint_dir``: where checkpoints go (every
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
    bar = ProgressBar(cfg, recorder, progress)
    total_steps = n_samples(cfg) * recorder.per_sample

    def attrs():
        rot_wall = ckpts.rotation_wall()
        return dict(n_small=cfg.n_small, n_large=cfg.n_large, dt=cfg.dt, collision_time=cfg.collision_time,
                    steps=system.steps, wall_time_s=_time.perf_counter() - wall0, rotation_wall_time_s=rot_wall,
                    particle_steps_per_s=len(system.radius) * system.steps / rot_wall if rot_wall > 0 else 0.0,
                    worst_overlap=system.worst_overlap, impact_speed=cfg.impact_speed, resumed=int(ck is not None))

    try:
        rotate(system, recorder, total_steps, hooks=(bar, ckpts))
    except SimulationError as exc:
        partial = recorder.dataset(system, attrs(), complete=False, stop_reason=str(exc))
        path, rev = ckpts.last if ckpts.last else (None, None)
        raise RunStopped(str(exc), partial, path, rev, overlap="max_overlap" in str(exc),
                         worst_overlap=system.worst_overlap, bound=cfg.max_overlap) from exc
    finally:
        bar.close()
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
    text = (f"{stop.cause}. Nothing computed is lost: the {n} samples up to revolution "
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
