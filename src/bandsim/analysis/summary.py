"""Phase tables over two sweep axes (default drum length x friction contrast), one row per run in.

Input: a pandas DataFrame with one row per run: the two ``axes`` columns (default drum_length
(m) and contrast (mu_SS / mu_LL); any two columns of the run table, e.g. mu_cap x fill_fraction
of a sweep study), seed, and what the table needs: oscillating and oscillation_period_rotations
(rev) for ``phase_oscillation``; n_s_bands, n_l_bands (or their _paper counts) for
``phase_bands``; cap_layer_left / _right and cap_s_share_left / _right (cap_s_share_bed if
known) for ``phase_cap_layer`` (e.g. ``runs_frame`` of a list of ``analyze`` dicts, or the
study's runs.csv). Every table has the two axis columns first, one row per cell that holds runs,
sorted by the axes; rows whose axis value is missing are left out.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["PHASE_KEYS", "CAP_LAYER_SPECIES", "runs_frame", "phase_oscillation", "phase_bands", "phase_cap_layer"]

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


def _require(df: pd.DataFrame, columns) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ValueError(f"run table lacks columns {missing} (has {list(df.columns)})")


def phase_oscillation(df: pd.DataFrame, axes=PHASE_KEYS) -> pd.DataFrame:
    """Oscillation phase table, one row per cell of the two ``axes`` (default drum_length [m] x
    contrast).

    Columns: the two axes, n_seeds (distinct seeds), n_runs, n_oscillating,
    fraction_oscillating (0..1), median_period_rotations (rev, median over the oscillating
    runs; NaN when none oscillates).
    """
    axes = _axes(axes)
    _require(df, axes + ["seed", "oscillating", "oscillation_period_rotations"])
    d = df[axes + ["seed"]].copy()
    d["oscillating"] = df["oscillating"].astype("boolean").fillna(False).astype(bool)
    period = pd.to_numeric(df["oscillation_period_rotations"], errors="coerce")
    d["period"] = period.where(d["oscillating"])
    table = d.groupby(axes, sort=True).agg(
        n_seeds=("seed", "nunique"),
        n_runs=("seed", "size"),
        n_oscillating=("oscillating", "sum"),
        fraction_oscillating=("oscillating", "mean"),
        median_period_rotations=("period", "median"),
    )
    return table.reset_index()


def phase_bands(df: pd.DataFrame, convention: str = "full", axes=PHASE_KEYS) -> pd.DataFrame:
    """Band-count phase table, one row per cell of the two ``axes`` (default drum_length [m] x
    contrast).

    ``convention`` "full" uses n_s_bands / n_l_bands (every band), "paper" uses n_s_bands_paper /
    n_l_bands_paper (S-bands at the end caps left out, the paper's counts). Columns: the two
    axes, n_seeds, n_runs, n_s_bands_median / _min / _max and n_l_bands_median / _min / _max over
    the runs (seeds). ``table.attrs["convention"]`` says which counts these are
    (``plot_phase_bands`` puts it in the title).
    """
    if convention not in ("full", "paper"):
        raise ValueError(f"convention = {convention!r}; allowed: 'full', 'paper'")
    axes = _axes(axes)
    suffix = "_paper" if convention == "paper" else ""
    cols = {"n_s_bands": f"n_s_bands{suffix}", "n_l_bands": f"n_l_bands{suffix}"}
    _require(df, axes + ["seed"] + list(cols.values()))
    d = df[axes + ["seed"]].copy()
    for col, src in cols.items():
        d[col] = pd.to_numeric(df[src], errors="coerce")
    table = d.groupby(axes, sort=True).agg(
        n_seeds=("seed", "nunique"),
        n_runs=("seed", "size"),
        n_s_bands_median=("n_s_bands", "median"),
        n_s_bands_min=("n_s_bands", "min"),
        n_s_bands_max=("n_s_bands", "max"),
        n_l_bands_median=("n_l_bands", "median"),
        n_l_bands_min=("n_l_bands", "min"),
        n_l_bands_max=("n_l_bands", "max"),
    )
    table = table.reset_index()
    table.attrs["convention"] = convention  # not a column: phase_bands.csv keeps its columns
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
