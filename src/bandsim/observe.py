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
