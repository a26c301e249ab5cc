"""The study's tables and diagrams, from the runs' metrics.json files: runs.csv, the phase tables
and heat maps, and summary.md (one row per cell, what a user reads first).

runs.csv has one row per run (RUNS_COLUMNS, then the study's own axes). A cell is the runs that
differ only in their seed. The phase tables group runs.csv over the study's two phase axes (drum
length x contrast for a product study, phase_axes of a grid). Band counts stay integers: each
seed's count, and their mode with the range. The oscillation is a continuous measure over its
threshold (1 = the threshold), chosen by name from OSCILLATION_MEASURES.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from ..atomic import write_text, writing

# runs.csv columns, in order (docs/study.md describes each); a grid study adds its axes after them.
RUNS_COLUMNS = [
    "run_id", "drum_length", "drum_length_cm", "contrast", "seed", "mu_ss", "mu_ll",
    "n_small", "n_large", "n_grains", "rotations", "n_samples", "n_slices", "final_from_rev", "final_to_rev",
    "complete",
    "delta_seg", "delta_seg_left", "delta_seg_right", "delta_seg_left_paper", "delta_seg_right_paper",
    "delta_seg_mixed", "delta_seg_ratio",
    "band_state", "n_s_bands", "n_l_bands", "n_s_bands_paper", "n_l_bands_paper",
    "wall_band_left", "wall_band_right", "band_min_width",
    "cap_layer_left", "cap_layer_right", "cap_s_share_left", "cap_s_share_right", "cap_s_share_bed",
    "oscillating", "oscillation_period_rotations", "oscillation_strength", "oscillation_threshold",
    "oscillation_over_threshold",
    "window_from_rev", "window_to_rev", "analysis_window_source",
    "halves_phase_deg", "halves_correlation", "halves_out_of_phase",
    "radial_segregation", "radial_core_l_bands",
    "rotation_rate", "dt", "steps", "threads", "wall_time_s", "particle_steps_per_s",
    "engine_digest",
]
DEFAULT_PHASE_AXES = ("drum_length", "contrast")
BAND_CONVENTIONS = {
    "paper": ("_paper", "bands in the paper's convention: S-bands at the end caps not counted"),
    "full": ("", "every band counted, those at the end caps included"),
}


# ---- runs.csv ----------------------------------------------------------------------------------
def _ratio(a, b):
    return a / b if a is not None and b else None


def _runs_row(m: dict) -> dict:
    """One runs.csv row from a metrics.json dict (axes of a grid study as extra columns)."""
    axes = m.get("axes") or {}
    walls = m.get("wall_bands") or [None, None]
    row = {k: m.get(k) for k in RUNS_COLUMNS}
    last = (m.get("analysis") or {}).get("last_fraction")
    rotations = m.get("rotations")
    row.update(
        drum_length=axes.get("drum_length", m.get("drum_length")),
        contrast=axes.get("contrast", m.get("contrast")),
        seed=axes.get("seed", m.get("seed")),
        n_grains=(m.get("n_small") or 0) + (m.get("n_large") or 0),
        delta_seg_ratio=_ratio(m.get("delta_seg"), m.get("delta_seg_mixed")),
        oscillation_over_threshold=_ratio(m.get("oscillation_strength"), m.get("oscillation_threshold")),
        final_from_rev=rotations * (1.0 - last) if rotations is not None and last is not None else None,
        final_to_rev=rotations,
        wall_band_left=walls[0],
        wall_band_right=walls[-1],
    )
    row["drum_length_cm"] = 100.0 * row["drum_length"] if row["drum_length"] is not None else None
    for key, value in axes.items():
        if key not in row:
            row[key] = value
    return row


def runs_table(metrics_paths):
    """pandas DataFrame, one row per run: RUNS_COLUMNS then the study's other axes; sorted by the
    axis values and seed (by drum length, contrast, seed for a product study)."""
    import pandas as pd

    metrics = [json.loads(Path(p).read_text()) for p in metrics_paths]
    rows = [_runs_row(m) for m in metrics]
    extra = list(dict.fromkeys(k for r in rows for k in r if k not in RUNS_COLUMNS))
    axes = list(dict.fromkeys(k for m in metrics for k in (m.get("axes") or {}) if k != "seed"))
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
    """Write the study's summary/runs.csv from the runs' metrics.json files; returns the DataFrame.
    Warns (stderr) when runs of different engines are mixed."""
    df = runs_table(metrics_paths)
    warning = engine_warning(df)
    if warning:
        print(f"bandsim: {warning}", file=sys.stderr)
    _write_csv(df, out_path)
    return df


# ---- the oscillation measure -------------------------------------------------------------------
def strength_measure(cell, control=None, run_files=None) -> dict:
    """The 2-D Fourier test's strength over its 1 % threshold, run by run (oscillating at >= 1);
    the cell's value is the median over its runs."""
    per_run = (np.asarray(cell["oscillation_strength"], dtype=float)
               / np.asarray(cell["oscillation_threshold"], dtype=float))
    finite = per_run[np.isfinite(per_run)]
    value = float(np.median(finite)) if finite.size else math.nan
    return dict(value=value, per_run=[float(v) for v in per_run], low=None, high=None,
                above=bool(value >= 1.0), p_value=None)


def comparative_measure(cell, control, run_files) -> dict:
    """The contrast runs' oscillation spectrum against their equal-friction control's
    (``bandsim.analysis.comparative_oscillation``): ratio over threshold with its interval; the
    cell is above when the comparison is significant. NaN for a cell without control runs."""
    from .. import analysis
    from .config import StudyError

    compare = getattr(analysis, "comparative_oscillation", None)
    if compare is None:
        raise StudyError("analysis.oscillation_measure: 'comparative' needs bandsim.analysis."
                         "comparative_oscillation, which this bandsim lacks; allowed here: 'strength'")
    if control is None or len(control) == 0:
        return dict(value=math.nan, per_run=[], low=None, high=None, above=False, p_value=None)
    contrast_runs = [analysis.open_run(run_files[r]) for r in cell["run_id"]]
    control_runs = [analysis.open_run(run_files[r]) for r in control["run_id"]]
    res = compare(contrast_runs, control_runs)
    threshold = float(res["threshold"])
    return dict(value=float(res["ratio"]) / threshold, per_run=[], low=float(res["ci_low"]) / threshold,
                high=float(res["ci_high"]) / threshold, above=bool(res["significant"]),
                p_value=float(res["p_value"]))


# name -> (function(cell rows, control rows, run files) -> dict, what its value is, per run or per cell)
OSCILLATION_MEASURES = {
    "strength": (strength_measure, "oscillation strength / its 1 % threshold (2-D Fourier test of c_s(z, t))"),
    "comparative": (comparative_measure, "oscillation against the equal-friction control: spectral ratio / "
                    "its threshold"),
}


def _measure(name: str):
    if name not in OSCILLATION_MEASURES:
        raise ValueError(f"oscillation measure = {name!r}; allowed: {', '.join(OSCILLATION_MEASURES)}")
    return OSCILLATION_MEASURES[name]


def _axes(df, axes) -> list[str]:
    axes = [axes] if isinstance(axes, str) else list(axes)
    missing = [a for a in axes + ["seed"] if a not in df.columns]
    if missing:
        raise ValueError(f"run table lacks columns {missing} (has {list(df.columns)})")
    return axes


def _by_seed(seeds, values, fmt) -> str:
    """``s1:3, s2:2`` (a missing value: ``-``)."""
    out = []
    for seed, v in zip(seeds, values):
        ok = v is not None and not (isinstance(v, float) and not math.isfinite(v))
        out.append(f"s{int(seed)}:{fmt(v) if ok else '-'}")
    return ", ".join(out)


def oscillation_table(df, axes=DEFAULT_PHASE_AXES, measure: str = "strength", controls: dict | None = None,
                      run_files: dict | None = None):
    """One row per cell of ``axes``: the oscillation measure over its threshold.

    Columns: the axes; n_seeds, n_runs; n_oscillating (the detector's calls, run by run);
    measure (its name); is_control (the cell is another's equal-friction control); over_threshold (the cell's value, 1 = the threshold), over_threshold_low
    and _high (its interval, where the measure has one), over_threshold_by_seed (``s1:0.34,
    s2:0.44``, where the measure is per run); above_threshold; p_value; median_period_rotations
    (rev, over the oscillating runs); window_from_rev_min / _max, window_to_rev_min / _max (rev:
    the runs' analysis windows). ``controls``: run id -> its control's run ids; ``run_files``: run
    id -> cs.nc (both for the comparative measure)."""
    import pandas as pd

    axes = _axes(df, axes)
    fn, _ = _measure(measure)
    rows, per_run = [], {}
    control_ids = {c for ids in (controls or {}).values() for c in ids}
    for key, cell in df.groupby(axes, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        cell = cell.sort_values("seed", kind="stable")
        control = None
        if controls and "run_id" in df:
            ids = list(dict.fromkeys(c for r in cell["run_id"] for c in controls.get(r, [])))
            control = df[df["run_id"].isin(ids)]
        m = fn(cell, control, run_files)
        per_run[key] = list(zip(cell["seed"], m["per_run"]))
        oscillating = cell["oscillating"].astype("boolean").fillna(False).astype(bool)
        period = pd.to_numeric(cell["oscillation_period_rotations"], errors="coerce").where(oscillating)
        w0 = pd.to_numeric(cell.get("window_from_rev", pd.Series(np.nan, index=cell.index)), errors="coerce")
        w1 = pd.to_numeric(cell.get("window_to_rev", pd.Series(np.nan, index=cell.index)), errors="coerce")
        rows.append({
            **dict(zip(axes, key)),
            "n_seeds": int(cell["seed"].nunique()), "n_runs": int(len(cell)),
            "n_oscillating": int(oscillating.sum()), "measure": measure,
            "is_control": bool("run_id" in cell and set(cell["run_id"]) & control_ids),
            "over_threshold": m["value"], "over_threshold_low": m["low"], "over_threshold_high": m["high"],
            "over_threshold_by_seed": _by_seed(cell["seed"], m["per_run"], lambda v: f"{v:.2f}") if m["per_run"] else "",
            "above_threshold": m["above"], "p_value": m["p_value"],
            "median_period_rotations": float(period.median()) if period.notna().any() else math.nan,
            "window_from_rev_min": w0.min(), "window_from_rev_max": w0.max(),
            "window_to_rev_min": w1.min(), "window_to_rev_max": w1.max(),
        })
    table = pd.DataFrame(rows)
    table.attrs["per_run"] = per_run  # cell -> [(seed, value)], for summary.md (not a column)
    return table


# ---- band counts -------------------------------------------------------------------------------
def _mode(values) -> float:
    """The most common value (ties: the smaller); NaN without values."""
    values = [int(v) for v in values if np.isfinite(v)]
    if not values:
        return math.nan
    counts = {v: values.count(v) for v in sorted(set(values))}
    return float(max(counts, key=lambda v: (counts[v], -v)))


def band_count_table(df, axes=DEFAULT_PHASE_AXES, convention: str = "paper"):
    """One row per cell of ``axes``: the final band counts as integers.

    ``convention`` "paper" (n_s_bands_paper, n_l_bands_paper: S-bands at the end caps not
    counted) or "full" (n_s_bands, n_l_bands). Columns: the axes; n_seeds, n_runs; per species
    (s, l) n_{s,l}_bands_by_seed (``s1:3, s2:2``), _mode (the most common count; ties: the
    smaller), _min and _max; final_from_rev_min, final_to_rev_max (rev: the final state's
    window). ``table.attrs["convention"]`` names the convention."""
    import pandas as pd

    if convention not in BAND_CONVENTIONS:
        raise ValueError(f"convention = {convention!r}; allowed: {', '.join(BAND_CONVENTIONS)}")
    axes = _axes(df, axes)
    suffix = BAND_CONVENTIONS[convention][0]
    rows = []
    for key, cell in df.groupby(axes, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        cell = cell.sort_values("seed", kind="stable")
        row = {**dict(zip(axes, key)), "n_seeds": int(cell["seed"].nunique()), "n_runs": int(len(cell))}
        for sp in ("s", "l"):
            counts = pd.to_numeric(cell[f"n_{sp}_bands{suffix}"], errors="coerce").to_numpy(float)
            row[f"n_{sp}_bands_by_seed"] = _by_seed(cell["seed"], counts, lambda v: f"{int(v)}")
            row[f"n_{sp}_bands_mode"] = _mode(counts)
            row[f"n_{sp}_bands_min"] = float(np.nanmin(counts)) if np.isfinite(counts).any() else math.nan
            row[f"n_{sp}_bands_max"] = float(np.nanmax(counts)) if np.isfinite(counts).any() else math.nan
        nan = pd.Series(np.nan, index=cell.index)
        row["final_from_rev_min"] = pd.to_numeric(cell.get("final_from_rev", nan), errors="coerce").min()
        row["final_to_rev_max"] = pd.to_numeric(cell.get("final_to_rev", nan), errors="coerce").max()
        rows.append(row)
    table = pd.DataFrame(rows)
    table.attrs["convention"] = convention
    return table


# ---- what each diagram states --------------------------------------------------------------------
def _span(lo_min, lo_max, hi_min, hi_max) -> str:
    """``6-28 rev``, or ``6-20 to 6-28 rev`` when the runs' windows differ."""
    f = lambda v: f"{v:.3g}"  # noqa: E731
    if not all(np.isfinite(v) for v in (lo_min, lo_max, hi_min, hi_max)):
        return "window: -"
    if np.isclose(lo_min, lo_max) and np.isclose(hi_min, hi_max):
        return f"{f(lo_min)}-{f(hi_min)} rev"
    return f"{f(lo_min)}-{f(hi_min)} to {f(lo_max)}-{f(hi_max)} rev (each run's own)"


def oscillation_window_text(table) -> str:
    return "window " + _span(table["window_from_rev_min"].min(), table["window_from_rev_max"].max(),
                             table["window_to_rev_min"].min(), table["window_to_rev_max"].max())


def band_window_text(df) -> str:
    import pandas as pd

    nan = pd.Series(np.nan, index=df.index)
    lo = pd.to_numeric(df.get("final_from_rev", nan), errors="coerce")
    hi = pd.to_numeric(df.get("final_to_rev", nan), errors="coerce")
    return "final state: " + _span(lo.min(), lo.max(), hi.min(), hi.max())


# ---- files -------------------------------------------------------------------------------------
def _write_csv(table, path) -> None:
    with writing(path) as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g")


def _write_png(plot, table, path, **kwargs) -> None:
    with writing(path) as tmp:
        plot(table, tmp, **kwargs)


def write_phase_diagrams(runs_csv, oscillation_csv, oscillation_png, bands_csv, bands_png, cap_layer_csv,
                         cap_layer_png, axes=DEFAULT_PHASE_AXES, measure: str = "strength",
                         band_convention: str = "paper", controls: dict | None = None,
                         run_files: dict | None = None) -> dict:
    """Phase tables and heat maps over the two phase ``axes`` (x, y; default drum length x
    contrast; any two columns of runs.csv, e.g. a grid's mu_cap x fill_fraction).

    phase_oscillation: ``oscillation_table`` with the named ``measure``; phase_bands:
    ``band_count_table`` in ``band_convention``; phase_cap_layer: the caps called S / L / mixed,
    the majority call and the mean S volume share of the cap layer beside the bed's
    (bandsim.analysis.phase_cap_layer). Each figure states its window and its convention. Every
    file is written under a temporary name and renamed when complete. Returns the three tables."""
    import pandas as pd

    from ..analysis import phase_cap_layer
    from ..plots import plot_phase_bands, plot_phase_cap_layer, plot_phase_oscillation

    axes = tuple(axes)
    df = pd.read_csv(runs_csv)
    n = len(df)
    tables = {
        "phase_oscillation": oscillation_table(df, axes, measure, controls, run_files),
        "phase_bands": band_count_table(df, axes, band_convention),
        "phase_cap_layer": phase_cap_layer(df, axes=axes),
    }
    for name, csv in (("phase_oscillation", oscillation_csv), ("phase_bands", bands_csv),
                      ("phase_cap_layer", cap_layer_csv)):
        _write_csv(tables[name], csv)
    osc_window = oscillation_window_text(tables["phase_oscillation"])
    final = band_window_text(df)
    _write_png(plot_phase_oscillation, tables["phase_oscillation"], oscillation_png, axes=axes,
               title=f"oscillation ({n} runs): {OSCILLATION_MEASURES[measure][1]}\n{osc_window}")
    _write_png(plot_phase_bands, tables["phase_bands"], bands_png, axes=axes,
               title=f"bands in the final state ({n} runs); {final}")
    _write_png(plot_phase_cap_layer, tables["phase_cap_layer"], cap_layer_png, axes=axes,
               title=f"layer on the end caps ({n} runs, two caps each); {final}\n"
                     "(colour: S volume share; text: caps called S / L / mixed)")
    return tables


def _cap_calls(cell) -> str:
    out = []
    for seed, left, right in zip(cell["seed"], cell["cap_layer_left"], cell["cap_layer_right"]):
        calls = ["-" if not isinstance(c, str) else c for c in (left, right)]
        out.append(f"s{int(seed)}:{calls[0]}/{calls[1]}")
    return ", ".join(out)


def _axis_text(axis: str, value) -> str:
    if axis == "drum_length":
        return f"{100 * float(value):g}"
    return f"{value:g}" if isinstance(value, (int, float, np.floating)) and not isinstance(value, bool) else str(value)


AXIS_HEADERS = {"drum_length": "l (cm)", "contrast": "μ_SS/μ_LL", "run": "run"}


def summary_markdown(df, cell_axes, name: str, measure: str = "strength", band_convention: str = "paper",
                     controls: dict | None = None, run_files: dict | None = None) -> str:
    """summary.md: one row per cell (``cell_axes``): each seed's bands (L + S), the oscillation
    measure over its threshold (per seed where it is per run; ``**`` marks a value >= 1) and the
    cap layers (left/right), with the windows and conventions stated above the table."""
    cell_axes = list(cell_axes)
    bands = band_count_table(df, cell_axes, band_convention).set_index(cell_axes)
    osc_table = oscillation_table(df, cell_axes, measure, controls, run_files)
    osc = osc_table.set_index(cell_axes)
    osc.attrs["per_run"] = osc_table.attrs["per_run"]
    lines = [
        f"# Study {name}: {len(df)} runs, {len(bands)} cells",
        "",
        f"- Bands (L + S, each seed): {BAND_CONVENTIONS[band_convention][1]}; {band_window_text(df)}.",
        f"- Oscillation: {OSCILLATION_MEASURES[measure][1]}; 1 = the threshold, **bold** at or above it; "
        f"{oscillation_window_text(osc_table)}.",
        f"- Cap layers (left/right, each seed): the species of the layer touching each end cap "
        f"(S, L or mixed); {band_window_text(df)}.",
        "",
        "| " + " | ".join(AXIS_HEADERS.get(a, a) for a in cell_axes) + " | seeds | bands | oscillation | cap layers |",
        "|" + " --- |" * (len(cell_axes) + 4),
    ]
    for key, cell in df.groupby(cell_axes, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        cell = cell.sort_values("seed", kind="stable")
        row = key if len(cell_axes) > 1 else key[0]  # pandas reads a 1-tuple as (rows, columns)
        b, o = bands.loc[row], osc.loc[row]
        suffix = BAND_CONVENTIONS[band_convention][0]
        pattern = [f"s{int(seed)}: {n_l} L + {n_s} S" for seed, n_l, n_s in
                   zip(cell["seed"], _counts(cell[f"n_l_bands{suffix}"]), _counts(cell[f"n_s_bands{suffix}"]))]
        per_run = osc.attrs["per_run"][key]
        if per_run:
            value = ", ".join(f"s{int(s)}: {_bold(v)}" for s, v in per_run)
        elif math.isfinite(o["over_threshold"]):
            value = _bold(o["over_threshold"])
            if o["over_threshold_low"] is not None and math.isfinite(o["over_threshold_low"]):
                value += f" [{o['over_threshold_low']:.2f}, {o['over_threshold_high']:.2f}]"
        else:
            value = "- (a control)" if o["is_control"] else "- (no control)"
        lines.append("| " + " | ".join(_axis_text(a, v) for a, v in zip(cell_axes, key))
                     + f" | {b['n_seeds']} | {'; '.join(pattern)} | {value} | {_cap_calls(cell)} |")
    return "\n".join(lines) + "\n"


def _counts(series) -> list[str]:
    """Counts as integer text, ``-`` where missing."""
    import pandas as pd

    values = pd.to_numeric(series, errors="coerce")
    return [str(int(v)) if np.isfinite(v) else "-" for v in values]


def _bold(v: float) -> str:
    if not math.isfinite(v):
        return "-"
    return f"**{v:.2f}**" if v >= 1 else f"{v:.2f}"


def write_summary_md(runs_csv, out_md, cell_axes, name: str, measure: str = "strength",
                     band_convention: str = "paper", controls: dict | None = None,
                     run_files: dict | None = None) -> str:
    """Write summary.md (``summary_markdown``) atomically; returns its text."""
    import pandas as pd

    text = summary_markdown(pd.read_csv(runs_csv), cell_axes, name, measure, band_convention, controls, run_files)
    write_text(Path(out_md), text)
    return text
