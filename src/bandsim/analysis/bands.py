"""Binary space-time map and band counting (Taberlet, Losert & Richard 2004, Fig. 1a).

A slice is "S" when its small-bead count exceeds the mean N_s / (number of slices), "L"
otherwise (the paper's rule for the black pixels of Fig. 1a). Bands are maximal runs of
equal slices along z.

Rules (see docs/analysis.md):

* Final state: the mean of cs over the last 10 % of revolutions (``last_fraction``).
* Minimum band width: ``min_width`` slices (default 2). A run narrower than that is merged
  into its neighbours (it takes their species), shortest run first, leftmost on ties, until
  every run is at least ``min_width`` wide or a single run is left.
* Wall rule: bands touching an end wall are counted like any other band (once they pass the
  minimum width). So S L S L S gives 3 S-bands and 2 L-bands, and ``wall_bands`` reports the
  species at the two end caps (left, right).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "Band",
    "final_window",
    "final_profile",
    "binary_map",
    "band_runs",
    "count_bands",
]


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
        raise ValueError("last_fraction must be in (0, 1]")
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


def band_runs(binary, min_width: int = 2) -> list[Band]:
    """Bands of a 1-D binary profile (True = S) after merging runs narrower than ``min_width`` slices."""
    binary = np.asarray(binary, dtype=bool)
    if binary.ndim != 1 or binary.size == 0:
        raise ValueError("binary profile must be a non-empty 1-D array")
    runs = _runs(binary)
    while len(runs) > 1:
        lengths = [n for _, n in runs]
        i = int(np.argmin(lengths))
        if lengths[i] >= min_width:
            break
        if i == 0:
            runs[1][1] += runs[0][1]
            del runs[0]
        elif i == len(runs) - 1:
            runs[-2][1] += runs[-1][1]
            del runs[-1]
        else:  # both neighbours are of the other species: the three runs become one
            runs[i - 1][1] += runs[i][1] + runs[i + 1][1]
            del runs[i : i + 2]
    bands, start = [], 0
    for is_s, n in runs:
        bands.append(Band("S" if is_s else "L", start, start + n))
        start += n
    return bands


def count_bands(profile, n_small=None, min_width: int = 2) -> dict:
    """Count S- and L-bands in a small-bead profile (small beads per slice, 1-D over z).

    Returns a dict with n_s_bands, n_l_bands (int), wall_bands (species at the left and right
    end caps, e.g. ["S", "S"]), bands (list of (species, start, stop) slice ranges) and
    min_width (slices). Wall bands are counted (module docstring).
    """
    profile = np.asarray(profile, dtype=float)
    bands = band_runs(binary_map(profile, n_small), min_width=min_width)
    return {
        "n_s_bands": sum(b.species == "S" for b in bands),
        "n_l_bands": sum(b.species == "L" for b in bands),
        "wall_bands": [bands[0].species, bands[-1].species],
        "bands": [(b.species, b.start, b.stop) for b in bands],
        "min_width": int(min_width),
    }
