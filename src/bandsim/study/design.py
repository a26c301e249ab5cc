"""A study's runs: the three designs of a study file, expanded into runs with stable ids.

1. product: ``drum_lengths`` x ``contrasts`` x ``seeds`` (ids ``L40cm_c0.50_s1``);
2. grid: the product of any axes x ``seeds`` (``grid: {mu_cap: [...], fill_fraction: [...]}``,
   ids ``mu_cap0.10_fill_fraction0.20_s1``); an axis is a run key that changes results (e.g.
   fill_fraction, friction_solver, dt_fraction) or a derived axis (DERIVED_AXES); ``phase_axes``
   names the two axes of the phase diagrams;
3. runs: named runs with their own keys (``runs: {B: {...}, C: {...}}``; ids ``B``, or ``B_s1``
   with ``seeds``).
Every run is ``run:`` + its own keys, validated with RunConfig before any job starts. The keys
that change no result bit (bandsim.params.BIT_NEUTRAL, the thread count among them) are runtime
keys: they are not written into the run's config.yaml (changing them reruns nothing) but passed
to the job when it starts.

A cell is the runs that differ only in their seed; a cell's control is the cell of equal
friction (contrast 1) with the same other axes, or for named runs the run named by ``control``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

from ..params import BIT_NEUTRAL, PARAMETERS, ConfigError, RunConfig
from .config import DESIGNS, StudyError, compose, load_study_file, validate_study
from .resources import RESOURCE_DEFAULTS, estimate_resources

# Keys passed to each job at run time rather than written into its config.yaml.
RUNTIME_KEYS = ("threads",) + tuple(sorted(BIT_NEUTRAL - {"threads"}))
# Derived grid axes: name -> the run keys it sets.
DERIVED_AXES = {"contrast": ("mu_ss",), "mu_cap": ("mu_cap_s", "mu_cap_l")}
# The study checkpoints every run (so that a stopped run can always resume): every
# min(STUDY_CHECKPOINT_EVERY_REV, revolutions / 10) revolutions unless checkpoint_every_rev is set.
STUDY_CHECKPOINT_EVERY_REV = 5.0
# The name of a study that names itself nowhere (config/sweep.yaml sets it too).
DEFAULT_NAME = "default"
RESULTS_ROOT = "results"
EQUAL_FRICTION = 1.0  # the contrast of a control cell


@dataclass(frozen=True)
class Run:
    """One run of a study: its id, the values that make it, its config and runtime keys."""

    id: str
    config: dict  # RunConfig keys, runtime keys left out (the run's config.yaml)
    axes: dict  # what distinguishes it: its axes' values and seed, or run name and seed
    runtime: dict = field(default_factory=dict)  # RUNTIME_KEYS values, given to the job
    analysis_window: tuple | None = None  # (first, last) revolution of the analysis, or None: the run's own
    control: str | None = None  # named runs: the run (name) that is this one's equal-friction control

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
    def cell(self) -> tuple:
        """The run's cell: its axes' values without the seed, as ((axis, value), ...)."""
        return tuple((k, v) for k, v in self.axes.items() if k != "seed")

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
    """One part of a run id: ``L40cm`` (drum_length), ``c0.50`` (contrast), ``ndt30`` (dt_fraction:
    dt = t_c/30), ``explicit`` (friction_solver), ``fill_fraction0.20`` (any other key)."""
    if axis == "drum_length":
        return f"L{format_number(100.0 * float(value))}cm"
    if axis == "contrast":
        return f"c{format_number(float(value), 2)}"
    if axis == "dt_fraction":
        return f"ndt{format_number(float(value))}"
    if axis == "friction_solver":
        return str(value)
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
def design_kind(study: dict) -> str:
    """'product', 'grid' or 'runs'; StudyError unless the file names exactly one."""
    kinds = [k for k, keys in DESIGNS.items() if any(key in study for key in keys)]
    if "adaptive" in kinds:
        for key in ("design", "adaptive"):
            if key not in study:
                raise StudyError(f"invalid study config: {key} is missing: an adaptive study names design: "
                                 "adaptive and its rules in adaptive: (docs/study.md)")
        kinds = [k for k in kinds if k != "product"]
    if len(kinds) != 1:
        found = ", ".join(sorted(k for keys in DESIGNS.values() for k in keys if k in study)) or "none"
        raise StudyError("invalid study config: a study names one design: drum_lengths + contrasts + seeds, "
                         f"or grid (+ phase_axes) + seeds, or runs (+ seeds); found: {found}")
    kind = kinds[0]
    if kind in ("product", "adaptive"):
        missing = [k for k in ("drum_lengths", "contrasts", "seeds") if k not in study]
        if missing:
            what = "the product design needs" if kind == "product" else "an adaptive study's starting grid is"
            raise StudyError(f"invalid study config: {missing[0]} is missing: {what} "
                             "drum_lengths, contrasts and seeds")
    if kind == "grid" and "seeds" not in study:
        raise StudyError("invalid study config: seeds is missing: a grid design needs seeds")
    return kind


def design_axes(study: dict) -> list[tuple[str, list]]:
    """The axes of a product or grid design, in order: [(name, values)] (seeds not included)."""
    kind = design_kind(study)
    if kind in ("product", "adaptive"):
        return [("drum_length", list(study["drum_lengths"])), ("contrast", list(study["contrasts"]))]
    if kind == "runs":
        return []
    axes = list(study["grid"].items())
    setters: dict[str, str] = {}
    for name, _ in axes:
        if name in DERIVED_AXES:
            keys = DERIVED_AXES[name]
        elif name in PARAMETERS and name not in RUNTIME_KEYS and name != "seed":
            keys = (name,)
        else:
            raise StudyError(f"invalid study config: grid.{name}: unknown axis; allowed: a run key that "
                             f"changes results (not seed: use seeds) or {', '.join(DERIVED_AXES)}")
        for key in keys:
            if key in setters:
                raise StudyError(f"invalid study config: grid.{name} and grid.{setters[key]} both set {key}")
            setters[key] = name
    return axes


def phase_axes(study: dict) -> tuple[str, str] | None:
    """The two axes of the phase diagrams, or None (named runs, or a grid of one axis)."""
    kind = design_kind(study)
    if kind in ("product", "adaptive"):
        return ("drum_length", "contrast")
    if kind == "runs":
        return None
    names = [a for a, _ in design_axes(study)]
    chosen = study.get("phase_axes") or names[:2]
    if len(chosen) < 2:
        return None
    for a in chosen:
        if a not in names:
            raise StudyError(f"invalid study config: phase_axes: {a!r} is not an axis of grid ({', '.join(names)})")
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


def _check_run_section(section: dict, kind: str, axes) -> None:
    for axis, _ in axes:
        for key in _set_by(axis):
            if key in section:
                source = f"grid.{axis}" if kind == "grid" else {"drum_length": "drum_lengths",
                                                                 "contrast": "contrasts"}[axis]
                raise StudyError(f"invalid study config: run.{key} is set by the design ({source}), not in run:")
    if kind != "runs" and "seed" in section:
        raise StudyError("invalid study config: run.seed is set by the design (seeds), not in run:")


def expand_runs(study: dict) -> dict[str, Run]:
    """Every run of a validated study, keyed by run id, in the study's order.

    Every run's configuration is validated with RunConfig; a bad value raises StudyError naming
    the run and the key, before any job starts."""
    kind = design_kind(study)
    section = dict(study.get("run") or {})
    window = (study.get("analysis") or {}).get("window")
    axes = design_axes(study)
    _check_run_section(section, kind, axes)
    points = []  # (id, run keys, axes dict, analysis window, control)
    if kind in ("product", "grid", "adaptive"):
        names = [a for a, _ in axes]
        for combo in itertools.product(*[v for _, v in axes], study["seeds"]):
            points.append(_axes_point(section, dict(zip(names, combo[:-1])), int(combo[-1]), window))
    else:
        named = study["runs"]
        for name, own in named.items():
            own = dict(own)
            own_window = own.pop("analysis_window", window)
            control = own.pop("control", None)
            if control is not None and (control not in named or control == name):
                raise StudyError(f"invalid study config: runs.{name}.control: {control!r} is not another run of "
                                 f"this study (runs: {', '.join(named)})")
            if "seeds" in study:
                if "seed" in own or "seed" in section:
                    raise StudyError(f"invalid study config: runs.{name}: seed is set by seeds, not by the run")
                for seed in study["seeds"]:
                    points.append((f"{name}_s{int(seed)}", {**section, **own, "seed": int(seed)},
                                   {"run": name, "seed": int(seed)}, own_window, control))
            else:
                keys = {**section, **own}
                points.append((name, keys, {"run": name, "seed": int(keys.get("seed", RunConfig().seed))},
                               own_window, control))
    return _make_runs(points)


def _axes_point(section: dict, values: dict, seed: int, window) -> tuple:
    """(id, run keys, axes dict, analysis window, control) of one point of a product or grid."""
    keys = dict(section)
    for axis, value in values.items():
        _apply_axis(keys, axis, value)
    keys["seed"] = seed
    rid = "_".join([axis_label(a, v) for a, v in values.items()] + [f"s{seed}"])
    return rid, keys, {**values, "seed": seed}, window, None


def axes_run(study: dict, values: dict, seed: int) -> Run:
    """The run of a product-like study at axis ``values`` (e.g. {drum_length, contrast}) and
    ``seed``, whether or not its design lists it (an adaptive round's runs); validated."""
    section = dict(study.get("run") or {})
    window = (study.get("analysis") or {}).get("window")
    return next(iter(_make_runs([_axes_point(section, dict(values), int(seed), window)]).values()))


def _make_runs(points) -> dict[str, Run]:
    runs: dict[str, Run] = {}
    for rid, keys, values, win, control in points:
        if rid in runs:
            raise StudyError(f"two runs of the study get the id {rid!r}; make their axis values distinct")
        try:
            config, runtime = _split(keys)
        except ConfigError as exc:
            shown = ", ".join(f"{k}={v}" for k, v in values.items())
            raise StudyError(f"run {rid} ({shown}): {exc}") from None
        runs[rid] = Run(rid, config, values, runtime, tuple(win) if win is not None else None, control)
    return runs


def format_duration(seconds: float) -> str:
    """``45 s``, ``42 min``, ``1 h 28 min``."""
    if seconds < 120:
        return f"{seconds:.0f} s"
    minutes = int(round(seconds / 60.0))
    return f"{minutes // 60} h {minutes % 60:02d} min" if minutes >= 60 else f"{minutes} min"


def lpt_wall_seconds(seconds_threads, cores: int) -> float:
    """Wall time (s) of jobs started in the given order whenever enough of ``cores`` are free:
    ``seconds_threads`` = [(seconds, threads)] (list scheduling; longest first makes it LPT)."""
    cores = max(1, int(cores))
    running: list[tuple[float, int]] = []  # (end time, threads)
    now = end = 0.0
    for seconds, threads in seconds_threads:
        need = min(max(1, int(threads)), cores)
        while sum(t for _, t in running) + need > cores:
            running.sort()
            now = max(now, running.pop(0)[0])
        running.append((now + seconds, need))
        end = max(end, now + seconds)
    return end


class Study:
    """A validated study: its name, runs, resource settings, phase axes and cells."""

    def __init__(self, study: dict, layers=()):
        self.spec = study
        self.layers = list(layers)  # the base files it was layered on (docs/study.md)
        self.name = study.get("name") or DEFAULT_NAME
        self.design = design_kind(study)
        self.axes = design_axes(study)
        self.phase_axes = phase_axes(study)
        self._runs = expand_runs(study)  # an adaptive study's starting grid (round 0)
        self._added: tuple = ((), {})  # adaptive: (round files' stamps, their runs)
        self.resources = {**RESOURCE_DEFAULTS, **(study.get("resources") or {})}
        analysis = study.get("analysis") or {}
        self.oscillation_measure = analysis.get("oscillation_measure", "strength")
        self.band_convention = analysis.get("band_convention", "paper")
        self.paper = study.get("paper")  # the reproduction of bandsim.paper.make it ends with, or None
        self._estimates = {}
        if self.design == "adaptive":  # the budget and rules, before any job starts
            from .adaptive import check_settings, run_cost

            cost, _ = run_cost(self)
            check_settings(study, sum(cost(r.drum_length, r.contrast, r.seed) for r in self._runs.values()))

    def paper_files(self) -> list[str]:
        """The files of its reproduction (results/<name>/paper/), [] for a study without ``paper:``."""
        names = {"claims": ["claims.json", "claims.md"], "experiments": ["experiments.json", "experiments.md"],
                 "seeds": ["seeds.json", "seeds.md"], "slice": ["slice.json", "slice.md"],
                 "core": ["core_map_B.nc", "core_map_C.nc"]}
        return [f"{self.results}/paper/{n}" for n in names.get(self.paper, [])]

    @classmethod
    def from_config(cls, overlay: dict, root=".", schema_path=None, default_base="config/sweep.yaml",
                    configfiles=()) -> "Study":
        """The study of a Snakemake configuration: layered on its base, named, validated, expanded.
        ``configfiles``: Snakemake's --configfile paths (the study's default name is the last one's stem)."""
        composed, layers = compose(overlay, root, default_base, configfiles)
        return cls(validate_study(composed, schema_path), layers)

    @classmethod
    def from_file(cls, path, schema_path=None, root=None) -> "Study":
        """Load, layer (as Snakemake would with --configfile PATH), validate and expand a study file.
        ``root`` (where config/sweep.yaml is): default the folder above the file's config/ folder."""
        path = Path(path)
        if root is None:
            root = path.parent.parent if path.parent.name == "config" else Path.cwd()
        return cls.from_config(load_study_file(path), root, schema_path, configfiles=[path])

    @property
    def config(self) -> dict:
        """The composed study (what the workflow's scripts read as snakemake.config)."""
        return self.spec

    @property
    def results(self) -> str:
        """The study's folder, ``results/<name>`` (relative to the workflow folder)."""
        return f"{RESULTS_ROOT}/{self.name}"

    @property
    def runs(self) -> dict[str, Run]:
        """run id -> Run: the design's runs; for an adaptive study, the starting grid and the runs
        of every round file present (results/<name>/rounds/round_<k>.yaml, k >= 1: read again
        whenever one changes, so a round planned during the workflow is seen at once)."""
        if self.design != "adaptive":
            return self._runs
        from .adaptive import round_files, read_round

        files = round_files(self.results)
        stamps = tuple((str(p), p.stat().st_mtime_ns, p.stat().st_size) for p in files)
        if stamps != self._added[0]:
            added = {}
            for path in files:
                for entry in read_round(path)["runs"]:
                    run = axes_run(self.spec, {"drum_length": entry["drum_length"], "contrast": entry["contrast"]},
                                   entry["seed"])
                    added.setdefault(run.id, run)
            self._added = (stamps, added)
        return {**self._runs, **{k: v for k, v in self._added[1].items() if k not in self._runs}}

    @property
    def ids(self) -> list[str]:
        return list(self.runs)

    @property
    def threads(self) -> int:
        """The largest thread count of any run."""
        return max(r.threads for r in self.runs.values())

    # ---- cells and controls ------------------------------------------------------------------
    def cells(self) -> dict[tuple, list[str]]:
        """cell -> its run ids (the runs that differ only in their seed), in the study's order."""
        out: dict[tuple, list[str]] = {}
        for rid, run in self.runs.items():
            out.setdefault(run.cell, []).append(rid)
        return out

    def control_cell(self, cell: tuple) -> tuple | None:
        """The equal-friction control of a cell: the cell with contrast 1 and the same other axes
        (product, grid with a contrast axis), or the named run's ``control``; None when the cell is
        its own control or the study has none."""
        cells = self.cells()
        values = dict(cell)
        if self.design == "runs":
            control = self.runs[cells[cell][0]].control
            return (("run", control),) if control else None
        if "contrast" not in values or math.isclose(float(values["contrast"]), EQUAL_FRICTION):
            return None
        for other in cells:
            o = dict(other)
            if math.isclose(float(o["contrast"]), EQUAL_FRICTION) and all(
                    o[k] == v for k, v in values.items() if k != "contrast"):
                return other
        return None

    def controls(self) -> dict[str, list[str]]:
        """run id -> the run ids of its cell's control (empty when it has none); for the summary."""
        cells = self.cells()
        out = {}
        for cell, ids in cells.items():
            control = self.control_cell(cell)
            for rid in ids:
                out[rid] = list(cells.get(control, [])) if control else []
        return out

    # ---- cost and order ----------------------------------------------------------------------
    def estimate(self, rid: str) -> dict:
        """``estimate_resources`` of one run (cached)."""
        if rid not in self._estimates:
            run = self.runs[rid]
            self._estimates[rid] = estimate_resources(run.config, run.threads, self.resources)
        return self._estimates[rid]

    def longest_first(self) -> list[str]:
        """Run ids by expected wall time, longest first (ties: the study's order)."""
        return sorted(self.runs, key=lambda r: -self.estimate(r)["seconds"])

    def priority(self, rid: str) -> int:
        """Snakemake priority of a run's simulation: the rank of its expected wall time among the
        study's distinct ones (1 = the shortest), so that the scheduler starts the longest first.
        Times equal to two significant digits share a rank."""
        levels = sorted({float(f"{self.estimate(r)['seconds']:.2g}") for r in self.runs})
        return 1 + levels.index(float(f"{self.estimate(rid)['seconds']:.2g}"))

    @property
    def analysis_priority(self) -> int:
        """Above every simulation's: a run is analysed as soon as its simulation ends."""
        return 1 + max(self.priority(r) for r in self.runs)

    def total_cost(self) -> dict:
        """Sum over the runs: particle_steps, expected core-seconds (threads x seconds), runs."""
        est = {r: self.estimate(r) for r in self.runs}
        return dict(runs=len(est), particle_steps=sum(e["particle_steps"] for e in est.values()),
                    core_seconds=sum(e["seconds"] * self.runs[r].threads for r, e in est.items()))

    def wall_seconds(self, cores: int) -> float:
        """Expected wall time (s) of the simulations on ``cores`` cores, longest first (an estimate:
        filling and settling are in it, compilation and analysis are not)."""
        return lpt_wall_seconds([(self.estimate(r)["seconds"], self.runs[r].threads) for r in self.longest_first()],
                                cores)

    def cost_line(self, cores: int = 2) -> str:
        """The study's expected cost in one line (what config/sweep.yaml states, and a test checks)."""
        cost = self.total_cost()
        return (f"{cost['runs']} runs, {cost['particle_steps']:.3g} particle-steps, "
                f"{cost['core_seconds'] / 3600:.3g} core-hours at "
                f"{self.resources['throughput_per_thread']:.3g} particle-steps/s per thread: "
                f"~{format_duration(self.wall_seconds(cores))} on {cores} core{'s' if cores != 1 else ''}, longest first")

    def describe(self, cores: int | None = None) -> str:
        """One line for the start of a workflow: name, size, cost and where the study came from."""
        source = ("layered on " + ", ".join(str(p) for p in self.layers)) if self.layers else "no base file"
        line = (f"bandsim study {self.name!r} into {self.results}/ ({self.design} design, {source}): "
                f"{self.cost_line(cores or 1)} (estimate)")
        if self.design == "adaptive":
            a = self.spec["adaptive"]
            (unit, value), = a["budget"].items()
            line += (f"; the runs planned so far (round 0: the starting grid of {len(self._runs)} runs), of a budget "
                     f"of {value:g} {unit.replace('_', '-')} over at most {a['max_rounds']} more rounds")
        return line
