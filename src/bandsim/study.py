"""The parameter study behind the Snakemake workflow (Snakefile, docs/study.md).

A sweep file (config/sweep.yaml, schema workflow/schemas/sweep.schema.yaml) names drum lengths
(m), friction contrasts mu_SS/mu_LL and seeds; the study is their full product. Every other run
parameter comes from the file's ``run:`` section, with the engine's defaults where absent.

This module holds everything the workflow does, so that the Snakefile and the scripts in
workflow/scripts/ stay thin: load and validate a sweep, expand it into runs with stable ids
(``L40cm_c0.50_s1``), estimate each run's runtime and memory, write the per-run YAML config, run
one simulation, analyse one run (metrics, Delta_seg series, figures), and build the summary table
and the phase diagrams. It never imports Snakemake. Units: SI (m, s) unless a name says otherwise
(``_cm``, ``_min``, ``_mb``, ``_kb``).
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import math
import os
import shutil
import socket
import sys
import traceback
from dataclasses import dataclass
from importlib.util import find_spec
from pathlib import Path

import yaml

from .params import ConfigError, RunConfig

__all__ = [
    "SweepError",
    "Run",
    "Study",
    "SWEPT_KEYS",
    "RUNTIME_KEYS",
    "RUNS_COLUMNS",
    "default_schema_path",
    "load_sweep_file",
    "validate_sweep",
    "format_number",
    "run_id",
    "run_config_dict",
    "expand_runs",
    "estimate_resources",
    "config_text",
    "write_run_config",
    "job_threads",
    "engine_source_digest",
    "warm_numba_cache",
    "checkpoint_dir_for",
    "run_simulation",
    "analyze_run",
    "runs_table",
    "write_runs_csv",
    "write_phase_diagrams",
    "log_to",
]

# RunConfig keys set by the sweep itself (not allowed in the ``run:`` section).
SWEPT_KEYS = ("drum_length", "mu_ss", "seed")
# RunConfig keys that change no result and are therefore not written into the per-run config
# (so that changing them reruns nothing): the thread count is given to each job at run time.
RUNTIME_KEYS = ("threads",)


class SweepError(ValueError):
    """A sweep file that cannot run; the message names the key (and the run, for run values)."""


# ---- sweep file ------------------------------------------------------------------------------
def default_schema_path() -> Path:
    """workflow/schemas/sweep.schema.yaml: beside the working directory's workflow, else the repo's."""
    rel = Path("workflow") / "schemas" / "sweep.schema.yaml"
    for base in (Path.cwd(), Path(__file__).resolve().parents[2]):
        if (base / rel).is_file():
            return base / rel
    raise FileNotFoundError(f"cannot find {rel} in {Path.cwd()} or the bandsim source tree")


def load_sweep_file(path) -> dict:
    """Parse a sweep YAML file into a dict (not yet validated)."""
    path = Path(path)
    if not path.is_file():
        raise SweepError(f"sweep file {str(path)!r} does not exist")
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict):
        raise SweepError(f"sweep file {str(path)!r} must hold a mapping of keys to values")
    return data


def _json_path(error) -> str:
    """``contrasts[1]`` / ``run.fill_fraction`` for a jsonschema error."""
    out = ""
    for part in error.absolute_path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def _defaulting_validator(schema: dict):
    """A Draft 2020-12 validator that also fills each ``default`` in (as snakemake.utils.validate does)."""
    from jsonschema import Draft202012Validator, validators

    check_properties = Draft202012Validator.VALIDATORS["properties"]

    def properties(validator, props, instance, sub):
        if isinstance(instance, dict):
            for key, subschema in props.items():
                if "default" in subschema:
                    instance.setdefault(key, json.loads(json.dumps(subschema["default"])))
        yield from check_properties(validator, props, instance, sub)

    return validators.extend(Draft202012Validator, {"properties": properties})(schema)


def validate_sweep(config: dict, schema_path=None) -> dict:
    """Check a sweep dict against the JSON schema; returns a copy with the schema defaults filled in.

    Raises SweepError naming the offending key (e.g. ``contrasts[1]: 0 is less than or equal to the
    minimum of 0``). Run values are checked again per run by ``expand_runs``."""
    schema = yaml.safe_load(Path(schema_path or default_schema_path()).read_text())
    config = json.loads(json.dumps(config))  # deep copy, plain types
    errors = sorted(_defaulting_validator(schema).iter_errors(config), key=lambda e: list(e.absolute_path))
    if errors:
        raise SweepError("invalid sweep config: " + "; ".join(_describe(e) for e in errors))
    return config


def _describe(error) -> str:
    """``key: problem`` for one schema error; unknown keys get the list of allowed ones."""
    text = f"{_json_path(error)}: {error.message}"
    if error.validator == "additionalProperties" and isinstance(error.schema.get("properties"), dict):
        text += " (allowed keys: " + ", ".join(error.schema["properties"]) + ")"
        if list(error.absolute_path) == ["run"] and any(f"'{k}'" in error.message for k in SWEPT_KEYS):
            text += "; drum_length, mu_ss and seed are set by drum_lengths, contrasts (x mu_ll) and seeds"
    return text


# ---- runs ------------------------------------------------------------------------------------
def format_number(value: float, min_decimals: int = 0, max_decimals: int = 6) -> str:
    """Shortest fixed-point text with at least ``min_decimals`` decimals that reads back as ``value``."""
    for d in range(min_decimals, max_decimals + 1):
        text = f"{value:.{d}f}"
        if math.isclose(float(text), value, rel_tol=1e-9, abs_tol=1e-12):
            return text
    return f"{value:.{max_decimals}f}"


def run_id(drum_length: float, contrast: float, seed: int) -> str:
    """Stable readable id of a run: drum length in cm, contrast (>= 2 decimals), seed: ``L40cm_c0.50_s1``."""
    return f"L{format_number(100.0 * drum_length)}cm_c{format_number(contrast, 2)}_s{int(seed)}"


def _clean(x: float) -> float:
    """Round off float noise (12 significant digits), e.g. 0.3 x 0.7 -> 0.21."""
    return float(f"{x:.12g}")


def run_config_dict(run_section: dict, drum_length: float, contrast: float, seed: int) -> dict:
    """The complete RunConfig dict of one run (engine defaults filled, threads left out), validated.

    mu_ss = contrast x mu_ll (mu_ll from ``run_section`` or the engine default). Raises ConfigError."""
    base = dict(run_section or {})
    swept = sorted(set(base) & set(SWEPT_KEYS))
    if swept:
        raise ConfigError(f"run.{swept[0]} is set by the sweep (drum_lengths, contrasts, seeds), not in run:")
    mu_ll = base.get("mu_ll", RunConfig().mu_ll)
    base.update(drum_length=float(drum_length), mu_ss=_clean(float(contrast) * float(mu_ll)), seed=int(seed))
    cfg = RunConfig.from_dict(base)
    full = cfg.to_dict()
    for key in RUNTIME_KEYS:
        full.pop(key, None)
    return full


@dataclass(frozen=True)
class Run:
    """One point of the sweep: its id, swept values and complete run configuration."""

    id: str
    drum_length: float  # m
    contrast: float  # mu_SS / mu_LL
    seed: int
    config: dict  # RunConfig keys (threads excluded)

    @property
    def run_config(self) -> RunConfig:
        return RunConfig.from_dict(self.config)

    def swept(self) -> dict:
        """The swept values: drum_length (m), contrast, seed."""
        return {"drum_length": self.drum_length, "contrast": self.contrast, "seed": self.seed}


def expand_runs(sweep: dict) -> dict[str, Run]:
    """Full product drum_lengths x contrasts x seeds, keyed by run id, in that order.

    Every run's configuration is validated with RunConfig.from_dict; a bad value raises SweepError
    naming the run and the key, before any job starts."""
    runs: dict[str, Run] = {}
    section = sweep.get("run") or {}
    for length, contrast, seed in itertools.product(sweep["drum_lengths"], sweep["contrasts"], sweep["seeds"]):
        rid = run_id(length, contrast, seed)
        if rid in runs:
            raise SweepError(f"two sweep points give the run id {rid!r}; make drum_lengths/contrasts distinct")
        try:
            config = run_config_dict(section, length, contrast, seed)
        except ConfigError as exc:
            raise SweepError(f"run {rid} (drum_length={length}, contrast={contrast}, seed={seed}): {exc}") from None
        runs[rid] = Run(rid, float(length), float(contrast), int(seed), config)
    return runs


# ---- resources -------------------------------------------------------------------------------
RESOURCE_DEFAULTS = dict(throughput_per_thread=6.0e6, safety_factor=2.0, settle_time_s=2.0,
                         min_runtime_min=10, mem_base_mb=1000, mem_per_grain_kb=4.0)
GHOST_KB_PER_GRAIN_THREAD = 0.1  # per-thread force buffers (10 float64 per grain), rounded up


def estimate_resources(config: dict, threads: int = 1, resources: dict | None = None) -> dict:
    """Runtime and memory of one simulation from grains x steps / throughput.

    particle_steps = N x (rotating steps + settle_time_s / dt); rotating steps = revolutions /
    rotation_rate / dt. runtime_min = max(min_runtime_min, ceil(safety_factor x particle_steps /
    (throughput_per_thread x threads) / 60)). mem_mb = ceil(mem_base_mb + N x (mem_per_grain_kb +
    0.1 x threads) / 1024). Returns n_grains, steps, settle_steps, particle_steps, seconds
    (expected, without the safety factor), runtime_min, mem_mb."""
    res = {**RESOURCE_DEFAULTS, **(resources or {})}
    cfg = RunConfig.from_dict(config)
    n = cfg.n_small + cfg.n_large
    steps = math.ceil(cfg.revolutions / cfg.rotation_rate / cfg.dt)
    settle = math.ceil(res["settle_time_s"] / cfg.dt)
    particle_steps = n * (steps + settle)
    seconds = particle_steps / (res["throughput_per_thread"] * max(1, int(threads)))
    runtime = max(int(res["min_runtime_min"]), math.ceil(res["safety_factor"] * seconds / 60.0))
    mem = math.ceil(res["mem_base_mb"] + n * (res["mem_per_grain_kb"] + GHOST_KB_PER_GRAIN_THREAD * threads) / 1024)
    return dict(n_grains=n, steps=steps, settle_steps=settle, particle_steps=particle_steps,
                seconds=seconds, runtime_min=runtime, mem_mb=mem)


class Study:
    """A validated sweep: its runs, thread count per run and resource settings."""

    def __init__(self, sweep: dict):
        self.sweep = sweep
        self.runs = expand_runs(sweep)
        self.threads = int((sweep.get("run") or {}).get("threads", RunConfig().threads))
        self.resources = {**RESOURCE_DEFAULTS, **(sweep.get("resources") or {})}
        self._estimates = {}

    @classmethod
    def from_file(cls, path, schema_path=None) -> "Study":
        """Load, validate (schema, then every run) and expand a sweep file."""
        return cls(validate_sweep(load_sweep_file(path), schema_path))

    @property
    def ids(self) -> list[str]:
        return list(self.runs)

    def estimate(self, rid: str) -> dict:
        """``estimate_resources`` of one run (cached)."""
        if rid not in self._estimates:
            self._estimates[rid] = estimate_resources(self.runs[rid].config, self.threads, self.resources)
        return self._estimates[rid]

    def total_cost(self) -> dict:
        """Sum over the runs: particle_steps, expected core-seconds (threads x seconds), runs."""
        est = [self.estimate(r) for r in self.runs]
        return dict(runs=len(est), particle_steps=sum(e["particle_steps"] for e in est),
                    core_seconds=sum(e["seconds"] * self.threads for e in est))


# ---- per-run config --------------------------------------------------------------------------
def config_text(config: dict) -> str:
    """Canonical YAML text of a run config (sorted keys, one per line)."""
    return yaml.safe_dump(config, sort_keys=True, default_flow_style=False)


def write_run_config(config: dict, path) -> bool:
    """Write the run's config.yaml only when its content changes (keeps the mtime otherwise).

    Returns True when the file was (re)written. Written atomically (temporary file + rename)."""
    path = Path(path)
    text = config_text(config)
    if path.is_file() and path.read_text() == text:
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return True


# ---- simulation ------------------------------------------------------------------------------
def job_threads(requested: int) -> int:
    """Threads for this job: SLURM_CPUS_PER_TASK inside a SLURM job, else ``requested``."""
    value = os.environ.get("SLURM_CPUS_PER_TASK")
    if value:
        try:
            return max(1, int(value))
        except ValueError:
            raise ValueError(f"SLURM_CPUS_PER_TASK = {value!r} is not an integer") from None
    return max(1, int(requested))


def engine_source_digest() -> str:
    """SHA-256 over the source of bandsim's Numba-compiled modules (files that contain ``@njit``).

    The numba_cache rule uses it as a rerun trigger: the cache is rebuilt when the engine changes."""
    pkg = Path(find_spec("bandsim").origin).parent
    h = hashlib.sha256()
    for path in sorted(pkg.rglob("*.py")):
        text = path.read_bytes()
        if b"@njit" in text:
            h.update(str(path.relative_to(pkg)).encode() + b"\0" + text)
    return h.hexdigest()


# A drum of 60 grains turning for 0.02 rev (~350 steps, under a second once compiled): enough to
# compile every kernel a run uses (rain, settle, the step loop, the axial counts).
WARM_CONFIG = dict(n_grains=60, drum_length=0.05, drum_radius=0.03, revolutions=0.02,
                   sample_every_rev=0.01, dt_fraction=10.0, seed=1)


def warm_numba_cache(done_path, threads: int = 1) -> dict:
    """Compile (or load) every Numba kernel once, so that simulation jobs only read the cache.

    Runs one SS impact (``bandsim collide --pair SS --speed 0.5``) and a tiny drum run, then writes
    ``done_path`` (JSON: NUMBA_CACHE_DIR, digest, seconds)."""
    import time

    from .collide import collide
    from .runner import simulate

    t0 = time.perf_counter()
    impact = collide("SS", 0.5)
    ds = simulate({**WARM_CONFIG, "threads": threads}, progress=False)
    info = dict(numba_cache_dir=os.environ.get("NUMBA_CACHE_DIR"), engine_digest=engine_source_digest(),
                seconds=time.perf_counter() - t0, collide_keys=sorted(impact), warm_steps=int(ds.attrs["steps"]))
    _write_json(info, done_path)
    return info


def checkpoint_dir_for(config_path, out_path, threads: int = 1) -> Path:
    """``cs.nc.checkpoint-<sha256(config.yaml, threads)[:12]>/`` beside the output: one per
    configuration and thread count (the engine resumes only the exact run a checkpoint came from,
    threads included), so that a changed run never meets an incompatible checkpoint."""
    digest = hashlib.sha256(Path(config_path).read_bytes() + f"\nthreads={int(threads)}".encode()).hexdigest()[:12]
    out = Path(out_path)
    return out.with_name(f"{out.name}.checkpoint-{digest}")


def run_simulation(config_path, out_path, threads: int = 1) -> int:
    """Run one simulation from a per-run config.yaml into a netCDF file; returns the exit status.

    Runs ``bandsim run CONFIG -o OUT --threads N --checkpoint-dir DIR`` in this process (the
    engine's CLI: the file is written atomically, nothing is left at ``out_path`` on failure; on
    SIGTERM, e.g. a SLURM time limit, it writes a checkpoint and returns 75, and the next attempt
    resumes from it). Checkpoint directories of other configurations are removed first. Exit
    statuses: 0 done, 2 bad input, 3 unphysical, 4 the bed did not settle, 5 checkpoint error,
    75 interrupted after a checkpoint."""
    from .cli import main

    out = Path(out_path)
    ckdir = checkpoint_dir_for(config_path, out, threads)
    for stale in out.parent.glob(f"{out.name}.checkpoint*"):
        if stale != ckdir and stale.is_dir():
            shutil.rmtree(stale)
    args = ["run", str(config_path), "-o", str(out), "--threads", str(int(threads)), "--checkpoint-dir", str(ckdir)]
    print(f"host {socket.gethostname()}, SLURM_JOB_ID {os.environ.get('SLURM_JOB_ID', 'none')}, "
          f"threads {int(threads)}\nbandsim " + " ".join(args), flush=True)
    return main(args)


# ---- analysis of one run -----------------------------------------------------------------------
# Engine attributes of the run file copied into metrics.json (docs/schema.md).
PERFORMANCE_ATTRS = ("wall_time_s", "particle_steps_per_s", "steps", "dt", "threads")


def analyze_run(nc_path, metrics_path, series_path, spacetime_path, binary_path, delta_seg_path,
                run: str | None = None, swept: dict | None = None) -> dict:
    """Metrics, Delta_seg series and the three figures of one run file.

    metrics.json = ``bandsim.analysis.analyze`` (docs/analysis.md) plus ``run_id``, ``sweep``
    (drum_length m, contrast, seed as swept) and the engine's wall_time_s (s),
    particle_steps_per_s, steps, dt (s), threads. delta_seg.csv = ``delta_seg_series``. Figures:
    grey space-time c_s(z,t) (paper Fig. 3), binary map (Fig. 1a), Delta_seg(t) with its left and
    right parts (Figs. 2 and 4)."""
    import xarray as xr

    from .analysis import analyze, delta_seg_series
    from .plots import plot_delta_seg, plot_spacetime, plot_spacetime_binary

    with xr.open_dataset(nc_path) as ds:
        ds = ds.load()
    metrics = analyze(ds)
    name = run or Path(nc_path).parent.name
    metrics["run_id"] = name
    metrics["sweep"] = swept or {"drum_length": metrics["drum_length"], "contrast": metrics["contrast"],
                                 "seed": metrics["seed"]}
    for key in PERFORMANCE_ATTRS:
        value = ds.attrs.get(key)
        metrics[key] = value.item() if hasattr(value, "item") else value

    series = delta_seg_series(ds)
    _ensure_parent(series_path)
    series.to_csv(series_path, index=False, float_format="%.6g")
    label = _run_label(metrics)
    plot_spacetime(ds, spacetime_path, title=f"{name}: $c_s(z,t)$ (small beads per slice)\n{label}")
    plot_spacetime_binary(ds, binary_path, title=f"{name}: slices with count > $N_s$/#slices\n{label}")
    plot_delta_seg(series, delta_seg_path, delta_seg_mixed=metrics["delta_seg_mixed"],
                   title=f"{name}: segregation function\n{label}")
    _write_json(metrics, metrics_path)
    return metrics


def _run_label(m: dict) -> str:
    """One-line description of a run for figure titles."""
    return (f"l = {100 * m['drum_length']:g} cm, $\\mu_{{SS}}/\\mu_{{LL}}$ = {m['sweep']['contrast']:g}, "
            f"seed {m['seed']}, $N_S$ = {m['n_small']}, $N_L$ = {m['n_large']}")


# ---- summary ---------------------------------------------------------------------------------
# runs.csv columns, in order (docs/study.md describes each).
RUNS_COLUMNS = [
    "run_id", "drum_length", "drum_length_cm", "contrast", "seed", "mu_ss", "mu_ll",
    "n_small", "n_large", "n_grains", "rotations", "n_samples", "n_slices",
    "delta_seg", "delta_seg_left", "delta_seg_right", "delta_seg_mixed", "delta_seg_ratio",
    "n_s_bands", "n_l_bands", "wall_band_left", "wall_band_right", "band_min_width",
    "oscillating", "oscillation_period_rotations", "oscillation_strength", "oscillation_threshold",
    "radial_segregation", "rotation_rate", "dt", "steps", "threads", "wall_time_s", "particle_steps_per_s",
]


def _runs_row(m: dict) -> dict:
    """One runs.csv row from a metrics.json dict."""
    sweep = m.get("sweep") or {}
    walls = m.get("wall_bands") or [None, None]
    ratio = None
    if m.get("delta_seg") is not None and m.get("delta_seg_mixed"):
        ratio = m["delta_seg"] / m["delta_seg_mixed"]
    row = {k: m.get(k) for k in RUNS_COLUMNS}
    row.update(
        drum_length=sweep.get("drum_length", m.get("drum_length")),
        contrast=sweep.get("contrast", m.get("contrast")),
        seed=sweep.get("seed", m.get("seed")),
        n_grains=(m.get("n_small") or 0) + (m.get("n_large") or 0),
        delta_seg_ratio=ratio,
        wall_band_left=walls[0],
        wall_band_right=walls[-1],
    )
    row["drum_length_cm"] = 100.0 * row["drum_length"] if row["drum_length"] is not None else None
    return row


def runs_table(metrics_paths):
    """pandas DataFrame, one row per run (columns RUNS_COLUMNS), sorted by length, contrast, seed."""
    import pandas as pd

    rows = [_runs_row(json.loads(Path(p).read_text())) for p in metrics_paths]
    df = pd.DataFrame(rows, columns=RUNS_COLUMNS)
    return df.sort_values(["drum_length", "contrast", "seed"], kind="stable").reset_index(drop=True)


def write_runs_csv(metrics_paths, out_path):
    """Write results/summary/runs.csv from the runs' metrics.json files; returns the DataFrame."""
    df = runs_table(metrics_paths)
    _ensure_parent(out_path)
    df.to_csv(out_path, index=False, float_format="%.6g")
    return df


def write_phase_diagrams(runs_csv, oscillation_csv, oscillation_png, bands_csv, bands_png) -> dict:
    """Phase tables and heat maps over (drum length, contrast) from runs.csv.

    phase_oscillation: per cell n_seeds, n_runs, n_oscillating, fraction_oscillating,
    median_period_rotations (rev); phase_bands: n_seeds, n_runs and median/min/max of n_s_bands and
    n_l_bands (bandsim.analysis.summary). Returns both DataFrames."""
    import pandas as pd

    from .analysis import phase_bands, phase_oscillation
    from .plots import plot_phase_bands, plot_phase_oscillation

    df = pd.read_csv(runs_csv)
    osc, bands = phase_oscillation(df), phase_bands(df)
    n = len(df)
    for table, csv in ((osc, oscillation_csv), (bands, bands_csv)):
        _ensure_parent(csv)
        table.to_csv(csv, index=False, float_format="%.6g")
    plot_phase_oscillation(osc, oscillation_png,
                           title=f"oscillating bands: fraction of seeds ({n} runs)")
    plot_phase_bands(bands, bands_png, title=f"number of bands in the final state ({n} runs)")
    return dict(phase_oscillation=osc, phase_bands=bands)


# ---- helpers ---------------------------------------------------------------------------------
def _ensure_parent(path) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)


def _write_json(obj, path) -> None:
    """JSON file written atomically (temporary file + rename)."""
    path = Path(path)
    _ensure_parent(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n")
    os.replace(tmp, path)


@contextlib.contextmanager
def log_to(path):
    """Send stdout and stderr (warnings, progress, a traceback on failure) to a log file."""
    _ensure_parent(path)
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
