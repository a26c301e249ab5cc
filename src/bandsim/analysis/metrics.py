"""One-run metrics from a run file (docs/schema.md only; the engine is never imported)."""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np
import xarray as xr

from pathlib import Path

from .bands import DEFAULT_LEVEL, count_bands, final_window, mixed_expectation
from .caps import cap_layers
from .core import core_index_early, radial_core_per_band, radial_core_series
from .motion import band_motion_summary, band_tracks, halves_phase
from .oscillation import DEFAULT_MIN_CYCLES, detect_oscillation
from .segregation import delta_seg_mixed, delta_seg_series, slice_edges
from .spectra import SEGMENT_REV, halves_band_variance, halves_band_variance_keys, paper_descriptors
from .timeline import band_count_timeline, pattern_and_merging, window_before_merging

__all__ = [
    "REQUIRED_ATTRS",
    "RunFileError",
    "validate_schema",
    "run_parameters",
    "open_run",
    "analyze",
    "analyze_dataset",
    "AnalysisOptions",
    "MEASURES",
    "analyze_file",
]

REQUIRED_VARIABLES = ("cs", "cl")
REQUIRED_COORDS = {"time": "time", "rotation": "time", "z": "z"}  # name -> its dimension
REQUIRED_ATTRS = ("drum_length", "rotation_rate", "n_small", "n_large")


def validate_schema(ds) -> None:
    """Raise ValueError naming every part of docs/schema.md that the analysis needs and ``ds`` lacks.

    Needed: data variables cs and cl with dims (time, z); coordinates time (s) and rotation
    (rev) along time and z (m) along z, each non-empty; attributes drum_length (m),
    rotation_rate (rev/s), n_small and n_large.
    """
    problems = []
    for name in REQUIRED_VARIABLES:
        if name not in ds.data_vars:
            problems.append(f"missing data variable {name!r}")
        elif set(ds[name].dims) != {"time", "z"} or ds[name].ndim != 2:
            problems.append(f"data variable {name!r} has dims {ds[name].dims}, expected ('time', 'z')")
    for name, dim in REQUIRED_COORDS.items():
        if name not in ds.variables:
            problems.append(f"missing coordinate {name!r}")
        elif ds[name].dims != (dim,):
            problems.append(f"coordinate {name!r} has dims {ds[name].dims}, expected ({dim!r},)")
    for dim in ("time", "z"):
        if ds.sizes.get(dim, 0) < 1:
            problems.append(f"dimension {dim!r} is missing or empty")
    for name in REQUIRED_ATTRS:
        if name not in ds.attrs:
            problems.append(f"missing attribute {name!r}")
    if problems:
        raise ValueError("run file does not follow docs/schema.md: " + "; ".join(problems))


def _plain(value):
    """JSON-safe plain Python value: numpy scalars/arrays converted, NaN/inf -> None, "none" -> None."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, Integral):
        return int(value)
    if isinstance(value, Real):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, str) and value.lower() == "none":
        return None
    return value


def run_parameters(attrs) -> dict:
    """The run's configuration: attrs["config_json"] parsed if present, else the attributes themselves."""
    if "config_json" in attrs:
        params = json.loads(attrs["config_json"])
        if not isinstance(params, dict):
            raise ValueError("config_json is not a JSON object")
    else:
        params = dict(attrs)
    return _plain(params)


def _number(value):
    """A real number (not a bool) as float, else None."""
    ok = isinstance(value, (Real, np.floating, np.integer)) and not isinstance(value, bool)
    return float(value) if ok else None


def _mean_or_none(values):
    values = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.mean(values)) if values else None


@dataclass(frozen=True)
class AnalysisOptions:
    """The options of the one-run analysis (docs/analysis.md): ``window`` (rev) of the time-resolved
    tests (None: the run's window before its first merging, else ``transient_fraction``), the
    final state's share of the record ``last_fraction``, the bands' ``min_band_width`` (slices) and
    ``band_level``, the oscillation test's ``alpha`` and ``min_cycles``, the cap layers' ``cap_level``."""

    window: tuple | None = None
    last_fraction: float = 0.1
    transient_fraction: float = 0.2
    min_band_width: int = 2
    alpha: float = 0.01
    band_level: float = DEFAULT_LEVEL
    min_cycles: int = DEFAULT_MIN_CYCLES
    cap_level: float = 0.01


def final_state(ds, opt: AnalysisOptions) -> dict:
    """The final state, over the last ``last_fraction`` of the record: Delta_seg and its halves
    against the mixed bed's floor, the bands (significance test), the cap layers, the radial index
    (whole drum, in the L-band slices, per L-band) and the core index of the first revolutions."""
    cs = ds["cs"].transpose("time", "z").values
    rotation = np.asarray(ds["rotation"].values, dtype=float)
    z = np.asarray(ds["z"].values, dtype=float)
    drum_length = float(ds.attrs["drum_length"])
    params = run_parameters(ds.attrs)
    r_small = _number(params.get("r_small"))
    r_small = _number(ds.attrs.get("r_small")) if r_small is None else r_small
    final = final_window(rotation, opt.last_fraction)
    keys = ["delta_seg", "delta_seg_left", "delta_seg_right", "delta_seg_left_paper", "delta_seg_right_paper"]
    means = delta_seg_series(ds).loc[final, keys].mean()
    n_counted = int(round(float(cs[final].sum(axis=1).mean())))
    profile = cs[final].mean(axis=0)
    expected, _ = mixed_expectation(z, drum_length, profile.sum(), r_small)
    bands = count_bands(profile, expected=expected, min_width=opt.min_band_width, level=opt.band_level)
    edges = slice_edges(z, drum_length)
    radial = None
    if "radial_segregation" in ds.data_vars:
        radial = float(np.nanmean(np.asarray(ds["radial_segregation"].values, dtype=float)[final]))
    core = radial_core_series(ds, min_width=opt.min_band_width)
    core_final = core.loc[final, "core_l_bands"] if len(core) else []
    return {
        **{k: means[k] for k in keys},
        "delta_seg_mixed": delta_seg_mixed(n_counted, cs.shape[1], drum_length, z=z),
        "band_state": bands["state"],
        **{k: bands[k] for k in ("n_s_bands", "n_l_bands", "n_s_bands_paper", "n_l_bands_paper", "wall_bands")},
        "bands": [dict(species=sp, z_from_m=float(edges[a]), z_to_m=float(edges[b]), statistic=t)
                  for (sp, a, b), t in zip(bands["bands"], bands["band_statistics"])],
        "band_min_width": bands["min_width"],
        "band_level": bands["band_level"],
        "band_critical": bands["band_critical"],
        **cap_layers(ds, final, level=opt.cap_level),
        "radial_segregation": radial,
        "radial_core_l_bands": _mean_or_none(list(core_final)),
        "radial_core_per_l_band": radial_core_per_band(ds, bands["bands"], final),
        **core_index_early(ds, min_width=opt.min_band_width),
    }


def _no_descriptors() -> dict:
    """paper_descriptors' record when the window is shorter than one Welch segment."""
    return dict(halves=dict(phase_deg=None, coherence=None, dominant_period_rev=None), bands=[], neighbours=[],
                periods_rev=None, l_band_position_rms_m=None, l_band_width_rms_m=None,
                s_band_position_rms_m=None, s_band_width_rms_m=None)


def windowed_tests(ds, opt: AnalysisOptions) -> dict:
    """The time-resolved tests over the window (the given one, else the run's own before its first
    merging): the band pattern's formation and merging, the 2-D Fourier oscillation test, the
    halves' band-limited variance and phase, the band descriptors' fluctuations and the band motion."""
    cs = ds["cs"].transpose("time", "z").values
    rotation = np.asarray(ds["rotation"].values, dtype=float)
    z = np.asarray(ds["z"].values, dtype=float)
    events = pattern_and_merging(band_count_timeline(ds, min_width=opt.min_band_width, level=opt.band_level))
    window, window_source = opt.window, "given"
    if window is None:
        window = window_before_merging(rotation, events, transient_fraction=opt.transient_fraction)
        window_source = "pre_merging" if events["formed_rev"] is not None else "transient"
    osc = detect_oscillation(cs, rotation, z, transient_fraction=opt.transient_fraction, alpha=opt.alpha,
                             window=window, min_cycles=opt.min_cycles)
    freq = osc.frequency_per_rotation if osc.oscillating else None
    phase = halves_phase(delta_seg_series(ds), freq, window, opt.transient_fraction, opt.min_cycles)
    tracks, _ = band_tracks(ds, window, opt.transient_fraction, opt.min_band_width, opt.band_level)
    motion = band_motion_summary(tracks, freq, opt.min_cycles)
    inner = [m for m in motion if not m["at_wall"]]
    lo, hi = osc.window_from_rev, osc.window_to_rev
    if hi - lo >= SEGMENT_REV:
        fluct = halves_band_variance(ds, (lo, hi))
        desc = paper_descriptors(ds, (lo, hi), min_width=opt.min_band_width, level=opt.band_level)
    else:  # shorter than one Welch segment: no band-limited fluctuation is measured
        fluct, desc = dict.fromkeys(halves_band_variance_keys()), _no_descriptors()

    def amplitude(species, key):
        return _mean_or_none([m[key] for m in inner if m["species"] == species])

    return {
        "oscillating": osc.oscillating,
        "oscillation_period_rotations": osc.period_rotations,
        "oscillation_strength": osc.strength,
        "oscillation_threshold": osc.threshold,
        "oscillation_frequency_per_rotation": osc.frequency_per_rotation,
        "oscillation_wavenumber_per_m": osc.wavenumber_per_m,
        "oscillation_min_cycles": osc.min_cycles,
        "window_from_rev": lo,
        "window_to_rev": hi,
        "window_source": window_source,
        "pattern_formed_rev": events["formed_rev"],
        "n_bands_formed": events["n_bands_formed"],
        "merging_rev": events["merging_rev"],
        "last_before_merging_rev": events["last_before_merging_rev"],
        **fluct,
        "halves_cross_phase_deg": desc["halves"]["phase_deg"],
        "halves_coherence": desc["halves"]["coherence"],
        "halves_dominant_period_rev": desc["halves"]["dominant_period_rev"],
        **{k: desc[k] for k in ("l_band_position_rms_m", "l_band_width_rms_m", "s_band_position_rms_m",
                                "s_band_width_rms_m")},
        "band_fluctuations": desc["bands"],
        "neighbour_fluctuations": desc["neighbours"],
        **phase,
        "band_motion": motion,
        "l_band_position_amplitude_m": amplitude("L", "centre_amplitude_m"),
        "l_band_width_amplitude_m": amplitude("L", "width_amplitude_m"),
        "s_band_position_amplitude_m": amplitude("S", "centre_amplitude_m"),
        "s_band_width_amplitude_m": amplitude("S", "width_amplitude_m"),
        "fluctuation_periods_rev": desc["periods_rev"],
    }


def provenance(ds, opt: AnalysisOptions) -> dict:
    """What the record is and where it came from: its size and file (schema, completeness, engine),
    the run's drum, counts and friction (read by key from its configuration) and the configuration."""
    params = run_parameters(ds.attrs)
    mu_ss, mu_ll = _number(params.get("mu_ss")), _number(params.get("mu_ll"))
    return {
        "rotations": float(np.asarray(ds["rotation"].values, dtype=float).max()),
        "n_samples": int(ds.sizes["time"]),
        "n_slices": int(ds.sizes["z"]),
        "schema_version": ds.attrs.get("schema_version"),
        "complete": bool(ds.attrs.get("complete", 1)),
        "stop_reason": ds.attrs.get("stop_reason", ""),
        "engine_digest": ds.attrs.get("engine_digest"),
        "drum_length": float(ds.attrs["drum_length"]),
        "rotation_rate": float(ds.attrs["rotation_rate"]),
        "n_small": ds.attrs["n_small"],
        "n_large": ds.attrs["n_large"],
        "seed": params.get("seed"),
        "mu_ss": params.get("mu_ss"),
        "mu_ll": params.get("mu_ll"),
        "contrast": mu_ss / mu_ll if mu_ss is not None and mu_ll else None,
        "params": params,
    }


# The measures of one run, each a record of its own keys; analyze_dataset composes them. A new
# measure is a function (ds, AnalysisOptions) -> dict added here.
MEASURES = (provenance, final_state, windowed_tests)


def analyze_dataset(ds, window=None, **options) -> dict:
    """All one-run metrics as a JSON-serialisable dict (plain floats, ints, bools, str, None): the
    records of ``MEASURES`` (provenance, final state, windowed tests) and the options used
    (``analysis``). ``window`` (rev) and ``options``: ``AnalysisOptions``. The window of the
    time-resolved tests is ``window``, else the run's own before its first merging (from where its
    band pattern forms, ``window_before_merging``), else the record after ``transient_fraction``.
    The final state is always the last ``last_fraction`` of the record. docs/analysis.md defines
    every key."""
    validate_schema(ds)
    opt = AnalysisOptions(window=window, **options)
    out = {}
    for measure in MEASURES:
        out.update(measure(ds, opt))
    out["analysis"] = {**dataclasses.asdict(opt), "window": [out["window_from_rev"], out["window_to_rev"]],
                       "window_source": out["window_source"],
                       "fluctuation_periods_rev": out.pop("fluctuation_periods_rev")}
    return _plain(out)


# The name the study has always called; the same function.
analyze = analyze_dataset


class RunFileError(ValueError):
    """A run file that cannot be read: not netCDF, truncated or damaged, or not the schema."""


_SIGNATURES = (b"\x89HDF\r\n\x1a\n", b"CDF\x01", b"CDF\x02", b"CDF\x05")


def open_run(path):
    """The run file at ``path`` read fully into memory (xarray Dataset), the file closed.

    Raises FileNotFoundError, or RunFileError with one line naming the file: not a netCDF file
    (by its signature), truncated or damaged (the netCDF library cannot read it), or lacking
    what docs/schema.md requires.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such run file")
    if path.is_dir():
        raise RunFileError(f"{path}: is a directory, not a run file")
    with open(path, "rb") as fh:
        head = fh.read(8)
    if not any(head.startswith(sig) for sig in _SIGNATURES):
        what = "empty" if not head else "not a netCDF file"
        raise RunFileError(f"{path}: {what} (a run file is netCDF; see docs/schema.md)")
    try:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
    except Exception as exc:  # the netCDF/HDF5 layers raise OSError, RuntimeError, KeyError, ...
        raise RunFileError(f"{path}: truncated or damaged netCDF file ({type(exc).__name__}: "
                           f"{str(exc).splitlines()[0] if str(exc) else 'unreadable'})") from None
    try:
        validate_schema(ds)
    except ValueError as exc:
        raise RunFileError(f"{path}: {exc}") from None
    return ds


def analyze_file(path, window=None, **kwargs) -> dict:
    """``analyze_dataset`` on a run file (``open_run``: errors name the file)."""
    return analyze_dataset(open_run(path), window=window, **kwargs)
