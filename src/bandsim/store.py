"""Writing run files: the netCDF schema of docs/schema.md, always atomically."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

from . import __version__

SCHEMA_VERSION = 1


def make_dataset(times, rotations, z_centres, cs, cl, kinetic_energy, radial, surface_angle,
                 resolved: dict, extra_attrs: dict) -> xr.Dataset:
    """Assemble a run Dataset following docs/schema.md."""
    ds = xr.Dataset(
        data_vars=dict(
            cs=(("time", "z"), np.asarray(cs, dtype=np.int32),
                {"units": "1", "long_name": "small beads per axial slice"}),
            cl=(("time", "z"), np.asarray(cl, dtype=np.int32),
                {"units": "1", "long_name": "large beads per axial slice"}),
            kinetic_energy=("time", np.asarray(kinetic_energy, dtype=np.float64),
                            {"units": "J", "long_name": "total kinetic energy"}),
            radial_segregation=("time", np.asarray(radial, dtype=np.float64),
                                {"units": "1", "long_name": "radial segregation index 1 - <r>_S/<r>_L"}),
            surface_angle=("time", np.asarray(surface_angle, dtype=np.float64),
                           {"units": "degree", "long_name": "dynamic angle of repose of the free surface"}),
        ),
        coords=dict(
            time=("time", np.asarray(times, dtype=np.float64),
                  {"units": "s", "long_name": "time since rotation started"}),
            rotation=("time", np.asarray(rotations, dtype=np.float64),
                      {"units": "1", "long_name": "drum revolutions since rotation started"}),
            z=("z", np.asarray(z_centres, dtype=np.float64),
               {"units": "m", "long_name": "axial slice centre"}),
        ),
    )
    attrs = {"schema_version": SCHEMA_VERSION, "bandsim_version": __version__,
             "config_json": json.dumps(resolved, sort_keys=True)}
    for key, value in resolved.items():
        attrs[key] = "none" if value is None else value
    attrs.update(extra_attrs)
    ds.attrs.update({k: (int(v) if isinstance(v, (bool, np.bool_)) else v) for k, v in attrs.items()})
    return ds


def atomic_path(path: Path):
    """A temporary file beside ``path`` (same file system, so rename is atomic)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; the finished file follows the umask
    return Path(tmp)


def commit(tmp: Path, path: Path) -> None:
    """fsync the temporary file and rename it onto ``path``."""
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    try:
        dfd = os.open(Path(path).parent, os.O_RDONLY)
        os.fsync(dfd)
        os.close(dfd)
    except OSError:
        pass


def write_netcdf(ds: xr.Dataset, path) -> Path:
    """Write ``ds`` to ``path`` atomically: a partial file never appears at ``path``."""
    path = Path(path)
    tmp = atomic_path(path)
    try:
        ds.to_netcdf(tmp, format="NETCDF4", engine="netcdf4")
        commit(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
