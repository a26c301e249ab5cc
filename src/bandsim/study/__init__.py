"""The study behind the Snakemake workflow (Snakefile, docs/study.md), one job per module.

- config: study files, layering a partial file on config/sweep.yaml, the study's name, the JSON
  schema (generated run and resources parts);
- design: the three designs (product, grid of any axes, named runs) expanded into runs; cells,
  controls, cost and the longest-first order;
- resources: each simulation's runtime and memory;
- jobs: a run's config.yaml, its simulation, logs;
- progress: how many simulations are done and the time left;
- engine: the engine's digest and the Numba cache;
- per_run: the analysis and figures of one run;
- summary: runs.csv, the phase tables and diagrams, summary.md;
- adaptive: an adaptive study's cell table, round plans and rounds table;
- synthetic_engine: a stand-in for the engine (run files from a known phase map), for tests.

It never imports Snakemake. Units: SI (m, s) unless a name says otherwise (``_cm``, ``_min``,
``_mb``, ``_kb``).
"""

from .synthetic_engine import run_synthetic
from .adaptive import (append_rounds_md, cell_table, plan_line, plan_round, plan_round_file, read_round, round_files, rounds_markdown,
                       rounds_table, start_round, write_cell_table, write_round, write_rounds)
from .config import (DEFAULT_STUDY, RESERVED_NAMES, StudyError, compose, default_schema_path, load_study_file,
                     merge, schema, validate_study)
from .design import (DEFAULT_NAME, DERIVED_AXES, RUNTIME_KEYS, STUDY_CHECKPOINT_EVERY_REV, Run, Study, axis_label,
                     design_axes, design_kind, expand_runs, format_number, lpt_wall_seconds, phase_axes, run_id)
from .engine import WARM_CONFIG, engine_source_digest, numba_marker, warm_numba_cache
from .jobs import checkpoint_dir_for, config_text, job_threads, log_to, run_simulation, write_run_config
from .per_run import PERFORMANCE_ATTRS, analyze_dataset, analyze_run, drum_view, has_snapshots, write_json
from .progress import progress, progress_line
from .resources import RESOURCE_DEFAULTS, RESOURCES, estimate_resources
from .summary import (RUNS_COLUMNS, band_count_table, engine_warning, oscillation_table,
                      runs_table, write_phase_diagrams, write_runs_csv, write_summary_md)

__all__ = [
    "DEFAULT_NAME", "DEFAULT_STUDY", "DERIVED_AXES", "PERFORMANCE_ATTRS", "RESERVED_NAMES",
    "RESOURCES", "RESOURCE_DEFAULTS", "RUNS_COLUMNS", "RUNTIME_KEYS", "STUDY_CHECKPOINT_EVERY_REV", "WARM_CONFIG",
    "Run", "Study", "StudyError", "analyze_dataset", "analyze_run", "axis_label", "band_count_table",
    "checkpoint_dir_for", "compose", "config_text", "default_schema_path", "design_axes", "design_kind", "drum_view",
    "engine_source_digest", "engine_warning", "estimate_resources", "expand_runs", "format_number", "has_snapshots",
    "job_threads",
    "load_study_file", "log_to", "lpt_wall_seconds", "merge", "numba_marker", "oscillation_table", "phase_axes",
    "progress", "progress_line", "run_id", "run_simulation", "runs_table", "schema", "validate_study",
    "warm_numba_cache", "append_rounds_md", "run_synthetic", "cell_table", "plan_line", "plan_round", "plan_round_file", "read_round", "round_files",
    "rounds_markdown", "rounds_table", "start_round", "write_cell_table", "write_round", "write_rounds", "write_json", "write_phase_diagrams", "write_run_config", "write_runs_csv",
    "write_summary_md",
]
