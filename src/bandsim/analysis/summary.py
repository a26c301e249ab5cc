"""Phase tables over two sweep axes (default drum length x friction contrast), one row per run in.

Input: a pandas DataFrame with one row per run: the two ``axes`` columns (default drum_length
(m) and contrast (mu_SS / mu_LL); any two columns of the run table, e.g. mu_cap x fill_fraction
of a sweep study), seed, and what the table needs: oscillating and oscillation_period_rotations
(rev) for ``phase_oscillation``; n_s_bands, n_l_bands (or their _paper counts) for
``phase_bands``; cap_layer_left / _right and cap_s_share_left / _right (cap_s_share_bed if
known) for ``phase_cap_layer`` (e.g. ``runs_frame`` of a list of ``analyze`` dicts, or the
study's runs.csv). Every table has the two axis columns first, one row per cell that holds runs,
sorted by the axes; rows whose axis value is missing are left out.

These are the only implementations of the phase tables: the study (bandsim.study) writes them to
files, the plots (bandsim.plots) draw them. ``phase_oscillation`` carries the oscillation
measure named in OSCILLATION_MEASURES, with 1 = its threshold: ``strength`` (each run's 2-D
Fourier strength over its 1 % threshold), ``comparative`` (``comparative.study_comparative``:
the three components against the equal-friction control, between-seed variance pooled over the
table's cells, Holm over the contrast cells) or ``comparative_seeds`` (the older per-cell
two-seed test, ``comparative_oscillation``). The comparative measures need ``controls`` (run id
-> its control's run ids) and ``run_files`` (run id -> run file).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

__all__ = ["PHASE_KEYS", "CAP_LAYER_SPECIES", "OSCILLATION_MEASURES", "BAND_CONVENTIONS", "runs_frame",
           "phase_oscillation", "phase_bands", "phase_cap_layer", "oscillation_by_cell", "bands_by_cell"]

PHASE_KEYS = ("drum_length", "contrast")
# The cap-layer calls of bandsim.analysis.caps (a missing value: no call).
CAP_LAYER_SPECIES = ("S", "L", "mixed")


def runs_frame(records) -> pd.DataFrame:
    """One row per run from ``analyze`` dicts; nested dicts flattened as ``params.<key>``."""
    return pd.json_normalize(list(records), sep=".")


def _axes(axes) -> list[str]:
    axes = [axes] if isinstance(axes, str) else list(axes)
    if len(axes) != 2 or len(set(axes)) != 2 or not all(isinstance(a, str) and a for a in axes):
        raise ValueError(f"axes = {axes!r}; allowed: two different column names, e.g. {PHASE_KEYS!r}")
    return axes


def _cell_axes(axes) -> list[str]:
    """One or more different column names (the cells of summary.md: a grid's axes, or "run")."""
    axes = [axes] if isinstance(axes, str) else list(axes)
    if not axes or len(set(axes)) != len(axes) or "seed" in axes or not all(isinstance(a, str) and a for a in axes):
        raise ValueError(f"axes = {axes!r}; allowed: one or more different column names other than 'seed'")
    return axes


def _require(df: pd.DataFrame, columns) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ValueError(f"run table lacks columns {missing} (has {list(df.columns)})")


# ---- the oscillation measures -------------------------------------------------------------------
def _nan_cell(**kw) -> dict:
    out = dict(value=math.nan, per_run=[], low=None, high=None, above=False, p_value=None, ratio=None,
               ci_low=None, ci_high=None, p_adjusted=None, called=False, component=None)
    out.update(kw)
    return out


def strength_measure(cells, control_of, run_files) -> dict:
    """The 2-D Fourier test's strength over its 1 % threshold, run by run (oscillating at >= 1);
    the cell's value is the median over its runs (NaN where the table has no strength)."""
    out = {}
    for key, cell in cells:
        if not {"oscillation_strength", "oscillation_threshold"} <= set(cell.columns):
            out[key] = _nan_cell()
            continue
        per_run = (pd.to_numeric(cell["oscillation_strength"], errors="coerce").to_numpy(float)
                   / pd.to_numeric(cell["oscillation_threshold"], errors="coerce").to_numpy(float))
        finite = per_run[np.isfinite(per_run)]
        value = float(np.median(finite)) if finite.size else math.nan
        out[key] = _nan_cell(value=value, per_run=[float(v) for v in per_run], above=bool(value >= 1.0),
                             called=bool(value >= 1.0))
    return out


def _open(run_files, run_ids):
    from .metrics import open_run

    missing = [r for r in run_ids if r not in (run_files or {})]
    if missing:
        raise ValueError(f"run_files lacks the runs {missing}: the comparative measures read each run file")
    return [open_run(run_files[r]) for r in run_ids]


# The comparative measure's value: log p_adjusted / log 0.01 (1 at the 1 % level), capped here
# (p_adjusted 1e-20) so that the diagram's colour scale stays finite.
SIGNIFICANCE_CAP = 10.0


def comparative_measure(cells, control_of, run_files) -> dict:
    """The three components of every run against the equal-friction control
    (``comparative.study_comparative``; tau^2 pooled over all the cells, Holm over the contrast
    cells). The cell's value is log p_adjusted / log 0.01: 1 at the 1 % level, above it when
    called; NaN for a cell without control runs."""
    from .comparative import SIGNIFICANCE, run_components, study_comparative

    ids = {key: list(cell["run_id"]) for key, cell in cells}
    controls = {key: list(c["run_id"]) for key, c in control_of.items() if c is not None and len(c)}
    every = list(dict.fromkeys([r for v in ids.values() for r in v] + [r for v in controls.values() for r in v]))
    comps = {r: run_components(ds) for r, ds in zip(every, _open(run_files, every))}
    res = study_comparative(ids, controls, comps)["cells"]
    out = {}
    for key, _ in cells:
        if key not in res:
            out[key] = _nan_cell()
            continue
        r = res[key]
        best = r[r["combined"]["component"]] if r["combined"]["component"] else {}
        p_adj = r["p_adjusted"]
        value = (min(SIGNIFICANCE_CAP, abs(math.log(min(max(p_adj, 1e-300), 1.0)) / math.log(SIGNIFICANCE)))
                 if p_adj is not None else math.nan)
        out[key] = _nan_cell(value=value, above=bool(r["called"]), p_value=r["combined"]["p_value"],
                             ratio=best.get("ratio"), ci_low=best.get("ci_low"), ci_high=best.get("ci_high"),
                             p_adjusted=p_adj, called=bool(r["called"]), component=r["combined"]["component"])
    return out


def comparative_seeds_measure(cells, control_of, run_files) -> dict:
    """The older per-cell two-seed test (``comparative_oscillation``: halves at 2-10 rev over the
    window common to the cell's runs, error from the cell's seeds): ratio over its threshold with
    its interval; above when significant at 1 %. NaN for a cell without control runs."""
    from .comparative import comparative_oscillation

    out = {}
    for key, cell in cells:
        control = control_of.get(key)
        if control is None or len(control) == 0:
            out[key] = _nan_cell()
            continue
        res = comparative_oscillation(_open(run_files, list(cell["run_id"])), _open(run_files, list(control["run_id"])))
        threshold = float(res["threshold"])
        out[key] = _nan_cell(value=float(res["ratio"]) / threshold, low=float(res["ci_low"]) / threshold,
                             high=float(res["ci_high"]) / threshold, above=bool(res["significant"]),
                             p_value=float(res["p_value"]), ratio=float(res["ratio"]), ci_low=float(res["ci_low"]),
                             ci_high=float(res["ci_high"]), called=bool(res["significant"]), component="halves")
    return out


# name -> (function(cells, control of each cell, run files) -> {cell: dict}, what its value is)
OSCILLATION_MEASURES = {
    "strength": (strength_measure, "oscillation strength / its 1 % threshold (2-D Fourier test of c_s(z, t))"),
    "comparative": (comparative_measure, "oscillation against the equal-friction control (halves, band positions, "
                    "band widths; Holm over them and over the cells): log p_adjusted / log 0.01"),
    "comparative_seeds": (comparative_seeds_measure,
                          "oscillation against the equal-friction control, per-cell two-seed test: spectral "
                          "ratio / its threshold"),
}


def _measure(name: str):
    if name not in OSCILLATION_MEASURES:
        raise ValueError(f"oscillation measure = {name!r}; allowed: {', '.join(OSCILLATION_MEASURES)}")
    return OSCILLATION_MEASURES[name]


def _by_seed(seeds, values, fmt) -> str:
    """``s1:3, s2:2`` (a missing value: ``-``)."""
    out = []
    for seed, v in zip(seeds, values):
        ok = v is not None and not (isinstance(v, float) and not math.isfinite(v))
        out.append(f"s{int(seed)}:{fmt(v) if ok else '-'}")
    return ", ".join(out)


def _cells(df, axes):
    out = []
    for key, cell in df.groupby(axes, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        out.append((key, cell.sort_values("seed", kind="stable")))
    return out


def phase_oscillation(df: pd.DataFrame, axes=PHASE_KEYS, measure: str = "strength", controls: dict | None = None,
                      run_files: dict | None = None) -> pd.DataFrame:
    """Oscillation phase table, one row per cell of the two ``axes`` (default drum_length [m] x
    contrast): ``oscillation_by_cell`` over two axes."""
    return oscillation_by_cell(df, _axes(axes), measure, controls, run_files)


def oscillation_by_cell(df: pd.DataFrame, axes=PHASE_KEYS, measure: str = "strength", controls: dict | None = None,
                        run_files: dict | None = None) -> pd.DataFrame:
    """One row per cell of ``axes`` (one or more columns): the detector's calls and the
    oscillation ``measure`` (OSCILLATION_MEASURES).

    Columns: the axes; n_seeds (distinct seeds), n_runs; n_oscillating, fraction_oscillating
    (0..1; the single-run detector's calls); median_period_rotations (rev, over the oscillating
    runs; NaN when none oscillates); measure (its name); is_control (the cell is another's
    equal-friction control); over_threshold (the cell's value, 1 = the threshold),
    over_threshold_low / _high (its interval, where the measure has one),
    over_threshold_by_seed (``s1:0.34, s2:0.44``, where the measure is per run); above_threshold;
    ratio, ci_low, ci_high (the contrast over control ratio of the comparative measures, for
    ``comparative`` that of the component that carries the call, named in ``component``);
    p_value (the cell's raw p: for ``comparative`` Holm over its components, before the cells'
    correction), p_adjusted (Holm over the contrast cells), called; window_from_rev_min / _max,
    window_to_rev_min / _max (rev: the runs' analysis windows, where the table has them).
    ``controls``: run id -> its control's run ids; ``run_files``: run id -> run file (both for
    the comparative measures)."""
    axes = _cell_axes(axes)
    _require(df, axes + ["seed", "oscillating", "oscillation_period_rotations"])
    fn, _ = _measure(measure)
    df = df.dropna(subset=axes)
    cells = _cells(df, axes)
    control_of, control_ids = {}, {c for ids in (controls or {}).values() for c in ids}
    for key, cell in cells:
        control_of[key] = None
        if controls and "run_id" in df:
            ids = list(dict.fromkeys(c for r in cell["run_id"] for c in controls.get(r, [])))
            control_of[key] = df[df["run_id"].isin(ids)] if ids else None
    values = fn(cells, control_of, run_files)
    rows, per_run = [], {}
    nan = pd.Series(np.nan, index=df.index)
    for key, cell in cells:
        m = values[key]
        per_run[key] = list(zip(cell["seed"], m["per_run"]))
        oscillating = cell["oscillating"].astype("boolean").fillna(False).astype(bool)
        period = pd.to_numeric(cell["oscillation_period_rotations"], errors="coerce").where(oscillating)
        w0 = pd.to_numeric(cell.get("window_from_rev", nan[cell.index]), errors="coerce")
        w1 = pd.to_numeric(cell.get("window_to_rev", nan[cell.index]), errors="coerce")
        rows.append({
            **dict(zip(axes, key)),
            "n_seeds": int(cell["seed"].nunique()), "n_runs": int(len(cell)),
            "n_oscillating": int(oscillating.sum()), "fraction_oscillating": float(oscillating.mean()),
            "median_period_rotations": float(period.median()) if period.notna().any() else math.nan,
            "measure": measure,
            "is_control": bool("run_id" in cell and set(cell["run_id"]) & control_ids),
            "over_threshold": m["value"], "over_threshold_low": m["low"], "over_threshold_high": m["high"],
            "over_threshold_by_seed": _by_seed(cell["seed"], m["per_run"], lambda v: f"{v:.2f}") if m["per_run"] else "",
            "above_threshold": m["above"],
            "ratio": m["ratio"], "ci_low": m["ci_low"], "ci_high": m["ci_high"], "p_value": m["p_value"],
            "p_adjusted": m["p_adjusted"], "called": m["called"], "component": m["component"],
            "window_from_rev_min": w0.min(), "window_from_rev_max": w0.max(),
            "window_to_rev_min": w1.min(), "window_to_rev_max": w1.max(),
        })
    table = pd.DataFrame(rows)
    table.attrs["per_run"] = per_run  # cell -> [(seed, value)], for summary.md (not a column)
    return table


# ---- band counts -------------------------------------------------------------------------------
BAND_CONVENTIONS = {
    "paper": ("_paper", "bands in the paper's convention: S-bands at the end caps not counted"),
    "full": ("", "every band counted, those at the end caps included"),
}


def _mode(values) -> float:
    """The most common value (ties: the smaller); NaN without values."""
    values = [int(v) for v in values if np.isfinite(v)]
    if not values:
        return math.nan
    counts = {v: values.count(v) for v in sorted(set(values))}
    return float(max(counts, key=lambda v: (counts[v], -v)))


def phase_bands(df: pd.DataFrame, convention: str = "paper", axes=PHASE_KEYS) -> pd.DataFrame:
    """Band-count phase table, one row per cell of the two ``axes`` (default drum_length [m] x
    contrast): ``bands_by_cell`` over two axes."""
    if convention not in BAND_CONVENTIONS:
        raise ValueError(f"convention = {convention!r}; allowed: {', '.join(repr(c) for c in BAND_CONVENTIONS)}")
    return bands_by_cell(df, convention, _axes(axes))


def bands_by_cell(df: pd.DataFrame, convention: str = "paper", axes=PHASE_KEYS) -> pd.DataFrame:
    """One row per cell of ``axes`` (one or more columns): the final band counts as integers.

    ``convention`` "paper" (n_s_bands_paper, n_l_bands_paper: S-bands at the end caps not
    counted) or "full" (n_s_bands, n_l_bands: every band). Columns: the axes; n_seeds, n_runs;
    per species (s, l) n_{s,l}_bands_by_seed (``s1:3, s2:2``), _mode (the most common count;
    ties: the smaller; counts stay whole bands), _min and _max over the runs; final_from_rev_min,
    final_to_rev_max (rev: the final state's window, where the table has it).
    ``table.attrs["convention"]`` names the convention (``plot_phase_bands`` puts it in the
    title; not a column, so that phase_bands.csv keeps its columns)."""
    if convention not in BAND_CONVENTIONS:
        raise ValueError(f"convention = {convention!r}; allowed: {', '.join(repr(c) for c in BAND_CONVENTIONS)}")
    axes = _cell_axes(axes)
    suffix = BAND_CONVENTIONS[convention][0]
    _require(df, axes + ["seed", f"n_s_bands{suffix}", f"n_l_bands{suffix}"])
    rows = []
    for key, cell in _cells(df.dropna(subset=axes), axes):
        row = {**dict(zip(axes, key)), "n_seeds": int(cell["seed"].nunique()), "n_runs": int(len(cell))}
        for sp in ("s", "l"):
            counts = pd.to_numeric(cell[f"n_{sp}_bands{suffix}"], errors="coerce").to_numpy(float)
            ok = np.isfinite(counts).any()
            row[f"n_{sp}_bands_by_seed"] = _by_seed(cell["seed"], counts, lambda v: f"{int(v)}")
            row[f"n_{sp}_bands_mode"] = _mode(counts)
            row[f"n_{sp}_bands_min"] = float(np.nanmin(counts)) if ok else math.nan
            row[f"n_{sp}_bands_max"] = float(np.nanmax(counts)) if ok else math.nan
        nan = pd.Series(np.nan, index=cell.index)
        row["final_from_rev_min"] = pd.to_numeric(cell.get("final_from_rev", nan), errors="coerce").min()
        row["final_to_rev_max"] = pd.to_numeric(cell.get("final_to_rev", nan), errors="coerce").max()
        rows.append(row)
    table = pd.DataFrame(rows)
    table.attrs["convention"] = convention
    return table


def _cap_calls(df: pd.DataFrame, column: str) -> pd.Series:
    """The cap-layer calls of one column as strings, None where there is no call; an unknown
    label is an error (it would otherwise vanish from the counts)."""
    calls = df[column].astype(object).where(df[column].notna(), None)
    bad = sorted({str(v) for v in calls.dropna() if v not in CAP_LAYER_SPECIES})
    if bad:
        raise ValueError(f"{column} holds {bad}; allowed: {', '.join(CAP_LAYER_SPECIES)} or empty (no call)")
    return calls


def _majority(counts: pd.DataFrame) -> pd.Series:
    """The call held by the most caps of each row; ties joined by '/' (e.g. 'S/L'); None without calls."""
    def one(row):
        top = row.max()
        return None if top == 0 else "/".join(sp for sp in CAP_LAYER_SPECIES if row[sp] == top)

    return counts.apply(one, axis=1).astype(object)


def phase_cap_layer(df: pd.DataFrame, axes=PHASE_KEYS) -> pd.DataFrame:
    """End-cap layer phase table, one row per cell of the two ``axes`` (default drum_length [m]
    x contrast), from each run's two cap calls (bandsim.analysis.caps: "S", "L", "mixed", or
    missing when the run file has no cap histograms).

    Columns: the two axes; n_seeds (distinct seeds), n_runs; n_caps_s, n_caps_l, n_caps_mixed,
    n_caps_none: numbers of caps (two per run, left and right pooled) called S, L, mixed or not
    called; cap_layer_majority: the call of the most caps ("S", "L" or "mixed"; a tie joined by
    "/", e.g. "S/mixed"; empty without calls); cap_s_share_mean (0..1): the mean over the caps
    of the volume share of S in the cap contact layer (cap_s_share_left / _right; NaN without
    any); cap_s_share_bed (0..1): the mean of the runs' own bed volume share of S for
    reference (NaN when the run table has no cap_s_share_bed).
    """
    axes = _axes(axes)
    sides = ("left", "right")
    _require(df, axes + ["seed"] + [f"cap_layer_{s}" for s in sides] + [f"cap_s_share_{s}" for s in sides])
    d = df[axes + ["seed"]].copy()
    calls = [_cap_calls(df, f"cap_layer_{s}") for s in sides]
    for sp in CAP_LAYER_SPECIES:
        d[f"n_caps_{sp.lower()}"] = sum((c == sp).astype(int) for c in calls)
    d["n_caps_none"] = sum(c.isna().astype(int) for c in calls)
    shares = np.column_stack([pd.to_numeric(df[f"cap_s_share_{s}"], errors="coerce").to_numpy(float) for s in sides])
    d["share_sum"] = np.nansum(shares, axis=1)
    d["share_n"] = np.isfinite(shares).sum(axis=1)
    bed = df["cap_s_share_bed"] if "cap_s_share_bed" in df.columns else pd.Series(np.nan, index=df.index)
    d["bed"] = pd.to_numeric(bed, errors="coerce")
    count_cols = [f"n_caps_{sp.lower()}" for sp in CAP_LAYER_SPECIES] + ["n_caps_none"]
    table = d.groupby(axes, sort=True).agg(
        n_seeds=("seed", "nunique"),
        n_runs=("seed", "size"),
        **{c: (c, "sum") for c in count_cols},
        share_sum=("share_sum", "sum"),
        share_n=("share_n", "sum"),
        cap_s_share_bed=("bed", "mean"),
    ).reset_index()
    counts = table[[f"n_caps_{sp.lower()}" for sp in CAP_LAYER_SPECIES]]
    counts.columns = list(CAP_LAYER_SPECIES)
    table["cap_layer_majority"] = _majority(counts)
    with np.errstate(invalid="ignore", divide="ignore"):
        table["cap_s_share_mean"] = np.where(table["share_n"] > 0, table["share_sum"] / table["share_n"], np.nan)
    return table[axes + ["n_seeds", "n_runs"] + count_cols + ["cap_layer_majority", "cap_s_share_mean",
                                                              "cap_s_share_bed"]]
