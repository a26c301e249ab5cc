"""Band edges over time, the oscillation of band positions and widths, and the phase of the halves.

The paper (run C): "the position of a L-band oscillates as the width remains constant, whereas
the position of a S-band remains constant as its width oscillates", neighbouring bands of one
kind are out of phase, and Delta_seg_left and Delta_seg_right oscillate out of phase. Here:

* ``band_tracks``: the bands of the window's mean profile (``count_bands``) are followed through
  the window: at each sample every inner edge is the crossing of the excess profile
  cs - e (e the mixed-bed expectation) through zero nearest the edge's mean position, searched
  between the centres of the two bands it separates, linearly interpolated between slice
  centres (sub-slice precision; NaN when the crossing is lost, e.g. after a merging). Edges at
  the caps stay at 0 and l. Centre = (left + right) / 2, width = right - left (m).
* ``band_motion_summary``: per band, the amplitude (m) of its centre and of its width at the
  oscillation frequency (least-squares sinusoid on the series minus its running median) and
  their phases (degrees), plus the rms of each series about its running median.
* ``halves_phase``: zero-lag correlation of Delta_seg_left and Delta_seg_right (each minus its
  running median) and their phase difference at the oscillation frequency (degrees, in
  (-180, 180]); "out of phase" when cos(phase difference) < 0.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .bands import count_bands, mixed_expectation
from .oscillation import DEFAULT_MIN_CYCLES, analysis_window, running_median_trend
from .segregation import slice_edges

__all__ = ["band_tracks", "band_motion_summary", "sinusoid_fit", "halves_phase"]


def _window_mask(rotation, window, transient_fraction):
    lo, hi = analysis_window(rotation, window, transient_fraction)
    eps = 1e-9 * max(1.0, abs(hi))
    return (rotation >= lo - eps) & (rotation <= hi + eps), (lo, hi)


def _crossing(excess, centres, lo: int, hi: int, target: float) -> float:
    """Zero crossing of ``excess`` between slice centres lo..hi nearest ``target`` (m); NaN if none."""
    seg = excess[lo : hi + 1]
    pos = seg > 0
    idx = np.flatnonzero(pos[1:] != pos[:-1])
    if idx.size == 0:
        return float("nan")
    a, b = seg[idx], seg[idx + 1]
    frac = a / (a - b)
    x = centres[lo + idx] + frac * (centres[lo + idx + 1] - centres[lo + idx])
    return float(x[np.argmin(np.abs(x - target))])


def band_tracks(ds, window=None, transient_fraction: float = 0.2, min_width: int = 2, level: float = 0.01):
    """Centres and widths of the window's bands at every sample of the window (module docstring).

    Returns (tracks, bands): tracks a long DataFrame with columns rotation (rev), band (index
    from the left cap), species ("S"/"L"), left_m, right_m, centre_m, width_m (m); bands the
    list of dicts (band, species, left_m, right_m: mean edges; at_wall) of the window's mean
    profile. Both empty when that profile is mixed.
    """
    rotation = np.asarray(ds["rotation"].values, float)
    mask, _ = _window_mask(rotation, window, transient_fraction)
    cs = ds["cs"].transpose("time", "z").values.astype(float)[mask]
    rot = rotation[mask]
    z = np.asarray(ds["z"].values, float)
    length = float(ds.attrs["drum_length"])
    edges = slice_edges(z, length)
    r_s = ds.attrs.get("r_small")
    r_s = float(r_s) if isinstance(r_s, (int, float, np.floating, np.integer)) else None
    mean = cs.mean(axis=0)
    e_mean, p = mixed_expectation(z, length, mean.sum(), r_s)
    res = count_bands(mean, expected=e_mean, min_width=min_width, level=level)
    cols = ["rotation", "band", "species", "left_m", "right_m", "centre_m", "width_m"]
    if res["state"] == "mixed":
        return pd.DataFrame(columns=cols), []
    bands = res["bands"]
    n_b = len(bands)
    # slice-centre index ranges searched for each inner edge: from the centre of the band on the
    # left to the centre of the band on the right
    mids = [int((start + stop - 1) // 2) for _, start, stop in bands]
    ref = [float(edges[stop]) for _, _, stop in bands[:-1]]
    inner = np.full((rot.size, n_b - 1), np.nan)
    totals = cs.sum(axis=1)
    for t in range(rot.size):
        excess = cs[t] - totals[t] * p
        for k in range(n_b - 1):
            inner[t, k] = _crossing(excess, z, mids[k], max(mids[k + 1], mids[k] + 1), ref[k])
    left = np.concatenate([np.zeros((rot.size, 1)), inner], axis=1)
    right = np.concatenate([inner, np.full((rot.size, 1), length)], axis=1)
    frames = []
    for k, (species, _, _) in enumerate(bands):
        frames.append(pd.DataFrame({"rotation": rot, "band": k, "species": species, "left_m": left[:, k],
                                    "right_m": right[:, k], "centre_m": 0.5 * (left[:, k] + right[:, k]),
                                    "width_m": right[:, k] - left[:, k]}))
    tracks = pd.concat(frames, ignore_index=True)
    info = [dict(band=k, species=sp, left_m=float(np.nanmean(left[:, k])), right_m=float(np.nanmean(right[:, k])),
                 at_wall=bool(k == 0 or k == n_b - 1)) for k, (sp, _, _) in enumerate(bands)]
    return tracks, info


def sinusoid_fit(t, y, frequency: float):
    """Least-squares y ~ c + a cos(2 pi f t) + b sin(2 pi f t): (amplitude, phase in degrees),
    phase such that y ~ A cos(2 pi f t - phase). NaN samples are ignored; (nan, nan) if < 4."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    ok = np.isfinite(y) & np.isfinite(t)
    if ok.sum() < 4 or not np.isfinite(frequency) or frequency <= 0:
        return float("nan"), float("nan")
    w = 2 * np.pi * frequency * t[ok]
    a = np.column_stack([np.ones(w.size), np.cos(w), np.sin(w)])
    coef = np.linalg.lstsq(a, y[ok], rcond=None)[0]
    return float(np.hypot(coef[1], coef[2])), float(np.degrees(np.arctan2(coef[2], coef[1])))


def _detrended(y, min_cycles: int):
    """y minus its running median (width 2 n / min_cycles), NaNs filled by interpolation first."""
    y = np.asarray(y, float)
    ok = np.isfinite(y)
    if ok.sum() < 2:
        return np.full_like(y, np.nan)
    filled = np.interp(np.arange(y.size), np.flatnonzero(ok), y[ok])
    out = filled - running_median_trend(filled[:, None], int(round(2 * y.size / max(1, min_cycles))))[:, 0]
    out[~ok] = np.nan
    return out


def band_motion_summary(tracks: pd.DataFrame, frequency_per_rotation: float | None = None,
                        min_cycles: int = DEFAULT_MIN_CYCLES) -> list[dict]:
    """Per band of ``band_tracks``: species, at_wall, mean centre_m and width_m (m), the
    amplitudes (m) and phases (deg) of centre and width at ``frequency_per_rotation`` (cycles
    per revolution; None: amplitudes None) and their rms about the running median (m), and the
    fraction of samples where the band was found."""
    out = []
    if tracks.empty:
        return out
    n_b = int(tracks["band"].max()) + 1
    for k, g in tracks.groupby("band", sort=True):
        t = g["rotation"].to_numpy(float)
        row = dict(band=int(k), species=str(g["species"].iloc[0]), at_wall=bool(k == 0 or k == n_b - 1),
                   found=float(np.isfinite(g["width_m"]).mean()))
        for q in ("centre", "width"):
            y = g[f"{q}_m"].to_numpy(float)
            d = _detrended(y, min_cycles)
            row[f"{q}_m"] = float(np.nanmean(y)) if np.isfinite(y).any() else None
            row[f"{q}_rms_m"] = float(np.nanstd(d)) if np.isfinite(d).any() else None
            if frequency_per_rotation:
                amp, phase = sinusoid_fit(t, d, frequency_per_rotation)
                row[f"{q}_amplitude_m"], row[f"{q}_phase_deg"] = amp, phase
            else:
                row[f"{q}_amplitude_m"], row[f"{q}_phase_deg"] = None, None
        out.append(row)
    return out


def halves_phase(series: pd.DataFrame, frequency_per_rotation: float | None = None, window=None,
                 transient_fraction: float = 0.2, min_cycles: int = DEFAULT_MIN_CYCLES,
                 columns=("delta_seg_left_paper", "delta_seg_right_paper")) -> dict:
    """Phase relation of the two partial segregation functions over the window.

    ``series`` is ``delta_seg_series(ds)``. Returns halves_correlation (Pearson, zero lag, of
    each series minus its running median), halves_phase_deg (phase of left minus phase of right
    at ``frequency_per_rotation``, (-180, 180]; None without a frequency), halves_amplitude_left,
    halves_amplitude_right (amplitudes at that frequency, dimensionless) and halves_out_of_phase
    (cos(phase difference) < 0; None without a frequency).
    """
    rot = series["rotation"].to_numpy(float)
    mask, _ = _window_mask(rot, window, transient_fraction)
    t = rot[mask]
    left = _detrended(series[columns[0]].to_numpy(float)[mask], min_cycles)
    right = _detrended(series[columns[1]].to_numpy(float)[mask], min_cycles)
    ok = np.isfinite(left) & np.isfinite(right)
    corr = None
    if ok.sum() > 2 and np.std(left[ok]) > 0 and np.std(right[ok]) > 0:
        corr = float(np.corrcoef(left[ok], right[ok])[0, 1])
    out = dict(halves_correlation=corr, halves_phase_deg=None, halves_amplitude_left=None,
               halves_amplitude_right=None, halves_out_of_phase=None)
    if frequency_per_rotation:
        a_l, p_l = sinusoid_fit(t, left, frequency_per_rotation)
        a_r, p_r = sinusoid_fit(t, right, frequency_per_rotation)
        if np.isfinite(p_l) and np.isfinite(p_r):
            d = (p_l - p_r + 180.0) % 360.0 - 180.0
            d = 180.0 if d == -180.0 else d
            out.update(halves_phase_deg=float(d), halves_amplitude_left=a_l, halves_amplitude_right=a_r,
                       halves_out_of_phase=bool(np.cos(np.radians(d)) < 0))
    return out
