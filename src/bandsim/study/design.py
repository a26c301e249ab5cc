"""A study's runs: the three designs of a study file, expanded into runs with stable ids.

1. product: ``drum_lengths`` x ``contrasts`` x ``seeds`` (ids ``L40cm_c0.50_s1``);
2. sweep: the product of any axes x ``seeds`` (``sweep: {mu_cap: [...], fill_fraction: [...]}``,
   ids ``mu_cap0.10_fill_fraction0.20_s1``); an axis is a run key or a derived axis (DERIVED_AXES);
   ``phase_axes`` names the two axes of the phase diagrams;
3. runs: named runs with their own keys (``runs: {B: {...}, C: {...}}``; ids ``B``, or ``B_s1``
   with ``seeds``).
Every run is ``run:`` + its own keys, validated with RunConfig before any job starts. The keys
that change no result bit (bandsim.params.BIT_NEUTRAL) and the thread count are runtime keys:
they are not written into the run's config.yaml (changing them reruns nothing) but passed to the
job when it starts.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from ..params import BIT_NEUTRAL, PARAMETERS, ConfigError, RunConfig
from .config import DESIGNS, SweepError, compose, load_sweep_file, validate_sweep
from .resources import RESOURCE_DEFAULTS, estimate_resources

# Keys passed to each job at run time rather than written into its config.yaml.
RUNTIME_KEYS = ("threads",) + tuple(sorted(BIT_NEUTRAL - {"threads"}))
# Keys the product design sets (not allowed in its run: section).
SWEPT_KEYS = ("drum_length", "mu_ss", "seed")
# Derived sweep axes: name -> the run keys it sets.
DERIVED_AXES = {"contrast": ("mu_ss",), "mu_cap": ("mu_cap_s", "mu_cap_l")}
# The study checkpoints every run (so that a stopped run can always resume): every
# min(STUDY_CHECKPOINT_EVERY_REV, revolutions / 10) revolutions unless checkpoint_every_rev is set.
STUDY_CHECKPOINT_EVERY_REV = 5.0


@dataclass(frozen=True)
class Run:
    """One run of a study: its id, the values that make it, its config and runtime keys."""

    id: str
    config: dict  # RunConfig keys, runtime keys left out (the run's config.yaml)
    axes: dict  # what distinguishes it: swept values and seed, or run name and seed
    runtime: dict = field(default_factory=dict)  # RUNTIME_KEYS values, given to the job
    analysis_window: tuple | None = None  # (first, last) revolution of the analysis, or None

    def swept(self) -> dict:
        """The values that make this run (product: drum_length m, contrast, seed)."""
        return dict(self.axes)

    @property
    def seed(self) -> int:
        return int(self.config["seed"])

    @property
    def threads(self) -> int:
        return int(self.runtime.get("threads", RunConfig().threads))

    @property
    def drum_length(self) -> float:
        return float(self.config["drum_length"])

    @property
    def contrast(self) -> float | None:
        return self.axes.get("contrast")

    @property
    def run_config(self) -> RunConfig:
        """The complete configuration the job runs (runtime keys included)."""
        return RunConfig.from_dict({**self.config, **self.runtime})


# ---- ids ---------------------------------------------------------------------------------------
def format_number(value: float, min_decimals: int = 0, max_decimals: int = 6) -> str:
    """Shortest fixed-point text with at least ``min_decimals`` decimals that reads back as ``value``."""
    for d in range(min_decimals, max_decimals + 1):
        text = f"{value:.{d}f}"
        if math.isclose(float(text), value, rel_tol=1e-9, abs_tol=1e-12):
            return text
    return f"{value:.{max_decimals}f}"


def axis_label(axis: str, value) -> str:
    """One part of a run id: ``L40cm`` (drum_length), ``c0.50`` (contrast), ``fill_fraction0.20``."""
    if axis == "drum_length":
        return f"L{format_number(100.0 * float(value))}cm"
    if axis == "contrast":
        return f"c{format_number(float(value), 2)}"
    if isinstance(value, bool):
        return f"{axis}{'On' if value else 'Off'}"
    if isinstance(value, str):
        return f"{axis}{value}"
    return f"{axis}{format_number(float(value), 2)}"


def run_id(drum_length: float, contrast: float, seed: int) -> str:
    """Stable readable id of a product run: length in cm, contrast (>= 2 decimals), seed: ``L40cm_c0.50_s1``."""
    return f"{axis_label('drum_length', drum_length)}_{axis_label('contrast', contrast)}_s{int(seed)}"


def _clean(x: float) -> float:
    """Round off float noise (12 significant digits), e.g. 0.3 x 0.7 -> 0.21."""
    return float(f"{x:.12g}")


# ---- designs -----------------------------------------------------------------------------------
def design_kind(sweep: dict) -> str:
    """'product', 'sweep' or 'runs'; SweepError unless the file names exactly one."""
    kinds = [k for k, keys in DESIGNS.items() if any(key in sweep for key in keys)]
    if len(kinds) != 1:
        found = ", ".join(sorted(k for keys in DESIGNS.values() for k in keys if k in sweep)) or "none"
        raise SweepError("invalid sweep config: a study names one design: drum_lengths + contrasts + seeds, "
                         f"or sweep (+ phase_axes) + seeds, or runs (+ seeds); found: {found}")
    kind = kinds[0]
    if kind == "product":
        missing = [k for k in ("drum_lengths", "contrasts", "seeds") if k not in sweep]
        if missing:
            raise SweepError(f"invalid sweep config: {missing[0]} is missing: the product design needs "
                             "drum_lengths, contrasts and seeds")
    if kind == "sweep" and "seeds" not in sweep:
        raise SweepError("invalid sweep config: seeds is missing: a sweep design needs seeds")
    return kind


def sweep_axes(sweep: dict) -> list[tuple[str, list]]:
    """The axes of a product or sweep design, in order: [(name, values)] (seeds not included)."""
    kind = design_kind(sweep)
    if kind == "product":
        return [("drum_length", list(sweep["drum_lengths"])), ("contrast", list(sweep["contrasts"]))]
    if kind == "runs":
        return []
    axes = list(sweep["sweep"].items())
    setters: dict[str, str] = {}
    for name, _ in axes:
        if name in DERIVED_AXES:
            keys = DERIVED_AXES[name]
        elif name in PARAMETERS and name not in RUNTIME_KEYS and name != "seed":
            keys = (name,)
        else:
            raise SweepError(f"invalid sweep config: sweep.{name}: unknown axis; allowed: a run key that "
                             f"changes results (not seed: use seeds) or {', '.join(DERIVED_AXES)}")
        for key in keys:
            if key in setters:
                raise SweepError(f"invalid sweep config: sweep.{name} and sweep.{setters[key]} both set {key}")
            setters[key] = name
    return axes


def phase_axes(sweep: dict) -> tuple[str, str] | None:
    """The two axes of the phase diagrams, or None (named runs, or a sweep of one axis)."""
    kind = design_kind(sweep)
    if kind == "product":
        return ("drum_length", "contrast")
    if kind == "runs":
        return None
    names = [a for a, _ in sweep_axes(sweep)]
    chosen = sweep.get("phase_axes") or names[:2]
    if len(chosen) < 2:
        return None
    for a in chosen:
        if a not in names:
            raise SweepError(f"invalid sweep config: phase_axes: {a!r} is not an axis of sweep ({', '.join(names)})")
    return tuple(chosen)


def _apply_axis(keys: dict, axis: str, value) -> None:
    if axis == "contrast":
        mu_ll = keys.get("mu_ll", RunConfig().mu_ll)
        keys["mu_ss"] = _clean(float(value) * float(mu_ll))
    elif axis == "mu_cap":
        keys["mu_cap_s"] = keys["mu_cap_l"] = float(value)
    else:
        keys[axis] = value


def _set_by(axis: str) -> tuple[str, ...]:
    return DERIVED_AXES.get(axis, (axis,))


def _split(keys: dict) -> tuple[dict, dict]:
    """(config.yaml keys with every engine default filled, runtime keys) of one run; validated."""
    cfg = RunConfig.from_dict(keys)
    full = cfg.to_dict()
    runtime = {k: full.pop(k) for k in RUNTIME_KEYS}
    if runtime["checkpoint_every_rev"] is None and cfg.revolutions > 0:
        runtime["checkpoint_every_rev"] = min(STUDY_CHECKPOINT_EVERY_REV, cfg.revolutions / 10)
    return full, {k: v for k, v in runtime.items() if v is not None}


def run_config_dict(run_section: dict, drum_length: float, contrast: float, seed: int) -> dict:
    """The complete config.yaml dict of one product run (engine defaults filled, runtime keys left
    out), validated; mu_ss = contrast x mu_ll. Raises ConfigError."""
    base = dict(run_section or {})
    swept = sorted(set(base) & set(SWEPT_KEYS))
    if swept:
        raise ConfigError(f"run.{swept[0]} is set by the sweep (drum_lengths, contrasts, seeds), not in run:")
    base["drum_length"] = float(drum_length)
    _apply_axis(base, "contrast", contrast)
    base["seed"] = int(seed)
    return _split(base)[0]


def _check_run_section(section: dict, kind: str, axes) -> None:
    for axis, _ in axes:
        for key in _set_by(axis):
            if key in section:
                source = {"drum_length": "drum_lengths", "contrast": "contrasts"}.get(axis, f"sweep.{axis}")
                raise SweepError(f"invalid sweep config: run.{key} is set by the sweep ({source}), not in run:")
    if kind != "runs" and "seed" in section:
        raise SweepError("invalid sweep config: run.seed is set by the sweep (seeds), not in run:")


def expand_runs(sweep: dict) -> dict[str, Run]:
    """Every run of a validated study, keyed by run id, in the study's order.

    Every run's configuration is validated with RunConfig; a bad value raises SweepError naming
    the run and the key, before any job starts."""
    kind = design_kind(sweep)
    section = dict(sweep.get("run") or {})
    window = (sweep.get("analysis") or {}).get("window")
    axes = sweep_axes(sweep)
    _check_run_section(section, kind, axes)
    points = []  # (id, run keys, axes dict, analysis window)
    if kind in ("product", "sweep"):
        names = [a for a, _ in axes]
        for combo in itertools.product(*[v for _, v in axes], sweep["seeds"]):
            keys, values, seed = dict(section), dict(zip(names, combo[:-1])), int(combo[-1])
            for axis, value in values.items():
                _apply_axis(keys, axis, value)
            keys["seed"] = seed
            rid = "_".join([axis_label(a, v) for a, v in values.items()] + [f"s{seed}"])
            points.append((rid, keys, {**values, "seed": seed}, window))
    else:
        for name, own in sweep["runs"].items():
            own = dict(own)
            own_window = own.pop("analysis_window", window)
            if "seeds" in sweep:
                if "seed" in own or "seed" in section:
                    raise SweepError(f"invalid sweep config: runs.{name}: seed is set by seeds, not by the run")
                for seed in sweep["seeds"]:
                    points.append((f"{name}_s{int(seed)}", {**section, **own, "seed": int(seed)},
                                   {"run": name, "seed": int(seed)}, own_window))
            else:
                keys = {**section, **own}
                points.append((name, keys, {"run": name, "seed": int(keys.get("seed", RunConfig().seed))},
                               own_window))
    runs: dict[str, Run] = {}
    for rid, keys, values, win in points:
        if rid in runs:
            raise SweepError(f"two sweep points give the run id {rid!r}; make the swept values distinct")
        try:
            config, runtime = _split(keys)
        except ConfigError as exc:
            shown = ", ".join(f"{k}={v}" for k, v in values.items())
            raise SweepError(f"run {rid} ({shown}): {exc}") from None
        runs[rid] = Run(rid, config, values, runtime, tuple(win) if win is not None else None)
    return runs


class Study:
    """A validated study: its runs, resource settings and phase axes."""

    def __init__(self, sweep: dict, layers=()):
        self.sweep = sweep
        self.layers = list(layers)  # the base files it was layered on (docs/study.md)
        self.design = design_kind(sweep)
        self.axes = sweep_axes(sweep)
        self.phase_axes = phase_axes(sweep)
        self.runs = expand_runs(sweep)
        self.resources = {**RESOURCE_DEFAULTS, **(sweep.get("resources") or {})}
        self._estimates = {}

    @classmethod
    def from_config(cls, overlay: dict, root=".", schema_path=None, default_base="config/sweep.yaml") -> "Study":
        """The study of a Snakemake configuration: layered on its base, validated, expanded."""
        composed, layers = compose(overlay, root, default_base)
        return cls(validate_sweep(composed, schema_path), layers)

    @classmethod
    def from_file(cls, path, schema_path=None, root=None) -> "Study":
        """Load, layer (as Snakemake would with --configfile PATH), validate and expand a study file.
        ``root`` (where config/sweep.yaml is): default the folder above the file's config/ folder."""
        from pathlib import Path

        path = Path(path)
        if root is None:
            root = path.parent.parent if path.parent.name == "config" else Path.cwd()
        return cls.from_config(load_sweep_file(path), root, schema_path)

    @property
    def config(self) -> dict:
        """The composed study (what the workflow's scripts read as snakemake.config)."""
        return self.sweep

    @property
    def ids(self) -> list[str]:
        return list(self.runs)

    @property
    def threads(self) -> int:
        """The largest thread count of any run."""
        return max(r.threads for r in self.runs.values())

    def estimate(self, rid: str) -> dict:
        """``estimate_resources`` of one run (cached)."""
        if rid not in self._estimates:
            run = self.runs[rid]
            self._estimates[rid] = estimate_resources(run.config, run.threads, self.resources)
        return self._estimates[rid]

    def total_cost(self) -> dict:
        """Sum over the runs: particle_steps, expected core-seconds (threads x seconds), runs."""
        est = {r: self.estimate(r) for r in self.runs}
        return dict(runs=len(est), particle_steps=sum(e["particle_steps"] for e in est.values()),
                    core_seconds=sum(e["seconds"] * self.runs[r].threads for r, e in est.items()))

    def describe(self) -> str:
        """One line for the start of a workflow: size, cost and where the study came from."""
        cost = self.total_cost()
        source = ("layered on " + ", ".join(str(p) for p in self.layers)) if self.layers else "no base file"
        return (f"bandsim study: {cost['runs']} runs ({self.design} design, {source}), "
                f"{cost['particle_steps']:.3g} particle-steps, about {cost['core_seconds'] / 3600:.2f} "
                f"core-hours at {self.resources['throughput_per_thread']:.3g} particle-steps/s per thread")
