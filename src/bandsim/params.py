"""Run parameters and the constants derived from them: the one typed place.

Every default is the value of Taberlet, Losert & Richard (2004), SI units throughout.
Stiffness scaling: the paper prints k_ij = k0 R0/Reff, a misprint (see docs/physics.md);
bandsim uses k_ij = k0 Reff/R0 and gamma_ij = gamma0 (Reff/R0)^2, which keeps the
restitution coefficient independent of the species, as the paper intends.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

SPECIES_SMALL = 0
SPECIES_LARGE = 1
PAIR_TYPES = ("SS", "SL", "LL", "SW", "LW")


class ConfigError(ValueError):
    """A run configuration that cannot run; the message names key, value and allowed range."""


# name: (lower, upper, lower_inclusive, upper_inclusive); None = unbounded
_RANGES: dict[str, tuple] = {
    "r_small": (0.0, 1.0, False, True),
    "r_large": (0.0, 1.0, False, True),
    "density": (0.0, 1e5, False, True),
    "small_volume_fraction": (0.0, 1.0, False, False),
    "n_grains": (2, 10**8, True, True),
    "fill_fraction": (0.10, 0.50, True, True),
    "packing_fraction": (0.3, 0.74, True, True),
    "drum_radius": (0.0, 100.0, False, True),
    "drum_length": (0.0, 1000.0, False, True),
    "rotation_rate": (0.0, 10.0, True, True),
    "gravity": (0.0, 1000.0, True, True),
    "r0": (0.0, 1.0, False, True),
    "k0": (0.0, 1e12, False, True),
    "gamma0": (0.0, 1e6, True, True),
    "gamma_t": (0.0, 1e9, True, True),
    "stiffness_scale": (0.01, 100.0, True, True),
    "mu_ss": (0.0, 10.0, True, True),
    "mu_ll": (0.0, 10.0, True, True),
    "mu_sl": (0.0, 10.0, True, True),
    "mu_sw": (0.0, 10.0, True, True),
    "mu_lw": (0.0, 10.0, True, True),
    "dt_fraction": (0.0, 1e6, False, True),
    "skin": (0.0, 1.0, False, True),
    "revolutions": (0.0, 1e6, True, True),
    "sample_every_rev": (0.0, 1e6, False, True),
    "slice_width": (0.0, 1000.0, False, True),
    "settle_speed": (0.0, 1e3, False, True),
    "settle_max_time": (0.0, 1e6, False, True),
    "max_overlap": (0.0, 1.0, False, False),
    "seed": (0, 2**63 - 1, True, True),
    "threads": (1, 1024, True, True),
    "checkpoint_every_rev": (0.0, 1e6, False, True),
}

# Explicit integration of the normal spring-dashpot is stable for omega0*dt < 2 (pi/dt_fraction < 2,
# dt_fraction > pi/2); accuracy needs far more. 5 is the coarsest the accuracy study examines.
MIN_DT_FRACTION = 5.0


@dataclass(frozen=True)
class RunConfig:
    """One simulation. Units: m, kg, s; rotation_rate in revolutions per second."""

    # grains
    r_small: float = 2.4e-3  # R_S (m)
    r_large: float | None = None  # R_L (m); None -> 2 R_S
    density: float = 600.0  # rho (kg/m^3), both species
    small_volume_fraction: float = 0.5  # share of the grains' solid volume that is small beads
    n_grains: int | None = None  # total grains; None -> from fill_fraction
    fill_fraction: float = 0.20  # share of the drum volume taken by the settled bed
    packing_fraction: float = 0.58  # solid fraction of the settled bed (used with fill_fraction)
    # drum
    drum_radius: float | None = None  # R_d (m); None -> 40 R_S
    drum_length: float = 0.40  # l (m); run B/C: 40 cm
    rotation_rate: float = 0.5  # rev/s about the horizontal z axis
    gravity: float = 9.81  # m/s^2, along -y
    # contact law
    r0: float = 4e-3  # R0 (m)
    k0: float = 400.0  # k0 (N/m)
    gamma0: float = 0.012  # gamma0 (kg/s)
    gamma_t: float = 6.0  # tangential regularisation (kg/s)
    # shortcut (off = 1): k0 -> s k0 and gamma0 -> sqrt(s) gamma0, which keeps every restitution
    # coefficient and scales the collision time (hence dt) by 1/sqrt(s); see docs/accuracy.md
    stiffness_scale: float = 1.0
    mu_ss: float = 0.5
    mu_ll: float = 0.5
    mu_sl: float | None = None  # None -> (mu_ss + mu_ll)/2
    mu_sw: float = 0.5
    mu_lw: float = 0.5
    # integration
    dt_fraction: float = 30.0  # N_dt: dt = (shortest collision time)/N_dt
    skin: float | None = None  # neighbour-list skin (m); None -> 0.4 R_S
    # run
    revolutions: float = 2.0  # revolutions after rotation starts
    sample_every_rev: float = 0.1  # sampling interval (revolutions)
    slice_width: float | None = None  # axial slice width (m); None -> 2 R_L
    settle_speed: float = 0.01  # settled when total KE < (1/2) M_total settle_speed^2 (m/s)
    settle_max_time: float = 10.0  # give up settling after this simulated time (s)
    max_overlap: float = 0.3  # stop when an overlap exceeds this fraction of the smaller radius
    seed: int = 1
    threads: int = 1
    checkpoint_every_rev: float | None = None  # None: no checkpoints

    # ---- construction -------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict | None) -> "RunConfig":
        """Validate a mapping (e.g. parsed YAML) and build a config; raises ConfigError."""
        data = dict(data or {})
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise ConfigError(
                f"unknown key {unknown[0]!r} (value {data[unknown[0]]!r}); allowed keys: "
                + ", ".join(sorted(known))
            )
        clean = {}
        for name, value in data.items():
            clean[name] = _check_type(name, value, known[name])
        cfg = cls(**clean)
        cfg.validate()
        return cfg

    @classmethod
    def from_yaml(cls, path: str | Path) -> "RunConfig":
        import yaml

        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"config file {str(path)!r} does not exist")
        try:
            data = yaml.safe_load(path.read_text())
        except yaml.YAMLError as exc:
            raise ConfigError(f"config file {str(path)!r} is not valid YAML: {exc}") from None
        if data is not None and not isinstance(data, dict):
            raise ConfigError(f"config file {str(path)!r} must hold a mapping of keys to values")
        return cls.from_dict(data)

    def replace(self, **changes) -> "RunConfig":
        return RunConfig.from_dict({**self.to_dict(), **changes})

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def resolved(self) -> dict:
        """Every parameter with the None defaults filled in (what the run actually uses)."""
        d = self.to_dict()
        d.update(
            r_large=self.R_L,
            drum_radius=self.R_d,
            mu_sl=self.mu_SL,
            skin=self.skin_m,
            slice_width=self.slice_width_m,
            n_grains=self.n_small + self.n_large,
        )
        return d

    def config_hash(self) -> str:
        """SHA-256 of every resolved parameter that changes the result's bits (threads included;
        the checkpoint cadence excluded): a checkpoint resumes only the run it came from."""
        d = self.resolved()
        d.pop("checkpoint_every_rev")
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()

    # ---- validation -----------------------------------------------------------------------
    def validate(self) -> None:
        try:
            self._validate()
        except (OverflowError, ZeroDivisionError) as exc:
            raise ConfigError(f"the parameters give no finite derived constants ({exc}); "
                              "check radii, density, k0 and gamma0 for extreme values") from None

    def _validate(self) -> None:
        for name, (lo, hi, lo_inc, hi_inc) in _RANGES.items():
            value = getattr(self, name)
            if value is None:
                continue
            bad = (
                not math.isfinite(float(value))
                or (lo is not None and (value < lo if lo_inc else value <= lo))
                or (hi is not None and (value > hi if hi_inc else value >= hi))
            )
            if bad:
                raise ConfigError(f"{name} = {value!r} is out of range; allowed: {_range_text(name)}")
        if self.R_L <= self.r_small:
            raise ConfigError(
                f"r_large = {self.R_L!r} must be larger than r_small = {self.r_small!r} (R_L > R_S)"
            )
        if self.dt_fraction < MIN_DT_FRACTION:
            tc = self.collision_time
            raise ConfigError(
                f"dt_fraction = {self.dt_fraction!r} gives dt = {tc / self.dt_fraction:.3g} s, above the "
                f"stability limit; allowed: dt_fraction >= {MIN_DT_FRACTION:g} (dt <= t_c/{MIN_DT_FRACTION:g} "
                f"= {tc / MIN_DT_FRACTION:.3g} s; explicit integration diverges beyond dt = 2/omega0 = t_c/1.57)"
            )
        if self.R_d < 3 * self.R_L:
            raise ConfigError(
                f"drum_radius = {self.R_d!r} is too narrow for the grains; allowed: >= 3 R_L = {3 * self.R_L!r} m"
            )
        if self.drum_length < 4 * self.R_L:
            raise ConfigError(
                f"drum_length = {self.drum_length!r} is too short for the grains; allowed: >= 4 R_L = {4 * self.R_L!r} m"
            )
        if self.slice_width_m > self.drum_length:
            raise ConfigError(
                f"slice_width = {self.slice_width_m!r} exceeds drum_length = {self.drum_length!r}; "
                f"allowed: 0 < slice_width <= drum_length"
            )
        if self.n_small < 1 or self.n_large < 1:
            raise ConfigError(
                f"the config gives N_S = {self.n_small}, N_L = {self.n_large}: both species need at least one "
                f"grain; raise n_grains or fill_fraction, or change small_volume_fraction"
            )
        # every contact must be underdamped (a restitution coefficient exists)
        zetas = {}
        for name, (reff, meff) in self._pair_geometry().items():
            k, g = self.pair_stiffness(reff)
            zetas[name] = g / (2.0 * math.sqrt(k * meff))
        worst = max(zetas, key=zetas.get)
        if zetas[worst] >= 1.0:
            limit = self.gamma0 / zetas[worst]
            raise ConfigError(
                f"gamma0 = {self.gamma0!r} overdamps the {worst} contact (damping ratio "
                f"{zetas[worst]:.3g}) with k0 = {self.k0!r}; allowed: gamma0 < {limit:.3g} kg/s "
                f"for these k0, radii and density"
            )
        # settled bed must fit with room above it: bed volume <= 50 % of drum
        if self.bed_volume > 0.5 * self.drum_volume * 1.0001:
            raise ConfigError(
                f"n_grains = {self.n_small + self.n_large} makes a bed of {100 * self.bed_volume / self.drum_volume:.0f} % "
                f"of the drum volume; allowed: at most 50 % (paper: 20-50 %)"
            )

    # ---- derived geometry and counts ---------------------------------------------------------
    @property
    def R_L(self) -> float:
        return 2.0 * self.r_small if self.r_large is None else float(self.r_large)

    @property
    def R_d(self) -> float:
        return 40.0 * self.r_small if self.drum_radius is None else float(self.drum_radius)

    @property
    def mu_SL(self) -> float:
        return 0.5 * (self.mu_ss + self.mu_ll) if self.mu_sl is None else float(self.mu_sl)

    @property
    def skin_m(self) -> float:
        return 0.4 * self.r_small if self.skin is None else float(self.skin)

    @property
    def slice_width_m(self) -> float:
        return 2.0 * self.R_L if self.slice_width is None else float(self.slice_width)

    @property
    def drum_volume(self) -> float:
        return math.pi * self.R_d**2 * self.drum_length

    @property
    def grain_volume_small(self) -> float:
        return 4.0 / 3.0 * math.pi * self.r_small**3

    @property
    def grain_volume_large(self) -> float:
        return 4.0 / 3.0 * math.pi * self.R_L**3

    @property
    def mass_small(self) -> float:
        return self.density * self.grain_volume_small

    @property
    def mass_large(self) -> float:
        return self.density * self.grain_volume_large

    def _counts(self) -> tuple[int, int]:
        x, vs, vl = self.small_volume_fraction, self.grain_volume_small, self.grain_volume_large
        if self.n_grains is not None:
            # N_S vs = x V, N_L vl = (1-x) V, N_S + N_L = N
            ratio = (x / vs) / ((1 - x) / vl)  # N_S / N_L
            n_large = int(round(self.n_grains / (1.0 + ratio)))
            return self.n_grains - n_large, n_large
        solid = self.fill_fraction * self.packing_fraction * self.drum_volume
        return int(round(x * solid / vs)), int(round((1 - x) * solid / vl))

    @property
    def n_small(self) -> int:
        return self._counts()[0]

    @property
    def n_large(self) -> int:
        return self._counts()[1]

    @property
    def bed_volume(self) -> float:
        solid = self.n_small * self.grain_volume_small + self.n_large * self.grain_volume_large
        return solid / self.packing_fraction

    @property
    def k0_eff(self) -> float:
        """k0 after the stiffness shortcut (N/m)."""
        return self.k0 * self.stiffness_scale

    @property
    def gamma0_eff(self) -> float:
        """gamma0 after the stiffness shortcut (kg/s): scaled by sqrt(s) so that e is unchanged."""
        return self.gamma0 * math.sqrt(self.stiffness_scale)

    @property
    def omega_drum(self) -> float:
        """Drum angular velocity (rad/s)."""
        return 2.0 * math.pi * self.rotation_rate

    # ---- contact constants --------------------------------------------------------------
    def _pair_geometry(self) -> dict[str, tuple[float, float]]:
        """(Reff, m_eff) per pair type; a wall has infinite radius and mass."""
        rs, rl, ms, ml = self.r_small, self.R_L, self.mass_small, self.mass_large
        return {
            "SS": (rs / 2, ms / 2),
            "SL": (rs * rl / (rs + rl), ms * ml / (ms + ml)),
            "LL": (rl / 2, ml / 2),
            "SW": (rs, ms),
            "LW": (rl, ml),
        }

    def pair_stiffness(self, reff: float) -> tuple[float, float]:
        """k_ij = k0 Reff/R0 (N/m) and gamma_ij = gamma0 (Reff/R0)^2 (kg/s), shortcut included."""
        return self.k0_eff * reff / self.r0, self.gamma0_eff * (reff / self.r0) ** 2

    def pair_table(self) -> dict[str, dict[str, float]]:
        """Per pair type: Reff, m_eff, k, gamma, mu, collision time, restitution (clipped and not)."""
        mu = {"SS": self.mu_ss, "SL": self.mu_SL, "LL": self.mu_ll, "SW": self.mu_sw, "LW": self.mu_lw}
        out = {}
        for name, (reff, meff) in self._pair_geometry().items():
            k, g = self.pair_stiffness(reff)
            out[name] = dict(
                reff=reff, m_eff=meff, k=k, gamma=g, mu=mu[name], **spring_dashpot(k, g, meff)
            )
        return out

    @property
    def collision_time(self) -> float:
        """Shortest collision time over the pair types (s)."""
        return min(p["t_c"] for p in self.pair_table().values())

    @property
    def dt(self) -> float:
        return self.collision_time / self.dt_fraction

    def mu_matrix(self) -> np.ndarray:
        """mu[i, j] for species i, j in {S=0, L=1, wall=2}."""
        m = np.empty((3, 3))
        m[0, 0], m[1, 1] = self.mu_ss, self.mu_ll
        m[0, 1] = m[1, 0] = self.mu_SL
        m[0, 2] = m[2, 0] = self.mu_sw
        m[1, 2] = m[2, 1] = self.mu_lw
        m[2, 2] = 0.0
        return m


def spring_dashpot(k: float, gamma: float, m_eff: float) -> dict[str, float]:
    """Analytical linear spring-dashpot impact: F = k d + gamma d' (repulsive), d the overlap.

    Returns t_c and e of the unclipped law (force may pull at the end), and t_c_clipped, e_clipped
    for the law used by bandsim, where the force is clipped at zero: the grains leave the contact with
    the velocity they have when k d + gamma d' first reaches 0 and then fly apart freely until d = 0.
    """
    w0 = math.sqrt(k / m_eff)
    zeta = gamma / (2.0 * math.sqrt(k * m_eff))
    if zeta >= 1.0:
        raise ConfigError(f"overdamped contact (zeta = {zeta:.3g} >= 1): lower gamma0 or raise k0")
    wd = w0 * math.sqrt(1.0 - zeta**2)
    t_c = math.pi / wd
    e = math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta**2))
    # clipped: d(t) = (v0/wd) exp(-zeta w0 t) sin(wd t); force zero when tan(wd t) = -2 zeta sqrt(1-z^2)/(1-2 z^2)
    phase = math.pi - math.atan2(2.0 * zeta * math.sqrt(1.0 - zeta**2), 1.0 - 2.0 * zeta**2)
    t_star = phase / wd
    decay = math.exp(-zeta * w0 * t_star)
    d_star = decay * math.sin(wd * t_star) / wd  # per unit v0
    v_star = decay * (math.cos(wd * t_star) - zeta * w0 / wd * math.sin(wd * t_star))  # d'/v0 (<0)
    return dict(
        omega0=w0,
        zeta=zeta,
        t_c=t_c,
        e=e,
        t_c_clipped=t_star + d_star / abs(v_star),
        e_clipped=abs(v_star),
    )


def _range_text(name: str) -> str:
    lo, hi, lo_inc, hi_inc = _RANGES[name]
    parts = []
    if lo is not None:
        parts.append(f"{'>=' if lo_inc else '>'} {lo:g}")
    if hi is not None:
        parts.append(f"{'<=' if hi_inc else '<'} {hi:g}")
    return " and ".join(parts) if parts else "any finite number"


_INT_KEYS = {"n_grains", "seed", "threads"}


def _check_type(name: str, value, f: dataclasses.Field):
    optional = "None" in str(f.type)
    if value is None:
        if optional:
            return None
        raise ConfigError(f"{name} = None is not allowed; give a value ({_range_text(name)})")
    if isinstance(value, bool):
        raise ConfigError(f"{name} = {value!r} has the wrong type; expected a number ({_range_text(name)})")
    if name in _INT_KEYS:
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, (int, np.integer)):
            raise ConfigError(f"{name} = {value!r} has the wrong type; expected an integer ({_range_text(name)})")
        return int(value)
    if not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(f"{name} = {value!r} has the wrong type; expected a number ({_range_text(name)})")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{name} = {value!r} is not finite; allowed: {_range_text(name)}")
    return value
