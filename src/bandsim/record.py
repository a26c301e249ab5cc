"""The record of a run so far, read from its newest checkpoint (``bandsim record``).

A run that is still going, or was stopped, keeps its samples and snapshots in its checkpoint. The
record assembles them exactly as a stopped run's OUTPUT.partial.nc is assembled (``Recorder.dataset``,
complete = 0, ``stop_reason`` naming the revolution), so that bandsim.analysis reads a long run
before it ends. Nothing is integrated: the checkpoint is only read.
"""

from __future__ import annotations

import xarray as xr

from . import checkpoint
from .params import RunConfig
from .recorder import Recorder

__all__ = ["record_of_checkpoint"]


def record_of_checkpoint(config, checkpoint_dir, snapshots: bool = True) -> xr.Dataset:
    """The Dataset of the samples (and, with ``snapshots``, the particle snapshots) held by the
    newest checkpoint in ``checkpoint_dir`` of the run ``config`` (a RunConfig or a dict of its keys).
    Raises CheckpointError when there is none or it belongs to another configuration."""
    cfg = config if isinstance(config, RunConfig) else RunConfig.from_dict(dict(config))
    ck = checkpoint.load(checkpoint_dir, cfg.config_hash(), warn=lambda m: None)
    if ck is None:
        raise checkpoint.CheckpointError(f"no checkpoint in {checkpoint_dir}: nothing to record")
    system = checkpoint.restore(cfg, ck)
    rec = Recorder.from_extra(cfg, ck)
    rev = float(rec.rows["rotation"][-1])
    wall = float(ck["meta"]["rotation_wall_s"])
    attrs = dict(n_small=cfg.n_small, n_large=cfg.n_large, dt=cfg.dt, collision_time=cfg.collision_time,
                 steps=system.steps, rotation_wall_time_s=wall,
                 particle_steps_per_s=len(system.radius) * system.steps / wall if wall > 0 else 0.0,
                 worst_overlap=system.worst_overlap, impact_speed=cfg.impact_speed, resumed=1)
    ds = rec.dataset(system, attrs, complete=False,
                     stop_reason=f"record of the run's checkpoint at revolution {rev:.2f} of {cfg.revolutions:g}")
    if not snapshots and "snapshot" in ds.dims:
        ds = ds.drop_dims("snapshot")
    return ds
