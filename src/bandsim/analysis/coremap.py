"""The radial core made visible: the small-bead share over the bed's cross-section, per kind of band.

The paper's core is small beads running inside the L-bands, nearer the drum's axis than the large
ones. From the particle snapshots (schema v2: ``snapshot_position``, ``grain_species``,
``grain_radius``), at each requested revolution:

* snapshots: those within ``span_rev`` of it (the nearest one if none is), the maps summed over
  them;
* bands: from the c_s profile at that time, the mean of the sampled cs over the samples within
  ``profile_rev`` / 2 of each snapshot, counted with ``count_bands`` (its significance test); a
  bed called mixed is split at its mixed-bed expectation instead (``core.l_band_mask``, no test);
  every grain is labelled by the kind of band its slice belongs to (L or S);
* map: the grains' cross-section positions (x, y: the drum's axis at 0, m) binned in squares of
  ``bin_m`` (default 2 R_L); per bin the volume share of S, n_S R_S^3 / (n_S R_S^3 + n_L R_L^3)
  (NaN with fewer than ``min_grains`` grains), beside the bed's own share (the share of a
  radially mixed bed);
* index: per slice, 1 - <r>_S / <r>_L with r measured from that slice's cross-section centroid
  (the schema's ``r_mean_s`` / ``r_mean_l`` definition), and the same over all the slices of each
  kind of band (grains pooled).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from .bands import count_bands, mixed_expectation
from .core import l_band_mask
from .merging import has_snapshots
from .segregation import slice_edges

__all__ = ["has_particle_snapshots", "core_map"]

KINDS = ("L", "S")


def has_particle_snapshots(ds) -> bool:
    """True when the run file holds snapshots with every grain's species and radius."""
    return has_snapshots(ds) and "grain_radius" in ds.variables


def _snapshots_near(revs, at: float, span_rev: float) -> np.ndarray:
    near = np.flatnonzero(np.abs(revs - at) <= span_rev + 1e-9)
    return near if near.size else np.array([int(np.argmin(np.abs(revs - at)))])


def _slice_kinds(ds, at_rev: float, profile_rev: float, snapshot_cs, min_width: int, level: float):
    """(kind of each slice, "L"/"S"; banded: bool) from the c_s profile at ``at_rev``."""
    z = np.asarray(ds["z"].values, float)
    length = float(ds.attrs["drum_length"])
    rot = np.asarray(ds["rotation"].values, float)
    near = np.abs(rot - at_rev) <= 0.5 * profile_rev + 1e-9
    profile = (ds["cs"].transpose("time", "z").values[near].astype(float).mean(axis=0) if near.any()
               else np.asarray(snapshot_cs, float))
    r_s = ds.attrs.get("r_small")
    r_s = float(r_s) if isinstance(r_s, (int, float, np.integer, np.floating)) else None
    expected, _ = mixed_expectation(z, length, profile.sum(), r_s)
    res = count_bands(profile, expected=expected, min_width=min_width, level=level)
    kinds = np.full(z.size, "L", dtype=object)
    if res["state"] == "banded":
        for species, start, stop in res["bands"]:
            kinds[start:stop] = species
        return kinds, True
    kinds[~l_band_mask(profile, expected, min_width)] = "S"
    return kinds, False


def _index(x, y, small, mask) -> float:
    """1 - <r>_S / <r>_L of the grains in ``mask``, r from their centroid (NaN if a species is absent)."""
    if not (mask & small).any() or not (mask & ~small).any():
        return float("nan")
    cx, cy = x[mask].mean(), y[mask].mean()
    r = np.hypot(x - cx, y - cy)
    return float(1.0 - r[mask & small].mean() / r[mask & ~small].mean())


def core_map(ds, at=(5.0, 20.0, 40.0), span_rev: float = 2.5, profile_rev: float = 2.0, bin_m: float | None = None,
             min_grains: int = 5, min_width: int = 2, level: float = 0.01) -> xr.Dataset:
    """Cross-section maps of the S volume share in the L- and S-band slices (module docstring).

    ``at``: revolutions. Returns an xarray Dataset with dims (time, band, y, x): n_small,
    n_large (grains per bin, summed over the snapshots), s_share (volume share of S, NaN below
    ``min_grains``); (time, band): core_index (pooled over the slices of that kind), n_slices;
    (time, z): slice_kind ("L"/"S"), slice_index (per-slice index, mean over the snapshots);
    (time,): banded, n_snapshots; coordinates time (rev requested), snapshot_rev_from/_to (the
    snapshots used), x, y (bin centres, m), z; attributes bed_s_share, bin_m, r_small, r_large.
    Raises ValueError without snapshots.
    """
    if not has_particle_snapshots(ds):
        raise ValueError("the run file holds no particle snapshots (set snapshot_revolutions in the run config)")
    at = [float(a) for a in np.atleast_1d(at)]
    revs = np.asarray(ds["snapshot_rotation"].values, float)
    species = np.asarray(ds["grain_species"].values).astype(int)
    radius = np.asarray(ds["grain_radius"].values, float)
    small = species == 0
    r_s = float(radius[small].mean()) if small.any() else float("nan")
    r_l = float(radius[~small].mean()) if (~small).any() else float("nan")
    vol = radius**3
    bed_share = float(vol[small].sum() / vol.sum())
    z = np.asarray(ds["z"].values, float)
    edges = slice_edges(z, float(ds.attrs["drum_length"]))
    r_d = float(ds.attrs.get("drum_radius", np.abs(ds["snapshot_position"].values[..., :2]).max()))
    bin_m = float(bin_m or 2.0 * r_l)
    n_bins = max(1, int(np.ceil(2.0 * r_d / bin_m)))
    xy_edges = np.linspace(-0.5 * n_bins * bin_m, 0.5 * n_bins * bin_m, n_bins + 1)
    centres = 0.5 * (xy_edges[1:] + xy_edges[:-1])
    shape = (len(at), len(KINDS), n_bins, n_bins)
    n_small, n_large = np.zeros(shape, np.int64), np.zeros(shape, np.int64)
    index = np.full((len(at), len(KINDS)), np.nan)
    n_slices = np.zeros((len(at), len(KINDS)), int)
    slice_kind = np.full((len(at), z.size), "", dtype=object)
    slice_index = np.full((len(at), z.size), np.nan)
    banded = np.zeros(len(at), bool)
    n_snap = np.zeros(len(at), int)
    used = np.zeros((len(at), 2))
    for t, rev in enumerate(at):
        idx = _snapshots_near(revs, rev, span_rev)
        used[t] = revs[idx].min(), revs[idx].max()
        n_snap[t] = idx.size
        radii = {k: [] for k in KINDS}  # distances from each slice's own centroid, grains of that kind
        is_small = {k: [] for k in KINDS}
        per_slice = []
        for i in idx:
            pos = np.asarray(ds["snapshot_position"].isel(snapshot=int(i)).transpose("grain", "xyz").values, float)
            sl = np.clip(np.searchsorted(edges, pos[:, 2], side="right") - 1, 0, z.size - 1)
            kinds, is_banded = _slice_kinds(ds, float(revs[i]), profile_rev,
                                            np.bincount(sl[small], minlength=z.size), min_width, level)
            banded[t] |= is_banded
            slice_kind[t] = kinds
            grain_kind = kinds[sl]
            for b, kind in enumerate(KINDS):
                m = grain_kind == kind
                n_slices[t, b] = int(np.sum(kinds == kind))
                for arr, sp in ((n_small, small), (n_large, ~small)):
                    h, _, _ = np.histogram2d(pos[m & sp, 1], pos[m & sp, 0], bins=[xy_edges, xy_edges])
                    arr[t, b] += h.astype(np.int64)
                # the index pooled over the band kind, r from each slice's own centroid
                r = np.full(pos.shape[0], np.nan)
                for s in np.flatnonzero(kinds == kind):
                    here = sl == s
                    if here.any():
                        r[here] = np.hypot(pos[here, 0] - pos[here, 0].mean(), pos[here, 1] - pos[here, 1].mean())
                radii[kind].append(r[m])
                is_small[kind].append(small[m])
            per_slice.append([_index(pos[:, 0], pos[:, 1], small, sl == s) for s in range(z.size)])
        for b, kind in enumerate(KINDS):
            r = np.concatenate(radii[kind])
            sm = np.concatenate(is_small[kind])
            if sm.any() and (~sm).any():
                index[t, b] = 1.0 - np.nanmean(r[sm]) / np.nanmean(r[~sm])
        per_slice = np.asarray(per_slice, float)
        counted = np.isfinite(per_slice).sum(axis=0)
        slice_index[t] = np.where(counted > 0, np.nansum(per_slice, axis=0) / np.maximum(counted, 1), np.nan)
    vs, vl = n_small * r_s**3, n_large * r_l**3
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(n_small + n_large >= min_grains, vs / (vs + vl), np.nan)
    dims = ("time", "band", "y", "x")
    out = xr.Dataset(
        {"n_small": (dims, n_small), "n_large": (dims, n_large),
         "s_share": (dims, share, {"units": "1", "long_name": "volume share of small beads"}),
         "core_index": (("time", "band"), index, {"units": "1", "long_name": "1 - <r>_S / <r>_L"}),
         "n_slices": (("time", "band"), n_slices),
         "slice_kind": (("time", "z"), slice_kind.astype(str)),
         "slice_index": (("time", "z"), slice_index, {"units": "1"}),
         "banded": (("time",), banded), "n_snapshots": (("time",), n_snap)},
        coords={"time": ("time", np.asarray(at), {"units": "rev"}), "band": ("band", list(KINDS)),
                "x": ("x", centres, {"units": "m"}), "y": ("y", centres, {"units": "m"}),
                "z": ("z", z, {"units": "m"}),
                "snapshot_rev_from": ("time", used[:, 0]), "snapshot_rev_to": ("time", used[:, 1])},
        attrs=dict(bed_s_share=bed_share, bin_m=bin_m, r_small=r_s, r_large=r_l, drum_radius=r_d),
    )
    return out
