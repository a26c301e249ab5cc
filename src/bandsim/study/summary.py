"""The study's tables and phase diagrams, from the runs' metrics.json files.

runs.csv has one row per run (RUNS_COLUMNS, then the study's own sweep axes); the phase tables
group it over the study's two phase axes (drum length x contrast for a product study, phase_axes
of a sweep).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..atomic import writing

# runs.csv columns, in order (docs/study.md describes each); a sweep study adds its axes after them.
RUNS_COLUMNS = [
    "run_id", "drum_length", "drum_length_cm", "contrast", "seed", "mu_ss", "mu_ll",
    "n_small", "n_large", "n_grains", "rotations", "n_samples", "n_slices", "complete",
    "delta_seg", "delta_seg_left", "delta_seg_right", "delta_seg_left_paper", "delta_seg_right_paper",
    "delta_seg_mixed", "delta_seg_ratio",
    "band_state", "n_s_bands", "n_l_bands", "n_s_bands_paper", "n_l_bands_paper",
    "wall_band_left", "wall_band_right", "band_min_width",
    "cap_layer_left", "cap_layer_right", "cap_s_share_left", "cap_s_share_right", "cap_s_share_bed",
    "oscillating", "oscillation_period_rotations", "oscillation_strength", "oscillation_threshold",
    "window_from_rev", "window_to_rev", "halves_phase_deg", "halves_correlation", "halves_out_of_phase",
    "radial_segregation", "radial_core_l_bands",
    "rotation_rate", "dt", "steps", "threads", "wall_time_s", "particle_steps_per_s",
    "engine_digest",
]
DEFAULT_PHASE_AXES = ("drum_length", "contrast")


def _runs_row(m: dict) -> dict:
    """One runs.csv row from a metrics.json dict (axes of a sweep study as extra columns)."""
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
    for key, value in sweep.items():
        if key not in row:
            row[key] = value
    return row


def runs_table(metrics_paths):
    """pandas DataFrame, one row per run: RUNS_COLUMNS then the sweep's other axes; sorted by the
    swept values and seed (by drum length, contrast, seed for a product study)."""
    import pandas as pd

    metrics = [json.loads(Path(p).read_text()) for p in metrics_paths]
    rows = [_runs_row(m) for m in metrics]
    extra = list(dict.fromkeys(k for r in rows for k in r if k not in RUNS_COLUMNS))
    axes = list(dict.fromkeys(k for m in metrics for k in (m.get("sweep") or {}) if k != "seed"))
    df = pd.DataFrame(rows, columns=RUNS_COLUMNS + extra)
    order = [a for a in axes if a in df] or list(DEFAULT_PHASE_AXES)
    return df.sort_values(order + ["seed", "run_id"], kind="stable").reset_index(drop=True)


def engine_warning(df) -> str | None:
    """A warning when the runs were made by different engines (engine_digest), else None."""
    digests = sorted({d for d in df["engine_digest"].dropna()}) if "engine_digest" in df else []
    if len(digests) <= 1:
        return None
    groups = {d[:12]: list(df.loc[df["engine_digest"] == d, "run_id"]) for d in digests}
    return ("warning: the runs come from " + str(len(digests)) + " different engines (engine_digest): "
            + "; ".join(f"{d}: {', '.join(ids)}" for d, ids in groups.items())
            + ". Rerun the older ones (--forcerun simulate) before comparing them.")


def write_runs_csv(metrics_paths, out_path):
    """Write results/summary/runs.csv from the runs' metrics.json files; returns the DataFrame.
    Warns (stderr) when runs of different engines are mixed."""
    df = runs_table(metrics_paths)
    warning = engine_warning(df)
    if warning:
        print(f"bandsim: {warning}", file=sys.stderr)
    Path(out_path).parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(out_path, index=False, float_format="%.6g")
    return df


def _write_csv(table, path) -> None:
    with writing(path) as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g")


def _write_png(plot, table, path, **kwargs) -> None:
    with writing(path) as tmp:
        plot(table, tmp, **kwargs)


def write_phase_diagrams(runs_csv, oscillation_csv, oscillation_png, bands_csv, bands_png, cap_layer_csv,
                         cap_layer_png, axes=DEFAULT_PHASE_AXES) -> dict:
    """Phase tables and heat maps over the two phase ``axes`` (x, y; default drum length x
    contrast; any two columns of runs.csv, e.g. a sweep's mu_cap x fill_fraction).

    phase_oscillation: per cell n_seeds, n_runs, n_oscillating, fraction_oscillating,
    median_period_rotations (rev); phase_bands: n_seeds, n_runs and median/min/max of n_s_bands and
    n_l_bands; phase_cap_layer: n_seeds, n_runs, the caps called S / L / mixed / not called, the
    majority call and the mean S volume share of the cap layer beside the bed's
    (bandsim.analysis.summary). Every file is written under a temporary name and renamed when
    complete. Returns the three DataFrames by name."""
    import pandas as pd

    from ..analysis import phase_bands, phase_cap_layer, phase_oscillation
    from ..plots import plot_phase_bands, plot_phase_cap_layer, plot_phase_oscillation

    axes = tuple(axes)
    df = pd.read_csv(runs_csv)
    n = len(df)
    tables = {
        "phase_oscillation": phase_oscillation(df, axes=axes),
        "phase_bands": phase_bands(df, axes=axes),
        "phase_cap_layer": phase_cap_layer(df, axes=axes),
    }
    for name, csv in (("phase_oscillation", oscillation_csv), ("phase_bands", bands_csv),
                      ("phase_cap_layer", cap_layer_csv)):
        _write_csv(tables[name], csv)
    for plot, name, path, title in (
        (plot_phase_oscillation, "phase_oscillation", oscillation_png, f"oscillating bands: fraction of seeds ({n} runs)"),
        (plot_phase_bands, "phase_bands", bands_png, f"number of bands in the final state ({n} runs)"),
        (plot_phase_cap_layer, "phase_cap_layer", cap_layer_png,
         f"layer on the end caps in the final state ({n} runs, two caps each)\n"
         "(colour: S volume share; text: caps called S / L / mixed)"),
    ):
        _write_png(plot, tables[name], path, title=title, axes=axes)
    return tables
