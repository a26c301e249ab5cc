"""Band-limited fluctuations of a run's descriptors: the partial Delta_seg halves, each band's position and width.

The paper reads run C's oscillation off its descriptors: Delta_seg_left and Delta_seg_right
fluctuate out of phase, an L-band moves at constant width, an S-band breathes at a fixed
position, neighbours of a kind are out of phase. Here each descriptor is a time series over the
analysis window, and its fluctuation is measured the same way for every one:

* detrend: minus a centred running mean over ``detrend_rev`` (6 rev; near the window's ends over
  the samples there are), so that growth, plateaus and slow drifts leave no residual at periods
  below a few revolutions;
* spectrum: Welch's estimate of the power spectral density (``scipy.signal.welch``: Hann
  segments of ``segment_rev`` = 6 rev, half overlapping), in (unit of the series)^2 per cycle
  per revolution;
* band-limited variance over periods [T1, T2] (rev): the sum of the spectrum times the
  frequency step over the bins with T1 <= 1/f <= T2 (periods of 2-5 rev: the bins at 1/3 and 1/2
  cycle per rev; 2-10 rev adds 1/6); its degrees of freedom nu = 2 K_eff m / 1.5 (m bins, 1.5 the
  Hann window's equivalent noise bandwidth in bins, K_eff = K / (1 + 2 (1 - 1/K) 0.167^2) for K
  half-overlapping Hann segments: Welch 1967), so that the estimate is about nu^-1 chi^2_nu
  times the true value.

The partial functions are the paper's (``delta_seg_left_paper``, ``delta_seg_right_paper``,
divided by l). The measure of the halves (``halves_band_variance``) is the mean of the two
halves' band-limited variances. ``cs_spectrum_2d`` is the (frequency, wavenumber) spectrum of
the space-time field c_s(z, t) with the same detrend and segments, for the comparative test.
``motion_series`` gives the comparative test's series (the halves, the interior bands' centres
and widths) and ``joint_band_variance`` the band power of a group of series with the variance
of its logarithm from their spectra and cross-spectra.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr
from scipy import signal

from .motion import band_tracks
from .oscillation import analysis_window
from .segregation import delta_seg_series

__all__ = [
    "DETREND_REV",
    "SEGMENT_REV",
    "PERIOD_BANDS",
    "detrended",
    "welch_spectrum",
    "band_variance",
    "halves_band_variance",
    "halves_band_variance_keys",
    "descriptor_series",
    "descriptor_spectra",
    "paper_descriptors",
    "cs_spectrum_2d",
    "motion_series",
    "joint_band_variance",
]

DETREND_REV = 6.0
SEGMENT_REV = 6.0
PERIOD_BANDS = ((2.0, 5.0), (2.0, 10.0))  # rev: the measure's two bands
HANN_ENBW_BINS = 1.5
HANN_HALF_OVERLAP_RHO = 0.167  # correlation of two half-overlapping Hann segments' periodograms' amplitudes


def band_key(periods) -> str:
    """Suffix of a period band in metric names: (2, 5) -> "2_5rev"."""
    lo, hi = periods
    return f"{lo:g}_{hi:g}rev".replace(".", "p")


def _step(rotation) -> float:
    rotation = np.asarray(rotation, float)
    if rotation.size < 2:
        raise ValueError("a record of fewer than 2 samples has no spectrum")
    return float(np.median(np.diff(rotation)))


def _window_mask(rotation, window):
    lo, hi = analysis_window(rotation, window, 0.0)
    eps = 1e-9 * max(1.0, abs(hi))
    return (rotation >= lo - eps) & (rotation <= hi + eps), (lo, hi)


def detrended(y, step_rev: float, detrend_rev: float = DETREND_REV) -> np.ndarray:
    """``y`` minus its centred running mean over ``detrend_rev`` revolutions (samples ``step_rev``
    apart; shorter windows at the ends). NaN samples are filled by linear interpolation first and
    stay NaN; all NaN gives all NaN."""
    y = np.asarray(y, float)
    ok = np.isfinite(y)
    if ok.sum() < 2:
        return np.full_like(y, np.nan)
    filled = np.interp(np.arange(y.size), np.flatnonzero(ok), y[ok])
    width = max(1, int(round(detrend_rev / step_rev)))
    trend = pd.Series(filled).rolling(width, center=True, min_periods=1).mean().to_numpy()
    out = filled - trend
    out[~ok] = np.nan
    return out


def welch_spectrum(y, step_rev: float, segment_rev: float = SEGMENT_REV):
    """(f (cycles/rev), PSD ((unit of y)^2 per cycle/rev), K segments) of a detrended series by
    Welch's method; NaN samples are replaced by 0 (the series' mean after detrending)."""
    y = np.nan_to_num(np.asarray(y, float))
    nper = max(4, int(round(segment_rev / step_rev)))
    if y.size < nper:
        raise ValueError(f"a window of {y.size * step_rev:.3g} rev is shorter than one {segment_rev:g}-rev segment")
    f, p = signal.welch(y, fs=1.0 / step_rev, nperseg=nper)
    n_seg = 1 + (y.size - nper) // (nper - nper // 2)
    return f, p, n_seg


def _band_bins(f, periods) -> np.ndarray:
    lo, hi = sorted(float(v) for v in periods)
    if not lo > 0:
        raise ValueError(f"periods = {periods!r}; allowed: two periods > 0 (rev)")
    return (f >= 1.0 / hi - 1e-9) & (f <= 1.0 / lo + 1e-9) & (f > 0)


def _dof(n_seg: int, n_bins: int) -> float:
    k_eff = n_seg / (1.0 + 2.0 * (1.0 - 1.0 / max(n_seg, 1)) * HANN_HALF_OVERLAP_RHO**2)
    return float(2.0 * k_eff * max(n_bins / HANN_ENBW_BINS, 1.0))


def band_variance(y, step_rev: float, periods=(2.0, 10.0), detrend_rev: float = DETREND_REV,
                  segment_rev: float = SEGMENT_REV) -> tuple[float, float]:
    """(variance of ``y`` at periods in ``periods`` (rev), in (unit of y)^2; its degrees of
    freedom) by the module's recipe. NaN when no Welch bin lies in the band."""
    f, p, n_seg = welch_spectrum(detrended(y, step_rev, detrend_rev), step_rev, segment_rev)
    m = _band_bins(f, periods)
    if not m.any():
        return float("nan"), float("nan")
    return float(np.sum(p[m]) * (f[1] - f[0])), _dof(n_seg, int(m.sum()))


def _halves(ds, window):
    series = delta_seg_series(ds)
    rot = series["rotation"].to_numpy(float)
    mask, (lo, hi) = _window_mask(rot, window)
    return series.loc[mask].reset_index(drop=True), _step(rot[mask]), (lo, hi)


def halves_band_variance_keys(bands=PERIOD_BANDS) -> list[str]:
    """The keys of ``halves_band_variance`` for the period ``bands``."""
    return [f"delta_seg_halves_variance_{part}{band_key(p)}" for p in bands for part in ("", "left_", "right_", "dof_")]


def halves_band_variance(ds, window=None, bands=PERIOD_BANDS) -> dict:
    """The measure of the partial segregation functions over ``window`` (rev; None: the record):
    per period band (rev) ``delta_seg_halves_variance_<T1>_<T2>rev`` (mean of the two halves),
    ``..._left_...``, ``..._right_...`` (each half) and ``..._dof_...`` (degrees of freedom of the
    mean, the two halves' estimates taken as independent); all dimensionless."""
    series, step, _ = _halves(ds, window)
    out = {}
    for periods in bands:
        key = band_key(periods)
        v = {h: band_variance(series[f"delta_seg_{h}_paper"].to_numpy(float), step, periods)
             for h in ("left", "right")}
        out[f"delta_seg_halves_variance_{key}"] = 0.5 * (v["left"][0] + v["right"][0])
        out[f"delta_seg_halves_variance_left_{key}"] = v["left"][0]
        out[f"delta_seg_halves_variance_right_{key}"] = v["right"][0]
        out[f"delta_seg_halves_variance_dof_{key}"] = v["left"][1] + v["right"][1]
    return out


def descriptor_series(ds, window=None, min_width: int = 2, level: float = 0.01) -> pd.DataFrame:
    """The paper's descriptors over ``window`` (rev), one row per sample: rotation (rev),
    delta_seg_left_paper, delta_seg_right_paper (the paper's partial functions, dimensionless) and, for each
    band k of the window's mean profile (``band_tracks``), ``band<k>_<S|L>_centre_m`` and
    ``band<k>_<S|L>_width_m`` (m; NaN where the edge is lost)."""
    series, _, (lo, hi) = _halves(ds, window)
    out = series.loc[:, ["rotation", "delta_seg_left_paper", "delta_seg_right_paper"]].copy()
    tracks, _ = band_tracks(ds, (lo, hi), 0.0, min_width, level)
    for k, g in tracks.groupby("band", sort=True):
        name = f"band{int(k)}_{g['species'].iloc[0]}"
        for q in ("centre", "width"):
            out[f"{name}_{q}_m"] = np.interp(out["rotation"], g["rotation"].to_numpy(float),
                                             g[f"{q}_m"].to_numpy(float))
    return out


def descriptor_spectra(series: pd.DataFrame, segment_rev: float = SEGMENT_REV,
                       detrend_rev: float = DETREND_REV) -> pd.DataFrame:
    """Welch spectrum of every column of ``descriptor_series`` (detrended as the module says):
    columns frequency_per_rev, period_rev and one PSD column per descriptor ((unit)^2 per cycle/rev)."""
    step = _step(series["rotation"])
    cols = [c for c in series.columns if c != "rotation"]
    out = {}
    for c in cols:
        f, p, _ = welch_spectrum(detrended(series[c].to_numpy(float), step, detrend_rev), step, segment_rev)
        out[c] = p
    df = pd.DataFrame({"frequency_per_rev": f, "period_rev": np.where(f > 0, 1.0 / np.where(f > 0, f, 1), np.inf),
                       **out})
    return df


def _cross(a, b, step, periods, segment_rev=SEGMENT_REV):
    """(correlation, phase of a relative to b (deg) and coherence at the bin in ``periods`` with
    the largest cross-spectral magnitude, that bin's period (rev)) of two detrended series."""
    a, b = np.nan_to_num(a), np.nan_to_num(b)
    corr = float(np.corrcoef(a, b)[0, 1]) if np.std(a) > 0 and np.std(b) > 0 else None
    nper = max(4, int(round(segment_rev / step)))
    f, pxy = signal.csd(a, b, fs=1.0 / step, nperseg=nper)
    with np.errstate(invalid="ignore", divide="ignore"):  # a constant series has no coherence
        _, coh = signal.coherence(a, b, fs=1.0 / step, nperseg=nper)
    m = np.flatnonzero(_band_bins(f, periods))
    if m.size == 0 or not np.any(np.abs(pxy[m]) > 0):
        return corr, None, None, None
    j = int(m[np.argmax(np.abs(pxy[m]))])
    # scipy's csd is conj(A) B: its angle is the phase of b relative to a
    coherence = float(coh[j]) if np.isfinite(coh[j]) else None
    return corr, float(-np.degrees(np.angle(pxy[j]))), coherence, float(1.0 / f[j])


def paper_descriptors(ds, window=None, periods=(2.0, 10.0), min_width: int = 2, level: float = 0.01,
                      max_lost: float = 0.2) -> dict:
    """The paper's descriptors of run C over ``window`` (rev), band-limited to ``periods`` (rev).

    Returns a JSON-serialisable dict: ``halves`` (variance of each half, their zero-lag
    correlation, the phase of left relative to right (deg, (-180, 180]) and their coherence at the
    dominant period of the cross-spectrum, that period (rev)); ``bands`` (per band of the window:
    band, species, at_wall, centre_m, width_m (means, m), centre_rms_m, width_rms_m (band-limited
    rms, m), lost (fraction of samples whose edges were lost; None values when above
    ``max_lost``)); ``neighbours`` (per pair of interior bands of one kind next but one to each
    other: the L-bands' centres, the S-bands' widths: correlation and phase at the dominant
    period); and the interior bands' mean rms by species: ``l_band_position_rms_m``,
    ``l_band_width_rms_m``, ``s_band_position_rms_m``, ``s_band_width_rms_m``.
    """
    series = descriptor_series(ds, window, min_width, level)
    step = _step(series["rotation"])
    left = detrended(series["delta_seg_left_paper"].to_numpy(float), step)
    right = detrended(series["delta_seg_right_paper"].to_numpy(float), step)
    corr, phase, coh, period = _cross(left, right, step, periods)
    halves = dict(variance_left=band_variance(series["delta_seg_left_paper"].to_numpy(float), step, periods)[0],
                  variance_right=band_variance(series["delta_seg_right_paper"].to_numpy(float), step, periods)[0],
                  correlation=corr, phase_deg=phase, coherence=coh, dominant_period_rev=period)
    names = sorted({c.rsplit("_", 2)[0] for c in series.columns if c.startswith("band")},
                   key=lambda n: int(n[4:].split("_")[0]))
    bands, detr = [], {}
    for k, name in enumerate(names):
        species = name.split("_")[1]
        row = dict(band=k, species=species, at_wall=bool(k == 0 or k == len(names) - 1))
        for q in ("centre", "width"):
            y = series[f"{name}_{q}_m"].to_numpy(float)
            lost = float(np.mean(~np.isfinite(y)))
            row["lost"] = lost
            row[f"{q}_m"] = float(np.nanmean(y)) if np.isfinite(y).any() else None
            ok = lost <= max_lost
            row[f"{q}_rms_m"] = float(np.sqrt(band_variance(y, step, periods)[0])) if ok else None
            detr[(k, q)] = detrended(y, step) if ok else None
        bands.append(row)
    neighbours = []
    for k, row in enumerate(bands):
        j = k + 2
        if row["at_wall"] or j >= len(bands) or bands[j]["at_wall"]:
            continue
        q = "centre" if row["species"] == "L" else "width"
        if detr[(k, q)] is None or detr[(j, q)] is None:
            continue
        c, ph, co, per = _cross(detr[(k, q)], detr[(j, q)], step, periods)
        neighbours.append(dict(bands=[k, j], species=row["species"], descriptor=q, correlation=c, phase_deg=ph,
                               coherence=co, dominant_period_rev=per))

    def mean_rms(species, q):
        v = [b[f"{q}_rms_m"] for b in bands if b["species"] == species and not b["at_wall"]
             and b[f"{q}_rms_m"] is not None]
        return float(np.mean(v)) if v else None

    return dict(periods_rev=[float(p) for p in periods], window_rev=[float(series["rotation"].iloc[0]),
                                                                      float(series["rotation"].iloc[-1])],
                halves=halves, bands=bands, neighbours=neighbours,
                l_band_position_rms_m=mean_rms("L", "centre"), l_band_width_rms_m=mean_rms("L", "width"),
                s_band_position_rms_m=mean_rms("S", "centre"), s_band_width_rms_m=mean_rms("S", "width"))


def cs_spectrum_2d(ds, window=None, detrend_rev: float = DETREND_REV, segment_rev: float = SEGMENT_REV):
    """(frequency, wavenumber) spectrum of c_s(z, t) over ``window`` (rev) as an xarray Dataset.

    Field: cs per slice over the window, each slice minus its centred running mean over
    ``detrend_rev``, minus the mean over slices at each time (k = 0). Spectrum: FFT over z, then
    Welch over time of each wavenumber (two-sided, folded onto f >= 0 so that a band moving either
    way counts once), in (small beads per slice)^2 per cycle/rev. Variables ``power`` (frequency,
    wavenumber); coordinates frequency (cycles/rev) and wavenumber (cycles/m); attributes dof
    (degrees of freedom of each cell, as the module docstring's nu with one bin, times 2 for the
    fold), n_slices, slice_width_m, step_rev, window_from_rev, window_to_rev.
    """
    rotation = np.asarray(ds["rotation"].values, float)
    mask, (lo, hi) = _window_mask(rotation, window)
    step = _step(rotation[mask])
    cs = ds["cs"].transpose("time", "z").values.astype(float)[mask]
    width = max(1, int(round(detrend_rev / step)))
    trend = pd.DataFrame(cs).rolling(width, center=True, min_periods=1).mean().to_numpy()
    y = cs - trend
    y = y - y.mean(axis=1, keepdims=True)
    z = np.asarray(ds["z"].values, float)
    dz = float(np.median(np.diff(z))) if z.size > 1 else 1.0
    yk = np.fft.rfft(y, axis=1)
    nper = max(4, int(round(segment_rev / step)))
    if yk.shape[0] < nper:
        raise ValueError(f"a window of {yk.shape[0] * step:.3g} rev is shorter than one {segment_rev:g}-rev segment")
    f, p = signal.welch(yk, fs=1.0 / step, nperseg=nper, axis=0, return_onesided=False)
    order = np.argsort(f)
    f, p = f[order], p[order]
    pos = f >= 0
    folded = p[pos].copy()
    fp = f[pos]
    for i, fv in enumerate(fp):
        if fv > 0:
            neg = np.flatnonzero(np.isclose(f, -fv))
            if neg.size:
                folded[i] += p[neg[0]]
    n_seg = 1 + (yk.shape[0] - nper) // (nper - nper // 2)
    k = np.fft.rfftfreq(z.size, d=dz)
    out = xr.Dataset({"power": (("frequency", "wavenumber"), folded, {"units": "(beads per slice)^2 rev"})},
                     coords={"frequency": ("frequency", fp, {"units": "1/rev"}),
                             "wavenumber": ("wavenumber", k, {"units": "1/m"})})
    out.attrs.update(dof=2.0 * _dof(n_seg, 1), n_slices=int(z.size), slice_width_m=dz, step_rev=step,
                     window_from_rev=float(lo), window_to_rev=float(hi))
    return out


def motion_series(ds, window=None, min_width: int = 2, level: float = 0.01, max_lost: float = 0.2):
    """(step (rev), {"halves": [left, right], "position": [centres], "width": [widths]}) over
    ``window`` (rev): the paper's partial Delta_seg halves (dimensionless) and the centres and
    widths (m) of the interior bands whose edges were found in at least 1 - ``max_lost`` of the
    samples (``descriptor_series``). Bands at the end caps are left out: their centre and width
    are both their one free edge."""
    series = descriptor_series(ds, window, min_width, level)
    step = _step(series["rotation"])
    names = sorted({c.rsplit("_", 2)[0] for c in series.columns if c.startswith("band")},
                   key=lambda n: int(n[4:].split("_")[0]))
    ok = [n for n in names[1:-1] if np.mean(~np.isfinite(series[f"{n}_centre_m"].to_numpy(float))) <= max_lost]
    return step, {"halves": [series["delta_seg_left_paper"].to_numpy(float), series["delta_seg_right_paper"].to_numpy(float)],
                  "position": [series[f"{n}_centre_m"].to_numpy(float) for n in ok],
                  "width": [series[f"{n}_width_m"].to_numpy(float) for n in ok]}


# Correlation of the periodogram ordinates of bins 0, 1, 2 apart under a Hann window (white noise):
# the window's DFT is (1/2, -1/4) at offsets (0, 1), so neighbouring bins' DFT values correlate by
# -2/3 and two apart by 1/6 (sum of w^2 e^{-2 pi i k n / N} over sum of w^2); ordinates by their squares.
HANN_BIN_RHO2 = (1.0, 4.0 / 9.0, 1.0 / 36.0)


def _k_eff(n_seg: int) -> float:
    return n_seg / (1.0 + 2.0 * (1.0 - 1.0 / max(n_seg, 1)) * HANN_HALF_OVERLAP_RHO**2)


def log_power_variance(auto, cross, bins, n_seg: int) -> float:
    """var ln P of P = the sum of Welch estimates ``auto`` (series, bins) over the series and the
    bins (``joint_band_variance``'s formula): ``cross`` (series, series, bins) the cross-spectral
    magnitudes |S_ab| (its diagonal is not read: ``auto``), ``bins`` the bins' indices (their
    distance sets the Hann correlation), ``n_seg`` the Welch segments."""
    auto = np.asarray(auto, float)
    bins = np.asarray(bins)
    lag = np.abs(bins[:, None] - bins[None, :])
    rho2 = np.where(lag < len(HANN_BIN_RHO2), np.take(HANN_BIN_RHO2, np.minimum(lag, len(HANN_BIN_RHO2) - 1)), 0.0)
    mag = np.array(cross, float, copy=True)
    idx = np.arange(auto.shape[0])
    mag[idx, idx] = auto
    acc = float(np.einsum("abi,ij,abj->", mag, rho2, mag))
    return acc / (_k_eff(n_seg) * float(auto.sum()) ** 2)


def joint_band_variance(columns, step_rev: float, periods=(2.0, 10.0), detrend_rev: float = DETREND_REV,
                        segment_rev: float = SEGMENT_REV) -> tuple[float, float]:
    """(P, var ln P) of the mean over ``columns`` (series of one sampling) of their band-limited
    variances (``band_variance``), var ln P from the series' own spectra and cross-spectra.

    For Gaussian series the Welch estimates of two ordinates, series a at bin i and b at bin j,
    covary by |S_ab|^2 rho2(i - j) / K_eff (rho2: ``HANN_BIN_RHO2``, K_eff as the module says), so
    var P / P^2 = sum_{a,b,i,j} rho2(i - j) |S_ab(f_i)| |S_ab(f_j)| / (K_eff (sum_{a,i} S_aa(f_i))^2)
    (``log_power_variance``). |S_ab|^2 is estimated by Welch's |S^_ab|^2 minus its noise
    S^_aa S^_bb / K_eff (at least 0), so that independent series add no covariance: the mean of n
    independent series has n times the degrees of freedom of one, neighbouring bands that share
    an edge or the two halves of one drum fewer. var ln P = var P / P^2 (delta method). (nan,
    nan) without a finite series or band bin."""
    cols = [np.asarray(c, float) for c in columns]
    cols = [c for c in cols if np.isfinite(c).sum() >= 2]
    if not cols:
        return float("nan"), float("nan")
    y = np.nan_to_num(np.array([detrended(c, step_rev, detrend_rev) for c in cols]))
    nper = max(4, int(round(segment_rev / step_rev)))
    n = y.shape[1]
    if n < nper:
        raise ValueError(f"a window of {n * step_rev:.3g} rev is shorter than one {segment_rev:g}-rev segment")
    n_seg = 1 + (n - nper) // (nper - nper // 2)
    fs = 1.0 / step_rev
    f, auto = signal.welch(y, fs=fs, nperseg=nper, axis=-1)
    m = np.flatnonzero(_band_bins(f, periods))
    if m.size == 0:
        return float("nan"), float("nan")
    auto = auto[:, m]
    total = float(auto.sum())
    if not total > 0:
        return 0.0, float("nan")
    if y.shape[0] > 1:
        _, pab = signal.csd(y[:, None, :], y[None, :, :], fs=fs, nperseg=nper, axis=-1)
        cross = np.sqrt(np.maximum(np.abs(pab[..., m]) ** 2 - auto[:, None, :] * auto[None, :, :] / _k_eff(n_seg), 0.0))
    else:
        cross = np.zeros((1, 1, m.size))
    p = total * float(f[1] - f[0]) / y.shape[0]
    return p, log_power_variance(auto, cross, m, n_seg)
