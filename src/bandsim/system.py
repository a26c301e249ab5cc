"""A set of grains in a drum, advanced by the kernels: the state and the step loop, no I/O.

``System`` owns the structure-of-arrays state (positions, half-step velocities, spins, radii,
inverse masses and inertias, species, grain ids) and the work arrays the kernels need. Grains are
reordered in memory at each neighbour-list rebuild; ``grain_id`` keeps their identity.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .kernels import integrate as _int
from .kernels.forces import NGHOST
from .params import RunConfig

WALL = 2  # species index of the wall in the friction matrix


class SimulationError(RuntimeError):
    """The run became unphysical (NaN, a grain out of the drum, an overlap beyond the bound)."""


def set_threads(threads: int) -> None:
    """Set Numba's thread count, with a clear error when more are asked than Numba can use."""
    available = numba.config.NUMBA_NUM_THREADS
    if threads > available:
        raise ValueError(
            f"threads = {threads} exceeds the {available} threads Numba can use on this machine "
            f"(NUMBA_NUM_THREADS); allowed: 1 to {available}"
        )
    numba.set_num_threads(threads)


class System:
    """Grains in a drum of radius ``drum_radius`` and length ``drum_length`` (m)."""

    def __init__(self, pos, radius, species, density, *, drum_radius, drum_length, k0, r0,
                 gamma0, gamma_t, mu, dt, gravity=(0.0, -9.81, 0.0), skin=None,
                 max_overlap=0.3, threads=1, vel=None, omega=None):
        n = len(radius)
        self.pos = np.ascontiguousarray(pos, dtype=np.float64).reshape(n, 3).copy()
        self.vel = np.zeros((n, 3)) if vel is None else np.array(vel, dtype=np.float64).reshape(n, 3)
        self.omega = np.zeros((n, 3)) if omega is None else np.array(omega, dtype=np.float64).reshape(n, 3)
        self.radius = np.asarray(radius, dtype=np.float64).copy()
        self.species = np.asarray(species, dtype=np.int64).copy()
        mass = density * 4.0 / 3.0 * math.pi * self.radius**3
        self.inv_mass = 1.0 / mass
        self.inv_inertia = 1.0 / (0.4 * mass * self.radius**2)  # solid spheres
        self.grain_id = np.arange(n, dtype=np.int64)
        self.density = float(density)
        self.drum_radius = float(drum_radius)
        self.drum_length = float(drum_length)
        self.k0_over_r0 = k0 / r0
        self.gamma0_over_r0sq = gamma0 / r0**2
        self.gamma_t = float(gamma_t)
        self.mu = np.ascontiguousarray(mu, dtype=np.float64)
        self.dt = float(dt)
        self.gravity = tuple(float(g) for g in gravity)
        self.skin = float(0.4 * self.radius.min() if skin is None else skin)
        self.max_overlap = float(max_overlap)
        self.threads = int(threads)
        self.omega_drum = 0.0  # rad/s about +z
        self.time = 0.0
        self.steps = 0
        self.worst_overlap = 0.0
        # per-grain state carried between steps (reordered with the grains)
        self.force = np.zeros((n, 3))  # total force of the last step (N)
        self.vstar = self.vel.copy()  # friction predictors, see kernels/forces.py
        self.wstar = self.omega.copy()
        # Gershgorin weight (contacts + 1)(1/m + R^2/I) of each grain at the last step (1/kg)
        self.mobility = self.inv_mass + self.radius**2 * self.inv_inertia
        self.ft_wall = np.zeros((n, 2, 3))  # friction memory: cylinder, cap
        self._setup_grid()
        self._alloc(capacity=16)

    @classmethod
    def from_config(cls, cfg: RunConfig, pos, radius, species, **overrides) -> "System":
        kw = dict(
            drum_radius=cfg.R_d, drum_length=cfg.drum_length, k0=cfg.k0_eff, r0=cfg.r0,
            gamma0=cfg.gamma0_eff, gamma_t=cfg.gamma_t, mu=cfg.mu_matrix(), dt=cfg.dt,
            gravity=(0.0, -cfg.gravity, 0.0), skin=cfg.skin_m, max_overlap=cfg.max_overlap,
            threads=cfg.threads,
        )
        kw.update(overrides)
        return cls(pos, radius, species, cfg.density, **kw)

    # ---- set-up ----------------------------------------------------------------------------
    def _setup_grid(self):
        self.cell_size = 2.0 * self.radius.max() + self.skin
        margin = self.cell_size
        self.grid_lo = np.array([-self.drum_radius - margin, -self.drum_radius - margin, -margin])
        span = np.array([2 * (self.drum_radius + margin)] * 2 + [self.drum_length + 2 * margin])
        self.ncell = np.maximum(1, np.floor(span / self.cell_size)).astype(np.int64)
        if self.ncell.prod() > 20_000_000:
            raise ValueError("drum too large for the cell grid (more than 2e7 cells)")

    def _alloc(self, capacity):
        n = len(self.radius)
        nb = self.threads
        self.nbr = np.zeros((n, capacity), dtype=np.int32)
        self.n_nbr = np.zeros(n, dtype=np.int32)
        # friction memory per list slot: the implicit solver's warm start (float32 is plenty)
        self.ft_pair = np.zeros((n, capacity, 3), dtype=np.float32)
        self.old_nbr = np.zeros_like(self.nbr)
        self.old_n_nbr = np.zeros_like(self.n_nbr)
        self.old_ft = np.zeros_like(self.ft_pair)
        self.ncont = np.zeros(n)
        self.pos_at_build = self.pos.copy()
        self.block_start = np.linspace(0, n, nb + 1).round().astype(np.int64)
        self.torque = np.zeros((n, 3))
        self.ghost = np.zeros((nb, n, NGHOST))
        self.ghost_hi = np.zeros(nb, dtype=np.int64)
        self.block_max_overlap = np.zeros(nb)
        self.block_worst_grain = np.zeros(nb, dtype=np.int64)
        self.block_disp = np.zeros(nb)
        self.block_bad = np.full(nb, -1, dtype=np.int64)
        self.need_rebuild = np.ones(1, dtype=np.int64)
        self.status = np.zeros(4, dtype=np.int64)

    @property
    def n(self) -> int:
        return len(self.radius)

    # ---- state (what a checkpoint holds) ------------------------------------------------------
    # Every array the next step reads; everything else is a work array, recomputed each step.
    STATE_ARRAYS = ("pos", "vel", "omega", "vstar", "wstar", "radius", "inv_mass", "inv_inertia",
                    "species", "grain_id", "mobility", "ft_wall", "pos_at_build", "nbr", "n_nbr",
                    "ft_pair", "need_rebuild")
    STATE_SCALARS = ("time", "steps", "worst_overlap", "omega_drum")
    # The other arrays: constants of the config and buffers the kernels refill before reading
    # (tests/test_checkpoint.py: every array attribute is in exactly one of the two tuples).
    WORK_ARRAYS = ("mu", "grid_lo", "ncell", "block_start", "force", "torque", "ncont", "old_nbr",
                   "old_n_nbr", "old_ft", "ghost", "ghost_hi", "block_max_overlap", "block_worst_grain",
                   "block_disp", "block_bad", "status")

    def state(self) -> dict:
        """The full dynamical state as one mapping of names to arrays and scalars: enough to
        continue the run bit for bit in a System built from the same config (load_state)."""
        out = {k: getattr(self, k) for k in self.STATE_ARRAYS}
        out.update({k: getattr(self, k) for k in self.STATE_SCALARS})
        return out

    def load_state(self, state: dict) -> None:
        """Take back a mapping made by state() (of a System of the same config)."""
        missing = [k for k in self.STATE_ARRAYS + self.STATE_SCALARS if k not in state]
        if missing:
            raise ValueError(f"state lacks {', '.join(missing)}")
        capacity = np.shape(state["nbr"])[1]
        if self.nbr.shape[1] != capacity:
            self._alloc(capacity)
        for k in self.STATE_ARRAYS:
            arr, src = getattr(self, k), np.asarray(state[k])
            if arr.shape != src.shape:
                raise ValueError(f"state array {k} has shape {src.shape}, expected {arr.shape}")
            arr[...] = src
        for k in self.STATE_SCALARS:
            setattr(self, k, type(getattr(self, k))(state[k]))

    # ---- stepping --------------------------------------------------------------------------
    def run(self, n_steps: int) -> None:
        """Advance n_steps time steps; raises SimulationError if the run becomes unphysical."""
        set_threads(self.threads)
        left = int(n_steps)
        while left > 0:
            ov = _int.advance(
                left, self.pos, self.vel, self.vstar, self.omega, self.wstar, self.radius,
                self.inv_mass, self.inv_inertia, self.species, self.grain_id, self.mobility,
                self.ncont, self.ft_wall, self.pos_at_build, self.nbr, self.n_nbr, self.ft_pair,
                self.old_nbr, self.old_n_nbr, self.old_ft, self.block_start, self.grid_lo, self.cell_size, self.ncell, self.skin,
                self.k0_over_r0, self.gamma0_over_r0sq, self.gamma_t, self.mu, self.dt,
                self.drum_radius, self.drum_length, self.omega_drum, *self.gravity,
                self.max_overlap, self.force, self.torque, self.ghost,
                self.ghost_hi, self.block_max_overlap, self.block_worst_grain, self.block_disp,
                self.block_bad, self.need_rebuild, self.status,
            )
            self.worst_overlap = max(self.worst_overlap, ov)
            if self.status[3] % 2:  # the kernels swapped the list buffers
                self.nbr, self.old_nbr = self.old_nbr, self.nbr
                self.n_nbr, self.old_n_nbr = self.old_n_nbr, self.n_nbr
                self.ft_pair, self.old_ft = self.old_ft, self.ft_pair
            done, code, info = int(self.status[0]), int(self.status[1]), int(self.status[2])
            self.steps += done
            self.time += done * self.dt
            left -= done
            if code == _int.OK:
                continue
            if code == _int.ERR_NEIGHBOUR_CAPACITY:
                self._grow(info + 8)
                continue
            self._raise(code, info)

    def _grow(self, capacity):
        """Widen the neighbour list. The pair friction memory (the implicit solver's warm start)
        restarts from zero: rare (the list widens a few times per run at most) and deterministic."""
        pos_at_build = self.pos_at_build
        self._alloc(capacity)  # the list is rebuilt on the next step
        self.pos_at_build = pos_at_build

    def _raise(self, code, index):
        gid = int(self.grain_id[index]) if index >= 0 else -1
        where = f"grain {gid} (species {'SL'[self.species[index]]}, position {self.pos[index].round(5).tolist()} m)" if index >= 0 else "a grain"
        cause = {
            _int.ERR_OVERLAP: f"an overlap beyond max_overlap = {self.max_overlap} of the smaller radius "
                              f"(worst {self.block_max_overlap.max():.3f}); the time step is too large or the impact too fast",
            _int.ERR_NAN: "a non-finite (NaN) position",
            _int.ERR_ESCAPED: "the grain left the drum",
        }[code]
        raise SimulationError(f"step {self.steps}, t = {self.time:.6g} s: {where}: {cause}")

    # ---- measurements ------------------------------------------------------------------------
    @property
    def mass(self) -> np.ndarray:
        return 1.0 / self.inv_mass

    def kinetic_energy(self, vel=None, omega=None) -> float:
        """Translational + rotational kinetic energy (J) of the given (default: half-step) velocities."""
        vel = self.vel if vel is None else vel
        omega = self.omega if omega is None else omega
        return float(0.5 * np.sum(self.mass * np.sum(vel**2, axis=1))
                     + 0.5 * np.sum(np.sum(omega**2, axis=1) / self.inv_inertia))

    def potential_energy(self) -> float:
        """Elastic energy in all contacts, sum of k delta^2 / 2, plus gravitational energy (J)."""
        from scipy.spatial import cKDTree

        e = 0.0
        r = self.radius
        tree = cKDTree(self.pos)
        pairs = tree.query_pairs(2.0 * r.max(), output_type="ndarray")
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            d = np.linalg.norm(self.pos[i] - self.pos[j], axis=1)
            delta = r[i] + r[j] - d
            reff = r[i] * r[j] / (r[i] + r[j])
            m = delta > 0
            e += float(np.sum(0.5 * self.k0_over_r0 * reff[m] * delta[m] ** 2))
        rho = np.hypot(self.pos[:, 0], self.pos[:, 1])
        for delta in (rho + r - self.drum_radius, r - self.pos[:, 2], self.pos[:, 2] + r - self.drum_length):
            m = delta > 0
            e += float(np.sum(0.5 * self.k0_over_r0 * r[m] * delta[m] ** 2))
        g = np.asarray(self.gravity)
        e -= float(np.sum(self.mass * (self.pos @ g)))
        return e

    def by_id(self, array: np.ndarray) -> np.ndarray:
        """A per-grain array in the original grain order (undoing the memory reordering)."""
        out = np.empty_like(array)
        out[self.grain_id] = array
        return out
