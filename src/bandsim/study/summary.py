"""The study's tables and phase diagrams, from the runs' metrics.json files.

runs.csv has one row per run (RUNS_COLUMNS, then the study's own sweep axes); the phase tables
group it over the study's two phase axes (drum length x contrast for a product study).
"""

from __future__ import annotations

import inspect
import json
import sys
from pathlib import Path

# runs.csv columns, in order (docs/study.md describes each); a sweep study adds its axes after them.
RUNS_COLUMNS = [
    "run_id", "drum_length", "drum_length_cm", "contrast", "seed", "mu_ss", "mu_ll",
    "n_small", "n_large", "n_grains", "rotations", "n_samples", "n_slices", "complete",
    "delta_seg", "delta_seg_left", "delta_seg_right", "delta_seg_left_paper", "delta_seg_right_paper",
    "delta_seg_mixed", "delta_seg_ratio",
    "band_state", "n_s_bands", "n_l_bands", "n_s_bands_paper", "n_l_bands_paper",
    "wall_band_left", "wall_band_right", "band_min_width",
    "cap_layer_left", "cap_layer_right", "cap_s_share_left", "cap_s_share_right",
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


def _takes(fn, name: str) -> bool:
    return name in inspect.signature(fn).parameters


def write_phase_diagrams(runs_csv, oscillation_csv, oscillation_png, bands_csv, bands_png,
                         axes=DEFAULT_PHASE_AXES) -> dict:
    """Phase tables and heat maps over the two phase ``axes`` (default drum length x contrast).

    phase_oscillation: per cell n_seeds, n_runs, n_oscillating, fraction_oscillating,
    median_period_rotations (rev); phase_bands: n_seeds, n_runs and median/min/max of n_s_bands and
    n_l_bands (bandsim.analysis.summary). Returns both DataFrames. Axes other than the default are
    passed to the analysis and plots where they take ``axes``; until they do, the tables are made
    over the axes renamed to the default columns (correct), and the figures say which axes they show."""
    import pandas as pd

    from ..analysis import phase_bands, phase_oscillation
    from ..plots import plot_phase_bands, plot_phase_oscillation

    axes = tuple(axes)
    df = pd.read_csv(runs_csv)
    n = len(df)
    default = axes == DEFAULT_PHASE_AXES
    tables = {}
    for name, fn in (("phase_oscillation", phase_oscillation), ("phase_bands", phase_bands)):
        if default:
            tables[name] = fn(df)
        elif _takes(fn, "axes"):
            tables[name] = fn(df, axes=axes)
        else:
            renamed = df.drop(columns=list(DEFAULT_PHASE_AXES)).rename(columns=dict(zip(axes, DEFAULT_PHASE_AXES)))
            tables[name] = fn(renamed).rename(columns=dict(zip(DEFAULT_PHASE_AXES, axes)))
    for name, csv in (("phase_oscillation", oscillation_csv), ("phase_bands", bands_csv)):
        Path(csv).parent.mkdir(parents=True, exist_ok=True)
        tables[name].to_csv(csv, index=False, float_format="%.6g")
    where = "" if default else f" over {axes[0]} x {axes[1]}"
    for plot, table, path, title in (
        (plot_phase_oscillation, tables["phase_oscillation"], oscillation_png,
         f"oscillating bands: fraction of seeds ({n} runs){where}"),
        (plot_phase_bands, tables["phase_bands"], bands_png, f"number of bands in the final state ({n} runs){where}"),
    ):
        if default:
            plot(table, path, title=title)
        elif _takes(plot, "axes"):
            plot(table, path, title=title, axes=axes)
        else:
            shown = table.rename(columns=dict(zip(axes, DEFAULT_PHASE_AXES)))
            plot(shown, path, title=f"{title}\n(placeholder axis labels: x = {axes[0]} x 100, y = {axes[1]})")
    return tables
