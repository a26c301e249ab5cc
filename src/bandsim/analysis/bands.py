"""Binary space-time map and band counting (Taberlet, Losert & Richard 2004, Fig. 1a).

Binary map (the paper's rule for the black pixels of Fig. 1a): a slice is "S" when its
small-bead count exceeds the mean N_s / (number of slices), "L" otherwise.

Band counting (``count_bands``; docs/analysis.md gives the rates behind each choice):

* Final state: the mean of cs over the last 10 % of revolutions (``last_fraction``).
* Reference: the profile a mixed bed would have, e_i = N_s p_i, with p_i proportional to the
  length of slice i where a small bead's centre can lie ([R_S, l - R_S]: the excluded volume at
  the end caps); uniform when R_S is not given. A slice is S when its count exceeds e_i.
* Candidate bands: maximal runs of equal slices along z; runs narrower than ``min_width``
  slices (default 2) are merged into their neighbours, shortest first (single-slice flicker).
* Significance: a run's excess over the mixed bed, T = s sum_i (x_i - e_i) / sqrt(sum_i v_i)
  (s = +1 for S, -1 for L; v_i = N_s p_i (1 - p_i), the binomial variance of one snapshot, an
  upper bound for a time average), must reach the critical value c, the (1 - level) quantile of
  the largest T that a mixed bed of the same number of slices produces (Monte Carlo, cached).
  No significant run: the bed is "mixed" and no band is reported; a mixed bed is therefore
  called banded with probability ``level`` (default 0.01).
* Otherwise the significant runs are anchors: every interior run holding no anchor is merged with
  its neighbours (weakest first), a run holding an anchor is never merged away, and runs at the
  end caps are kept (the complement of a significant neighbour).
* Counts: ``n_s_bands``, ``n_l_bands`` count every band; the paper's convention
  (``n_s_bands_paper``, ``n_l_bands_paper``) leaves out S-bands touching an end cap, which the
  paper treats as wall layers (docs/model.md, "Counting bands"). The thin layer on each cap is measured apart, from the
  cap histograms (``bandsim.analysis.caps``).
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .segregation import slice_edges

__all__ = [
    "Band",
    "DEFAULT_LEVEL",
    "final_window",
    "final_profile",
    "binary_map",
    "band_runs",
    "mixed_expectation",
    "significant_runs",
    "band_critical_value",
    "count_bands",
]

DEFAULT_LEVEL = 0.01
_CALIBRATION_DRAWS = 10_000
_CALIBRATION_SEED = 20040101


class Band(NamedTuple):
    """One band: species "S" or "L", slices [start, stop) (slice indices)."""

    species: str
    start: int
    stop: int

    @property
    def width(self) -> int:
        """Width in slices."""
        return self.stop - self.start


def final_window(rotation, last_fraction: float = 0.1) -> np.ndarray:
    """Boolean mask of the samples in the last ``last_fraction`` of the revolutions (rev).

    Samples with rotation >= r_end - last_fraction * (r_end - r_start); never empty.
    """
    rotation = np.asarray(rotation, dtype=float)
    if rotation.size == 0:
        raise ValueError("empty record")
    if not 0 < last_fraction <= 1:
        raise ValueError(f"last_fraction = {last_fraction!r}; allowed: 0 < value <= 1")
    r0, r1 = rotation.min(), rotation.max()
    mask = rotation >= r1 - last_fraction * (r1 - r0)
    if not mask.any():  # pragma: no cover - the last sample always qualifies
        mask[np.argmax(rotation)] = True
    return mask


def final_profile(ds, last_fraction: float = 0.1) -> np.ndarray:
    """Final-state small-bead profile (small beads per slice): mean of cs over the last revolutions."""
    cs = ds["cs"].transpose("time", "z").values.astype(float)
    mask = final_window(ds["rotation"].values, last_fraction)
    return cs[mask].mean(axis=0)


def binary_map(cs, n_small=None) -> np.ndarray:
    """True ("S", black in Fig. 1a) where the count exceeds N_s / (number of slices).

    ``cs`` is (..., n_z) small beads per slice. N_s is ``n_small`` when given, else the total
    count of each row (each time).
    """
    cs = np.asarray(cs, dtype=float)
    n_z = cs.shape[-1]
    total = cs.sum(axis=-1, keepdims=True) if n_small is None else float(n_small)
    return cs > total / n_z


def _runs(binary) -> list[list]:
    """Run-length encoding of a 1-D boolean array: [[is_s, length], ...]."""
    binary = np.asarray(binary, dtype=bool)
    change = np.flatnonzero(np.diff(binary.astype(np.int8))) + 1
    starts = np.concatenate([[0], change])
    lengths = np.diff(np.concatenate([starts, [binary.size]]))
    return [[bool(binary[s]), int(n)] for s, n in zip(starts, lengths)]


def _merge(runs: list[list], i: int) -> None:
    """Merge run i into its neighbours in place (an interior run joins them into one)."""
    if i == 0:
        runs[1][1] += runs[0][1]
        del runs[0]
    elif i == len(runs) - 1:
        runs[-2][1] += runs[-1][1]
        del runs[-1]
    else:  # both neighbours are of the other species: the three runs become one
        runs[i - 1][1] += runs[i][1] + runs[i + 1][1]
        del runs[i : i + 2]


def _merge_narrow(runs: list[list], min_width: int) -> None:
    """Merge runs narrower than ``min_width``, shortest first, leftmost on ties (in place)."""
    while len(runs) > 1:
        i = min(range(len(runs)), key=lambda k: runs[k][1])
        if runs[i][1] >= min_width:
            break
        _merge(runs, i)


def _to_bands(runs) -> list[Band]:
    bands, start = [], 0
    for is_s, n in runs:
        bands.append(Band("S" if is_s else "L", start, start + n))
        start += n
    return bands


def band_runs(binary, min_width: int = 2) -> list[Band]:
    """Bands of a 1-D binary profile (True = S) after merging runs narrower than ``min_width`` slices."""
    binary = np.asarray(binary, dtype=bool)
    if binary.ndim != 1 or binary.size == 0:
        raise ValueError("binary profile must be a non-empty 1-D array")
    runs = _runs(binary)
    _merge_narrow(runs, min_width)
    return _to_bands(runs)


def mixed_expectation(z, drum_length: float, n_small: float, r_small: float | None = None):
    """Small beads per slice expected in a mixed bed, and the slice probabilities p_i.

    p_i is proportional to the length of slice i (edges from ``slice_edges``, m) inside
    [R_S, l - R_S], where a small bead's centre can lie (``r_small`` = R_S in m; None or 0: the
    whole slice). Returns (N_s p (beads per slice), p (sums to 1)).
    """
    edges = slice_edges(z, drum_length)
    lo = float(r_small or 0.0)
    hi = float(drum_length) - lo
    if not hi > lo:
        raise ValueError(f"r_small = {r_small!r} m leaves no room in a drum of length {drum_length!r} m")
    acc = np.clip(np.minimum(edges[1:], hi) - np.maximum(edges[:-1], lo), 0.0, None)
    p = acc / acc.sum()
    return float(n_small) * p, p


def _run_stats(runs, excess, var):
    """Per run: the signed statistic T for runs [[is_s, n], ...] over excess/var arrays."""
    ce = np.concatenate([[0.0], np.cumsum(excess)])
    cv = np.concatenate([[0.0], np.cumsum(var)])
    stats, start = [], 0
    for is_s, n in runs:
        e = float(ce[start + n] - ce[start])
        v = float(cv[start + n] - cv[start])
        if v > 0:
            stats.append((e if is_s else -e) / np.sqrt(v))
        else:
            stats.append(np.inf if e != 0 and (e > 0) == is_s else 0.0)
        start += n
    return stats


def significant_runs(excess, var, min_width: int, critical: float):
    """The band procedure of the module docstring on an excess profile (beads per slice).

    ``excess`` = x - e (observed minus mixed-bed expectation), ``var`` the noise variance per
    slice. Returns (runs [[is_s, n], ...], statistics T per run, banded: bool). Banded when a
    run after the min-width step reaches ``critical`` (these runs are the anchors). Then every
    interior run holding no anchor is merged with its neighbours, weakest first; a run holding
    an anchor is never merged, so a mixed bed is called banded with exactly the calibrated
    probability. When not banded the runs are those after the min-width step (diagnostics).
    """
    excess = np.asarray(excess, dtype=float)
    var = np.asarray(var, dtype=float)
    runs = _runs(excess > 0)
    _merge_narrow(runs, min_width)
    stats = _run_stats(runs, excess, var)
    if len(runs) < 2 or max(stats) < critical:
        return runs, stats, False
    anchored = [t >= critical for t in stats]
    while len(runs) > 2:
        free = [(stats[i], i) for i in range(1, len(runs) - 1) if not anchored[i]]
        if not free:
            break
        i = min(free)[1]
        merged = anchored[i - 1] or anchored[i + 1]
        _merge(runs, i)
        anchored[i - 1 : i + 2] = [merged]
        stats = _run_stats(runs, excess, var)
    return runs, stats, True


def _max_statistic(excess, var, min_width: int) -> float:
    runs = _runs(excess > 0)
    _merge_narrow(runs, min_width)
    return -np.inf if len(runs) < 2 else max(_run_stats(runs, excess, var))


@lru_cache(maxsize=64)
def band_critical_value(n_slices: int, min_width: int = 2, level: float = DEFAULT_LEVEL,
                        n_draws: int = _CALIBRATION_DRAWS) -> float:
    """Critical band statistic c: a mixed bed gives max T >= c with probability ``level``.

    Monte Carlo over ``n_draws`` mixed beds with independent standard normal slice excesses
    (the counting noise of a large bed; standardised, so c depends only on the number of slices,
    the minimum width and the level), with a fixed seed: the same value on every call.
    """
    if not 0 < level < 1:
        raise ValueError(f"level = {level!r}; allowed: 0 < level < 1")
    if n_slices < 2:
        return np.inf
    rng = np.random.default_rng(_CALIBRATION_SEED + 1000 * int(n_slices) + int(min_width))
    ones = np.ones(int(n_slices))
    stats = np.array([_max_statistic(row, ones, int(min_width)) for row in rng.standard_normal((n_draws, n_slices))])
    return float(np.quantile(stats, 1.0 - level))


def count_bands(profile, n_small=None, min_width: int = 2, expected=None, level: float = DEFAULT_LEVEL,
                significance: bool = True) -> dict:
    """Count S- and L-bands in a small-bead profile (small beads per slice, 1-D over z).

    ``expected``: the mixed-bed profile (beads per slice; default uniform N_s / n_z, see
    ``mixed_expectation``); N_s is ``n_small`` or the profile's total. ``significance=False``
    gives the paper's plain binary map with the minimum width only (no test).

    Returns a dict: state ("mixed" or "banded"), n_s_bands, n_l_bands (every band),
    n_s_bands_paper, n_l_bands_paper (S-bands touching an end cap left out), wall_bands
    (species at the left and right caps; [None, None] when mixed), bands (list of (species,
    start, stop) slice ranges), band_statistics (T per band), band_critical (c), band_level,
    min_width (slices).
    """
    profile = np.asarray(profile, dtype=float)
    if profile.ndim != 1 or profile.size == 0:
        raise ValueError("profile must be a non-empty 1-D array of small beads per slice")
    n_z = profile.size
    total = float(profile.sum()) if n_small is None else float(n_small)
    if expected is None:
        expected = np.full(n_z, total / n_z)
    expected = np.asarray(expected, dtype=float)
    if expected.shape != profile.shape:
        raise ValueError(f"expected has {expected.size} slices, the profile {n_z}")
    p = expected / expected.sum() if expected.sum() > 0 else np.full(n_z, 1.0 / n_z)
    var = total * p * (1.0 - p)
    excess = profile - expected
    if significance:
        critical = band_critical_value(n_z, int(min_width), float(level))
        runs, stats, banded = significant_runs(excess, var, int(min_width), critical)
    else:
        critical = None
        runs = _runs(excess > 0)
        _merge_narrow(runs, int(min_width))
        stats = _run_stats(runs, excess, var)
        banded = len(runs) > 1
    bands = _to_bands(runs) if banded else []
    n_s = sum(b.species == "S" for b in bands)
    n_l = sum(b.species == "L" for b in bands)
    walls = [bands[0].species, bands[-1].species] if bands else [None, None]
    s_walls = sum(w == "S" for w in walls) if len(bands) > 1 else 0
    return {
        "state": "banded" if banded else "mixed",
        "n_s_bands": n_s,
        "n_l_bands": n_l,
        "n_s_bands_paper": n_s - s_walls,
        "n_l_bands_paper": n_l,
        "wall_bands": walls,
        "bands": [(b.species, b.start, b.stop) for b in bands],
        "band_statistics": [float(t) for t in stats] if banded else [],
        "band_critical": critical,
        "band_level": float(level) if significance else None,
        "min_width": int(min_width),
    }
