"""A run's particle snapshots in the files that OVITO and ParaView open (``bandsim export``).

Reads only the run-file schema (docs/schema.md: ``snapshot_position``, ``grain_species``,
``grain_radius``, ``snapshot_rotation``, ``snapshot_time``). The format follows the output's suffix:

* ``.vtu``: VTK XML unstructured grid, one vertex per grain (ParaView; written with pyevtk);
* ``.pvd``: a ParaView time series, one ``.vtu`` per snapshot beside it (``NAME_0000.vtu``, ...);
* ``.dump``: a LAMMPS text dump, one frame per snapshot (OVITO, which reads neither ``.vtu`` nor
  ``.pvd`` of points as particles, reads this one with its radii and named types).

Every grain carries its ``id`` (the run file's grain index, from 0), its species (``type`` S or L in
the dump, ``species`` 0 small / 1 large in VTK) and its ``radius`` (m); with ``bands`` also the
``band`` its centre lay in at that snapshot (``bandsim.analysis``'s bands of the snapshot's own
small-bead profile, numbered from the left cap; -1 where the bed is mixed). Bands are asked for,
not given by default: their significance test is calibrated once per process by Monte Carlo,
7-10 s for 16-40 slices and minutes for 84 on one core here, where the rest of an export takes
about a second. Positions in m, z along the drum axis from the left cap. The snapshots hold no
velocities, so none are written. Every file is written atomically; a
time series' ``.pvd`` appears only once all its ``.vtu`` files are complete.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from .analysis.merging import grain_labels, has_snapshots, snapshot_bands
from .atomic import writing

__all__ = ["FORMATS", "ExportError", "snapshot_grains", "export_snapshots"]

FORMATS = {".vtu": "VTK unstructured grid (ParaView)", ".pvd": "ParaView time series of .vtu files",
           ".dump": "LAMMPS text dump (OVITO)"}
SPECIES_NAMES = np.array(["S", "L"])  # grain_species 0, 1
NO_SNAPSHOTS = ("holds no particle snapshots: record them with snapshot_revolutions in the run's config "
                "(the revolutions at which every grain's position is stored, e.g. snapshot_revolutions: "
                "[0, 10, 20]; docs/parameters.md), then run it again")


class ExportError(ValueError):
    """Bad input to an export (no snapshots, an unknown suffix, a snapshot out of range)."""


def snapshot_grains(ds, index: int, bands: bool = False) -> pd.DataFrame:
    """Every grain of snapshot ``index``: id, type (S/L), species (0/1), radius (m), x, y, z (m),
    and with ``bands`` band (index from the left cap of the band the grain's centre lies in; -1: none)."""
    pos = np.asarray(ds["snapshot_position"].isel(snapshot=index).transpose("grain", "xyz").values)
    species = np.asarray(ds["grain_species"].values).astype(np.int32)
    grains = pd.DataFrame({
        "id": np.arange(species.size, dtype=np.int64),
        "type": SPECIES_NAMES[species],
        "species": species,
        "radius": np.asarray(ds["grain_radius"].values).astype(np.float64),
        # float32 in the file: widened exactly, so every reader gets the stored value
        "x": pos[:, 0].astype(np.float64), "y": pos[:, 1].astype(np.float64), "z": pos[:, 2].astype(np.float64),
    })
    if bands:
        found, slice_of, _ = snapshot_bands(ds, index)
        grains["band"] = grain_labels(found, slice_of).astype(np.int32)
    return grains


def _check(ds, path: Path, snapshot, all_snapshots: bool, name: str) -> list[int]:
    """Indices of the snapshots to write; ExportError naming the bad value before anything is written."""
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ExportError(f"output {path.name}: suffix {path.suffix or '(none)'!r} is not an export format; "
                          f"allowed: {', '.join(FORMATS)}")
    if not has_snapshots(ds):
        raise ExportError(f"{name} {NO_SNAPSHOTS}")
    n = int(ds.sizes["snapshot"])
    if snapshot is not None and all_snapshots:
        raise ExportError("give either snapshot or all snapshots, not both")
    if snapshot is not None:
        if isinstance(snapshot, bool) or not isinstance(snapshot, (int, np.integer)) or not -n <= snapshot < n:
            raise ExportError(f"snapshot = {snapshot!r}; allowed: 0 to {n - 1} (or -1 the last), "
                              f"{name} has {n} snapshot(s)")
        return [int(snapshot) % n]
    if all_snapshots or suffix == ".pvd":
        if suffix == ".vtu" and n > 1:
            raise ExportError(f"output {path.name}: a .vtu file holds one snapshot; for all {n} write a "
                              f".pvd time series (one .vtu per snapshot beside it)")
        return list(np.argsort(np.asarray(ds["snapshot_rotation"].values, float), kind="stable"))
    return [int(np.argmax(np.asarray(ds["snapshot_rotation"].values, float)))]  # the last


def _write_vtu(grains: pd.DataFrame, path: Path) -> Path:
    from pyevtk.hl import pointsToVTK

    data = {name: np.ascontiguousarray(grains[name].to_numpy()) for name in ("radius", "species", "id", "band")
            if name in grains}
    with writing(path) as tmp:
        # pyevtk adds ".vtu" to the name it is given
        written = pointsToVTK(str(tmp), *(np.ascontiguousarray(grains[c].to_numpy()) for c in "xyz"), data=data)
        os.replace(written, tmp)
    return path


def _write_pvd(ds, indices, path: Path, bands: bool) -> list[Path]:
    from pyevtk.vtk import VtkGroup

    times = np.asarray(ds["snapshot_time"].values, float)  # the series' time: s since rotation started
    parts = [path.with_name(f"{path.stem}_{k:04d}.vtu") for k in range(len(indices))]
    try:
        for part, i in zip(parts, indices):
            _write_vtu(snapshot_grains(ds, i, bands), part)
        with writing(path) as tmp:
            group = VtkGroup(str(tmp))  # writes tmp + ".pvd"; file names relative to its folder
            for part, i in zip(parts, indices):
                group.addFile(str(part), sim_time=float(times[i]))
            group.save()
            os.replace(f"{tmp}.pvd", tmp)
    except BaseException:
        for part in parts:  # no time series half-written
            part.unlink(missing_ok=True)
        raise
    return [path, *parts]


def _dump_frame(ds, grains: pd.DataFrame, i: int) -> str:
    """One LAMMPS dump frame: timestep (the run's step count at the snapshot), the drum's box
    (non-periodic: x, y in [-R_drum, R_drum], z in [0, l]), one line per grain."""
    r_drum, length = float(ds.attrs["drum_radius"]), float(ds.attrs["drum_length"])
    dt = ds.attrs.get("dt")
    t = float(ds["snapshot_time"].values[i])
    step = int(round(t / float(dt))) if dt else int(i)
    head = ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", str(len(grains)), "ITEM: BOX BOUNDS ff ff ff",
            f"{-r_drum:.9g} {r_drum:.9g}", f"{-r_drum:.9g} {r_drum:.9g}", f"0 {length:.9g}",
            "ITEM: ATOMS " + " ".join(grains.columns.drop("species"))]
    # 9 significant digits give every float32 value back exactly
    body = grains.drop(columns="species").to_csv(sep=" ", header=False, index=False, float_format="%.9g")
    return "\n".join(head) + "\n" + body


def _write_dump(ds, indices, path: Path, bands: bool) -> list[Path]:
    with writing(path) as tmp:
        with open(tmp, "w") as fh:
            for i in indices:
                fh.write(_dump_frame(ds, snapshot_grains(ds, i, bands), i))
    return [path]


def export_snapshots(ds, path, snapshot: int | None = None, all_snapshots: bool = False, bands: bool = False,
                     name: str = "the run file") -> list[Path]:
    """Write the snapshots of run ``ds`` to ``path`` in the format of its suffix (``FORMATS``):
    snapshot index ``snapshot`` (negative from the end), or every snapshot (``all_snapshots``; a
    ``.pvd`` has them all unless ``snapshot`` is given), else the last; with ``bands`` each grain's
    band too. Returns the files written.
    ExportError (a ValueError) before anything is written when the run has no snapshots, the
    suffix is unknown or the snapshot is out of range; ``name`` names the run in that message."""
    path = Path(path)
    indices = _check(ds, path, snapshot, all_snapshots, name)
    suffix = path.suffix.lower()
    if suffix == ".pvd":
        return _write_pvd(ds, indices, path, bands)
    if suffix == ".dump":
        return _write_dump(ds, indices, path, bands)
    return [_write_vtu(snapshot_grains(ds, indices[0], bands), path)]
