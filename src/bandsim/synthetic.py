"""Synthetic run files: band fields c_s(z, t) in the run-file schema (docs/schema.md), with known answers.

One generator serves the tests, ``benchmarks/analysis_rates.py`` and
``benchmarks/detectable_amplitude.py``. It imports nothing from the engine or the analysis.

Band patterns are band boundaries along z (m) for every sample: an array (n_time, n_bands + 1)
from 0 to the drum length; species alternate from ``s_first``. The expected number of small
beads in a slice is proportional to the fraction of the slice covered by S-bands (pure bands;
``core_fraction`` adds a radial core of that relative density inside L-bands), blended with a
uniform mixture by the segregation contrast a (0 mixed, 1 the bands), optionally restricted to
where a small bead's centre can lie ([R_S, l - R_S]: the excluded volume at the caps), and scaled
to ``n_small``; large beads fill the complement. Counts are Poisson draws, the rounded
expectation, one frozen multinomial snapshot, or Gaussian noise correlated in time.

Sections: slices and counts; scenarios with known answers (still, moving, breathing, growing,
stepping and merging bands); random patterns at a study's size with the non-oscillating
evolutions a detector must not flag and band edges moving as sinusoids or as narrow-band random
processes (``edge_motion``); bead positions for schema version 2 (radial profiles, cap
histograms, particle snapshots).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy import signal

ROTATION_RATE = 0.5  # rev/s, as in the paper
DRUM_LENGTH = 0.40  # m, runs B and C
N_SLICES = 80  # slices of 5 mm
N_SMALL = 16_000
N_LARGE = 2_000  # N_S = 8 N_L
R_S = 2.4e-3  # m, the paper's small-bead radius
R_L = 4.8e-3  # m, the paper's large-bead radius


# ---- slices and counts -------------------------------------------------------------------------


def slice_grid(drum_length: float = DRUM_LENGTH, n_slices: int = N_SLICES):
    """(edges, centres) of uniform slices covering [0, drum_length] (m)."""
    edges = np.linspace(0.0, drum_length, n_slices + 1)
    return edges, 0.5 * (edges[1:] + edges[:-1])


def s_cover(boundaries, edges, s_first: bool = True) -> np.ndarray:
    """Fraction (0..1) of each slice covered by S-bands, per sample: (n_time, n_slices).

    ``boundaries`` (n_time, n_bands + 1) in m, from 0 to the drum length (a band whose right
    edge has crossed its left one is empty).
    """
    boundaries = np.atleast_2d(np.asarray(boundaries, dtype=float))
    lo_e, hi_e = edges[:-1][None, :], edges[1:][None, :]
    cover = np.zeros((boundaries.shape[0], edges.size - 1))
    first = 0 if s_first else 1
    for b in range(first, boundaries.shape[1] - 1, 2):
        lo = boundaries[:, b : b + 1]
        hi = np.maximum(boundaries[:, b + 1 : b + 2], lo)
        cover += np.clip(np.minimum(hi_e, hi) - np.maximum(lo_e, lo), 0.0, None)
    return cover / np.diff(edges)[None, :]


def accessible_fraction(edges, r_small: float) -> np.ndarray:
    """Fraction of each slice inside [R_S, l - R_S], where a small bead's centre can lie."""
    length = edges[-1]
    acc = np.clip(np.minimum(edges[1:], length - r_small) - np.maximum(edges[:-1], r_small), 0.0, None)
    return acc / np.diff(edges)


def expected_counts(cover, n_small=N_SMALL, contrast=1.0, core_fraction=0.0, accessible=None) -> np.ndarray:
    """Expected small beads per slice (n_time, n_slices) from the S coverage: mixed (1 - a) plus
    banded a (a = ``contrast``, per sample or scalar), times the ``accessible`` fraction of each
    slice (None: all of it), normalised to n_small at every sample."""
    cover = np.atleast_2d(cover)
    a = np.broadcast_to(np.asarray(contrast, dtype=float), (cover.shape[0],))[:, None]
    dens = (1.0 - a) + a * (cover + core_fraction * (1.0 - cover))
    if accessible is not None:
        dens = dens * np.asarray(accessible, dtype=float)[None, :]
    return n_small * dens / dens.sum(axis=1, keepdims=True)


def draw_counts(rng, expected, noise: str = "poisson", tau_rev: float = 1.0, step: float = 0.1) -> np.ndarray:
    """Counts around ``expected`` (n_time, n_slices): "poisson" (independent per sample), "none"
    (the rounded expectation), "frozen" (one multinomial snapshot for every sample: a bed that does
    not rearrange) or "ar1" (Gaussian with the Poisson variance and an exponential time
    correlation of ``tau_rev`` revolutions, samples ``step`` rev apart)."""
    expected = np.asarray(expected, dtype=float)
    if noise == "poisson":
        return rng.poisson(expected)
    if noise == "none":
        return np.rint(expected)
    if noise == "frozen":
        total = int(round(expected[0].sum()))
        snap = rng.multinomial(total, expected[0] / expected[0].sum())
        return np.broadcast_to(snap, expected.shape).copy()
    if noise == "ar1":
        rho = np.exp(-step / tau_rev)
        e = np.empty_like(expected)
        e[0] = rng.standard_normal(expected.shape[1])
        kicks = rng.standard_normal(expected.shape) * np.sqrt(1.0 - rho**2)
        for i in range(1, expected.shape[0]):
            e[i] = rho * e[i - 1] + kicks[i]
        return np.clip(np.rint(expected + np.sqrt(expected) * e), 0, None)
    raise ValueError(f"noise = {noise!r}; allowed: 'poisson', 'none', 'frozen', 'ar1'")


def counts_from_cover(cover, n_small=N_SMALL, n_large=N_LARGE, core_fraction=0.0, noise="poisson", rng=None,
                      contrast=1.0):
    """(cs, cl) int32 counts per slice from S coverage (module docstring; no excluded volume).
    ``contrast`` (per sample or scalar, 0..1) blends the band pattern with a uniform mixture."""
    rng = np.random.default_rng(rng)
    a = np.broadcast_to(np.asarray(contrast, dtype=float), (cover.shape[0],))[:, None]
    exp_s = expected_counts(cover, n_small, contrast, core_fraction)
    dens_l = (1.0 - a) + a * (1.0 - cover)
    exp_l = n_large * dens_l / np.maximum(dens_l.sum(axis=1, keepdims=True), 1e-300)
    if noise == "poisson":
        return rng.poisson(exp_s).astype(np.int32), rng.poisson(exp_l).astype(np.int32)
    if noise == "none":
        return np.rint(exp_s).astype(np.int32), np.rint(exp_l).astype(np.int32)
    raise ValueError(f"noise = {noise!r}; allowed: 'poisson', 'none'")


def equal_boundaries(n_bands: int, drum_length: float = DRUM_LENGTH, n_time: int = 1) -> np.ndarray:
    """Boundaries of ``n_bands`` bands of equal width, repeated for n_time samples (m)."""
    return np.tile(np.linspace(0.0, drum_length, n_bands + 1), (n_time, 1))


def rotations(n_rev: float = 200.0, sample_every_rev: float = 0.5) -> np.ndarray:
    """Sample revolutions 0, step, ..., n_rev (rev)."""
    return sample_every_rev * np.arange(int(round(n_rev / sample_every_rev)) + 1)


def make_dataset(
    cs,
    cl=None,
    rotation=None,
    drum_length: float = DRUM_LENGTH,
    rotation_rate: float = ROTATION_RATE,
    n_small: int = N_SMALL,
    n_large: int = N_LARGE,
    mu_ss: float = 0.3,
    mu_ll: float = 0.6,
    seed: int = 1,
    extra_config: dict | None = None,
) -> xr.Dataset:
    """A run Dataset exactly as docs/schema.md (variables, coordinates, units, attributes)."""
    cs = np.asarray(cs, dtype=np.int32)
    n_time, n_slices = cs.shape
    cl = np.zeros_like(cs) if cl is None else np.asarray(cl, dtype=np.int32)
    rotation = np.arange(n_time) * 0.5 if rotation is None else np.asarray(rotation, dtype=float)
    _, z = slice_grid(drum_length, n_slices)
    sample_every = float(rotation[1] - rotation[0]) if n_time > 1 else 0.5
    config = {
        "drum_length": drum_length,
        "drum_radius": 0.096,
        "rotation_rate": rotation_rate,
        "n_small": int(n_small),
        "n_large": int(n_large),
        "mu_ss": mu_ss,
        "mu_ll": mu_ll,
        "mu_sl": 0.5 * (mu_ss + mu_ll),
        "mu_sw": 0.5,
        "mu_lw": 0.5,
        "seed": int(seed),
        "rotations": float(rotation[-1]),
        "sample_every_rev": sample_every,
        "slice_width": drum_length / n_slices,
        "filling_fraction": None,
    }
    config.update(extra_config or {})
    attrs = {k: ("none" if v is None else v) for k, v in config.items()}
    attrs.update(
        schema_version=1,
        bandsim_version="0.1.0",
        config_json=json.dumps(config),
        n_small=int(n_small),
        n_large=int(n_large),
        dt=3.98e-5,
        collision_time=1.195e-3,
        slice_width=drum_length / n_slices,
        wall_time_s=1.0,
        particle_steps_per_s=1.0e6,
        steps=int(round(rotation[-1] / rotation_rate / 3.98e-5)),
    )
    time = rotation / rotation_rate
    ds = xr.Dataset(
        data_vars={
            "cs": (("time", "z"), cs, {"units": "1", "long_name": "small beads per slice"}),
            "cl": (("time", "z"), cl, {"units": "1", "long_name": "large beads per slice"}),
            "kinetic_energy": (("time",), np.full(n_time, 1e-3), {"units": "J"}),
            "radial_segregation": (("time",), np.zeros(n_time), {"units": "1"}),
        },
        coords={
            "time": ("time", time, {"units": "s"}),
            "rotation": ("time", rotation, {"units": "1"}),
            "z": ("z", z, {"units": "m"}),
        },
        attrs=attrs,
    )
    return ds


# ---- scenarios with known answers -------------------------------------------------------------



def still_bands(n_bands=7, s_first=True, n_rev=100.0, noise="poisson", seed=0, core_fraction=0.0, **kw):
    """Still equal-width bands (default S L S L S L S: 4 S-bands, 3 L-bands, S at both walls)."""
    rot = rotations(n_rev)
    edges, _ = slice_grid(kw.get("drum_length", DRUM_LENGTH), kw.pop("n_slices", N_SLICES))
    bounds = equal_boundaries(n_bands, edges[-1], rot.size)
    cs, cl = counts_from_cover(s_cover(bounds, edges, s_first), core_fraction=core_fraction, noise=noise, rng=seed,
                               n_small=kw.get("n_small", N_SMALL), n_large=kw.get("n_large", N_LARGE))
    return make_dataset(cs, cl, rot, seed=seed, **kw)


def oscillating_positions(period_rev=8.0, amplitude_m=0.012, n_rev=200.0, seed=0, **kw):
    """S L S L S with both L-bands moving sideways at constant width, in antiphase (paper, run C)."""
    rot = rotations(n_rev)
    edges, _ = slice_grid()
    base = equal_boundaries(5, DRUM_LENGTH, rot.size)
    shift = amplitude_m * np.sin(2 * np.pi * rot / period_rev)
    bounds = base.copy()
    bounds[:, 1:3] += shift[:, None]  # first L-band [b1, b2] moves by +shift
    bounds[:, 3:5] -= shift[:, None]  # second L-band [b3, b4] moves by -shift (antiphase)
    cs, cl = counts_from_cover(s_cover(bounds, edges, True), rng=seed)
    return make_dataset(cs, cl, rot, seed=seed, **kw)


def oscillating_widths(period_rev=12.0, amplitude_m=0.008, n_rev=200.0, seed=0, antiphase=True, **kw):
    """L S L S L with both S-bands at fixed centres breathing (width oscillating by +-amplitude_m),
    in antiphase (default) or in phase."""
    rot = rotations(n_rev)
    edges, _ = slice_grid()
    base = equal_boundaries(5, DRUM_LENGTH, rot.size)
    half = 0.5 * amplitude_m * np.sin(2 * np.pi * rot / period_rev)
    sign = -1.0 if antiphase else 1.0
    bounds = base.copy()
    bounds[:, 1] -= half  # S-band [b1, b2] widens by 2*half about its centre
    bounds[:, 2] += half
    bounds[:, 3] -= sign * half  # S-band [b3, b4] narrows (antiphase) or widens too (in phase)
    bounds[:, 4] += sign * half
    cs, cl = counts_from_cover(s_cover(bounds, edges, False), rng=seed)
    return make_dataset(cs, cl, rot, seed=seed, **kw)


def evolving_bands(bounds_t, s_first=True, contrast=1.0, n_rev=200.0, sample_every_rev=0.5, seed=0,
                   core_fraction=0.0, **kw):
    """Poisson counts of a band pattern evolving in time: ``bounds_t`` (n_time, n_bands + 1) m (or
    one row for all samples) and ``contrast`` (n_time,) or scalar, on the default slices."""
    rot = rotations(n_rev, sample_every_rev)
    edges, _ = slice_grid()
    bounds_t = np.atleast_2d(np.asarray(bounds_t, dtype=float))
    if bounds_t.shape[0] == 1:
        bounds_t = np.repeat(bounds_t, rot.size, axis=0)
    contrast = contrast(rot) if callable(contrast) else contrast
    cs, cl = counts_from_cover(s_cover(bounds_t, edges, s_first), contrast=contrast, core_fraction=core_fraction,
                               rng=seed)
    return make_dataset(cs, cl, rot, seed=seed, **kw)


def growth_then_plateau(t_plateau=70.0, seed=0, **kw):
    """Still L S L S L whose contrast rises linearly from 0 to 1 until t_plateau (rev), then stays
    (the shape of the paper's Fig. 2: a rise, then a sharp plateau)."""
    return evolving_bands(equal_boundaries(5), s_first=False, contrast=lambda r: np.minimum(1.0, r / t_plateau),
                          seed=seed, **kw)


def contrast_step(t_step=120.0, before=0.5, seed=0, **kw):
    """Still L S L S L whose contrast jumps from ``before`` to 1 in one sample at t_step (rev)."""
    return evolving_bands(equal_boundaries(5), s_first=False, contrast=lambda r: np.where(r < t_step, before, 1.0),
                          seed=seed, **kw)


def merging(t_start=100.0, duration_rev=25.0, n_rev=200.0, seed=0, oscillation=None, sample_every_rev=0.5, **kw):
    """L S L S L in which the second S-band closes linearly between t_start and t_start +
    duration_rev (rev): the two right-hand L-bands merge (runs B/C: 3 L + 2 S, then 2 L + 1 S).
    ``oscillation`` = (period_rev, amplitude_m): the middle L-band also moves sideways at
    constant width, until the merging starts."""
    rot = rotations(n_rev, sample_every_rev)
    b = np.tile(equal_boundaries(5)[0], (rot.size, 1))
    centre, half = 0.5 * (b[0, 3] + b[0, 4]), 0.5 * (b[0, 4] - b[0, 3])
    shrink = np.clip((rot - t_start) / duration_rev, 0.0, 1.0)
    b[:, 3], b[:, 4] = centre - half * (1 - shrink), centre + half * (1 - shrink)
    if oscillation is not None:
        period, amp = oscillation
        d = amp * np.sin(2 * np.pi * rot / period) * (rot < t_start)
        b[:, 2] += d
        b[:, 3] = np.maximum(b[:, 3] + d, b[:, 2])
    return evolving_bands(b, s_first=False, n_rev=n_rev, sample_every_rev=sample_every_rev, seed=seed, **kw)


def mixed(n_rev=100.0, seed=0, n_small=N_SMALL, n_slices=N_SLICES, **kw):
    """Random (multinomial) placement of n_small beads over uniform slices at every sample."""
    rng = np.random.default_rng(seed)
    rot = rotations(n_rev)
    cs = rng.multinomial(n_small, np.full(n_slices, 1.0 / n_slices), size=rot.size)
    cl = rng.multinomial(N_LARGE, np.full(n_slices, 1.0 / n_slices), size=rot.size)
    return make_dataset(cs, cl, rot, n_small=n_small, seed=seed, **kw)


# ---- random patterns at a study's size ---------------------------------------------------------


@dataclass(frozen=True)
class Size:
    """A field's size: small beads, slices over the drum length (m), revolutions recorded (rev)
    and the sampling step (rev)."""

    name: str
    n_small: int
    n_slices: int
    n_rev: float
    step: float = 0.1
    drum_length: float = 0.40

    @property
    def slice_width(self) -> float:
        """Slice width (m)."""
        return self.drum_length / self.n_slices

    @property
    def rotation(self) -> np.ndarray:
        """Sample revolutions 0, step, ..., n_rev."""
        return self.step * np.arange(int(round(self.n_rev / self.step)) + 1)

    @property
    def edges(self) -> np.ndarray:
        return np.linspace(0.0, self.drum_length, self.n_slices + 1)

    @property
    def z(self) -> np.ndarray:
        """Slice centres (m)."""
        e = self.edges
        return 0.5 * (e[1:] + e[:-1])

    def label(self) -> str:
        return (f"{self.n_small:,} small beads, l = {100 * self.drum_length:g} cm ({self.n_slices} slices of "
                f"{1e3 * self.slice_width:.2f} mm), {self.n_rev:g} rev sampled every {self.step:g} rev")


def random_pattern(rng, size: Size, n_bands=None, min_width_slices: int = 3):
    """(boundaries (n_bands + 1,) m, s_first) of a random alternating band pattern.

    n_bands from {3, 5} on up to 42 slices and {3, 5, 7} above, unless given. Equal volumes of
    S and L at equal packing: the S-bands together cover half the drum, the L-bands the other
    half, each band at least ``min_width_slices`` wide; edges anywhere inside slices.
    """
    if n_bands is None:
        n_bands = int(rng.choice([3, 5] if size.n_slices <= 42 else [3, 5, 7]))
    s_first = bool(rng.integers(0, 2))
    species = np.array([(b % 2 == 0) == s_first for b in range(n_bands)])
    half = 0.5 * size.drum_length
    w_min = min_width_slices * size.slice_width
    widths = np.empty(n_bands)
    for sp in (True, False):
        k = int(np.sum(species == sp))
        if k * w_min > half:
            raise ValueError(f"{n_bands} bands of >= {min_width_slices} slices do not fit {size.n_slices} slices")
        widths[species == sp] = w_min + (half - k * w_min) * rng.dirichlet(np.ones(k))
    bounds = np.concatenate([[0.0], np.cumsum(widths)])
    bounds[-1] = size.drum_length
    return bounds, s_first


def size_counts(rng, size: Size, bounds_t, s_first: bool, contrast=1.0, core: float = 0.0,
                noise: str = "poisson") -> np.ndarray:
    """Small beads per slice (n_time, n_slices) of a band pattern at ``size``: excluded volume at
    the caps, ``noise`` as in ``draw_counts``."""
    exp = expected_counts(s_cover(bounds_t, size.edges, s_first), size.n_small, contrast, core,
                          accessible_fraction(size.edges, R_S))
    return draw_counts(rng, exp, noise, step=size.step)


def interior_bands(bounds, s_first: bool, species: str) -> list[int]:
    """Indices b of the interior bands [bounds[b], bounds[b+1]] of a species (any interior if none)."""
    n = len(bounds) - 1
    sp = ["S" if (b % 2 == 0) == s_first else "L" for b in range(n)]
    inner = [b for b in range(1, n - 1) if sp[b] == species]
    return inner or list(range(1, n - 1))


# The non-oscillating evolutions an oscillation call must not flag.
NULL_SCENARIOS = {
    "still": "still bands (radial core 0-0.5 of the S density inside L-bands)",
    "growing": "contrast rising over the whole record, a = 1 - exp(-t/tau), tau = 0.3-1 record",
    "plateauing": "contrast rising linearly to a sharp plateau at 30-80 % of the record (paper Fig. 2)",
    "stepped": "contrast jumping once (0.2-0.8 to 1) at 30-90 % of the record, within 0-10 % of it",
    "merging": "an interior S-band closing within 0.5 rev to half the record, from 30-80 % of it",
    "growth+merging": "growth to a plateau (10-40 %), then an S-band closing (50-80 %): runs B/C",
    "wandering": "every inner band edge doing a random walk (0.5 slice rms per 10 rev)",
    "correlated noise": "still bands with counting noise correlated over 1 rev (AR(1))",
}


def null_field(rng, size: Size, scenario: str):
    """(cs (n_time, n_slices), rotation (n_time,) rev) of one non-oscillating field of ``scenario``."""
    rot = size.rotation
    t = rot / size.n_rev  # 0..1 over the record
    n_bands = None
    if scenario in ("merging", "growth+merging"):
        n_bands = 5 if size.n_slices <= 42 else int(rng.choice([5, 7]))
    bounds, s_first = random_pattern(rng, size, n_bands)
    bounds_t = np.tile(bounds, (rot.size, 1))
    contrast = np.ones(rot.size)
    core = 0.0
    noise = "poisson"
    if scenario == "still":
        core = rng.uniform(0.0, 0.5)
    elif scenario == "growing":
        contrast = 1.0 - np.exp(-t / rng.uniform(0.3, 1.0))
    elif scenario == "plateauing":
        contrast = np.minimum(1.0, t / rng.uniform(0.3, 0.8))
    elif scenario == "stepped":
        a1, t_s, d = rng.uniform(0.2, 0.8), rng.uniform(0.3, 0.9), rng.uniform(0.0, 0.1)
        contrast = a1 + (1.0 - a1) * np.clip((t - t_s) / max(d, 1e-9), 0.0, 1.0)
    elif scenario in ("merging", "growth+merging"):
        if scenario == "growth+merging":
            contrast = np.minimum(1.0, t / rng.uniform(0.1, 0.4))
            t_m = rng.uniform(0.5, 0.8) * size.n_rev
        else:
            t_m = rng.uniform(0.3, 0.8) * size.n_rev
        b = int(rng.choice(interior_bands(bounds, s_first, "S")))
        centre, half = 0.5 * (bounds[b] + bounds[b + 1]), 0.5 * (bounds[b + 1] - bounds[b])
        shrink = np.clip((rot - t_m) / rng.uniform(0.5, 0.5 * size.n_rev), 0.0, 1.0)
        bounds_t[:, b] = centre - half * (1.0 - shrink)
        bounds_t[:, b + 1] = centre + half * (1.0 - shrink)
    elif scenario == "wandering":
        sigma = 0.5 * size.slice_width * np.sqrt(size.step / 10.0)  # 0.5 slice rms after 10 rev
        walk = np.cumsum(rng.normal(0.0, sigma, size=(rot.size, bounds.size - 2)), axis=0)
        bounds_t[:, 1:-1] += walk
        bounds_t[:, 1:-1] = np.clip(bounds_t[:, 1:-1], 0.0, size.drum_length)
        bounds_t = np.sort(bounds_t, axis=1)
    elif scenario == "correlated noise":
        noise = "ar1"
    else:
        raise ValueError(f"scenario = {scenario!r}; allowed: {', '.join(NULL_SCENARIOS)}")
    return size_counts(rng, size, bounds_t, s_first, contrast, core, noise), rot


def edge_motion(rng, rotation, period_rev: float, amplitude_m: float, quality=None) -> np.ndarray:
    """Displacement (m) of a band edge at each revolution of ``rotation`` (uniform steps).

    quality None: a sinusoid amplitude_m sin(2 pi t / T + phi), random phase. quality Q: a
    narrow-band Gaussian process, white noise through a resonator of centre frequency 1/T and
    bandwidth (1/T)/Q (``scipy.signal.iirpeak``: -3 dB points 1/T (1 +- 1/(2Q))), started long
    before the record (10 Q periods) so that it is stationary, scaled to the ensemble rms
    amplitude_m / sqrt(2) of the sinusoid (equal mean power): its amplitude and phase wander on
    a time scale of about Q T / pi, so a record of a few periods holds a few coherent cycles.
    """
    rotation = np.asarray(rotation, dtype=float)
    if quality is None:
        return amplitude_m * np.sin(2 * np.pi * rotation / period_rev + rng.uniform(0, 2 * np.pi))
    if not quality > 0:
        raise ValueError(f"quality = {quality!r}; allowed: > 0")
    step = float(rotation[1] - rotation[0])
    b, a = signal.iirpeak(1.0 / period_rev, float(quality), fs=1.0 / step)
    impulse = signal.lfilter(b, a, np.r_[1.0, np.zeros(int(round(50 * quality * period_rev / step)))])
    burn = int(round(10 * quality * period_rev / step))
    x = signal.lfilter(b, a, rng.standard_normal(burn + rotation.size))[burn:]
    return amplitude_m / np.sqrt(2.0) * x / np.sqrt(np.sum(impulse**2))


def oscillating_field(rng, size: Size, amplitude_m: float, period_rev: float, kind: str = "position",
                      quality=None, noise: str = "poisson"):
    """(cs, rotation) of still pure bands with one interior band oscillating (``edge_motion``).

    kind "position": both edges of an interior L-band move by d(t) (constant width); "width":
    the edges of an interior S-band move apart and together by d(t) each (fixed centre).
    ``quality`` None: sinusoid of amplitude ``amplitude_m``; Q: narrow-band random process of
    the same mean power. Random pattern and phase.
    """
    rot = size.rotation
    bounds, s_first = random_pattern(rng, size)
    b = int(rng.choice(interior_bands(bounds, s_first, "L" if kind == "position" else "S")))
    d = edge_motion(rng, rot, period_rev, amplitude_m, quality)
    bounds_t = np.tile(bounds, (rot.size, 1))
    if kind == "position":
        bounds_t[:, b] += d
        bounds_t[:, b + 1] += d
    elif kind == "width":
        bounds_t[:, b] -= d
        bounds_t[:, b + 1] += d
    else:
        raise ValueError(f"kind = {kind!r}; allowed: 'position', 'width'")
    return size_counts(rng, size, bounds_t, s_first, noise=noise), rot


# The motions the comparative test must see (bandsim.analysis.comparative_test), each of the
# interior bands of one kind, neighbours of that kind out of phase: "translation" moves the
# L-bands' centres at constant width (claim 5c), "breathing" the S-bands' widths at fixed centres,
# "width" the L-bands' widths at fixed centres.
BAND_MOTIONS = {
    "translation": ("L", "centre"),
    "breathing": ("S", "width"),
    "width": ("L", "width"),
}


def edge_jitter(rng, n_time: int, n_edges: int, rms_m: float, tau_rev: float = 1.0, step: float = 0.1):
    """(n_time, n_edges) independent AR(1) displacements (m) of rms ``rms_m``, correlated over
    ``tau_rev``: the broadband wandering of a real run's band edges (started stationary)."""
    phi = float(np.exp(-step / tau_rev))
    x = np.empty((n_time, n_edges))
    x[0] = rng.standard_normal(n_edges)
    innov = np.sqrt(1.0 - phi**2) * rng.standard_normal((n_time, n_edges))
    for t in range(1, n_time):
        x[t] = phi * x[t - 1] + innov[t]
    return rms_m * x


def moving_bands(rng, size: Size, motion: str | None, rms_m: float = 0.0, period_rev: float = 3.5,
                 quality: float = 3.0, n_bands: int = 7, jitter_m: float = 0.0, jitter_tau_rev: float = 1.0,
                 noise: str = "poisson"):
    """(cs, rotation) of ``n_bands`` equal pure bands, S first (7: three L-bands between four
    S-bands), whose interior bands of one kind move as ``BAND_MOTIONS[motion]`` says: each edge
    displaced by a narrow-band process (``edge_motion``, an AR(2) resonator of period
    ``period_rev`` and quality ``quality``) of rms ``rms_m`` (m), one independent draw per band
    with alternate signs (neighbours of the kind out of phase). ``motion`` None: bands at rest.
    ``jitter_m``: every inner edge also wanders independently (``edge_jitter``, rms in m)."""
    rot = size.rotation
    bounds = np.linspace(0.0, size.drum_length, n_bands + 1)
    bounds_t = np.tile(bounds, (rot.size, 1))
    if motion is not None and motion not in BAND_MOTIONS:
        raise ValueError(f"motion = {motion!r}; allowed: {', '.join(BAND_MOTIONS)} or None")
    if not (rms_m >= 0 and jitter_m >= 0):
        raise ValueError(f"rms_m = {rms_m!r}, jitter_m = {jitter_m!r}; allowed: >= 0 (m)")
    if jitter_m > 0:
        bounds_t[:, 1:-1] += edge_jitter(rng, rot.size, n_bands - 1, jitter_m, jitter_tau_rev, size.step)
    if motion is not None:
        species, what = BAND_MOTIONS[motion]
        for j, b in enumerate(interior_bands(bounds, True, species)):
            d = (-1) ** j * edge_motion(rng, rot, period_rev, np.sqrt(2.0) * rms_m, quality)
            bounds_t[:, b] += -d if what == "width" else d
            bounds_t[:, b + 1] += d
    inner = np.clip(bounds_t[:, 1:-1], 0.0, size.drum_length)
    bounds_t[:, 1:-1] = np.sort(inner, axis=1)  # edges never cross (a band shrinks to nothing)
    return size_counts(rng, size, bounds_t, True, noise=noise), rot


def field_dataset(cs, size: Size, **kw) -> xr.Dataset:
    """A run Dataset (``make_dataset``) of a field drawn at ``size``."""
    return make_dataset(cs, rotation=size.rotation, drum_length=size.drum_length, n_small=size.n_small,
                        n_large=size.n_small // 8, **kw)



# ---- schema version 2: bead positions, surface-gap histograms, radial profiles, snapshots ------
#
# ``particle_run`` places every bead explicitly at every sample (independent draws per sample):
# axial positions from the band pattern (S beads with density 1 in S-bands and core_fraction in
# L-bands; L beads in L-bands only), each centre inside [R, l - R] (the excluded volume at the
# caps); cross-section positions uniform in a disc of radius BED_RADIUS, except the small beads
# inside L-bands, which sit in a disc of core_radius_ratio * BED_RADIUS (a radial core: with
# uniform discs the mean distance from the centre is 2/3 of the radius, so the core index
# 1 - <r>_S / <r>_L in the L-bands is 1 - core_radius_ratio). Optional thin layers on the caps:
# "S" puts small beads in contact with the cap (surface gap below R_S / 8) and pushes the large
# beads out of contact; "L" the other way round. Everything the analysis reads is then computed
# from the positions as docs/schema.md (version 2) defines it.

BED_RADIUS = 0.03  # m, radius of the synthetic bed's cross-section


def _sample_in_bands(rng, n, bounds, in_band, lo, hi, grid_step=1e-4):
    """n axial positions (m) uniform over the union of bands flagged ``in_band`` within [lo, hi]
    plus, where ``in_band`` is a density per band (float), proportionally to it."""
    grid = np.arange(lo, hi, grid_step) + 0.5 * grid_step
    band = np.clip(np.searchsorted(bounds, grid, side="right") - 1, 0, len(in_band) - 1)
    w = np.asarray(in_band, dtype=float)[band]
    if w.sum() <= 0:
        w = np.ones_like(grid)
    cdf = np.cumsum(w) / w.sum()
    idx = np.searchsorted(cdf, rng.uniform(0, 1, size=n))
    return grid[np.clip(idx, 0, grid.size - 1)] + rng.uniform(-0.5, 0.5, size=n) * grid_step


def _disc(rng, n, radius):
    r = radius * np.sqrt(rng.uniform(0, 1, size=n))
    phi = rng.uniform(0, 2 * np.pi, size=n)
    return r * np.cos(phi), r * np.sin(phi)


def place_beads(rng, bounds, s_first=True, n_small=2000, n_large=250, drum_length=0.2, core_fraction=0.0,
                core_radius_ratio=1.0, cap_layer=(None, None), mixed=False):
    """(x, y, z, species) of one configuration (m; species 0 small, 1 large); module notes above.
    ``mixed``: both species uniform along the drum (the band pattern only sets the core)."""
    n_b = len(bounds) - 1
    is_s = np.array([(b % 2 == 0) == s_first for b in range(n_b)])
    dens_s = np.ones(n_b) if mixed else np.where(is_s, 1.0, core_fraction)
    dens_l = np.ones(n_b) if mixed else np.where(is_s, 0.0, 1.0)
    zs = _sample_in_bands(rng, n_small, bounds, dens_s, R_S, drum_length - R_S)
    zl = _sample_in_bands(rng, n_large, bounds, dens_l, R_L, drum_length - R_L)
    band_s = np.clip(np.searchsorted(bounds, zs, side="right") - 1, 0, n_b - 1)
    xs, ys = _disc(rng, n_small, BED_RADIUS)
    core = ~is_s[band_s]
    xs[core], ys[core] = _disc(rng, int(core.sum()), core_radius_ratio * BED_RADIUS)
    xl, yl = _disc(rng, n_large, BED_RADIUS)
    for cap, kind in enumerate(cap_layer):
        if kind is None:
            continue
        layer, other = (zs, zl) if kind == "S" else (zl, zs)
        r_layer, r_other = (R_S, R_L) if kind == "S" else (R_L, R_S)
        gap_layer = layer - r_layer if cap == 0 else drum_length - layer - r_layer
        gap_other = other - r_other if cap == 0 else drum_length - other - r_other
        # beads of the layer species within 3 R_S of the cap come into contact ...
        near = gap_layer < 3 * R_S
        new_gap = rng.uniform(0, R_S / 8, size=int(near.sum()))
        layer[near] = r_layer + new_gap if cap == 0 else drum_length - r_layer - new_gap
        # ... and the other species leaves the contact layer (pushed to a gap of R_S to 2 R_S)
        out = gap_other < R_S
        new_gap = rng.uniform(R_S, 2 * R_S, size=int(out.sum()))
        other[out] = r_other + new_gap if cap == 0 else drum_length - r_other - new_gap
    x = np.concatenate([xs, xl])
    y = np.concatenate([ys, yl])
    z = np.concatenate([zs, zl])
    species = np.concatenate([np.zeros(n_small, np.int8), np.ones(n_large, np.int8)])
    return x, y, z, species


def observe(x, y, z, species, edges, drum_length):
    """Everything schema v2 derives from one configuration: cs, cl (slice counts), r_mean_s,
    r_mean_l (m, NaN where absent), cap_cs, cap_cl (cap, gap) counts by surface gap."""
    n_z = edges.size - 1
    sl = np.clip(np.searchsorted(edges, z, side="right") - 1, 0, n_z - 1)
    small = species == 0
    cs = np.bincount(sl[small], minlength=n_z)
    cl = np.bincount(sl[~small], minlength=n_z)
    r_s, r_l = np.full(n_z, np.nan), np.full(n_z, np.nan)
    for i in range(n_z):
        here = sl == i
        if not here.any():
            continue
        cx, cy = x[here].mean(), y[here].mean()
        r = np.hypot(x - cx, y - cy)
        if (here & small).any():
            r_s[i] = r[here & small].mean()
        if (here & ~small).any():
            r_l[i] = r[here & ~small].mean()
    radius = np.where(small, R_S, R_L)
    gap_edges = np.arange(17) * (R_S / 4)  # 16 bins from 0 to 2 R_L
    caps_s, caps_l = np.zeros((2, 16), np.int32), np.zeros((2, 16), np.int32)
    for cap, g in enumerate((z - radius, drum_length - z - radius)):
        g = np.maximum(g, 0.0)  # pressed into the cap: first bin
        keep = g < gap_edges[-1]
        caps_s[cap] = np.histogram(g[keep & small], bins=gap_edges)[0]
        caps_l[cap] = np.histogram(g[keep & ~small], bins=gap_edges)[0]
    return cs, cl, r_s, r_l, caps_s, caps_l


def particle_run(bounds_t, s_first=True, n_small=2000, n_large=250, drum_length=0.2, n_slices=40, rotation=None,
                 core_fraction=0.0, core_radius_ratio=1.0, cap_layer=(None, None), seed=0, mixed=False, **kw):
    """A schema-v2 Dataset from explicit bead positions at every sample (module notes above).

    ``bounds_t``: (n_time, n_bands + 1) band boundaries (m) per sample, or one row for all;
    ``core_radius_ratio``: scalar or one value per sample.
    """
    rng = np.random.default_rng(seed)
    bounds_t = np.atleast_2d(np.asarray(bounds_t, dtype=float))
    rotation = rotations(50.0, 0.5) if rotation is None else np.asarray(rotation, dtype=float)
    if bounds_t.shape[0] == 1:
        bounds_t = np.repeat(bounds_t, rotation.size, axis=0)
    ratio = np.broadcast_to(np.asarray(core_radius_ratio, dtype=float), (rotation.size,))
    edges, _ = slice_grid(drum_length, n_slices)
    fields = [observe(*place_beads(rng, b, s_first, n_small, n_large, drum_length, core_fraction, q, cap_layer,
                                   mixed), edges, drum_length) for b, q in zip(bounds_t, ratio)]
    cs, cl, r_s, r_l, cap_s, cap_l = (np.stack(f) for f in zip(*fields))
    ds = make_dataset(cs, cl, rotation, drum_length=drum_length, n_small=n_small, n_large=n_large, **kw)
    return to_v2(ds, r_s, r_l, cap_s, cap_l)


def to_v2(ds, r_mean_s=None, r_mean_l=None, cap_cs=None, cap_cl=None):
    """Add the schema-v2 variables, coordinates and attributes to a make_dataset Dataset."""
    ds = ds.copy()
    n_t, n_z = ds["cs"].shape
    ds.attrs.update(schema_version=2, complete=1, stop_reason="", engine_digest="0" * 16, r_small=R_S,
                    r_large=R_L, Conventions="CF-1.10")
    if r_mean_s is not None:
        ds["r_mean_s"] = (("time", "z"), np.asarray(r_mean_s, float), {"units": "m"})
        ds["r_mean_l"] = (("time", "z"), np.asarray(r_mean_l, float), {"units": "m"})
    if cap_cs is not None:
        ds = ds.assign_coords(cap=("cap", np.array([0, 1], np.int32)),
                              gap=("gap", (np.arange(16) + 0.5) * R_S / 4, {"units": "m"}))
        ds["cap_cs"] = (("time", "cap", "gap"), np.asarray(cap_cs, np.int32), {"units": "1"})
        ds["cap_cl"] = (("time", "cap", "gap"), np.asarray(cap_cl, np.int32), {"units": "1"})
    return ds


def add_snapshots(ds, snapshot_rotation, positions, species, radius=None):
    """Add particle snapshots (schema v2) to a Dataset: positions (n_snap, n_grain, 3) in m."""
    positions = np.asarray(positions, np.float32)
    species = np.asarray(species, np.int8)
    radius = np.where(species == 0, R_S, R_L).astype(np.float32) if radius is None else radius
    rot = np.asarray(snapshot_rotation, float)
    ds = ds.assign_coords(snapshot_rotation=("snapshot", rot),
                          snapshot_time=("snapshot", rot / float(ds.attrs["rotation_rate"]), {"units": "s"}))
    ds["snapshot_position"] = (("snapshot", "grain", "xyz"), positions, {"units": "m"})
    ds["grain_species"] = (("grain",), species)
    ds["grain_radius"] = (("grain",), np.asarray(radius, np.float32), {"units": "m"})
    return ds


# A constructed merging with known answers: 42 cm drum, 84 slices of 5 mm. At t0 = 40 rev,
# seven bands of 6 cm, L0 S1 L2 S3 L4 S5 L6 (100 large grains per L-band, 200 small per S-band).
# At t1 = 110 rev, five bands: L0' [0, 6], S1' [6, 14], L24' [14, 26], S5' [26, 36], L6' [36, 42] cm.
# L-bands: L0 -> L0'; L2: 99 -> L24', 1 -> L0'; L4 -> L24'; L6 -> L6'.
# S-bands: S1 -> S1'; S3: 60 -> S1', 140 -> S5' (it disappears, 30 % left, 70 % right); S5 -> S5'.
MERGE_T0 = [(0, 6), (6, 12), (12, 18), (18, 24), (24, 30), (30, 36), (36, 42)]  # cm
MERGE_T1 = [(0, 6), (6, 14), (14, 26), (26, 36), (36, 42)]


def merging_snapshots():
    """The constructed merging above: a schema-v2 Dataset with snapshots at 40 and 110 rev."""
    rng = np.random.default_rng(31)
    length = 0.42
    species, start, end = [], [], []
    for band, dest in ((0, [(0, 100)]), (2, [(2, 99), (0, 1)]), (4, [(2, 100)]), (6, [(4, 100)])):
        for target, n in dest:
            species += [1] * n
            start += [band] * n
            end += [target] * n
    for band, dest in ((1, [(1, 200)]), (3, [(1, 60), (3, 140)]), (5, [(3, 200)])):
        for target, n in dest:
            species += [0] * n
            start += [band] * n
            end += [target] * n
    species = np.array(species)

    def positions(bands_cm, labels):
        lo = np.array([bands_cm[k][0] for k in labels]) / 100 + 1e-3
        hi = np.array([bands_cm[k][1] for k in labels]) / 100 - 1e-3
        z = rng.uniform(lo, hi)
        x, y = _disc(rng, z.size, BED_RADIUS)
        return np.column_stack([x, y, z])

    snaps = np.stack([positions(MERGE_T0, start), positions(MERGE_T1, end)])
    edges, _ = slice_grid(length, 84)
    counts = [observe(*snap.T, species, edges, length)[:2] for snap in snaps]
    cs = np.stack([counts[0][0], counts[0][0], counts[1][0], counts[1][0]])
    cl = np.stack([counts[0][1], counts[0][1], counts[1][1], counts[1][1]])
    ds = make_dataset(cs, cl, np.array([0.0, 40.0, 110.0, 120.0]), drum_length=length,
                          n_small=int((species == 0).sum()), n_large=int((species == 1).sum()))
    return add_snapshots(to_v2(ds), [40.0, 110.0], snaps, species)


def core_snapshots(bounds=(0.0, 0.05, 0.15, 0.2), s_first=False, core_fraction=0.3, core_radius_ratio=0.5,
                   snapshot_rotation=(4.0, 5.0, 6.0), n_small=4000, n_large=500, drum_length=0.2, n_slices=40,
                   seed=0):
    """A schema-v2 Dataset with particle snapshots of a known radial core: still bands (default
    L S L, 5-15 cm the S-band), a fraction ``core_fraction`` of the S density inside the L-bands
    sitting in a disc of ``core_radius_ratio`` times BED_RADIUS (the large beads fill the whole
    disc), sampled every 0.5 rev up to the last snapshot; every snapshot a fresh placement."""
    rng = np.random.default_rng(seed)
    snaps = np.asarray(snapshot_rotation, float)
    rotation = rotations(float(snaps.max()), 0.5)
    ds = particle_run([list(bounds)], s_first=s_first, n_small=n_small, n_large=n_large, drum_length=drum_length,
                      n_slices=n_slices, rotation=rotation, core_fraction=core_fraction,
                      core_radius_ratio=core_radius_ratio, seed=seed)
    placed = [place_beads(rng, np.asarray(bounds, float), s_first, n_small, n_large, drum_length, core_fraction,
                          core_radius_ratio) for _ in snaps]
    positions = np.stack([np.column_stack([x, y, z]) for x, y, z, _ in placed])
    return add_snapshots(ds, snaps, positions, placed[0][3])
