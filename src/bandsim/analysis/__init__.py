"""Analysis of bandsim run files (docs/schema.md): segregation, bands, oscillations, caps, merging.

Reads only the run-file schema; never imports the engine. Definitions: docs/analysis.md;
measured error rates: docs/validation.md. The entry point for one run is ``analyze_dataset(ds, window=(from_rev, to_rev))``
(``analyze`` is the same function) or ``analyze_file(path, window=...)``; between runs,
``comparative_test(contrast_runs, control_runs)`` (the older ``comparative_oscillation`` beside it).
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
from .comparative import comparative_oscillation, comparative_test, ratio_spectrum, study_comparative
from .core import core_index_early, radial_core_per_band, radial_core_series
from .coremap import core_map
from .merging import merging_shares
from .metrics import RunFileError, analyze, analyze_dataset, analyze_file, open_run, run_parameters, validate_schema
from .motion import band_motion_summary, band_tracks, halves_phase
from .oscillation import (
    OscillationResult,
    analysis_window,
    detect_oscillation,
    oscillation_from_dataset,
)
from .segregation import (
    binomial_mean_abs_deviation,
    delta_seg,
    delta_seg_halves,
    delta_seg_mixed,
    delta_seg_series,
    slice_edges,
)
from .spectra import cs_spectrum_2d, descriptor_series, descriptor_spectra, halves_band_variance, paper_descriptors
from .summary import phase_bands, phase_cap_layer, phase_oscillation, runs_frame
from .timeline import band_count_timeline, pattern_and_merging, pre_merging_window

__all__ = [
    "Band",
    "OscillationResult",
    "RunFileError",
    "analysis_window",
    "analyze",
    "analyze_dataset",
    "analyze_file",
    "band_count_timeline",
    "band_critical_value",
    "band_motion_summary",
    "band_runs",
    "band_tracks",
    "binary_map",
    "binomial_mean_abs_deviation",
    "cap_layers",
    "cap_share_series",
    "comparative_oscillation",
    "comparative_test",
    "core_index_early",
    "core_map",
    "count_bands",
    "cs_spectrum_2d",
    "delta_seg",
    "delta_seg_halves",
    "delta_seg_mixed",
    "delta_seg_series",
    "descriptor_series",
    "descriptor_spectra",
    "detect_oscillation",
    "final_profile",
    "final_window",
    "halves_band_variance",
    "halves_phase",
    "merging_shares",
    "mixed_expectation",
    "open_run",
    "oscillation_from_dataset",
    "paper_descriptors",
    "pattern_and_merging",
    "phase_bands",
    "phase_cap_layer",
    "phase_oscillation",
    "pre_merging_window",
    "radial_core_per_band",
    "radial_core_series",
    "ratio_spectrum",
    "run_parameters",
    "runs_frame",
    "slice_edges",
    "study_comparative",
    "validate_schema",
]
