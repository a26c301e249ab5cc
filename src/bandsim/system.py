"""A set of grains in a drum, advanced by the kernels: the state and the step loop, no I/O.

``System`` owns the state as a few packed per-grain arrays (kernels/integrate.py names their
columns): ``xr`` (position, radius), ``kin`` (half-step velocity and spin, the friction
predictors, the Gershgorin weight, the position at the last list build), ``species``,
``grain_id``, the friction memory of pair and wall contacts, and the work arrays the kernels
need, all allocated here so that a step or a rebuild allocates nothing. Grains are reordered in
memory at each neighbour-list rebuild; ``grain_id`` keeps their identity. ``pos``, ``vel``,
``omega`` and ``radius`` are views into the packed arrays.
"""

from __future__ import annotations

import enum
import math

import numpy as np

from .kernels import layout as _lay
from .kernels import neighbours as _nb
from .kernels import pairs as _pairs
from .kernels import step as _step
from .kernels.contact import FRICTION_EXPLICIT, FRICTION_IMPLICIT
from .kernels.layout import AT_BUILD, KIN_COLUMNS, MOBILITY, SPIN, VEL, VSTAR, WSTAR
from .params import MU_CAPS, MU_CYLINDER, SPECIES_LARGE, SPECIES_SMALL, ConfigError, RunConfig
from .threads import use_threads

FRICTION_LAWS = {"implicit": FRICTION_IMPLICIT, "explicit": FRICTION_EXPLICIT}


class SimulationError(RuntimeError):
    """The run became unphysical (NaN, a grain out of the drum, an overlap beyond the bound).
    ``cause`` says which (a SimulationError.Cause; None where no engine check raised it)."""

    class Cause(enum.Enum):
        OVERLAP = "an overlap beyond max_overlap"
        NON_FINITE = "a non-finite position"
        ESCAPED = "a grain out of the drum"
        ENGINE_BUG = "a neighbour-list row beyond the next block"

    def __init__(self, message: str, cause: "SimulationError.Cause | None" = None):
        super().__init__(message)
        self.cause = cause


def set_threads(threads: int) -> None:
    """Set Numba's thread count (bandsim.threads.use_threads: checked against this machine)."""
    use_threads(threads)


def aligned_zeros(shape, dtype=np.float64, align: int = 64) -> np.ndarray:
    """Zeros whose first element sits on an ``align``-byte boundary, so that rows of 64 or 128
    bytes fill whole cache lines (NumPy only promises 16 bytes)."""
    dtype = np.dtype(dtype)
    count = int(np.prod(shape))
    raw = np.zeros(count * dtype.itemsize + align, dtype=np.uint8)
    start = (-raw.ctypes.data) % align
    return raw[start:start + count * dtype.itemsize].view(dtype).reshape(shape)


def contact_tables(cfg: RunConfig) -> tuple[np.ndarray, np.ndarray]:
    """The kernels' constants (kernels/step.py): pair_const[t, (k, gamma, mu, 1/R_min)] for the
    grain pairs t = 2 s_i + s_j, the cylinder (4 + s) and the caps (6 + s), and
    grain_const[s, (1/m, 1/I, m)], from the config's pair table (k = k0 Reff/R0 lives there)."""
    table = cfg.pair_table()
    radius = {SPECIES_SMALL: cfg.r_small, SPECIES_LARGE: cfg.resolved.r_large}
    name = {SPECIES_SMALL: "S", SPECIES_LARGE: "L"}
    mu = cfg.mu_matrix()
    pair_const = np.zeros((8, 4))
    for si in (SPECIES_SMALL, SPECIES_LARGE):
        for sj in (SPECIES_SMALL, SPECIES_LARGE):
            p = table["".join(sorted(name[si] + name[sj], key="SL".index))]
            pair_const[2 * si + sj] = (p["k"], p["gamma"], mu[si, sj], 1.0 / min(radius[si], radius[sj]))
        wall = table[name[si] + "W"]
        pair_const[_lay.CYLINDER_ROW + si] = (wall["k"], wall["gamma"], mu[si, MU_CYLINDER], 1.0 / radius[si])
        pair_const[_lay.CAP_ROW + si] = (wall["k"], wall["gamma"], mu[si, MU_CAPS], 1.0 / radius[si])
    grain_const = np.zeros((2, 3))
    for s, r in radius.items():
        m = cfg.density * 4.0 / 3.0 * math.pi * r**3
        grain_const[s] = (1.0 / m, 1.0 / (0.4 * m * r * r), m)  # solid spheres
    return pair_const, grain_const


class System:
    """Grains in a drum of radius ``drum_radius`` and length ``drum_length`` (m)."""

    # Every array the next step reads; everything else is a work array (WORK_ARRAYS), refilled
    # before it is read. A checkpoint holds exactly state().
    STATE_ARRAYS = ("xr", "kin", "species", "grain_id", "near_wall", "ft_wall", "row_start", "nbr",
                    "slot_row", "ft_pair", "block_start", "need_rebuild")
    STATE_SCALARS = ("time", "steps", "worst_overlap", "omega_drum")
    WORK_ARRAYS = ("acc", "xr2", "kin2", "ft_wall2", "small_tmp", "id_tmp", "cells",
                   "cell_start", "cursor", "order", "row_tmp", "old_row_start", "old_nbr",
                   "old_slot_row", "old_ft", "block_out", "index", "buf", "status", "sizes",
                   "pair_const", "grain_const", "grid_lo", "ncell", "cell_size")

    def __init__(self, cfg: RunConfig, pos, radius, species, *, drum_radius=None, drum_length=None,
                 gravity=None, skin=None, max_overlap=None, threads=None, vel=None, omega=None,
                 blocks=None):
        n = len(radius)
        self.drum_radius = float(cfg.resolved.drum_radius if drum_radius is None else drum_radius)
        self.drum_length = float(cfg.drum_length if drum_length is None else drum_length)
        self.gravity = tuple(float(g) for g in ((0.0, -cfg.gravity, 0.0) if gravity is None else gravity))
        self.skin = float(cfg.resolved.skin if skin is None else skin)
        self.max_overlap = float(cfg.max_overlap if max_overlap is None else max_overlap)
        self.threads = int(cfg.threads if threads is None else threads)
        self.gamma_t = float(cfg.gamma_t)
        self.dt = float(cfg.dt)
        self.density = float(cfg.density)
        self.friction_law = FRICTION_LAWS[cfg.friction_solver]
        self.caps_rotate = bool(cfg.caps_rotate)
        self.pair_const, self.grain_const = contact_tables(cfg)
        species = np.asarray(species, dtype=np.int8)
        expected = np.where(species == SPECIES_LARGE, cfg.resolved.r_large, cfg.r_small)
        if not np.allclose(radius, expected, rtol=1e-12, atol=0.0):
            raise ValueError("every grain's radius must be that of its species (r_small or R_L)")
        self.omega_drum = 0.0  # rad/s about +z
        self.time = 0.0
        self.steps = 0
        self.worst_overlap = 0.0
        self.rebuilds = 0  # neighbour-list builds so far (a work counter, not state)

        self.xr = aligned_zeros((n, 4))
        self.xr[:, :3] = np.asarray(pos, dtype=np.float64).reshape(n, 3)
        self.xr[:, 3] = expected
        self.kin = aligned_zeros((n, KIN_COLUMNS))
        if vel is not None:
            self.kin[:, VEL:VEL + 3] = np.asarray(vel, dtype=np.float64).reshape(n, 3)
        if omega is not None:
            self.kin[:, SPIN:SPIN + 3] = np.asarray(omega, dtype=np.float64).reshape(n, 3)
        self.kin[:, VSTAR:VSTAR + 3] = self.kin[:, VEL:VEL + 3]
        self.kin[:, WSTAR:WSTAR + 3] = self.kin[:, SPIN:SPIN + 3]
        gc = self.grain_const[species.astype(np.int64)]
        self.kin[:, MOBILITY] = gc[:, _lay.INV_MASS] + expected**2 * gc[:, _lay.INV_INERTIA]
        self.kin[:, AT_BUILD:AT_BUILD + 3] = self.xr[:, :3]
        self.species = species.copy()
        self.grain_id = np.arange(n, dtype=np.int64)
        self.near_wall = np.zeros(n, dtype=np.int8)
        self.ft_wall = np.zeros((n, 6))  # friction memory: cylinder (0:3), cap (3:6)
        self.acc = aligned_zeros((n, _lay.ACC_COLUMNS))  # per step: force, torque, contacts
        self.xr2 = aligned_zeros(self.xr.shape)
        self.kin2 = aligned_zeros(self.kin.shape)
        self.ft_wall2 = np.zeros_like(self.ft_wall)
        self.small_tmp = np.zeros(n, dtype=np.int8)
        self.id_tmp = np.zeros(n, dtype=np.int64)
        self.cells = np.zeros(n, dtype=np.int64)
        self.row_tmp = np.zeros((n, 24), dtype=np.uint32)  # one list row per grain, before compaction
        self.order = np.zeros(n, dtype=np.int64)
        self._setup_grid()
        # the block count is the grid's (never the thread count's); ``blocks`` overrides it for tests
        nblocks = _nb.block_count(self.ncell) if blocks is None else int(blocks)
        self.block_start = np.zeros(nblocks + 1, dtype=np.int64)
        self.block_start[-1] = n
        self.block_out = np.zeros((nblocks, _lay.BLOCK_OUT_COLUMNS))
        # the pair pass's buffers, one per task of a colour (kernels/pairs.py)
        tasks = (nblocks + 1) // 2
        self.index = aligned_zeros((tasks, _pairs.INDEX_SECTIONS * _pairs.CHUNK), np.uint32)
        self.buf = aligned_zeros((tasks, _pairs.COLUMNS * _pairs.CHUNK))
        self.need_rebuild = np.ones(1, dtype=np.int64)
        self.status = np.zeros(_step.STATUS_SIZE, dtype=np.int64)
        self.sizes = np.zeros(2, dtype=np.int64)
        self._alloc_lists(capacity=8 * n + 64)

    @classmethod
    def from_state(cls, cfg: RunConfig, state: dict, **overrides) -> "System":
        """A System continuing from ``state()`` of one built from the same config."""
        xr = np.asarray(state["xr"])
        system = cls(cfg, xr[:, :3], xr[:, 3], state["species"], **overrides)
        system.load_state(state)
        return system

    # ---- set-up ----------------------------------------------------------------------------
    def _setup_grid(self):
        """Cells one cutoff deep in y and z and a fraction of it along x, padded by empty cells
        where the stencil reaches beyond the drum (kernels/neighbours.py)."""
        cutoff = (2.0 * float(self.xr[:, 3].max()) + self.skin) * (1.0 + 1e-9)
        self.cell_size = np.array([cutoff / _nb.REACH_X, cutoff / _nb.REACH, cutoff / _nb.REACH])
        pad = np.array([_nb.REACH_X, _nb.REACH, 0]) * self.cell_size
        margin = cutoff  # grains may sit slightly outside the walls; beyond, they are clamped
        self.grid_lo = np.array([-self.drum_radius - margin, -self.drum_radius - margin, -margin]) - pad
        span = np.array([2 * (self.drum_radius + margin)] * 2 + [self.drum_length + 2 * margin])
        inner = np.maximum(1, np.ceil(span / self.cell_size)).astype(np.int64)
        self.ncell = inner + np.array([2 * _nb.REACH_X, 2 * _nb.REACH, _nb.REACH])
        n_cells = int(self.ncell.prod())
        if n_cells > 50_000_000:
            raise ConfigError(f"drum_radius = {self.drum_radius!r} and drum_length = {self.drum_length!r} "
                              f"need {n_cells:.3g} cells of the neighbour grid; allowed: at most 5e7")
        self.cell_start = np.zeros(n_cells + 1, dtype=np.int64)
        self.cursor = np.zeros(n_cells + 1, dtype=np.int64)

    def _alloc_lists(self, capacity):
        """Both neighbour-list buffers (the current one and the one a rebuild fills), empty: the
        pair friction memory restarts from zero."""
        n = self.n
        self.row_start = np.zeros(n + 1, dtype=np.int64)
        self.nbr = np.zeros(capacity, dtype=np.uint32)
        self.slot_row = np.zeros(capacity, dtype=np.uint32)
        # friction memory per list slot: the implicit solver's warm start (float32 is plenty)
        self.ft_pair = np.zeros((capacity, 3), dtype=np.float32)
        self.old_row_start = np.zeros_like(self.row_start)
        self.old_nbr = np.zeros_like(self.nbr)
        self.old_slot_row = np.zeros_like(self.slot_row)
        self.old_ft = np.zeros_like(self.ft_pair)

    @property
    def n(self) -> int:
        return self.xr.shape[0]

    @property
    def n_blocks(self) -> int:
        return self.block_start.size - 1

    # ---- views of the packed state -----------------------------------------------------------
    @property
    def pos(self) -> np.ndarray:
        """Positions x_n (m), a view."""
        return self.xr[:, 0:3]

    @property
    def radius(self) -> np.ndarray:
        return self.xr[:, 3]

    @property
    def vel(self) -> np.ndarray:
        """Half-step velocities v_{n-1/2} (m/s), a view."""
        return self.kin[:, VEL:VEL + 3]

    @property
    def omega(self) -> np.ndarray:
        """Half-step spins w_{n-1/2} (rad/s), a view."""
        return self.kin[:, SPIN:SPIN + 3]

    @property
    def inv_mass(self) -> np.ndarray:
        return self.grain_const[self.species.astype(np.int64), _lay.INV_MASS]

    @property
    def inv_inertia(self) -> np.ndarray:
        return self.grain_const[self.species.astype(np.int64), _lay.INV_INERTIA]

    @property
    def mass(self) -> np.ndarray:
        return self.grain_const[self.species.astype(np.int64), _lay.MASS]

    @property
    def force(self) -> np.ndarray:
        """Total force of the last step (N), from the predictor v* = v_{n+1/2} + dt F/m."""
        return (self.kin[:, VSTAR:VSTAR + 3] - self.vel) / (self.dt * self.inv_mass[:, None])

    @property
    def torque(self) -> np.ndarray:
        """Total torque of the last step (N m), from w* = w_{n+1/2} + dt T/I."""
        return (self.kin[:, WSTAR:WSTAR + 3] - self.omega) / (self.dt * self.inv_inertia[:, None])

    @property
    def block_max_overlap(self) -> np.ndarray:
        """Worst overlap ratio of each block at the last step."""
        return self.block_out[:, _lay.WORST_OVERLAP]

    # ---- state (what a checkpoint holds) ------------------------------------------------------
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
        capacity = np.shape(state["nbr"])[0]
        if self.nbr.shape[0] != capacity:
            self._alloc_lists(capacity)
        for k in self.STATE_ARRAYS:
            arr, src = getattr(self, k), np.asarray(state[k])
            if arr.shape != src.shape:
                raise ValueError(f"state array {k} has shape {src.shape}, expected {arr.shape}")
            arr[...] = src
        for k in self.STATE_SCALARS:
            setattr(self, k, type(getattr(self, k))(state[k]))

    # ---- stepping --------------------------------------------------------------------------
    # ---- the kernels' argument groups (kernels/step.py) ------------------------------------
    def rows(self) -> _step.Rows:
        return _step.Rows(self.xr, self.kin, self.ft_wall)

    def spare_rows(self) -> _step.Rows:
        return _step.Rows(self.xr2, self.kin2, self.ft_wall2)

    def grains(self) -> _step.Grains:
        return _step.Grains(self.species, self.grain_id, self.near_wall, self.cells)

    def neighbour_list(self) -> _step.NeighbourList:
        return _step.NeighbourList(self.row_start, self.nbr, self.slot_row, self.ft_pair)

    def spare_list(self) -> _step.NeighbourList:
        return _step.NeighbourList(self.old_row_start, self.old_nbr, self.old_slot_row, self.old_ft)

    def grid(self) -> _step.Grid:
        return _step.Grid(self.grid_lo, self.cell_size, self.ncell, self.skin, self.cell_start,
                          self.cursor, self.order, self.small_tmp, self.id_tmp, self.row_tmp)

    def blocks(self) -> _step.Blocks:
        return _step.Blocks(self.block_start, self.block_out, self.acc, self.index, self.buf)

    def drum(self, dt=None) -> _step.Drum:
        """The constants of a step (``dt`` overrides the time step, e.g. 0 to time a pass)."""
        gx, gy, gz = self.gravity
        return _step.Drum(self.pair_const, self.grain_const, self.gamma_t,
                          self.dt if dt is None else float(dt), gx, gy, gz, self.drum_radius,
                          self.drum_length, self.omega_drum,
                          self.omega_drum if self.caps_rotate else 0.0, self.friction_law,
                          self.max_overlap)

    def _swap_rows(self):
        self.xr, self.xr2 = self.xr2, self.xr
        self.kin, self.kin2 = self.kin2, self.kin
        self.ft_wall, self.ft_wall2 = self.ft_wall2, self.ft_wall

    def _swap_lists(self):
        self.row_start, self.old_row_start = self.old_row_start, self.row_start
        self.nbr, self.old_nbr = self.old_nbr, self.nbr
        self.slot_row, self.old_slot_row = self.old_slot_row, self.slot_row
        self.ft_pair, self.old_ft = self.old_ft, self.ft_pair

    # ---- stepping --------------------------------------------------------------------------
    def run(self, n_steps: int) -> None:
        """Advance n_steps time steps; raises SimulationError if the run becomes unphysical."""
        set_threads(self.threads)
        status = self.status
        left = int(n_steps)
        while left > 0:
            ov = self._advance(left)
            self.worst_overlap = max(self.worst_overlap, ov)
            self.rebuilds += int(status[_step.LIST_SWAPS])
            if status[_step.GRAIN_SWAPS] % 2:  # the kernels swapped the grain rows ...
                self._swap_rows()
            if status[_step.LIST_SWAPS] % 2:  # ... and the lists
                self._swap_lists()
            done, code, info = (int(status[k]) for k in (_step.STEPS_DONE, _step.CODE, _step.GRAIN))
            self.steps += done
            self.time += done * self.dt
            left -= done
            if code == _step.OK:
                continue
            if code == _step.ERR_BUFFERS:
                # rare (buffers widen a few times per run at most, mostly at the first build) and
                # deterministic; the pair friction memory restarts from zero
                slots, widest = int(self.sizes[_step.SLOTS_NEEDED]), int(self.sizes[_step.WIDEST_ROW])
                if widest > self.row_tmp.shape[1]:
                    self.row_tmp = np.zeros((self.n, widest + 8), dtype=np.uint32)
                self._alloc_lists(max(self.nbr.size, int(slots * 1.2) + 64))
                continue
            self._raise(code, info)

    def _advance(self, n_steps: int) -> float:
        """One call of the compiled loop over up to n_steps (kernels/step.py advance); its status
        is left in self.status for run() to read."""
        return _step.advance(n_steps, self.rows(), self.spare_rows(), self.grains(), self.neighbour_list(),
                             self.spare_list(), self.grid(), self.blocks(), self.drum(), self.need_rebuild,
                             self.status, self.sizes)

    def _raise(self, code, index):
        gid = int(self.grain_id[index]) if index >= 0 else -1
        where = (f"grain {gid} (species {'SL'[self.species[index]]}, position "
                 f"{self.pos[index].round(5).tolist()} m)") if index >= 0 else "a grain"
        stop = SimulationError.Cause
        cause, text = {
            _step.ERR_OVERLAP: (stop.OVERLAP, f"an overlap beyond max_overlap = {self.max_overlap} of the smaller "
                                f"radius (worst {self.block_max_overlap.max():.3f}); the time step is too large "
                                f"or the impact too fast"),
            _step.ERR_NAN: (stop.NON_FINITE, "a non-finite (NaN) position"),
            _step.ERR_ESCAPED: (stop.ESCAPED, "the grain left the drum"),
            _step.ERR_BLOCKS: (stop.ENGINE_BUG, "a neighbour-list row reaches beyond the next block (an engine "
                                                "bug: please report)"),
        }[code]
        raise SimulationError(f"step {self.steps}, t = {self.time:.6g} s: {where}: {text}", cause)

    # ---- measurements ------------------------------------------------------------------------
    def kinetic_energy(self, vel=None, omega=None) -> float:
        """Translational + rotational kinetic energy (J) of the given (default: half-step) velocities."""
        vel = self.vel if vel is None else vel
        omega = self.omega if omega is None else omega
        return float(0.5 * np.sum(self.mass * np.sum(vel**2, axis=1))
                     + 0.5 * np.sum(np.sum(omega**2, axis=1) / self.inv_inertia))

    def potential_energy(self) -> float:
        """Elastic energy in all contacts, sum of k delta^2 / 2, plus gravitational energy (J).
        Pairs are found with scipy's KD-tree, independently of the engine's neighbour list."""
        from scipy.spatial import cKDTree

        e = 0.0
        r = self.radius
        sp = self.species.astype(np.int64)
        tree = cKDTree(self.pos)
        pairs = tree.query_pairs(2.0 * r.max(), output_type="ndarray")
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            delta = r[i] + r[j] - np.linalg.norm(self.pos[i] - self.pos[j], axis=1)
            k = self.pair_const[2 * sp[i] + sp[j], _lay.K]
            m = delta > 0
            e += float(np.sum(0.5 * k[m] * delta[m] ** 2))
        rho = np.hypot(self.pos[:, 0], self.pos[:, 1])
        for row, delta in ((_lay.CYLINDER_ROW, rho + r - self.drum_radius),
                           (_lay.CAP_ROW, r - self.pos[:, 2]),
                           (_lay.CAP_ROW, self.pos[:, 2] + r - self.drum_length)):
            k = self.pair_const[row + sp, _lay.K]
            m = delta > 0
            e += float(np.sum(0.5 * k[m] * delta[m] ** 2))
        g = np.asarray(self.gravity)
        e -= float(np.sum(self.mass * (self.pos @ g)))
        return e

    def by_id(self, array: np.ndarray) -> np.ndarray:
        """A per-grain array in the original grain order (undoing the memory reordering)."""
        out = np.empty_like(array)
        out[self.grain_id] = array
        return out
