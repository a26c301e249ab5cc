"""Analysis of bandsim run files (docs/schema.md): segregation, bands, oscillations, caps, merging.

Reads only the run-file schema; never imports the engine. Definitions and measured error rates:
docs/analysis.md. The entry point for one run is ``analyze_dataset(ds, window=(from_rev, to_rev))``
(``analyze`` is the same function) or ``analyze_file(path, window=...)``.
"""

from .bands import (
    Band,
    band_critical_value,
    band_runs,
    binary_map,
    count_bands,
    final_profile,
    final_window,
    mixed_expectation,
)
from .caps import cap_layers, cap_share_series
from .core import radial_core_per_band, radial_core_series
from .merging import merging_shares
from .metrics import RunFileError, analyze, analyze_dataset, analyze_file, open_run, run_parameters, validate_schema
from .motion import band_motion_summary, band_tracks, halves_phase
from .oscillation import (
    OscillationResult,
    analysis_window,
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
from .summary import phase_bands, phase_cap_layer, phase_oscillation, runs_frame

__all__ = [
    "Band",
    "OscillationResult",
    "RunFileError",
    "analysis_window",
    "analyze",
    "analyze_dataset",
    "analyze_file",
    "band_critical_value",
    "band_motion_summary",
    "band_runs",
    "band_tracks",
    "binary_map",
    "binomial_mean_abs_deviation",
    "cap_layers",
    "cap_share_series",
    "count_bands",
    "delta_seg",
    "delta_seg_halves",
    "delta_seg_mixed",
    "delta_seg_series",
    "detect_oscillation",
    "false_positive_rate",
    "final_profile",
    "final_window",
    "halves_phase",
    "merging_shares",
    "mixed_expectation",
    "open_run",
    "oscillation_from_dataset",
    "phase_bands",
    "phase_cap_layer",
    "phase_oscillation",
    "radial_core_per_band",
    "radial_core_series",
    "run_parameters",
    "runs_frame",
    "slice_edges",
    "stationary_band_field",
    "validate_schema",
]
