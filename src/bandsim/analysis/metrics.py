"""One-run metrics from a run file (docs/schema.md only; the engine is never imported)."""

from __future__ import annotations

import json
import math
from numbers import Integral, Real

import numpy as np
import xarray as xr

from .bands import count_bands, final_window
from .oscillation import detect_oscillation
from .segregation import delta_seg_mixed, delta_seg_series

__all__ = ["REQUIRED_ATTRS", "validate_schema", "run_parameters", "analyze", "analyze_file"]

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


def _find(params: dict, key: str):
    """Value of ``key`` in a (possibly nested) parameter dict, case-insensitive; None if absent."""
    for k, v in params.items():
        if str(k).lower() == key:
            return v
    for v in params.values():
        if isinstance(v, dict):
            found = _find(v, key)
            if found is not None:
                return found
    return None


def analyze(
    ds,
    last_fraction: float = 0.1,
    transient_fraction: float = 0.2,
    min_band_width: int = 2,
    alpha: float = 0.01,
) -> dict:
    """All one-run metrics as a JSON-serialisable dict (plain floats, ints, bools, str, None).

    Keys (docs/analysis.md defines each): rotations (rev simulated), n_samples, n_slices,
    delta_seg, delta_seg_left, delta_seg_right (means over the last ``last_fraction`` of the
    revolutions), delta_seg_mixed (noise floor for the same bead count and slices), n_s_bands,
    n_l_bands, wall_bands, band_min_width (slices), oscillating, oscillation_period_rotations
    (rev), oscillation_strength, oscillation_threshold, radial_segregation (final mean, if in the
    file), drum_length (m), rotation_rate (rev/s), n_small, n_large, seed, mu_ss, mu_ll, contrast
    (mu_ss / mu_ll), params (the run configuration) and analysis (the settings used here).
    """
    validate_schema(ds)
    cs = ds["cs"].transpose("time", "z").values
    rotation = np.asarray(ds["rotation"].values, dtype=float)
    z = np.asarray(ds["z"].values, dtype=float)
    drum_length = float(ds.attrs["drum_length"])

    series = delta_seg_series(ds)
    final = final_window(rotation, last_fraction)
    means = series.loc[final, ["delta_seg", "delta_seg_left", "delta_seg_right"]].mean()
    n_counted = int(round(float(cs[final].sum(axis=1).mean())))
    bands = count_bands(cs[final].mean(axis=0), min_width=min_band_width)
    osc = detect_oscillation(cs, rotation, z, transient_fraction=transient_fraction, alpha=alpha)

    radial = None
    if "radial_segregation" in ds.data_vars:
        radial = float(np.nanmean(np.asarray(ds["radial_segregation"].values, dtype=float)[final]))

    params = run_parameters(ds.attrs)
    mu_ss, mu_ll = _find(params, "mu_ss"), _find(params, "mu_ll")
    contrast = mu_ss / mu_ll if isinstance(mu_ss, Real) and isinstance(mu_ll, Real) and mu_ll else None
    out = {
        "rotations": float(rotation.max()),
        "n_samples": int(cs.shape[0]),
        "n_slices": int(cs.shape[1]),
        "delta_seg": means["delta_seg"],
        "delta_seg_left": means["delta_seg_left"],
        "delta_seg_right": means["delta_seg_right"],
        "delta_seg_mixed": delta_seg_mixed(n_counted, cs.shape[1], drum_length, z=z),
        "n_s_bands": bands["n_s_bands"],
        "n_l_bands": bands["n_l_bands"],
        "wall_bands": bands["wall_bands"],
        "band_min_width": bands["min_width"],
        "oscillating": osc.oscillating,
        "oscillation_period_rotations": osc.period_rotations,
        "oscillation_strength": osc.strength,
        "oscillation_threshold": osc.threshold,
        "radial_segregation": radial,
        "drum_length": drum_length,
        "rotation_rate": float(ds.attrs["rotation_rate"]),
        "n_small": ds.attrs["n_small"],
        "n_large": ds.attrs["n_large"],
        "seed": _find(params, "seed"),
        "mu_ss": mu_ss,
        "mu_ll": mu_ll,
        "contrast": contrast,
        "params": params,
        "analysis": {
            "last_fraction": last_fraction,
            "transient_fraction": transient_fraction,
            "min_band_width": min_band_width,
            "alpha": alpha,
        },
    }
    return _plain(out)


def analyze_file(path, **kwargs) -> dict:
    """``analyze`` on a run file: opened with xarray, read fully into memory, closed."""
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    return analyze(ds, **kwargs)
