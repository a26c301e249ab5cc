"""Detection of band oscillations from the 2-D Fourier transform of c_s(z, t).

The paper (Taberlet, Losert & Richard 2004) detects oscillating bands as a peak in the 2-D
Fourier transform of the space-time plot c_s(z, t). Here (docs/analysis.md gives the measured
rates behind every choice):

1. Record: the samples inside the analysis window [from_rev, to_rev] (default: the whole record
   after an initial transient of ``transient_fraction`` = 20 % of the revolutions), on a uniform
   grid in revolutions (linear interpolation if the sampling is not uniform).
2. Fluctuation field: cs(t, z) minus a per-slice **running median** in time whose width is twice
   the longest tested period, minus its mean over z at each time (the k = 0 mode: the total
   count, which band motion leaves unchanged), times a Hann window in time. The running median
   of a monotone sequence is the sequence itself, so growth, plateaus, steps and merging (each
   slice's count evolving monotonically) leave no residual, whereas an oscillation spanning
   two or more periods of the median's width has a median near its mean and survives (a
   straight-line detrend leaves a kink or a step as power in the lowest frequency bins).
3. 2-D spectrum P(f, k) = |FFT_t,z|^2 (f in cycles per revolution, k in cycles per metre), and
   its k-integrated temporal spectrum S(f) = sum_k P(f, k) / n_z (Parseval: the sum over slices
   of the per-slice periodograms), so that a band oscillation at any wavenumber (a moving
   L-band, a breathing S-band, neighbours in antiphase) adds up in one frequency bin.
4. Tested frequencies: at least ``min_cycles`` (default 4) full cycles inside the window and a
   period longer than 2 samples (rFFT bins j with min_cycles <= j < n_t / 2): a periodicity
   claim needs several periods, and the lowest bins are where slow non-stationary evolution
   leaks.
5. Peak candidates: only bins where S(f) is a local maximum (S(f_j) >= S(f_j-1), S(f_j+1)): a
   spectrum falling from the lowest bins is a slope (slow evolution), not a peak.
6. Noise floor B(f): a robust (least-absolute-deviation, i.e. median) fit of log S against a
   polynomial in log f (degree 2 with >= 40 fitted bins, 1 with >= 16, else 0) over the tested
   bins and the two bins below them (so that the lowest tested bins are not at the end of the
   fitted range, where the polynomial bends towards a peak): it estimates the median of the
   spectrum and follows a smooth red background (drift, wandering bands) while ignoring narrow
   peaks.
7. Strength = max over the candidates of S(f) / B(f) (dimensionless). The run oscillates when
   the strength reaches the threshold K of ``significance_threshold``: the ratio with a
   family-wise false-alarm probability alpha (default 0.01) over all tested bins, in the worst
   case for the noise, where S(f) has two degrees of freedom (S / median ~ Exp(1) / ln 2, so
   P(S / median > K) = 2^-K), including the scatter of the fitted floor (asymptotic variance of
   median regression).
8. Period: 1 / f at the peak, refined by Gaussian (log-parabolic) interpolation over the three
   bins around it; if a significant bin sits at 1/2 or 1/3 of the peak frequency, the lowest one
   (the fundamental) gives the period.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy import ndimage, signal
from scipy.interpolate import interp1d
from scipy.optimize import brentq

__all__ = [
    "OscillationResult",
    "DEFAULT_MIN_CYCLES",
    "analysis_window",
    "uniform_record",
    "running_median_trend",
    "fluctuation_field",
    "spectrum_2d",
    "tested_bins",
    "noise_floor",
    "significance_threshold",
    "detect_oscillation",
    "oscillation_from_dataset",
]

MIN_TESTED_BINS = 8
DEFAULT_MIN_CYCLES = 4


@dataclass(frozen=True)
class OscillationResult:
    """Outcome of ``detect_oscillation``.

    oscillating: strength >= threshold. period_rotations: period (rev) of the strongest peak
    (its fundamental), None when not oscillating. strength: peak-to-floor ratio S/B
    (dimensionless), None when the record is too short to test. threshold: K (dimensionless).
    frequency_per_rotation (cycles/rev) and wavenumber_per_m (|k| of the strongest 2-D cell at
    that frequency, cycles/m) of the peak. n_samples: samples in the tested record.
    n_tests: number of tested frequency bins. window_from_rev, window_to_rev: the analysed
    window (rev). min_cycles: cycles required inside it.
    """

    oscillating: bool
    period_rotations: float | None
    strength: float | None
    threshold: float | None
    frequency_per_rotation: float | None
    wavenumber_per_m: float | None
    n_samples: int
    n_tests: int
    window_from_rev: float | None = None
    window_to_rev: float | None = None
    min_cycles: int = DEFAULT_MIN_CYCLES

    def as_dict(self) -> dict:
        return asdict(self)


def analysis_window(rotation, window=None, transient_fraction: float = 0.2) -> tuple[float, float]:
    """The analysed window (from_rev, to_rev) in revolutions.

    ``window`` = (from_rev, to_rev), either may be None (record start / end); default: the
    record after its first ``transient_fraction`` of the revolutions. Raises ValueError naming
    the value and the allowed range when the window is empty or outside the record.
    """
    rotation = np.asarray(rotation, dtype=float)
    if rotation.size == 0:
        raise ValueError("empty record: no samples")
    r0, r1 = float(np.min(rotation)), float(np.max(rotation))
    if window is None:
        if not 0 <= transient_fraction < 1:
            raise ValueError(f"transient_fraction = {transient_fraction!r}; allowed: 0 <= value < 1")
        return r0 + transient_fraction * (r1 - r0), r1
    lo, hi = window
    lo = r0 if lo is None else float(lo)
    hi = r1 if hi is None else float(hi)
    if not (np.isfinite(lo) and np.isfinite(hi)) or hi <= lo:
        raise ValueError(f"window = ({lo!r}, {hi!r}) rev: need from < to (finite revolutions)")
    if lo >= r1 or hi <= r0:
        raise ValueError(f"window = ({lo!r}, {hi!r}) rev lies outside the record; allowed: {r0:g} to {r1:g} rev")
    return max(lo, r0), min(hi, r1)


def uniform_record(cs, rotation, transient_fraction: float = 0.2, window=None):
    """Samples inside the analysis window on a uniform grid in revolutions.

    ``cs`` (n_t, n_z) small beads per slice, ``rotation`` (n_t,) in rev; ``window`` and
    ``transient_fraction`` as in ``analysis_window``. Returns (field (m, n_z) float, step in
    rev). Non-uniform sampling (relative spread of the steps > 1e-3) is linearly interpolated
    onto the median step.
    """
    cs = np.asarray(cs, dtype=float)
    rotation = np.asarray(rotation, dtype=float)
    if cs.ndim != 2 or cs.shape[0] != rotation.size:
        raise ValueError("cs must be (time, z) with one row per rotation sample")
    order = np.argsort(rotation, kind="stable")
    cs, rotation = cs[order], rotation[order]
    if rotation.size < 2:
        return cs, float("nan")
    lo, hi = analysis_window(rotation, window, transient_fraction)
    eps = 1e-9 * max(1.0, abs(hi))
    keep = (rotation >= lo - eps) & (rotation <= hi + eps)
    x, r = cs[keep], rotation[keep]
    if r.size < 2:
        return x, float("nan")
    steps = np.diff(r)
    step = float(np.median(steps))
    if step <= 0:
        raise ValueError("rotation must increase")
    if np.max(np.abs(steps - step)) > 1e-3 * step:
        grid = r[0] + step * np.arange(int(np.floor((r[-1] - r[0]) / step + 1e-9)) + 1)
        x = interp1d(r, x, axis=0)(grid)
    return x, step


def running_median_trend(x, width: int) -> np.ndarray:
    """Per-column centred running median in time (axis 0) over ``width`` samples (made odd).

    The record is extended at both ends by its first and last rows (``mode="nearest"``), so a
    monotone column is reproduced exactly, ends included: the median of a monotone window is its
    centre. The same as ``ndimage.median_filter(x, size=(width, 1), mode="nearest")``, column by
    column: scipy's one-dimensional filter is an order of magnitude faster than the n-d one.
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    width = int(max(1, min(width, 2 * n - 1)))
    width += 1 - width % 2
    return np.apply_along_axis(ndimage.median_filter, 0, x, size=width, mode="nearest")


def fluctuation_field(x, min_cycles: int = DEFAULT_MIN_CYCLES) -> np.ndarray:
    """The field whose spectrum is tested (same units as ``x``, (n_t, n_z)).

    ``x`` minus a per-slice running median of width 2 n_t / min_cycles (twice the longest tested
    period), minus the mean over slices at each time (the k = 0 mode), times a periodic Hann
    window.
    """
    x = np.asarray(x, dtype=float)
    y = x - running_median_trend(x, int(round(2 * x.shape[0] / max(1, min_cycles))))
    if y.shape[1] > 1:
        y = y - y.mean(axis=1, keepdims=True)
    return y * signal.windows.hann(x.shape[0], sym=False)[:, None]


def spectrum_2d(y, step_rotations: float, slice_width_m: float = 1.0):
    """2-D power spectrum of a (time, z) field.

    Returns (P, f, k): P (n_f, n_z) = |FFT over z of the rFFT over time|^2 (counts^2, arbitrary
    normalisation), f (n_f,) in cycles per revolution, k (n_z,) in cycles per metre.
    """
    y = np.asarray(y, dtype=float)
    spec = np.fft.fft(np.fft.rfft(y, axis=0), axis=1)
    power = spec.real**2 + spec.imag**2
    f = np.fft.rfftfreq(y.shape[0], d=step_rotations)
    k = np.fft.fftfreq(y.shape[1], d=slice_width_m)
    return power, f, k


def tested_bins(n_samples: int, min_cycles: int = DEFAULT_MIN_CYCLES) -> np.ndarray:
    """Indices j of the rFFT bins tested: j >= min_cycles cycles in the record, period n/j > 2 samples."""
    j = np.arange(n_samples // 2 + 1)
    return j[(j >= max(1, int(min_cycles))) & (2 * j < n_samples)]


def _l1_polyfit(a, y, n_iter: int = 100) -> np.ndarray:
    """Least-absolute-deviation fit (median regression) y ~ a @ beta by iteratively reweighted LS."""
    beta = np.linalg.lstsq(a, y, rcond=None)[0]
    for _ in range(n_iter):
        r = y - a @ beta
        sw = 1.0 / np.sqrt(np.maximum(np.abs(r), 1e-6))
        new = np.linalg.lstsq(a * sw[:, None], y * sw, rcond=None)[0]
        done = bool(np.all(np.abs(new - beta) <= 1e-9))
        beta = new
        if done:
            break
    return beta


def _floor_degree(n_bins: int) -> int:
    """Degree of the log-log background polynomial: 2 with >= 40 bins, 1 with >= 16, else 0."""
    return 2 if n_bins >= 40 else 1 if n_bins >= 16 else 0


def _design(f) -> np.ndarray:
    """Design matrix of the background fit: powers of standardised log f (degree _floor_degree)."""
    u = np.log(np.asarray(f, dtype=float))
    u = (u - u.mean()) / (u.std() if u.std() > 0 else 1.0)
    return np.vander(u, _floor_degree(u.size) + 1)


def noise_floor(f, s):
    """Median background of a spectrum, and the leverage of each bin in its fit.

    exp of a least-absolute-deviation (median) fit of log s against a polynomial in log f
    (degree ``_floor_degree``: 2 with >= 40 bins, 1 with >= 16, else 0, the plain median).
    ``f`` > 0 (cycles/rev), ``s`` > 0. Returns (floor at every f in units of s, leverage
    h_i = a_i^T (A^T A)^-1 a_i, the diagonal of the hat matrix).
    """
    a = _design(f)
    beta = _l1_polyfit(a, np.log(np.asarray(s, dtype=float)))
    leverage = np.einsum("ij,jk,ik->i", a, np.linalg.pinv(a.T @ a), a)
    return np.exp(a @ beta), leverage


FLOOR_EXTRA_LOW = 2  # untested bins below the tested range that the floor fit includes
# Probabilists' Gauss-Hermite rule for expectations over a standard normal variable.
_GH_X, _GH_W = np.polynomial.hermite_e.hermegauss(48)
_GH_W = _GH_W / np.sqrt(2.0 * np.pi)
# Asymptotic variance factor of a median (LAD) fit of log chi^2_2 / 2 data: 1 / (4 g(m)^2), with
# g(m) = ln(2) / 2 the density of log E (E ~ Exp(1)) at its median.
LAD_VARIANCE_FACTOR = 1.0 / (4.0 * (np.log(2.0) / 2.0) ** 2)


def significance_threshold(leverage, alpha: float = 0.01) -> float:
    """Peak-to-floor ratio K exceeded anywhere among the tested bins with probability ~alpha under noise.

    Worst case for the noise: S / median ~ Exp(1) / ln 2 in every bin (two degrees of freedom,
    the least concentrated spectrum), so P(S / median > K) = 2^-K. The fitted log-floor is in
    error by eps_i ~ N(0, c h_i) (c = LAD_VARIANCE_FACTOR, h_i the bin's leverage: asymptotic
    theory of median regression), so P(S_i / floor_i > K) = E[2^(-K exp(eps_i))] (Gauss-Hermite
    quadrature). K solves sum_i P_i(K) = alpha (scipy.optimize.brentq): a union bound on the
    family-wise false-alarm probability. Without fit error K = log2(n_tests / alpha).
    """
    sigma = np.sqrt(LAD_VARIANCE_FACTOR * np.clip(np.asarray(leverage, dtype=float), 0.0, None))[:, None]

    def excess(k: float) -> float:
        return float(np.sum(_GH_W * np.exp2(-k * np.exp(sigma * _GH_X)))) - float(alpha)

    return float(brentq(excess, 1e-3, 1e6))


def _refine(log_s, j: int, lo: int, hi: int) -> float:
    """Sub-bin offset of a peak by a parabola through log power at j-1, j, j+1."""
    if j - 1 < lo or j + 1 > hi:
        return 0.0
    a, b, c = log_s[j - 1], log_s[j], log_s[j + 1]
    den = a - 2.0 * b + c
    if not np.isfinite(den) or den >= 0:
        return 0.0
    return float(np.clip(0.5 * (a - c) / den, -0.5, 0.5))


def detect_oscillation(
    cs,
    rotation,
    z=None,
    transient_fraction: float = 0.2,
    alpha: float = 0.01,
    window=None,
    min_cycles: int = DEFAULT_MIN_CYCLES,
) -> OscillationResult:
    """Detect oscillating bands in a space-time field (module docstring gives the method).

    Parameters
    ----------
    cs : (n_t, n_z) small beads per slice.
    rotation : (n_t,) revolutions (rev).
    z : (n_z,) slice centres (m), only for the reported wavenumber (default 1 m spacing).
    transient_fraction : fraction of the revolutions skipped at the start (0.2) when no window.
    alpha : family-wise false-alarm probability (worst case) that sets the threshold K.
    window : (from_rev, to_rev) analysed window in revolutions (None: after the transient).
    min_cycles : full cycles the window must hold at the longest tested period (4).
    """
    if int(min_cycles) < 1:
        raise ValueError(f"min_cycles = {min_cycles!r}; allowed: integer >= 1")
    rotation = np.asarray(rotation, dtype=float)
    lo, hi = analysis_window(rotation, window, transient_fraction) if rotation.size else (None, None)
    x, step = uniform_record(cs, rotation, transient_fraction, window)
    n_t, n_z = x.shape
    bins = tested_bins(n_t, min_cycles)
    meta = dict(window_from_rev=lo, window_to_rev=hi, min_cycles=int(min_cycles))
    none = OscillationResult(False, None, None, None, None, None, int(n_t), int(bins.size), **meta)
    if bins.size < MIN_TESTED_BINS or not np.isfinite(step):
        return none
    y = fluctuation_field(x, min_cycles)
    scale = np.abs(x).mean() + 1.0
    if np.sqrt(np.mean(y**2)) <= 1e-9 * scale:  # no fluctuation at all: nothing to detect
        return OscillationResult(False, None, 0.0, None, None, None, int(n_t), int(bins.size), **meta)
    dz = float(np.median(np.diff(z))) if z is not None and len(z) > 1 else 1.0
    power, f, k = spectrum_2d(y, step, dz)
    s = power.sum(axis=1) / n_z
    s_t = np.maximum(s[bins], 1e-300 + 1e-30 * s[bins].max())
    # the floor is fitted over the tested bins and up to FLOOR_EXTRA_LOW bins below them, so that
    # the lowest tested bins are not at the end of the fitted range
    fbins = np.arange(max(1, int(bins[0]) - FLOOR_EXTRA_LOW), int(bins[-1]) + 1)
    off = int(bins[0] - fbins[0])
    s_f = np.maximum(s[fbins], 1e-300 + 1e-30 * s[bins].max())
    background, leverage = noise_floor(f[fbins], s_f)
    background, leverage = background[off:], leverage[off:]
    threshold = significance_threshold(leverage, alpha)
    ratio = s_t / background
    # only local maxima of S count: power piled up towards the lowest bins (slow evolution) is a
    # slope, not a peak
    left = s[bins - 1]
    right = s[np.minimum(bins + 1, s.size - 1)]
    ratio = np.where((s[bins] >= left) & (s[bins] >= right), ratio, 0.0)
    best = int(np.argmax(ratio))
    strength = float(ratio[best])
    if strength < threshold:
        return OscillationResult(False, None, strength, threshold, None, None, int(n_t), int(bins.size), **meta)
    # fundamental: a significant bin near 1/3 or 1/2 of the peak frequency takes over
    peak = best
    for m in (3, 2):
        near = np.flatnonzero((np.abs(bins - bins[best] / m) <= 1.0) & (ratio >= threshold))
        if near.size:
            peak = int(near[np.argmax(ratio[near])])
            break
    j = int(bins[peak])
    log_s = np.full(s.shape, -np.inf)
    log_s[bins] = np.log(s_t)
    offset = _refine(log_s, j, int(bins[0]), int(bins[-1]))
    freq = (j + offset) / (n_t * step)  # cycles per revolution
    kk = float(abs(k[int(np.argmax(power[j]))]))
    return OscillationResult(True, float(1.0 / freq), strength, threshold, float(freq), kk, int(n_t),
                             int(bins.size), **meta)


def oscillation_from_dataset(ds, transient_fraction: float = 0.2, alpha: float = 0.01, window=None,
                             min_cycles: int = DEFAULT_MIN_CYCLES) -> OscillationResult:
    """``detect_oscillation`` on the cs(time, z) of a run Dataset (docs/schema.md)."""
    return detect_oscillation(
        ds["cs"].transpose("time", "z").values,
        ds["rotation"].values,
        ds["z"].values,
        transient_fraction=transient_fraction,
        alpha=alpha,
        window=window,
        min_cycles=min_cycles,
    )
