"""The band-count timeline of a run, and the analysis window that ends before its first merging.

Timeline: the mean cs profile over consecutive windows of ``window_rev`` (2 rev) revolutions,
each counted with ``count_bands`` (the final state's significance test and mixed-bed
expectation): state, n_s, n_l (every band) and the paper's counts.

Pattern and merging (``pre_merging_window``): a count holds when the total n_s + n_l of a banded
state stays the same for ``hold`` timeline windows (3: 6 rev). The band pattern has formed at the
first window of a holding count higher than any before it (a pattern of 3 bands that becomes one
of 5 is still forming); the first merging is the first holding count lower than the pattern's
(a single window with a band lost in the noise is not one). The window of the time-resolved tests
starts where the pattern has formed (the centre of its first timeline window) or at a stated
``start_rev``, and ends at the centre of the last timeline window that still holds the earlier
count, one window before the bands are seen merged (runs B and C: 51 and 47 rev). Without a
merging it ends at the end of the record; without a pattern, the record after its first 20 %.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .bands import count_bands, mixed_expectation
from .oscillation import analysis_window

__all__ = ["band_count_timeline", "pattern_and_merging", "window_before_merging", "pre_merging_window"]

TIMELINE_WINDOW_REV = 2.0
HOLD_WINDOWS = 3


def _r_small(ds):
    v = ds.attrs.get("r_small")
    return float(v) if isinstance(v, (int, float, np.integer, np.floating)) else None


def band_count_timeline(ds, window_rev: float = TIMELINE_WINDOW_REV, min_width: int = 2,
                        level: float = 0.01) -> pd.DataFrame:
    """Band counts of the mean profile over consecutive windows of ``window_rev`` revolutions.

    Columns: rotation (window centre, rev), from_rev, to_rev, state ("mixed"/"banded"), n_s,
    n_l (every band), n_s_paper, n_l_paper (the paper's convention), n_bands (n_s + n_l).
    """
    if not window_rev > 0:
        raise ValueError(f"window_rev = {window_rev!r}; allowed: > 0 (revolutions)")
    rot = np.asarray(ds["rotation"].values, float)
    cs = ds["cs"].transpose("time", "z").values.astype(float)
    z = np.asarray(ds["z"].values, float)
    length = float(ds.attrs["drum_length"])
    rows = []
    start = float(rot.min())
    for lo in np.arange(start, rot.max() - window_rev + 1e-9, window_rev):
        mask = (rot >= lo) & (rot < lo + window_rev)
        if not mask.any():
            continue
        profile = cs[mask].mean(axis=0)
        expected, _ = mixed_expectation(z, length, profile.sum(), _r_small(ds))
        res = count_bands(profile, expected=expected, min_width=min_width, level=level)
        rows.append(dict(rotation=lo + 0.5 * window_rev, from_rev=lo, to_rev=lo + window_rev, state=res["state"],
                         n_s=res["n_s_bands"], n_l=res["n_l_bands"], n_s_paper=res["n_s_bands_paper"],
                         n_l_paper=res["n_l_bands_paper"], n_bands=res["n_s_bands"] + res["n_l_bands"]))
    return pd.DataFrame(rows, columns=["rotation", "from_rev", "to_rev", "state", "n_s", "n_l", "n_s_paper",
                                       "n_l_paper", "n_bands"])


def pattern_and_merging(timeline: pd.DataFrame, hold: int = HOLD_WINDOWS) -> dict:
    """Where the pattern forms and where it first merges on a ``band_count_timeline`` (module
    docstring). Returns formed_rev (centre of the pattern's first window, rev), n_bands_formed,
    last_before_merging_rev (centre of the last window at that count), merging_rev (centre of the
    first window with fewer bands), n_bands_after; None where there is none."""
    out = dict(formed_rev=None, n_bands_formed=None, last_before_merging_rev=None, merging_rev=None,
               n_bands_after=None)
    n = np.where(timeline["state"].to_numpy() == "banded", timeline["n_bands"].to_numpy(int), 0)
    rot = timeline["rotation"].to_numpy(float)
    hold = max(1, int(hold))

    def holds(i, pred):
        return i + hold <= n.size and all(pred(n[j]) for j in range(i, i + hold))

    count, formed, last = 0, None, None
    for i in range(n.size):
        if n[i] == count:
            last = i
            continue
        if not holds(i, lambda v, c=n[i]: v == c):
            continue
        if n[i] > count:  # a (richer) pattern has formed: the bands are still forming until here
            count, formed, last = int(n[i]), i, i
            out.update(formed_rev=float(rot[i]), n_bands_formed=count)
        elif count and 0 < n[i] < count:  # the first merging
            out.update(last_before_merging_rev=float(rot[last]), merging_rev=float(rot[i]), n_bands_after=int(n[i]))
            break
    return out


def window_before_merging(rotation, events: dict, start_rev: float | None = None,
                          transient_fraction: float = 0.2) -> tuple[float, float]:
    """The window of ``pre_merging_window`` from a record's revolutions and its
    ``pattern_and_merging`` events."""
    rot = np.asarray(rotation, float)
    r0, r1 = float(rot.min()), float(rot.max())
    if events["formed_rev"] is None and start_rev is None:
        return analysis_window(rot, None, transient_fraction)
    lo = float(start_rev) if start_rev is not None else events["formed_rev"]
    hi = events["last_before_merging_rev"] if events["last_before_merging_rev"] is not None else r1
    if not r0 <= lo < hi:
        raise ValueError(f"start_rev = {start_rev!r}: the window before the merging is {lo:g}-{hi:g} rev; "
                         f"allowed: {r0:g} <= start_rev < {hi:g}")
    return lo, hi


def pre_merging_window(ds, start_rev: float | None = None, window_rev: float = TIMELINE_WINDOW_REV,
                       hold: int = HOLD_WINDOWS, transient_fraction: float = 0.2) -> tuple[float, float]:
    """(rev_from, rev_to) of the time-resolved tests: from where the band pattern forms (or from
    ``start_rev``) to the last timeline window before the first merging (module docstring)."""
    events = pattern_and_merging(band_count_timeline(ds, window_rev), hold)
    return window_before_merging(ds["rotation"].values, events, start_rev, transient_fraction)
