"""Writing run files: the netCDF schema of docs/schema.md (version 2), always atomically.

The variables, their dimensions, types, units and names are listed once, in VARIABLES; the file
follows the CF conventions (``Conventions``, ``long_name`` everywhere, ``standard_name`` where CF
has one; checked with the IOOS compliance checker in tests/test_store.py).
"""

from __future__ import annotations

import json
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import xarray as xr

from . import __version__
from .atomic import writing

SCHEMA_VERSION = 2
CONVENTIONS = "CF-1.10"
PAPER = ("P. Taberlet, W. Losert and P. Richard, Understanding the dynamics of segregation bands of "
         "simulated granular material in a rotating drum, Europhys. Lett. 68, 522 (2004)")

# name: (dims, dtype, units, long_name, standard_name or None)
COORDINATES = {
    "time": (("time",), np.float64, "s", "time since rotation started", None),
    "rotation": (("time",), np.float64, "1", "drum revolutions since rotation started", None),
    "z": (("z",), np.float64, "m", "axial slice centre (0 at the left end cap)", None),
    "cap": (("cap",), np.int32, "1", "end cap (0: left, z = 0; 1: right, z = l)", None),
    "gap": (("gap",), np.float64, "m", "surface gap to the end cap, bin centre", None),
    "snapshot_rotation": (("snapshot",), np.float64, "1", "revolution of the snapshot (the sample nearest the request)", None),
    "snapshot_time": (("snapshot",), np.float64, "s", "time of the snapshot since rotation started", None),
}
VARIABLES = {
    "cs": (("time", "z"), np.int32, "1", "small beads per axial slice", None),
    "cl": (("time", "z"), np.int32, "1", "large beads per axial slice", None),
    "r_mean_s": (("time", "z"), np.float64, "m",
                 "mean distance of the small beads from the slice's cross-section centroid", None),
    "r_mean_l": (("time", "z"), np.float64, "m",
                 "mean distance of the large beads from the slice's cross-section centroid", None),
    "cap_cs": (("time", "cap", "gap"), np.int32, "1", "small beads by surface gap to the end cap", None),
    "cap_cl": (("time", "cap", "gap"), np.int32, "1", "large beads by surface gap to the end cap", None),
    "kinetic_energy": (("time",), np.float64, "J", "total kinetic energy of the grains", None),
    "radial_segregation": (("time",), np.float64, "1", "radial segregation index 1 - <r>_S/<r>_L", None),
    "surface_angle": (("time",), np.float64, "degree", "dynamic angle of repose of the free surface", None),
    "snapshot_position": (("snapshot", "grain", "xyz"), np.float32, "m",
                          "grain centre position (x, y, z) at the snapshot, by grain id", None),
    "grain_species": (("grain",), np.int8, "1", "grain species (0 small, 1 large), by grain id", None),
    "grain_radius": (("grain",), np.float32, "m", "grain radius, by grain id", None),
}
SAMPLED = ("cs", "cl", "r_mean_s", "r_mean_l", "cap_cs", "cap_cl", "kinetic_energy",
           "radial_segregation", "surface_angle")
SNAPSHOT_VARIABLES = ("snapshot_position", "grain_species", "grain_radius")


def _var(name: str, data, table=None):
    dims, dtype, units, long_name, standard_name = (table or VARIABLES)[name]
    attrs = {"units": units, "long_name": long_name}
    if standard_name:
        attrs["standard_name"] = standard_name
    return dims, np.asarray(data, dtype=dtype), attrs


def make_dataset(samples: dict, z_centres, gap_centres, resolved: dict, extra_attrs: dict,
                 snapshots: dict | None = None, complete: bool = True, stop_reason: str = "",
                 engine_digest: str = "", z_edges=None) -> xr.Dataset:
    """Assemble a run Dataset following docs/schema.md.

    ``z_edges`` (m, len(z) + 1): the slice edges, stored as the CF bounds ``z_bounds`` of z.
    ``samples``: ``time``, ``rotation`` and every name of SAMPLED, stacked over the samples.
    ``snapshots`` (or None): ``rotation``, ``time``, ``position`` (snapshot, grain, 3) by grain id,
    ``species`` and ``radius`` (grain). ``resolved``: RunConfig.resolved.to_dict()."""
    data_vars = {name: _var(name, samples[name]) for name in SAMPLED}
    coords = {
        "time": _var("time", samples["time"], COORDINATES),
        "rotation": _var("rotation", samples["rotation"], COORDINATES),
        "z": _var("z", z_centres, COORDINATES),
        "cap": _var("cap", [0, 1], COORDINATES),
        "gap": _var("gap", gap_centres, COORDINATES),
    }
    if snapshots is not None:
        coords["snapshot_rotation"] = _var("snapshot_rotation", snapshots["rotation"], COORDINATES)
        coords["snapshot_time"] = _var("snapshot_time", snapshots["time"], COORDINATES)
        data_vars["snapshot_position"] = _var("snapshot_position", np.reshape(
            snapshots["position"], (len(snapshots["rotation"]), -1, 3)))
        data_vars["grain_species"] = _var("grain_species", snapshots["species"])
        data_vars["grain_radius"] = _var("grain_radius", snapshots["radius"])
    if z_edges is not None:
        edges = np.asarray(z_edges, dtype=np.float64)
        # CF: a bounds variable takes its meaning and units from z (no attributes of its own)
        data_vars["z_bounds"] = (("z", "nv"), np.column_stack([edges[:-1], edges[1:]]))
        coords["z"][2]["bounds"] = "z_bounds"
    ds = xr.Dataset(data_vars=data_vars, coords=coords)
    attrs = {
        "Conventions": CONVENTIONS,
        "title": "bandsim run: axial segregation of bidisperse grains in a rotating drum",
        "source": f"bandsim {__version__} (DEM, Numba)",
        "references": PAPER,
        "history": f"{datetime.now(timezone.utc):%Y-%m-%dT%H:%M:%SZ} written by bandsim {__version__}",
        "schema_version": SCHEMA_VERSION,
        "bandsim_version": __version__,
        "engine_digest": engine_digest,
        "complete": int(bool(complete)),
        "stop_reason": stop_reason,
        "config_json": json.dumps(resolved, sort_keys=True),
    }
    for key, value in resolved.items():
        if value is not None:  # a missing value is an absent attribute (JSON null in config_json)
            attrs[key] = value
    attrs.update({k: v for k, v in extra_attrs.items() if v is not None})
    ds.attrs.update({k: _attr(v) for k, v in attrs.items()})
    return ds


def _attr(value):
    """netCDF has no boolean or list attribute types: bools as 0/1, lists as arrays."""
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, (list, tuple)):
        return np.asarray(value, dtype=np.float64)
    return value


def _encoding(ds: xr.Dataset) -> dict:
    """No _FillValue on coordinates or integer variables (CF: coordinates have no missing values);
    NaN marks a missing float (r_mean_s/l in a slice without that species)."""
    enc = {}
    for name, var in ds.variables.items():
        if name in ds.coords or name == "z_bounds" or not np.issubdtype(var.dtype, np.floating):
            enc[name] = {"_FillValue": None}
    return enc


def write_netcdf(ds: xr.Dataset, path) -> Path:
    """Write ``ds`` to ``path`` atomically: a partial file never appears at ``path``."""
    path = Path(path)
    with writing(path) as tmp:
        ds.to_netcdf(tmp, format="NETCDF4", engine="netcdf4", encoding=_encoding(ds))
    return path
