"""LAMMPS in the cross-check: a run from a settled bed, its dump turned into a bandsim run file.

Both codes' samples go through bandsim.recorder.Recorder, the recorder of every bandsim run: the
same observables (bandsim.observe) and the same run-file schema. A LAMMPS frame is handed to it
as a `Frame` with the attributes the recorder reads.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lmpdrum  # noqa: E402
from crosscheck_plan import config_attrs  # noqa: E402


class Frame:
    """One LAMMPS dump frame as the recorder sees a System: positions (grain-id order), radius,
    species, time and the kinetic energy of the frame's velocities and spins."""

    def __init__(self, time_s, pos, radius, species, kinetic_energy):
        self.time, self.pos, self.radius, self.species = time_s, pos, radius, species
        self._ke = kinetic_energy

    def kinetic_energy(self) -> float:
        return self._ke

    def by_id(self, array):
        return array


def run_lammps(cfg, bed: dict, workdir: Path, name: str, attrs: dict, limit_damping=True):
    """LAMMPS from ``bed`` with a dump every sample; the dump converted into a run Dataset
    (``attrs``: the run's attributes, with the run's own cost added)."""
    from bandsim.recorder import Recorder, n_sampling_intervals
    from bandsim.system import System

    recorder = Recorder(cfg)
    intervals = n_sampling_intervals(cfg)
    steps = intervals * recorder.per_sample
    data = lmpdrum.write_data(workdir / f"{name}.data", bed, cfg, title=name)
    dump = workdir / f"{name}.dump"
    deck = lmpdrum.render_deck(cfg, data.name, lmpdrum.dump_output(steps, recorder.per_sample, dump.name),
                               limit_damping=limit_damping)
    t0 = time.perf_counter()
    log = lmpdrum.run_lammps(deck, workdir, name, nproc=1)
    wall = time.perf_counter() - t0
    loop = lmpdrum.loop_times(log)[-1]
    ke_system = System(cfg, bed["pos"], bed["radius"], bed["species"])  # grain-id order
    radius = np.asarray(bed["radius"], float)
    species = np.asarray(bed["species"])
    for step, a in lmpdrum.read_dump(dump, len(radius)):
        if not np.array_equal(a[:, 1].astype(np.int64) - 1, species):
            raise lmpdrum.LammpsError(f"{dump}: step {step}: atom types do not match the bed")
        pos, vel, omega = a[:, 2:5], a[:, 5:8], a[:, 8:11]
        recorder.sample(Frame(step * cfg.dt, pos, radius, species,
                              ke_system.kinetic_energy(vel=vel, omega=omega)))
    if recorder.n != intervals + 1:
        raise lmpdrum.LammpsError(f"{dump}: {recorder.n} frames, expected {intervals + 1}")
    attrs = dict(config_attrs(cfg), **attrs, steps=steps, rotation_wall_time_s=loop["wall_s"], wall_time_s=wall,
                 particle_steps_per_s=loop["particle_steps_per_s"],
                 friction_solver="explicit (LAMMPS linear_nohistory)", lammps_limit_damping=int(limit_damping))
    ds = recorder.dataset(ke_system, attrs)
    dump.unlink()  # converted: the run file holds what the analysis reads
    return ds
