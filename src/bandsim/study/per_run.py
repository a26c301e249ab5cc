"""Analysis of one run: metrics.json, the Delta_seg series, the paper's three per-run figures and,
for a run with particle snapshots, the 3-D view of the drum at the last one.

Reads the run file through bandsim.analysis (the schema only) and draws with bandsim.plots.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..atomic import write_text

# Attributes of the run file copied into metrics.json (docs/schema.md).
PERFORMANCE_ATTRS = ("wall_time_s", "particle_steps_per_s", "steps", "dt", "threads", "engine_digest", "complete")


def write_json(obj, path) -> None:
    """JSON file written atomically."""
    write_text(Path(path), json.dumps(obj, indent=2, sort_keys=True) + "\n")


def run_window(ds, window=None) -> tuple[tuple | None, str]:
    """(window, where it came from) of one run's time-resolved tests: the configured ``window``
    (analysis.window, or a named run's analysis_window) when there is one ("config"); else the
    run's own window before its bands merge, ``bandsim.analysis.pre_merging_window(ds)``
    ("pre_merging"), where the analysis provides it; else None, the analysis default ("default")."""
    from .. import analysis

    if window is not None:
        return tuple(window), "config"
    own = getattr(analysis, "pre_merging_window", None)
    if own is not None:
        return tuple(own(ds)), "pre_merging"
    return None, "default"


def analyze_dataset(ds, window=None) -> dict:
    """bandsim.analysis's metrics of one run over its window (``run_window``: the configured
    (first, last) revolution, else the run's own before merging, else the analysis default)."""
    from .. import analysis

    window, source = run_window(ds, window)
    metrics = analysis.analyze_dataset(ds, window=window)
    metrics["analysis_window"] = None if window is None else list(window)
    metrics["analysis_window_source"] = source
    return metrics


def analyze_run(nc_path, metrics_path, series_path, spacetime_path, binary_path, delta_seg_path,
                run: str | None = None, axes: dict | None = None, window=None) -> dict:
    """Metrics, Delta_seg series and the three figures of one run file.

    metrics.json = the analysis's metrics (docs/analysis.md) plus ``run_id``, ``axes`` (the
    values that make the run: drum_length m, contrast, seed for a product study) and the engine's
    wall_time_s (s), particle_steps_per_s, steps, dt (s), threads, engine_digest, complete.
    delta_seg.csv = ``delta_seg_series``. Figures: grey space-time c_s(z,t) (paper Fig. 3),
    binary map (Fig. 1a), Delta_seg(t) with its left and right parts (Figs. 2 and 4)."""
    import xarray as xr

    from ..analysis import delta_seg_series
    from ..plots import plot_delta_seg, plot_spacetime, plot_spacetime_binary

    with xr.open_dataset(nc_path) as ds:
        ds = ds.load()
    metrics = analyze_dataset(ds, window)
    name = run or Path(nc_path).parent.name
    metrics["run_id"] = name
    metrics["axes"] = axes or {"drum_length": metrics["drum_length"], "contrast": metrics["contrast"],
                               "seed": metrics["seed"]}
    for key in PERFORMANCE_ATTRS:
        value = ds.attrs.get(key)
        metrics[key] = value.item() if hasattr(value, "item") else value

    series = delta_seg_series(ds)
    Path(series_path).parent.mkdir(parents=True, exist_ok=True)
    series.to_csv(series_path, index=False, float_format="%.6g")
    label = _run_label(metrics)
    plot_spacetime(ds, spacetime_path, title=f"{name}: $c_s(z,t)$ (small beads per slice)\n{label}")
    plot_spacetime_binary(ds, binary_path, title=f"{name}: slices with count > $N_s$/#slices\n{label}")
    plot_delta_seg(series, delta_seg_path, delta_seg_mixed=metrics["delta_seg_mixed"],
                   title=f"{name}: segregation function\n{label}")
    write_json(metrics, metrics_path)
    return metrics


def has_snapshots(config: dict) -> bool:
    """True when a run's config records particle snapshots (snapshot_revolutions set and not empty):
    such a run gets the 3-D view of its drum."""
    return bool(config.get("snapshot_revolutions"))


def drum_view(nc_path, view_path, run: str | None = None) -> dict:
    """The 3-D view of the drum at the run's last snapshot (``bandsim.plots.plot_drum_3d``: OVITO's
    ray tracer where it can render, else matplotlib); prints which renderer drew it and its time."""
    import xarray as xr

    from ..plots import plot_drum_3d

    with xr.open_dataset(nc_path) as ds:
        ds = ds.load()
    name = run or Path(nc_path).parent.name
    res = plot_drum_3d(ds, view_path, title=f"{name}: the drum at its last snapshot "
                                            f"({float(ds['snapshot_rotation'].max()):.4g} rev), "
                                            f"{ds.sizes['grain']:,} grains to scale (small: orange, large: blue)")
    print(f"{name}: 3-D view at {res['snapshot_rotation']:.4g} rev rendered with {res['renderer']} "
          f"in {res['seconds']:.1f} s")
    return res


def _run_label(m: dict) -> str:
    """One-line description of a run for figure titles."""
    contrast = m["axes"].get("contrast", m.get("contrast"))
    c = f"{contrast:g}" if isinstance(contrast, (int, float)) else "?"
    return (f"l = {100 * m['drum_length']:g} cm, $\\mu_{{SS}}/\\mu_{{LL}}$ = {c}, "
            f"seed {m['seed']}, $N_S$ = {m['n_small']}, $N_L$ = {m['n_large']}")
