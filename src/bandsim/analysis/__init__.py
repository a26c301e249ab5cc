"""Analysis of bandsim run files (docs/schema.md): segregation function, bands, oscillations.

Reads only the run-file schema; never imports the engine. Definitions: docs/analysis.md.
"""

from .bands import Band, band_runs, binary_map, count_bands, final_profile, final_window
from .metrics import analyze, analyze_file, run_parameters, validate_schema
from .oscillation import (
    OscillationResult,
    detect_oscillation,
    false_positive_rate,
    oscillation_from_dataset,
    stationary_band_field,
)
from .segregation import (
    binomial_mean_abs_deviation,
    delta_seg,
    delta_seg_halves,
    delta_seg_mixed,
    delta_seg_series,
    slice_edges,
)
from .summary import phase_bands, phase_oscillation, runs_frame

__all__ = [
    "Band",
    "OscillationResult",
    "analyze",
    "analyze_file",
    "band_runs",
    "binary_map",
    "binomial_mean_abs_deviation",
    "count_bands",
    "delta_seg",
    "delta_seg_halves",
    "delta_seg_mixed",
    "delta_seg_series",
    "detect_oscillation",
    "false_positive_rate",
    "final_profile",
    "final_window",
    "oscillation_from_dataset",
    "phase_bands",
    "phase_oscillation",
    "run_parameters",
    "runs_frame",
    "slice_edges",
    "stationary_band_field",
    "validate_schema",
]
