"""Observables sampled during a run (documented in docs/schema.md). Pure functions of positions.

The slicing (``RunConfig.slice_edges``) and the cap-gap bins (``RunConfig.cap_gap_edges``) are
defined once, in bandsim.params; here they are only used.
"""

from __future__ import annotations

import math

import numpy as np

from .params import SPECIES_LARGE, SPECIES_SMALL


def axial_counts(z: np.ndarray, species: np.ndarray, edges: np.ndarray):
    """Numbers of small and large bead centres per slice (centres outside [0, l] go to the end slices)."""
    zc = np.clip(z, edges[0], edges[-1])
    cs, _ = np.histogram(zc[species == SPECIES_SMALL], bins=edges)
    cl, _ = np.histogram(zc[species == SPECIES_LARGE], bins=edges)
    return cs.astype(np.int32), cl.astype(np.int32)


def _slice_index(z: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Slice of each centre, the end slices taking the centres beyond [0, l] (as axial_counts)."""
    idx = np.searchsorted(edges, z, side="right") - 1
    return np.clip(idx, 0, len(edges) - 2)


def slice_radial_means(pos: np.ndarray, species: np.ndarray, edges: np.ndarray):
    """Per slice, the mean distance (m) of the small and of the large bead centres from that
    slice's cross-section centroid (mean x, y of all its beads); NaN where the slice holds no bead
    of that species. Returns (r_mean_s, r_mean_l), float64 arrays of len(edges) - 1."""
    n = len(edges) - 1
    idx = _slice_index(pos[:, 2], edges)
    count = np.bincount(idx, minlength=n).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        cx = np.bincount(idx, weights=pos[:, 0], minlength=n) / count
        cy = np.bincount(idx, weights=pos[:, 1], minlength=n) / count
        r = np.hypot(pos[:, 0] - cx[idx], pos[:, 1] - cy[idx])
        out = []
        for sp in (SPECIES_SMALL, SPECIES_LARGE):
            m = species == sp
            num = np.bincount(idx[m], weights=r[m], minlength=n)
            den = np.bincount(idx[m], minlength=n).astype(float)
            out.append(np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan))
    return out[0], out[1]


def cap_gap_counts(z: np.ndarray, radius: np.ndarray, species: np.ndarray, drum_length: float,
                   gap_edges: np.ndarray):
    """Numbers of small and large beads by their surface gap to each end cap.

    g = z - R at the left cap (cap 0, z = 0) and g = l - z - R at the right cap (cap 1, z = l),
    binned by ``gap_edges`` (m, from 0); a bead pressed into the cap (g < 0) counts in the first
    bin, beads beyond the last edge are not counted. Returns (cap_cs, cap_cl), int32 arrays of
    shape (2, len(gap_edges) - 1)."""
    nb = len(gap_edges) - 1
    out = []
    for sp in (SPECIES_SMALL, SPECIES_LARGE):
        m = species == sp
        counts = np.zeros((2, nb), dtype=np.int32)
        for cap, gap in enumerate((z[m] - radius[m], drum_length - z[m] - radius[m])):
            g = np.maximum(gap, gap_edges[0])
            counts[cap], _ = np.histogram(g[g < gap_edges[-1]], bins=gap_edges)
        out.append(counts)
    return out[0], out[1]


def radial_segregation(pos: np.ndarray, species: np.ndarray) -> float:
    """1 - <r>_S / <r>_L, r the distance from the bed's cross-section centroid (0: mixed)."""
    c = pos[:, :2].mean(axis=0)
    r = np.hypot(pos[:, 0] - c[0], pos[:, 1] - c[1])
    rs = r[species == SPECIES_SMALL].mean()
    rl = r[species == SPECIES_LARGE].mean()
    return float(1.0 - rs / rl)


def surface_angle(pos: np.ndarray, radius: np.ndarray, bin_width: float) -> float:
    """Dynamic angle of repose (degrees): slope of the bed's free surface in the cross-section.

    The top of the bed (highest y + R per bin of x, bins of ``bin_width``) is fitted with a straight
    line over the middle half of the bed's width; positive when the surface rises towards +x (the
    side the drum lifts for a positive rotation rate)."""
    x, top = pos[:, 0], pos[:, 1] + radius
    lo, hi = np.percentile(x, [1, 99])
    a, b = lo + 0.25 * (hi - lo), hi - 0.25 * (hi - lo)
    edges = np.arange(a, b + bin_width, bin_width)
    if len(edges) < 4:
        return float("nan")
    idx = np.digitize(x, edges) - 1
    ok = (idx >= 0) & (idx < len(edges) - 1)
    best = np.full(len(edges) - 1, -np.inf)
    np.maximum.at(best, idx[ok], top[ok])
    centres = 0.5 * (edges[1:] + edges[:-1])
    good = np.isfinite(best)
    if good.sum() < 3:
        return float("nan")
    return math.degrees(math.atan(_slope(centres[good], best[good])))


def _slope(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of y on x from correctly rounded sums (math.fsum) and IEEE arithmetic
    alone, so that no BLAS kernel chosen for the CPU enters it: np.polyfit (LAPACK through
    OpenBLAS) gave another last bit in about one sample in 300 on a CPU with AVX-512 than on one
    without, from the same grains."""
    dx = x - math.fsum(x) / x.size
    dy = y - math.fsum(y) / y.size
    return math.fsum(dx * dy) / math.fsum(dx * dx)
