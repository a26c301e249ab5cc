"""The study's tables and diagrams, from the runs' metrics.json files: runs.csv, the phase tables
and heat maps, and summary.md (one row per cell, what a user reads first).

runs.csv has one row per run (RUNS_COLUMNS, then the study's own axes). A cell is the runs that
differ only in their seed. The phase tables group runs.csv over the study's two phase axes (drum
length x contrast for a product study, phase_axes of a grid). Band counts stay integers: each
seed's count, and their mode with the range. The oscillation is a continuous measure over its
threshold (1 = the threshold), chosen by name from bandsim.analysis.summary.OSCILLATION_MEASURES.
The tables themselves are computed by bandsim.analysis.summary (one implementation each); this
module writes them to files. bandsim.analysis is imported where it is used: the study's
Snakefile reads this package at every start.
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


# ---- the phase tables: one implementation each, in bandsim.analysis.summary ---------------------
def _measures() -> dict:
    from ..analysis.summary import OSCILLATION_MEASURES

    return OSCILLATION_MEASURES


def _conventions() -> dict:
    from ..analysis.summary import BAND_CONVENTIONS

    return BAND_CONVENTIONS


def __getattr__(name):  # the measures' and conventions' tables, from bandsim.analysis when asked for
    if name == "OSCILLATION_MEASURES":
        return _measures()
    if name == "BAND_CONVENTIONS":
        return _conventions()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def oscillation_table(df, axes=DEFAULT_PHASE_AXES, measure: str = "strength", controls: dict | None = None,
                      run_files: dict | None = None):
    """The oscillation table over ``axes`` (``bandsim.analysis.summary.oscillation_by_cell``)."""
    from ..analysis.summary import oscillation_by_cell

    return oscillation_by_cell(df, axes, measure, controls, run_files)


def band_count_table(df, axes=DEFAULT_PHASE_AXES, convention: str = "paper"):
    """The band-count table over ``axes`` (``bandsim.analysis.summary.bands_by_cell``)."""
    from ..analysis.summary import bands_by_cell

    return bands_by_cell(df, convention, axes)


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
               title=f"oscillation ({n} runs): {_measures()[measure][1]}\n{osc_window}")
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
    comparative = measure == "comparative"
    lines = [
        f"# Study {name}: {len(df)} runs, {len(bands)} cells",
        "",
        f"- Bands (L + S, each seed): {_conventions()[band_convention][1]}; {band_window_text(df)}.",
        f"- Oscillation: {_measures()[measure][1]}; 1 = the threshold, **bold** at or above it; "
        f"{oscillation_window_text(osc_table)}.",
        f"- Cap layers (left/right, each seed): the species of the layer touching each end cap "
        f"(S, L or mixed); {band_window_text(df)}.",
        *([f"- Comparative columns: ratio of the contrast runs' band power to their controls' with its "
           f"95 % interval, for the component that carries the call (halves, position or width); p: the cell's "
           f"one-sided p (Holm over its components); p_adj: Holm over the contrast cells; called: p_adj < 0.01."]
          if comparative else []),
        "",
        "| " + " | ".join(AXIS_HEADERS.get(a, a) for a in cell_axes) + " | seeds | bands | oscillation"
        + (" | ratio [95 %] | p | p_adj | called" if comparative else "") + " | cap layers |",
        "|" + " --- |" * (len(cell_axes) + 4 + 4 * comparative),
    ]
    for key, cell in df.groupby(cell_axes, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        cell = cell.sort_values("seed", kind="stable")
        row = key if len(cell_axes) > 1 else key[0]  # pandas reads a 1-tuple as (rows, columns)
        b, o = bands.loc[row], osc.loc[row]
        suffix = _conventions()[band_convention][0]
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
        extra = ""
        if comparative:
            extra = " | " + " | ".join(_comparative_cells(o))
        lines.append("| " + " | ".join(_axis_text(a, v) for a, v in zip(cell_axes, key))
                     + f" | {b['n_seeds']} | {'; '.join(pattern)} | {value}{extra} | {_cap_calls(cell)} |")
    return "\n".join(lines) + "\n"


def _finite(v) -> bool:
    return v is not None and isinstance(v, (int, float, np.floating)) and math.isfinite(v)


def _p_text(p) -> str:
    return "-" if not _finite(p) else (f"{p:.2g}" if p >= 1e-4 else f"{p:.1e}")


def _comparative_cells(o) -> list[str]:
    """ratio [95 %] (component), p, p_adj, called of one cell of the comparative measure."""
    if not _finite(o["ratio"]):
        return ["-", "-", "-", "-"]
    ratio = f"{o['ratio']:.2f} [{o['ci_low']:.2f}, {o['ci_high']:.2f}] ({o['component']})"
    return [ratio, _p_text(o["p_value"]), _p_text(o["p_adjusted"]), "**yes**" if bool(o["called"]) else "no"]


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
