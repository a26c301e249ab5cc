"""Observables sampled during a run (documented in docs/schema.md)."""

from __future__ import annotations

import numpy as np

from .params import SPECIES_LARGE, SPECIES_SMALL


def slice_edges(drum_length: float, slice_width: float) -> np.ndarray:
    """Edges of the axial slices (m): as many whole slices of about slice_width as fit in l."""
    n = max(1, int(round(drum_length / slice_width)))
    return np.linspace(0.0, drum_length, n + 1)


def axial_counts(z: np.ndarray, species: np.ndarray, edges: np.ndarray):
    """Numbers of small and large bead centres per slice (centres outside [0, l] go to the end slices)."""
    zc = np.clip(z, edges[0], edges[-1])
    cs, _ = np.histogram(zc[species == SPECIES_SMALL], bins=edges)
    cl, _ = np.histogram(zc[species == SPECIES_LARGE], bins=edges)
    return cs.astype(np.int32), cl.astype(np.int32)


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
    slope = np.polyfit(centres[good], best[good], 1)[0]
    return float(np.degrees(np.arctan(slope)))
