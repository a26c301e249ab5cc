"""Where the grains of each band go: particle tracking through a merging (paper, Fig. 5).

Needs the particle snapshots of schema version 2 (``snapshot_position`` (snapshot, grain, xyz)
in m, ``grain_species`` (grain) 0 small / 1 large, ``snapshot_rotation`` (snapshot) in rev).

At the snapshot nearest t0 and at the one nearest t1 (default: the last), the bands are those of
the snapshot's own small-bead profile on the run's slices (``count_bands``, with the mixed-bed
expectation and the significance test). Every grain is labelled by the band its centre lies in.
Then, for each species:

* ``final``: for each band at t1 of that species, the fraction of its grains (of that species)
  that were in each band at t0 ("from");
* ``initial``: for each band at t0 of that species, the fraction of its grains that are in each
  band at t1 ("to");
* ``disappeared``: the bands at t0 that are the main origin of no band at t1 of their species,
  with the shares of their grains that went to the bands of their species on their left and on
  their right at t1 (by band centre), and to bands of the other species.

The paper's run C: more than 99 % of the middle L-band's grains went to the right-hand band,
and less than 1 % of the left band's grains were dragged to the right.
"""

from __future__ import annotations

import numpy as np

from .bands import count_bands, mixed_expectation
from .segregation import slice_edges

__all__ = ["has_snapshots", "snapshot_index", "snapshot_bands", "grain_labels", "merging_shares"]

SPECIES = {"S": 0, "L": 1}


def has_snapshots(ds) -> bool:
    """True when the run file holds particle snapshots (schema v2, snapshot_revolutions set)."""
    return all(n in ds.variables for n in ("snapshot_position", "grain_species", "snapshot_rotation"))


def snapshot_index(ds, rev: float, tolerance_rev: float = 1.0) -> int:
    """Index of the snapshot nearest ``rev`` revolutions; ValueError naming the available ones
    when none lies within ``tolerance_rev`` (snapshots are taken at the sample nearest each
    requested revolution, so a requested value is always within a sampling step)."""
    if not has_snapshots(ds):
        raise ValueError("the run file holds no particle snapshots (set snapshot_revolutions in the run config)")
    revs = np.asarray(ds["snapshot_rotation"].values, float)
    i = int(np.argmin(np.abs(revs - float(rev))))
    if abs(revs[i] - float(rev)) > tolerance_rev:
        raise ValueError(f"no snapshot within {tolerance_rev:g} rev of {rev!r} rev; snapshots at "
                         + ", ".join(f"{r:g}" for r in revs) + " rev")
    return i


def _r_small(ds):
    v = ds.attrs.get("r_small")
    return float(v) if isinstance(v, (int, float, np.integer, np.floating)) else None


def snapshot_bands(ds, index: int, min_width: int = 2, level: float = 0.01):
    """(bands [(species, start, stop)], slice of every grain (grain,), result of count_bands) of
    snapshot ``index`` on the run's slices."""
    z = np.asarray(ds["z"].values, float)
    length = float(ds.attrs["drum_length"])
    edges = slice_edges(z, length)
    pos_z = np.asarray(ds["snapshot_position"].isel(snapshot=index).transpose("grain", "xyz").values[:, 2], float)
    species = np.asarray(ds["grain_species"].values)
    slice_of = np.clip(np.searchsorted(edges, pos_z, side="right") - 1, 0, z.size - 1)
    cs = np.bincount(slice_of[species == SPECIES["S"]], minlength=z.size).astype(float)
    expected, _ = mixed_expectation(z, length, cs.sum(), _r_small(ds))
    res = count_bands(cs, expected=expected, min_width=min_width, level=level)
    return res["bands"], slice_of, res


def grain_labels(bands, slice_of) -> np.ndarray:
    """Band index (0 from the left cap) of every grain from its slice; -1 if no band (mixed)."""
    lookup = np.full(int(slice_of.max()) + 1 if slice_of.size else 0, -1, dtype=int)
    for k, (_, start, stop) in enumerate(bands):
        lookup[start : min(stop, lookup.size)] = k
    return lookup[slice_of] if slice_of.size else np.zeros(0, dtype=int)


def _band_dicts(bands, edges):
    return [dict(band=k, species=sp, z_from_m=float(edges[a]), z_to_m=float(edges[b]))
            for k, (sp, a, b) in enumerate(bands)]


def merging_shares(ds, t0: float, t1: float | None = None, min_width: int = 2, level: float = 0.01) -> dict:
    """Band-to-band shares of the grains between the snapshots nearest t0 and t1 (module docstring).

    Returns a JSON-serialisable dict: t0_rev, t1_rev (the snapshots' revolutions), bands_t0,
    bands_t1 (band, species, z_from_m, z_to_m, n_small, n_large), and per species "L" and "S":
    final (per band at t1 of the species: n_grains and from {t0 band index: fraction}),
    initial (per band at t0 of the species: n_grains and to {t1 band index: fraction}),
    disappeared (band at t0, n_grains, to_left, to_right, to_other_species). Raises ValueError
    when the file has no snapshots or the bed is mixed at t0 or t1.
    """
    i0 = snapshot_index(ds, t0)
    revs = np.asarray(ds["snapshot_rotation"].values, float)
    i1 = int(np.argmax(revs)) if t1 is None else snapshot_index(ds, t1)
    if revs[i1] <= revs[i0]:
        raise ValueError(f"t1 = {revs[i1]:g} rev must come after t0 = {revs[i0]:g} rev")
    edges = slice_edges(np.asarray(ds["z"].values, float), float(ds.attrs["drum_length"]))
    species = np.asarray(ds["grain_species"].values).astype(int)
    out = dict(t0_rev=float(revs[i0]), t1_rev=float(revs[i1]))
    labels = {}
    for name, idx in (("t0", i0), ("t1", i1)):
        bands, slice_of, res = snapshot_bands(ds, idx, min_width, level)
        if res["state"] == "mixed":
            raise ValueError(f"the bed is mixed at {revs[idx]:g} rev (snapshot {idx}): no bands to follow")
        lab = grain_labels(bands, slice_of)
        labels[name] = (bands, lab)
        info = _band_dicts(bands, edges)
        for d in info:
            d["n_small"] = int(np.sum((lab == d["band"]) & (species == SPECIES["S"])))
            d["n_large"] = int(np.sum((lab == d["band"]) & (species == SPECIES["L"])))
        out[f"bands_{name}"] = info
    (b0, lab0), (b1, lab1) = labels["t0"], labels["t1"]
    centre0 = [0.5 * (edges[a] + edges[b]) for _, a, b in b0]
    centre1 = [0.5 * (edges[a] + edges[b]) for _, a, b in b1]
    for sp, code in SPECIES.items():
        g = species == code
        l0, l1 = lab0[g], lab1[g]
        idx0 = [k for k, (s, _, _) in enumerate(b0) if s == sp]
        idx1 = [k for k, (s, _, _) in enumerate(b1) if s == sp]
        final, initial, main_origin = [], [], set()
        for k1 in idx1:
            here = l0[l1 == k1]
            n = int(here.size)
            frac = {int(k0): float(np.mean(here == k0)) for k0 in range(len(b0))} if n else {}
            frac = {k: v for k, v in frac.items() if v > 0}
            final.append(dict(band=k1, n_grains=n, origin=frac))
            same = {k: v for k, v in frac.items() if k in idx0}
            if same:
                main_origin.add(max(same, key=same.get))
        for k0 in idx0:
            there = l1[l0 == k0]
            n = int(there.size)
            frac = {int(k1): float(np.mean(there == k1)) for k1 in range(len(b1))} if n else {}
            initial.append(dict(band=k0, n_grains=n, fate={k: v for k, v in frac.items() if v > 0}))
        disappeared = []
        for k0 in idx0:
            if k0 in main_origin:
                continue
            there = l1[l0 == k0]
            n = max(int(there.size), 1)
            left = sum(np.sum(there == k1) for k1 in idx1 if centre1[k1] < centre0[k0])
            right = sum(np.sum(there == k1) for k1 in idx1 if centre1[k1] >= centre0[k0])
            other = sum(np.sum(there == k1) for k1 in range(len(b1)) if k1 not in idx1)
            disappeared.append(dict(band=k0, n_grains=int(there.size), to_left=float(left / n),
                                    to_right=float(right / n), to_other_species=float(other / n)))
        out[sp] = dict(final=final, initial=initial, disappeared=disappeared)
    return out
