"""The study behind the Snakemake workflow (Snakefile, docs/study.md), one job per module.

- config: study files, layering a partial file on config/sweep.yaml, the JSON schema (generated
  run and resources parts);
- design: the three designs (product, sweep of any axes, named runs) expanded into runs;
- resources: each simulation's runtime and memory;
- jobs: a run's config.yaml, its simulation, logs;
- engine: the engine's digest and the Numba cache;
- per_run: the analysis and figures of one run;
- summary: runs.csv and the phase diagrams.

It never imports Snakemake. Units: SI (m, s) unless a name says otherwise (``_cm``, ``_min``,
``_mb``, ``_kb``).
"""

from .config import (DEFAULT_STUDY, SweepError, compose, default_schema_path, load_sweep_file, merge, schema,
                     validate_sweep)
from .design import (DERIVED_AXES, RUNTIME_KEYS, STUDY_CHECKPOINT_EVERY_REV, SWEPT_KEYS, Run, Study, axis_label,
                     design_kind, expand_runs, format_number, phase_axes, run_config_dict, run_id, sweep_axes)
from .engine import WARM_CONFIG, engine_source_digest, numba_marker, warm_numba_cache
from .jobs import checkpoint_dir_for, config_text, job_threads, log_to, run_simulation, write_run_config
from .per_run import PERFORMANCE_ATTRS, analyze_dataset, analyze_run, write_json
from .resources import RESOURCE_DEFAULTS, RESOURCES, estimate_resources
from .summary import RUNS_COLUMNS, engine_warning, runs_table, write_phase_diagrams, write_runs_csv

__all__ = [
    "DEFAULT_STUDY", "DERIVED_AXES", "PERFORMANCE_ATTRS", "RESOURCES", "RESOURCE_DEFAULTS", "RUNS_COLUMNS",
    "RUNTIME_KEYS", "STUDY_CHECKPOINT_EVERY_REV", "SWEPT_KEYS", "WARM_CONFIG", "Run", "Study", "SweepError",
    "analyze_dataset", "analyze_run", "axis_label", "checkpoint_dir_for", "compose", "config_text",
    "default_schema_path", "design_kind", "engine_source_digest", "engine_warning", "estimate_resources",
    "expand_runs", "format_number", "job_threads", "load_sweep_file", "log_to", "merge", "numba_marker",
    "phase_axes", "run_config_dict", "run_id", "run_simulation", "runs_table", "schema", "sweep_axes",
    "validate_sweep", "warm_numba_cache", "write_json", "write_phase_diagrams", "write_run_config",
    "write_runs_csv",
]
