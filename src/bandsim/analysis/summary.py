"""Phase tables over (drum length, friction contrast) from one row per run.

Input: a pandas DataFrame with one row per run and at least the columns drum_length (m),
contrast (mu_SS / mu_LL), seed, oscillating, oscillation_period_rotations (rev), n_s_bands,
n_l_bands (e.g. ``runs_frame`` of a list of ``analyze`` dicts).
"""

from __future__ import annotations

import pandas as pd

__all__ = ["PHASE_KEYS", "runs_frame", "phase_oscillation", "phase_bands"]

PHASE_KEYS = ["drum_length", "contrast"]


def runs_frame(records) -> pd.DataFrame:
    """One row per run from ``analyze`` dicts; nested dicts flattened as ``params.<key>``."""
    return pd.json_normalize(list(records), sep=".")


def _require(df: pd.DataFrame, columns) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ValueError(f"run table lacks columns {missing}")


def phase_oscillation(df: pd.DataFrame) -> pd.DataFrame:
    """Oscillation phase table, one row per (drum_length [m], contrast).

    Columns: drum_length, contrast, n_seeds (distinct seeds), n_runs, n_oscillating,
    fraction_oscillating (0..1), median_period_rotations (rev, median over the oscillating
    runs; NaN when none oscillates).
    """
    _require(df, PHASE_KEYS + ["seed", "oscillating", "oscillation_period_rotations"])
    d = df[PHASE_KEYS + ["seed"]].copy()
    d["oscillating"] = df["oscillating"].astype("boolean").fillna(False).astype(bool)
    period = pd.to_numeric(df["oscillation_period_rotations"], errors="coerce")
    d["period"] = period.where(d["oscillating"])
    table = d.groupby(PHASE_KEYS, sort=True).agg(
        n_seeds=("seed", "nunique"),
        n_runs=("seed", "size"),
        n_oscillating=("oscillating", "sum"),
        fraction_oscillating=("oscillating", "mean"),
        median_period_rotations=("period", "median"),
    )
    return table.reset_index()


def phase_bands(df: pd.DataFrame, convention: str = "full") -> pd.DataFrame:
    """Band-count phase table, one row per (drum_length [m], contrast).

    ``convention`` "full" uses n_s_bands / n_l_bands (every band), "paper" uses n_s_bands_paper /
    n_l_bands_paper (S-bands at the end caps left out, the paper's counts). Columns:
    drum_length, contrast, n_seeds, n_runs, n_s_bands_median / _min / _max and n_l_bands_median
    / _min / _max over the runs (seeds). ``table.attrs["convention"]`` says which counts these are
    (``plot_phase_bands`` puts it in the title).
    """
    if convention not in ("full", "paper"):
        raise ValueError(f"convention = {convention!r}; allowed: 'full', 'paper'")
    suffix = "_paper" if convention == "paper" else ""
    cols = {"n_s_bands": f"n_s_bands{suffix}", "n_l_bands": f"n_l_bands{suffix}"}
    _require(df, PHASE_KEYS + ["seed"] + list(cols.values()))
    d = df[PHASE_KEYS + ["seed"]].copy()
    for col, src in cols.items():
        d[col] = pd.to_numeric(df[src], errors="coerce")
    table = d.groupby(PHASE_KEYS, sort=True).agg(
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
