"""The samples of one run: taken from the grains every sample_every_rev, kept through checkpoints,
assembled into the run's Dataset (docs/schema.md).

The Recorder reads a System only through ``time``, ``pos``, ``radius``, ``species``,
``kinetic_energy()`` and ``by_id()``, so any object with these (a frame of another code, as in
the LAMMPS cross-check) is sampled by the same observables (bandsim.observe).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .observe import axial_counts, cap_gap_counts, radial_segregation, slice_radial_means, surface_angle
from .params import RunConfig
from .provenance import engine_digest
from .store import make_dataset


def steps_per_sample(cfg: RunConfig) -> int:
    """Time steps between two samples: sample_every_rev revolutions, rounded to whole steps."""
    return max(1, int(round(cfg.sample_every_rev / cfg.rotation_rate / cfg.dt)))


def n_sampling_intervals(cfg: RunConfig) -> int:
    """Sampling intervals in the run (the samples are one more: the first at rotation start)."""
    return int(math.floor(cfg.revolutions / cfg.sample_every_rev + 1e-9))


class Recorder:
    """Samples (every sample_every_rev) and snapshots (at snapshot_revolutions) of one run: taken
    from a System, kept through checkpoints (to_extra/from_extra), assembled into the Dataset."""

    FIELDS = ("time", "rotation", "cs", "cl", "r_mean_s", "r_mean_l", "cap_cs", "cap_cl",
              "kinetic_energy", "radial_segregation", "surface_angle")

    def __init__(self, cfg: RunConfig):
        self.cfg = cfg
        self.edges = cfg.slice_edges()
        self.gap_edges = cfg.cap_gap_edges()
        self.per_sample = steps_per_sample(cfg)
        self.rows = {k: [] for k in self.FIELDS}
        # sample index of each snapshot: the sample nearest the requested revolution
        rev_per_sample = self.per_sample * cfg.dt * cfg.rotation_rate
        last = n_sampling_intervals(cfg)
        wanted = [min(last, int(round(r / rev_per_sample))) for r in cfg.snapshot_revolutions or ()]
        self.snapshot_at = sorted(set(wanted))
        self.snapshots = {"index": [], "time": [], "rotation": [], "position": []}

    @property
    def n(self) -> int:
        return len(self.rows["time"])

    def sample(self, system) -> None:
        cfg, pos, species, radius = self.cfg, system.pos, system.species, system.radius
        cs, cl = axial_counts(pos[:, 2], species, self.edges)
        rs, rl = slice_radial_means(pos, species, self.edges)
        ccs, ccl = cap_gap_counts(pos[:, 2], radius, species, cfg.drum_length, self.gap_edges)
        index = self.n
        row = dict(time=system.time, rotation=system.time * cfg.rotation_rate, cs=cs, cl=cl,
                   r_mean_s=rs, r_mean_l=rl, cap_cs=ccs, cap_cl=ccl,
                   kinetic_energy=system.kinetic_energy(),
                   radial_segregation=radial_segregation(pos, species),
                   surface_angle=surface_angle(pos, radius, 2.0 * cfg.resolved.r_large))
        for k, v in row.items():
            self.rows[k].append(v)
        if index in self.snapshot_at:
            self.snapshots["index"].append(index)
            self.snapshots["time"].append(system.time)
            self.snapshots["rotation"].append(row["rotation"])
            self.snapshots["position"].append(system.by_id(pos).astype(np.float32))

    def to_extra(self) -> dict:
        """Arrays for a checkpoint (checkpoint.save's ``extra``)."""
        out = {f"sample_{k}": np.array(v) for k, v in self.rows.items()}
        pos = self.snapshots["position"]
        out.update(snapshot_index=np.array(self.snapshots["index"], dtype=np.int64),
                   snapshot_time=np.array(self.snapshots["time"], dtype=np.float64),
                   snapshot_rotation=np.array(self.snapshots["rotation"], dtype=np.float64),
                   snapshot_position=np.array(pos, dtype=np.float32) if pos else np.zeros((0, 0, 3), np.float32))
        return out

    @classmethod
    def from_extra(cls, cfg: RunConfig, ck: dict) -> "Recorder":
        """The recorder of a loaded checkpoint (checkpoint.load), its samples so far included."""
        from .checkpoint import CheckpointError

        rec = cls(cfg)
        missing = [k for k in rec.FIELDS if f"extra_sample_{k}" not in ck] + \
                  [k for k in ("index", "time", "rotation", "position") if f"extra_snapshot_{k}" not in ck]
        if missing:
            raise CheckpointError(f"the checkpoint {ck.get('path', '')} was written by an older bandsim "
                                  f"(it lacks {', '.join(missing)}); run with --fresh to start over")
        for k in rec.FIELDS:
            rec.rows[k] = list(ck[f"extra_sample_{k}"])
        for k in ("index", "time", "rotation", "position"):
            rec.snapshots[k] = list(ck[f"extra_snapshot_{k}"])
        return rec

    def dataset(self, system, extra_attrs: dict, complete: bool = True, stop_reason: str = "") -> xr.Dataset:
        """The run's Dataset: the samples so far, the config (resolved), ``extra_attrs``."""
        cfg = self.cfg
        samples = {k: np.array(v) for k, v in self.rows.items()}
        snaps = None
        if cfg.snapshot_revolutions is not None:
            pos = self.snapshots["position"]
            snaps = dict(time=np.array(self.snapshots["time"]), rotation=np.array(self.snapshots["rotation"]),
                         position=np.array(pos) if pos else np.zeros((0, len(system.radius), 3), np.float32),
                         species=system.by_id(system.species), radius=system.by_id(system.radius))
        return make_dataset(samples, 0.5 * (self.edges[1:] + self.edges[:-1]),
                            0.5 * (self.gap_edges[1:] + self.gap_edges[:-1]), cfg.resolved.to_dict(), extra_attrs,
                            snapshots=snaps, complete=complete, stop_reason=stop_reason,
                            engine_digest=engine_digest(), z_edges=self.edges)
