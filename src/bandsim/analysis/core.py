"""The radial core of small beads inside the L-bands (schema v2: r_mean_s, r_mean_l).

The whole-drum index 1 - <r>_S / <r>_L goes to zero once bands form even where a core of small
beads survives inside the L-bands (in an S-band there are few large beads to compare with, and
the bands' own contrast dominates the average). The paper's merging argument needs the core
inside the L-bands, so here the index is restricted to L-band slices:

    core = 1 - <r>_S / <r>_L,   <r>_S = sum_i cs_i r_mean_s_i / sum_i cs_i over L-band slices i

(and <r>_L likewise with cl and r_mean_l), r measured in each slice from that slice's
cross-section centroid. Positive when the small beads in the L-bands sit nearer the axis of the
bed than the large ones (a core), 0 for a radially mixed band, NaN when the L-bands hold no
small bead (no core at all). Beside it, the volume share of S in the L-band slices.

Time series: at each sample the L-band slices are those of the cs profile averaged over
``smooth_rev`` revolutions around it (slices at or below the mixed-bed expectation, runs
narrower than the minimum width merged; no significance test, so before bands form the value
tends to the whole-drum index over about half the slices).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .bands import _merge_narrow, _runs, _to_bands, mixed_expectation
from .segregation import slice_edges

__all__ = ["has_radial_profiles", "core_index", "l_band_mask", "radial_core_series", "radial_core_per_band",
           "core_index_early"]


def has_radial_profiles(ds) -> bool:
    """True when the run file holds r_mean_s and r_mean_l with dims (time, z) (schema v2)."""
    return all(n in ds.data_vars and set(ds[n].dims) == {"time", "z"} for n in ("r_mean_s", "r_mean_l"))


def _radii(ds):
    r_s = float(ds.attrs.get("r_small", 2.4e-3))
    r_l = ds.attrs.get("r_large")
    try:
        r_l = float(r_l)
    except (TypeError, ValueError):
        r_l = 2.0 * r_s
    return r_s, r_l


def core_index(cs, cl, r_s, r_l, mask) -> float:
    """Core index 1 - <r>_S / <r>_L over the slices ``mask`` of one sample (see module doc).

    cs, cl: beads per slice; r_s, r_l: mean distances (m, NaN where absent); mask: bool slices.
    """
    cs, cl = np.asarray(cs, float)[mask], np.asarray(cl, float)[mask]
    rs, rl = np.asarray(r_s, float)[mask], np.asarray(r_l, float)[mask]
    ws = np.where(np.isfinite(rs) & (cs > 0), cs, 0.0)
    wl = np.where(np.isfinite(rl) & (cl > 0), cl, 0.0)
    if ws.sum() <= 0 or wl.sum() <= 0:
        return float("nan")
    mean_s = float(np.sum(ws * np.nan_to_num(rs)) / ws.sum())
    mean_l = float(np.sum(wl * np.nan_to_num(rl)) / wl.sum())
    return 1.0 - mean_s / mean_l if mean_l > 0 else float("nan")


def _share(cs, cl, mask, rad_s, rad_l) -> float:
    vs = float(np.sum(np.asarray(cs, float)[mask])) * rad_s**3
    vl = float(np.sum(np.asarray(cl, float)[mask])) * rad_l**3
    return vs / (vs + vl) if vs + vl > 0 else float("nan")


def l_band_mask(profile, expected, min_width: int = 2) -> np.ndarray:
    """Boolean slices of the L-bands of one profile: at or below the mixed-bed ``expected``, runs
    narrower than ``min_width`` merged into their neighbours."""
    runs = _runs(np.asarray(profile, float) - np.asarray(expected, float) > 0)
    _merge_narrow(runs, int(min_width))
    mask = np.zeros(len(profile), dtype=bool)
    for band in _to_bands(runs):
        if band.species == "L":
            mask[band.start : band.stop] = True
    return mask


def _running_mean(x, width: int) -> np.ndarray:
    if width <= 1:
        return np.asarray(x, float)
    return pd.DataFrame(np.asarray(x, float)).rolling(int(width), center=True, min_periods=1).mean().to_numpy()


def radial_core_series(ds, smooth_rev: float = 1.0, min_width: int = 2) -> pd.DataFrame:
    """Per sample: rotation (rev), core_l_bands (index in L-band slices), s_share_l_bands (volume
    share of S there), core_all (the same index over every slice), n_l_band_slices. Empty
    without r_mean_s / r_mean_l."""
    cols = ["rotation", "core_l_bands", "s_share_l_bands", "core_all", "n_l_band_slices"]
    if not has_radial_profiles(ds):
        return pd.DataFrame(columns=cols)
    cs = ds["cs"].transpose("time", "z").values.astype(float)
    cl = ds["cl"].transpose("time", "z").values.astype(float)
    rs = ds["r_mean_s"].transpose("time", "z").values.astype(float)
    rl = ds["r_mean_l"].transpose("time", "z").values.astype(float)
    rot = np.asarray(ds["rotation"].values, float)
    step = float(np.median(np.diff(rot))) if rot.size > 1 else 1.0
    smooth = _running_mean(cs, int(round(smooth_rev / step)) if step > 0 else 1)
    rad_s, rad_l = _radii(ds)
    z, length = ds["z"].values, float(ds.attrs["drum_length"])
    _, p = mixed_expectation(z, length, 1.0, rad_s)
    rows = []
    everything = np.ones(cs.shape[1], dtype=bool)
    for t in range(cs.shape[0]):
        mask = l_band_mask(smooth[t], smooth[t].sum() * p, min_width)
        core = core_index(cs[t], cl[t], rs[t], rl[t], mask) if mask.any() else float("nan")
        share = _share(cs[t], cl[t], mask, rad_s, rad_l) if mask.any() else float("nan")
        rows.append((rot[t], core, share, core_index(cs[t], cl[t], rs[t], rl[t], everything), int(mask.sum())))
    return pd.DataFrame(rows, columns=cols)


def radial_core_per_band(ds, bands, sample_mask) -> list[dict]:
    """Per L-band of ``bands`` ((species, start, stop) slice ranges): the mean over the samples
    ``sample_mask`` of its core index and of its volume share of S. [] without r_mean_s/l."""
    if not has_radial_profiles(ds):
        return []
    sample_mask = np.asarray(sample_mask, dtype=bool)
    cs = ds["cs"].transpose("time", "z").values.astype(float)[sample_mask]
    cl = ds["cl"].transpose("time", "z").values.astype(float)[sample_mask]
    rs = ds["r_mean_s"].transpose("time", "z").values.astype(float)[sample_mask]
    rl = ds["r_mean_l"].transpose("time", "z").values.astype(float)[sample_mask]
    rad_s, rad_l = _radii(ds)
    z = np.asarray(ds["z"].values, float)
    edges = slice_edges(z, float(ds.attrs["drum_length"]))
    out = []
    for k, (species, start, stop) in enumerate(bands):
        if species != "L":
            continue
        mask = np.zeros(z.size, dtype=bool)
        mask[start:stop] = True
        cores = [core_index(cs[t], cl[t], rs[t], rl[t], mask) for t in range(cs.shape[0])]
        shares = [_share(cs[t], cl[t], mask, rad_s, rad_l) for t in range(cs.shape[0])]
        cores = np.asarray(cores, float)
        out.append(dict(band=k, z_from_m=float(edges[start]), z_to_m=float(edges[stop]),
                        core=float(np.nanmean(cores)) if np.isfinite(cores).any() else None,
                        s_share=float(np.nanmean(shares)) if np.isfinite(shares).any() else None))
    return out


def core_index_early(ds, from_rev: float = 5.0, to_rev: float = 10.0, min_width: int = 2) -> dict:
    """The index in the L-band slices while the bands are young, against the mixed bed's.

    radial_core_l_bands_early: mean of ``radial_core_series``' core_l_bands over the samples
    from ``from_rev`` to ``to_rev``; radial_core_mixed_bed: the same index over every slice at the
    first sample (rotation start: the poured, mixed bed); both None without r_mean_s / r_mean_l.
    """
    series = radial_core_series(ds, min_width=min_width)
    out = dict(radial_core_l_bands_early=None, radial_core_early_rev=[float(from_rev), float(to_rev)],
               radial_core_mixed_bed=None)
    if not len(series):
        return out
    rot = series["rotation"].to_numpy(float)
    early = series["core_l_bands"].to_numpy(float)[(rot >= from_rev) & (rot <= to_rev)]
    if np.isfinite(early).any():
        out["radial_core_l_bands_early"] = float(np.nanmean(early))
    first = float(series["core_all"].iloc[int(np.argmin(rot))])
    out["radial_core_mixed_bed"] = first if np.isfinite(first) else None
    return out
