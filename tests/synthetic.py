"""Synthetic run files following docs/schema.md exactly, with known answers.

Band patterns are given as band boundaries along z (m) for every sample: an array
(n_time, n_bands + 1) from 0 to drum_length; species alternate from ``s_first``. The expected
number of small beads in a slice is proportional to the fraction of the slice covered by
S-bands (pure bands; ``core_fraction`` adds a radial core of that relative density inside
L-bands), scaled to ``n_small``; large beads fill the complement, scaled to ``n_large``.
Counts are then Poisson draws (``noise="poisson"``) or the rounded expectation
(``noise="none"``). Nothing here imports the engine or the analysis.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

ROTATION_RATE = 0.5  # rev/s, as in the paper
DRUM_LENGTH = 0.40  # m, runs B and C
N_SLICES = 80  # slices of 5 mm
N_SMALL = 16_000
N_LARGE = 2_000  # N_S = 8 N_L


def slice_grid(drum_length: float = DRUM_LENGTH, n_slices: int = N_SLICES):
    """(edges, centres) of uniform slices covering [0, drum_length] (m)."""
    edges = np.linspace(0.0, drum_length, n_slices + 1)
    return edges, 0.5 * (edges[1:] + edges[:-1])


def s_cover(boundaries, edges, s_first: bool = True) -> np.ndarray:
    """Fraction (0..1) of each slice covered by S-bands, per sample: (n_time, n_slices).

    ``boundaries`` (n_time, n_bands + 1) in m, increasing, from 0 to the drum length.
    """
    boundaries = np.atleast_2d(np.asarray(boundaries, dtype=float))
    lo_e, hi_e = edges[:-1][None, :], edges[1:][None, :]
    cover = np.zeros((boundaries.shape[0], edges.size - 1))
    first = 0 if s_first else 1
    for b in range(first, boundaries.shape[1] - 1, 2):
        lo, hi = boundaries[:, b : b + 1], boundaries[:, b + 1 : b + 2]
        cover += np.clip(np.minimum(hi_e, hi) - np.maximum(lo_e, lo), 0.0, None)
    return cover / np.diff(edges)[None, :]


def counts_from_cover(cover, n_small=N_SMALL, n_large=N_LARGE, core_fraction=0.0, noise="poisson", rng=None):
    """(cs, cl) int32 counts per slice from S coverage (see module docstring)."""
    rng = np.random.default_rng(rng)
    dens_s = cover + core_fraction * (1.0 - cover)
    dens_l = 1.0 - cover
    exp_s = n_small * dens_s / dens_s.sum(axis=1, keepdims=True)
    exp_l = n_large * dens_l / np.maximum(dens_l.sum(axis=1, keepdims=True), 1e-300)
    if noise == "poisson":
        return rng.poisson(exp_s).astype(np.int32), rng.poisson(exp_l).astype(np.int32)
    if noise == "none":
        return np.rint(exp_s).astype(np.int32), np.rint(exp_l).astype(np.int32)
    raise ValueError(noise)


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


def oscillating_widths(period_rev=12.0, amplitude_m=0.008, n_rev=200.0, seed=0, **kw):
    """L S L S L with both S-bands at fixed centres breathing (width oscillating), in antiphase."""
    rot = rotations(n_rev)
    edges, _ = slice_grid()
    base = equal_boundaries(5, DRUM_LENGTH, rot.size)
    half = 0.5 * amplitude_m * np.sin(2 * np.pi * rot / period_rev)
    bounds = base.copy()
    bounds[:, 1] -= half  # S-band [b1, b2] widens by 2*half about its centre
    bounds[:, 2] += half
    bounds[:, 3] += half  # S-band [b3, b4] narrows (antiphase)
    bounds[:, 4] -= half
    cs, cl = counts_from_cover(s_cover(bounds, edges, False), rng=seed)
    return make_dataset(cs, cl, rot, seed=seed, **kw)


def mixed(n_rev=100.0, seed=0, n_small=N_SMALL, n_slices=N_SLICES, **kw):
    """Random (multinomial) placement of n_small beads over uniform slices at every sample."""
    rng = np.random.default_rng(seed)
    rot = rotations(n_rev)
    cs = rng.multinomial(n_small, np.full(n_slices, 1.0 / n_slices), size=rot.size)
    cl = rng.multinomial(N_LARGE, np.full(n_slices, 1.0 / n_slices), size=rot.size)
    return make_dataset(cs, cl, rot, n_small=n_small, seed=seed, **kw)
