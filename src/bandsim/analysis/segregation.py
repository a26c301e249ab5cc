"""Axial segregation function Delta_seg of Taberlet, Losert & Richard (2004).

The paper defines

    Delta_seg(t) = (1/l) * integral_0^l |c_s(z, t) - cbar_s| / cbar_s dz,

with c_s(z, t) the number of small beads per unit length along the drum axis and
cbar_s = N_s / l. It is 0 for a mixed bed and 1 for pure bands (no radial core) when the
S-bands fill half of the drum length (equal total volumes of S and L at equal packing);
in general a pure-band state gives 2 (1 - f_S), f_S the fraction of the length covered by S.

Everything here works on the slice grid of a run file (docs/schema.md): ``cs`` is the
number of small beads per slice, ``z`` the slice centres in m, ``drum_length`` in m.
The slice edges are the midpoints between neighbouring centres, closed by 0 and
``drum_length``; c_s is piecewise constant on the slices, so the integral is an exact sum.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.special import gammaln

__all__ = [
    "slice_edges",
    "range_weights",
    "delta_seg",
    "delta_seg_halves",
    "binomial_mean_abs_deviation",
    "delta_seg_mixed",
    "delta_seg_series",
]


def slice_edges(z, drum_length: float) -> np.ndarray:
    """Slice edges (m) from slice centres ``z`` (m) and the drum length (m).

    Inner edges are the midpoints between neighbouring centres; the outer edges are the end
    caps at 0 and ``drum_length``. Returns an array of ``len(z) + 1`` increasing edges.
    """
    z = np.asarray(z, dtype=float)
    if z.ndim != 1 or z.size == 0:
        raise ValueError("z must be a non-empty 1-D array of slice centres (m)")
    inner = 0.5 * (z[1:] + z[:-1])
    edges = np.concatenate([[0.0], inner, [float(drum_length)]])
    if np.any(np.diff(edges) <= 0):
        raise ValueError("slice centres must increase strictly inside [0, drum_length]")
    return edges


def range_weights(edges: np.ndarray, z_range=None) -> np.ndarray:
    """Fraction (0..1) of each slice [edges[i], edges[i+1]] that lies inside ``z_range`` (m).

    ``z_range=None`` means the whole drum, so every weight is 1.
    """
    edges = np.asarray(edges, dtype=float)
    if z_range is None:
        return np.ones(edges.size - 1)
    lo, hi = (float(v) for v in z_range)
    if not hi > lo:
        raise ValueError(f"z_range must be (z_min, z_max) with z_max > z_min, got {z_range!r}")
    overlap = np.minimum(edges[1:], hi) - np.maximum(edges[:-1], lo)
    return np.clip(overlap, 0.0, None) / np.diff(edges)


# how a partial Delta_seg is normalised: by the length of its range, or by l as the paper writes it
NORMALISATIONS = ("range", "paper")


def delta_seg(cs, z, drum_length: float, z_range=None, normalise: str = "range"):
    """Segregation function Delta_seg (dimensionless) on the slice grid.

    Parameters
    ----------
    cs : array (..., n_z)
        Small beads per slice (count); the last axis is z. A 2-D (time, z) array gives one
        value per time.
    z : array (n_z,)
        Slice centres (m).
    drum_length : float
        Drum length l (m).
    z_range : (z_min, z_max) in m, optional
        Integrate only over this interval (partial functions). The mean concentration is the
        same as for the whole drum, cbar_s = N_s / l with N_s the total small-bead count at
        that time, but the integral is divided by the interval length (z_max - z_min) rather
        than by l (``normalise="range"``), so that a half made of pure bands covering half of
        it gives about 1 too: then Delta_seg = (Delta_left + Delta_right) / 2 exactly.
    normalise : "range" or "paper" (NORMALISATIONS)
        Divide the integral by the length of ``z_range`` ("range", the half-normalised partial
        functions) or by the drum length l ("paper": the paper's literal "same definition",
        keeping 1/l, so that Delta_left + Delta_right = Delta_seg).

    Returns
    -------
    float or ndarray
        Delta_seg per time (NaN where N_s = 0).
    """
    cs = np.asarray(cs, dtype=float)
    edges = slice_edges(z, drum_length)
    if cs.shape[-1] != edges.size - 1:
        raise ValueError(f"cs has {cs.shape[-1]} slices on its last axis but z has {edges.size - 1}")
    width = np.diff(edges)  # m
    length = edges[-1] - edges[0]  # m
    weights = range_weights(edges, z_range)
    range_length = float(np.sum(weights * width))
    if range_length <= 0:
        raise ValueError(f"z_range {z_range!r} does not overlap the drum [0, {drum_length}] m")
    _check_normalise(normalise)
    if normalise == "paper":
        range_length = length
    n_small = cs.sum(axis=-1, keepdims=True)  # beads
    with np.errstate(invalid="ignore", divide="ignore"):
        cbar = n_small / length  # beads / m
        c = cs / width  # beads / m
        integrand = np.abs(c - cbar) / cbar
        out = np.sum(integrand * weights * width, axis=-1) / range_length
    return float(out) if out.ndim == 0 else out


def _check_normalise(normalise: str) -> None:
    if normalise not in NORMALISATIONS:
        raise ValueError(f"normalise = {normalise!r}; allowed: "
                         + ", ".join(repr(n) for n in NORMALISATIONS))


def delta_seg_halves(cs, z, drum_length: float, normalise: str = "range"):
    """Partial functions (Delta_left, Delta_right) over [0, l/2] and [l/2, l] (see delta_seg).

    normalise "range": divided by l/2 (mean of the two = Delta_seg; the keys delta_seg_left,
    delta_seg_right); "paper": the paper's literal reading, divided by l (sum of the two =
    Delta_seg; the keys delta_seg_left_paper, delta_seg_right_paper).
    """
    _check_normalise(normalise)
    half = 0.5 * float(drum_length)
    return (
        delta_seg(cs, z, drum_length, z_range=(0.0, half), normalise=normalise),
        delta_seg(cs, z, drum_length, z_range=(half, float(drum_length)), normalise=normalise),
    )


def binomial_mean_abs_deviation(n, p):
    """Exact E|X - n p| (beads) for X ~ Binomial(n, p) (de Moivre's closed form).

    E|X - np| = 2 v C(n, v) p^v (1 - p)^(n - v + 1), v = floor(n p) + 1, evaluated in logs
    (scipy.special.gammaln) so that it holds for n up to millions. Vectorised over p.
    """
    n = int(n)
    p = np.asarray(p, dtype=float)
    out = np.zeros_like(p)
    ok = (p > 0) & (p < 1) & (n > 0)
    if np.any(ok):
        pp = p[ok]
        v = np.floor(n * pp) + 1.0
        log_binom = gammaln(n + 1.0) - gammaln(v + 1.0) - gammaln(n - v + 1.0)
        out[ok] = 2.0 * v * np.exp(log_binom + v * np.log(pp) + (n - v + 1.0) * np.log1p(-pp))
    return float(out) if out.ndim == 0 else out


def delta_seg_mixed(n_small: int, n_slices: int, drum_length: float = 1.0, z_range=None, z=None) -> float:
    """Expected Delta_seg (dimensionless) of a random placement: the finite-count noise floor.

    ``n_small`` small beads are placed independently and uniformly along the drum, so the count
    in slice i is Binomial(n_small, w_i / l) (the slice counts jointly are multinomial). Since
    Delta_seg = sum_i f_i |X_i - N_s w_i / l| * l / (N_s L_range) is linear in the |.| terms,
    its expectation is exact: the sum of the binomial mean absolute deviations (no Monte
    Carlo). ``drum_length`` (m) and ``z`` (slice centres, m; default uniform slices) only
    matter for partial ranges ``z_range`` (m) or unequal slices. The normalisation by N_s is
    taken as fixed (it is: the multinomial total is n_small).
    """
    n_small = int(n_small)
    n_slices = int(n_slices)
    if n_slices < 1:
        raise ValueError("n_slices must be >= 1")
    if n_small <= 0:
        return float("nan")
    if z is None:
        edges = np.linspace(0.0, float(drum_length), n_slices + 1)
    else:
        edges = slice_edges(z, drum_length)
        if edges.size - 1 != n_slices:
            raise ValueError("len(z) must equal n_slices")
    width = np.diff(edges)
    length = edges[-1] - edges[0]
    weights = range_weights(edges, z_range)
    range_length = float(np.sum(weights * width))
    mad = binomial_mean_abs_deviation(n_small, width / length)  # beads per slice
    return float(np.sum(weights * mad) * length / (n_small * range_length))


def delta_seg_series(ds) -> pd.DataFrame:
    """Delta_seg, Delta_left, Delta_right per sample of a run Dataset (docs/schema.md).

    Returns a DataFrame with columns rotation (rev), time_s (s), delta_seg, delta_seg_left,
    delta_seg_right (divided by l/2: their mean is delta_seg) and delta_seg_left_paper,
    delta_seg_right_paper (the paper's literal partial functions, 1/l: they add up to
    delta_seg); all dimensionless.
    """
    cs = ds["cs"].transpose("time", "z").values
    z = ds["z"].values
    length = float(ds.attrs["drum_length"])
    left, right = delta_seg_halves(cs, z, length, "range")
    left_p, right_p = delta_seg_halves(cs, z, length, "paper")
    return pd.DataFrame(
        {
            "rotation": np.asarray(ds["rotation"].values, dtype=float),
            "time_s": np.asarray(ds["time"].values, dtype=float),
            "delta_seg": np.atleast_1d(delta_seg(cs, z, length)),
            "delta_seg_left": np.atleast_1d(left),
            "delta_seg_right": np.atleast_1d(right),
            "delta_seg_left_paper": np.atleast_1d(left_p),
            "delta_seg_right_paper": np.atleast_1d(right_p),
        }
    )
