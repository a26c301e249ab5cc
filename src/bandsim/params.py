"""Run parameters and the constants derived from them: the one typed place.

Every parameter is defined once, in ``RunConfig`` below: type, unit, default, allowed range and
one line of meaning (``param(...)``). From that single table come the validation
(``RunConfig.from_dict``), the JSON schema of the ``run:`` part of a study file
(``json_schema_properties``), the parameter table of docs/parameters.md (``markdown_table``) and
the set of keys that change no result bit (``BIT_NEUTRAL``).

Every default is the value of Taberlet, Losert & Richard (2004), SI units throughout.
Stiffness scaling: the paper prints k_ij = k0 R0/Reff, a misprint (see docs/physics.md);
bandsim uses k_ij = k0 Reff/R0 and gamma_ij = gamma0 (Reff/R0)^2, which keeps the
restitution coefficient independent of the species, as the paper intends.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

SPECIES_SMALL = 0
SPECIES_LARGE = 1
# indices of mu_matrix(): the two species, then the cylinder wall and the end caps
MU_CYLINDER = 2
MU_CAPS = 3
PAIR_TYPES = ("SS", "SL", "LL", "SW", "LW")
FRICTION_SOLVERS = ("implicit", "explicit")

# Explicit integration of the normal spring-dashpot is stable for omega0*dt < 2 (pi/dt_fraction < 2,
# dt_fraction > pi/2); accuracy needs far more. 5 is the coarsest the accuracy study examines.
MIN_DT_FRACTION = 5.0

# The derived overlap bound (max_overlap: null): margin on the largest overlap the drum's fastest
# impact gives, and the ceiling beyond which the contact geometry itself breaks down.
OVERLAP_MARGIN = 1.5
OVERLAP_CEILING = 0.9


class ConfigError(ValueError):
    """A run configuration that cannot run; the message names key, value and allowed range."""


class ArgumentError(ValueError):
    """A bad argument to a run that is not a parameter (an output name, the SLURM environment);
    like a ConfigError, it is bad input (exit status 2)."""


# ---- the parameter table ------------------------------------------------------------------------
# Why not pydantic: the one table below also writes the study's JSON schema, docs/parameters.md and
# `bandsim params`, carries each key's unit, its "null means" text and whether it changes result
# bits, and makes every error name the key, the value and the allowed range with its unit.
# pydantic would validate the types and bounds, but every one of those would stay as metadata and
# custom messages around it: a dependency more and no shorter file.
@dataclass(frozen=True)
class Param:
    """One parameter: what validation, the schema and the docs need to know about it."""

    name: str
    kind: str  # "float", "int", "bool", "choice" (one of ``choices``), "floats" (list of floats)
    default: object
    unit: str
    doc: str
    lo: float | None = None
    hi: float | None = None
    lo_inc: bool = True
    hi_inc: bool = True
    nullable: bool = False
    null_means: str = ""  # what None stands for ("" for a nullable key: nothing)
    choices: tuple = ()
    bit_neutral: bool = False  # changes no result bit (left out of the config hash)

    def range_text(self) -> str:
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        parts = []
        if self.lo is not None:
            parts.append(f"{'>=' if self.lo_inc else '>'} {self.lo:g}")
        if self.hi is not None:
            parts.append(f"{'<=' if self.hi_inc else '<'} {self.hi:g}")
        text = " and ".join(parts) if parts else "any finite number"
        if self.kind == "floats":
            text = f"a list of numbers, each {text}"
        if self.kind == "int":
            text = f"an integer {text}"
        return text

    def in_range(self, value) -> bool:
        v = value  # compared exactly (ints stay ints: seeds up to 2^63 - 1)
        if not math.isfinite(float(v)):
            return False
        if self.lo is not None and (v < self.lo if self.lo_inc else v <= self.lo):
            return False
        if self.hi is not None and (v > self.hi if self.hi_inc else v >= self.hi):
            return False
        return True

    def json_schema(self) -> dict:
        """JSON-schema (draft 2020-12) of this parameter's value."""
        bounds = {}
        if self.lo is not None:
            bounds["minimum" if self.lo_inc else "exclusiveMinimum"] = self.lo
        if self.hi is not None:
            bounds["maximum" if self.hi_inc else "exclusiveMaximum"] = self.hi
        base = {"float": "number", "int": "integer", "bool": "boolean", "choice": "string",
                "floats": "array"}[self.kind]
        out: dict = {"type": [base, "null"] if self.nullable else base}
        if self.kind in ("float", "int"):
            out.update(bounds)
        elif self.kind == "choice":
            out["enum"] = list(self.choices) + ([None] if self.nullable else [])
        elif self.kind == "floats":
            out["items"] = {"type": "number", **bounds}
        out["description"] = self.description()
        return out

    def default_text(self) -> str:
        if self.default is None:
            return f"null ({self.null_means})" if self.null_means else "null"
        if isinstance(self.default, bool):
            return str(self.default).lower()
        if isinstance(self.default, str):
            return self.default
        return f"{self.default:g}" if isinstance(self.default, float) else str(self.default)

    def description(self) -> str:
        unit = f" ({self.unit})" if self.unit and self.unit != "1" else ""
        return f"{self.doc}{unit}; default {self.default_text()}; allowed: {self.range_text()}"


def _range(text: str) -> dict:
    """'(0, 1]' -> lo=0, hi=1, lo_inc=False, hi_inc=True; 'inf' or '' for no bound."""
    lo_inc, hi_inc = text[0] == "[", text[-1] == "]"
    lo, hi = (s.strip() for s in text[1:-1].split(","))

    def number(t):
        return None if t in ("", "-inf", "inf") else int(t) if t.lstrip("-").isdigit() else float(t)

    return dict(lo=number(lo), hi=number(hi), lo_inc=lo_inc, hi_inc=hi_inc)


def param(default, unit: str, doc: str, allowed: str | None = None, *, kind: str | None = None,
          null_means: str = "", choices=(), bit_neutral: bool = False, nullable: bool | None = None):
    """A RunConfig field with its parameter description (see Param)."""
    if kind is None:
        kind = ("bool" if isinstance(default, bool) else "int" if isinstance(default, int)
                else "choice" if isinstance(default, str) else "float")
    spec = Param(name="", kind=kind, default=default, unit=unit, doc=doc,
                 nullable=(default is None) if nullable is None else nullable, null_means=null_means,
                 choices=tuple(choices), bit_neutral=bit_neutral, **(_range(allowed) if allowed else {}))
    return dataclasses.field(default=default, metadata={"param": spec})


@dataclass(frozen=True)
class RunConfig:
    """One simulation. Units: m, kg, s; rotation_rate in revolutions per second."""

    # grains
    r_small: float = param(2.4e-3, "m", "R_S, radius of the small beads", "(0, 1]")
    r_large: float | None = param(None, "m", "R_L, radius of the large beads", "(0, 1]", kind="float",
                                  null_means="2 R_S")
    density: float = param(600.0, "kg/m^3", "rho, density of both species", "(0, 1e5]")
    small_volume_fraction: float = param(0.5, "1", "share of the grains' solid volume that is small beads",
                                         "(0, 1)")
    n_grains: int | None = param(None, "grains", "total number of grains (overrides fill_fraction)",
                                 "[2, 1e8]", kind="int", null_means="from fill_fraction")
    fill_fraction: float = param(0.20, "1", "share of the drum volume taken by the settled bed", "[0.1, 0.5]")
    packing_fraction: float = param(0.58, "1", "solid fraction of the settled bed (with fill_fraction)",
                                    "[0.3, 0.74]")
    # drum
    drum_radius: float | None = param(None, "m", "R_d, drum radius", "(0, 100]", kind="float",
                                      null_means="40 R_S")
    drum_length: float = param(0.40, "m", "l, drum length (runs B, C: 0.4 m)", "(0, 10]")
    rotation_rate: float = param(0.5, "rev/s", "drum rotation rate about the horizontal z axis", "(0, 10]")
    caps_rotate: bool = param(True, "", "whether the end caps turn with the cylinder (false: caps at rest)")
    gravity: float = param(9.81, "m/s^2", "g, along -y", "[0, 1000]")
    # contact law
    r0: float = param(4e-3, "m", "R0, reference radius of the contact law", "(0, 1]")
    k0: float = param(400.0, "N/m", "k0, normal stiffness at Reff = R0", "(0, 1e12]")
    gamma0: float = param(0.012, "kg/s", "gamma0, normal damping at Reff = R0", "[0, 1e6]")
    gamma_t: float = param(6.0, "kg/s", "gamma_t, tangential regularisation of the friction law", "[0, 1e9]")
    # k0 -> s k0 and gamma0 -> sqrt(s) gamma0: keeps every e, scales t_c (hence dt) by 1/sqrt(s)
    stiffness_scale: float = param(1.0, "1", "stiffness shortcut s: k0 -> s k0, gamma0 -> sqrt(s) gamma0 "
                                   "(docs/accuracy.md)", "[0.01, 100]")
    mu_ss: float = param(0.5, "1", "small-small friction coefficient", "[0, 10]")
    mu_ll: float = param(0.5, "1", "large-large friction coefficient", "[0, 10]")
    mu_sl: float | None = param(None, "1", "small-large friction coefficient", "[0, 10]", kind="float",
                                null_means="(mu_ss + mu_ll)/2")
    mu_sw: float = param(0.5, "1", "small bead - cylinder wall friction coefficient", "[0, 10]")
    mu_lw: float = param(0.5, "1", "large bead - cylinder wall friction coefficient", "[0, 10]")
    mu_cap_s: float | None = param(None, "1", "small bead - end cap friction coefficient", "[0, 10]",
                                   kind="float", null_means="mu_sw")
    mu_cap_l: float | None = param(None, "1", "large bead - end cap friction coefficient", "[0, 10]",
                                   kind="float", null_means="mu_lw")
    friction_solver: str = param("implicit", "", "tangential force: 'implicit' (bandsim's solve) or "
                                 "'explicit' (from the current sliding velocity, as LAMMPS; cross-check only)",
                                 choices=FRICTION_SOLVERS)
    # integration
    dt_fraction: float = param(30.0, "1", "N_dt: dt = (shortest collision time) / N_dt; "
                               f"at least {MIN_DT_FRACTION:g} (stability)", "(0, 1e6]")
    skin: float | None = param(None, "m", "neighbour-list skin", "(0, 1]", kind="float", null_means="0.4 R_S")
    # run
    revolutions: float = param(2.0, "rev", "revolutions simulated after rotation starts", "[0, 1e6]")
    sample_every_rev: float = param(0.1, "rev", "sampling interval of the observables", "(0, 1e6]")
    slice_width: float | None = param(None, "m", "axial slice width", "(0, 1000]", kind="float",
                                      null_means="2 R_L")
    snapshot_revolutions: tuple | None = param(None, "rev", "revolutions at which to store every grain's "
                                               "position (the nearest sample each)", "[0, 1e6]", kind="floats",
                                               null_means="no snapshots")
    settle_speed: float = param(0.01, "m/s", "settled when total KE < (1/2) M_total settle_speed^2", "(0, 1e3]")
    settle_max_time: float = param(10.0, "s", "give up settling after this simulated time", "(0, 1e6]")
    # resolved when the config is made (__post_init__): cfg.max_overlap is the bound in force
    max_overlap: float | None = param(None, "1", "stop when an overlap exceeds this fraction of the smaller "
                                      "radius", "(0, 1)", kind="float", bit_neutral=True,
                                      null_means="min(0.9, 1.5 x the overlap of an impact at sqrt(4 g R_d) + 2 pi f R_d)")
    seed: int = param(1, "", "random seed of the filling", f"[0, {2**63 - 1}]")
    # the engine gives the same bits for any thread count (its blocks are the grid's, not the threads')
    threads: int = param(1, "threads", "Numba threads", "[1, 1024]", bit_neutral=True)
    checkpoint_every_rev: float | None = param(None, "rev", "checkpoint interval (a whole number of sampling "
                                               "intervals, the nearest)", "(0, 1e6]", kind="float",
                                               bit_neutral=True, null_means="checkpoints only on SIGTERM/SIGINT")

    # ---- construction -------------------------------------------------------------------
    def __post_init__(self):
        # max_overlap: null in a config means "derived from the model". The engine reads
        # cfg.max_overlap, so the derived bound is filled in here; to_dict() gives null back (the
        # config as written), so a changed geometry (replace) derives it again.
        if self.max_overlap is None:
            try:
                bound = min(OVERLAP_CEILING, OVERLAP_MARGIN * self.impact_overlap)
            except (ArithmeticError, ValueError, TypeError):
                bound = None  # parameters out of range: validate() names them
            finally:
                self.__dict__.pop("resolved", None)  # cached before the bound was known
            if bound is not None:
                object.__setattr__(self, "max_overlap", bound)
                object.__setattr__(self, "_max_overlap_derived", True)

    @property
    def max_overlap_derived(self) -> bool:
        """Whether max_overlap was derived from the model (null in the config)."""
        return getattr(self, "_max_overlap_derived", False)

    @classmethod
    def from_dict(cls, data: dict | None) -> "RunConfig":
        """Validate a mapping (e.g. parsed YAML) and build a config; raises ConfigError."""
        data = dict(data or {})
        unknown = sorted(set(data) - set(PARAMETERS), key=str)
        for key in unknown:
            if renamed_key_error(key):
                raise ConfigError(renamed_key_error(key))
        if unknown:
            raise ConfigError(
                f"unknown key {unknown[0]!r} (value {data[unknown[0]]!r}); allowed keys: "
                + ", ".join(sorted(PARAMETERS))
            )
        clean = {name: _check_type(PARAMETERS[name], value) for name, value in data.items()}
        cfg = cls(**clean)
        cfg.validate()
        return cfg

    @classmethod
    def from_yaml(cls, path: str | Path) -> "RunConfig":
        data = read_yaml(path, "config file")
        if data is not None and not isinstance(data, dict):
            raise ConfigError(f"config file {str(path)!r} must hold a mapping of keys to values")
        return cls.from_dict(data)

    def replace(self, **changes) -> "RunConfig":
        return RunConfig.from_dict({**self.to_dict(), **changes})

    def to_dict(self) -> dict:
        """Every key as given (None where a default is derived); plain YAML/JSON types."""
        d = {f.name: _plain(getattr(self, f.name)) for f in fields(self)}
        if self.max_overlap_derived:
            d["max_overlap"] = None
        return d

    @functools.cached_property
    def resolved(self) -> "ResolvedConfig":
        """Every parameter with the None defaults filled in (what the run actually uses): the one
        place the derived values have a name, the same name as the key (``cfg.resolved.r_large``)."""
        d = self.to_dict()
        d.update(
            r_large=2.0 * self.r_small if self.r_large is None else float(self.r_large),
            drum_radius=40.0 * self.r_small if self.drum_radius is None else float(self.drum_radius),
            mu_sl=0.5 * (self.mu_ss + self.mu_ll) if self.mu_sl is None else float(self.mu_sl),
            mu_cap_s=float(self.mu_sw) if self.mu_cap_s is None else float(self.mu_cap_s),
            mu_cap_l=float(self.mu_lw) if self.mu_cap_l is None else float(self.mu_cap_l),
            skin=0.4 * self.r_small if self.skin is None else float(self.skin),
            max_overlap=self.max_overlap,
        )
        d["slice_width"] = 2.0 * d["r_large"] if self.slice_width is None else float(self.slice_width)
        radii = ResolvedConfig(**d)  # the counts need the resolved radii: n_grains is filled in last
        return dataclasses.replace(radii, n_grains=sum(_grain_counts(self, radii)))

    def config_hash(self) -> str:
        """SHA-256 of every resolved parameter that changes the result's bits (the BIT_NEUTRAL keys
        left out): a checkpoint resumes only the run it came from, with any bit-neutral change."""
        d = {k: v for k, v in self.resolved.to_dict().items() if k not in BIT_NEUTRAL}
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()

    # ---- validation -----------------------------------------------------------------------
    def validate(self) -> None:
        try:
            self._validate()
        except (OverflowError, ZeroDivisionError) as exc:
            raise ConfigError(f"the parameters give no finite derived constants ({exc}); "
                              "check radii, density, k0 and gamma0 for extreme values") from None

    def _validate(self) -> None:
        for p in PARAMETERS.values():
            value = getattr(self, p.name)
            if value is None or p.kind in ("bool", "choice"):
                if p.kind == "choice" and value is not None and value not in p.choices:
                    raise ConfigError(f"{p.name} = {value!r} is not allowed; allowed: {p.range_text()}")
                continue
            for k, v in enumerate(value if p.kind == "floats" else [value]):
                if not p.in_range(v):
                    where = f"{p.name}[{k}]" if p.kind == "floats" else p.name
                    raise ConfigError(f"{where} = {v!r} is out of range; allowed: {p.range_text()}")
        res = self.resolved
        if res.r_large <= self.r_small:
            raise ConfigError(
                f"r_large = {res.r_large!r} must be larger than r_small = {self.r_small!r} (R_L > R_S)"
            )
        if self.dt_fraction < MIN_DT_FRACTION:
            tc = self.collision_time
            raise ConfigError(
                f"dt_fraction = {self.dt_fraction!r} gives dt = {tc / self.dt_fraction:.3g} s, above the "
                f"stability limit; allowed: dt_fraction >= {MIN_DT_FRACTION:g} (dt <= t_c/{MIN_DT_FRACTION:g} "
                f"= {tc / MIN_DT_FRACTION:.3g} s; explicit integration diverges beyond dt = 2/omega0 = t_c/1.57)"
            )
        if res.drum_radius < 3 * res.r_large:
            raise ConfigError(
                f"drum_radius = {res.drum_radius!r} is too narrow for the grains; allowed: >= 3 R_L = {3 * res.r_large!r} m"
            )
        if self.drum_length < 4 * res.r_large:
            raise ConfigError(
                f"drum_length = {self.drum_length!r} is too short for the grains; allowed: >= 4 R_L = {4 * res.r_large!r} m"
            )
        if res.slice_width > self.drum_length:
            raise ConfigError(
                f"slice_width = {res.slice_width!r} exceeds drum_length = {self.drum_length!r}; "
                f"allowed: 0 < slice_width <= drum_length"
            )
        for k, rev in enumerate(self.snapshot_revolutions or ()):
            if rev > self.revolutions + 1e-9:
                raise ConfigError(
                    f"snapshot_revolutions[{k}] = {rev!r} lies beyond the run's end; allowed: "
                    f"0 <= snapshot revolution <= revolutions = {self.revolutions!r}"
                )
        if self.max_overlap is None:
            raise ConfigError("max_overlap = null could not be derived from these parameters; give max_overlap "
                              "(0 < max_overlap < 1)")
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

    @property
    def impact_speed(self) -> float:
        """Fastest impact the drum allows (m/s): free fall across the diameter, sqrt(2 g 2 R_d),
        plus the wall speed 2 pi f R_d."""
        r_d = self.resolved.drum_radius
        return math.sqrt(4.0 * self.gravity * r_d) + self.omega_drum * r_d

    @property
    def impact_overlap(self) -> float:
        """Largest overlap at impact_speed over the pair types, as a fraction of the pair's smaller
        radius: v sqrt(m_eff/k) / R_min (the undamped spring's amplitude)."""
        rmin = self._pair_min_radius()
        worst = 0.0
        for name, (reff, meff) in self._pair_geometry().items():
            k, _ = self.pair_stiffness(reff)
            worst = max(worst, self.impact_speed * math.sqrt(meff / k) / rmin[name])
        return worst

    # ---- derived geometry and counts ---------------------------------------------------------
    @property
    def drum_volume(self) -> float:
        return math.pi * self.resolved.drum_radius**2 * self.drum_length

    @property
    def grain_volume_small(self) -> float:
        return 4.0 / 3.0 * math.pi * self.r_small**3

    @property
    def grain_volume_large(self) -> float:
        return 4.0 / 3.0 * math.pi * self.resolved.r_large**3

    @property
    def mass_small(self) -> float:
        return self.density * self.grain_volume_small

    @property
    def mass_large(self) -> float:
        return self.density * self.grain_volume_large

    def _counts(self) -> tuple[int, int]:
        return _grain_counts(self, self.resolved)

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

    def slice_edges(self) -> np.ndarray:
        """Edges of the axial slices (m): as many whole slices of about slice_width as fit in l."""
        n = max(1, int(round(self.drum_length / self.resolved.slice_width)))
        return np.linspace(0.0, self.drum_length, n + 1)

    def cap_gap_edges(self) -> np.ndarray:
        """Edges of the surface-gap bins at an end cap (m): width R_S/4 from 0 to 2 R_L."""
        width = 0.25 * self.r_small
        n = int(math.ceil(2.0 * self.resolved.r_large / width - 1e-9))
        return width * np.arange(n + 1)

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
        rs, rl, ms, ml = self.r_small, self.resolved.r_large, self.mass_small, self.mass_large
        return {
            "SS": (rs / 2, ms / 2),
            "SL": (rs * rl / (rs + rl), ms * ml / (ms + ml)),
            "LL": (rl / 2, ml / 2),
            "SW": (rs, ms),
            "LW": (rl, ml),
        }

    def _pair_min_radius(self) -> dict[str, float]:
        """The smaller radius of each pair type (the engine's overlaps are fractions of it)."""
        rs, rl = self.r_small, self.resolved.r_large
        return {"SS": rs, "SL": rs, "LL": rl, "SW": rs, "LW": rl}

    def pair_stiffness(self, reff: float) -> tuple[float, float]:
        """k_ij = k0 Reff/R0 (N/m) and gamma_ij = gamma0 (Reff/R0)^2 (kg/s), shortcut included."""
        return self.k0_eff * reff / self.r0, self.gamma0_eff * (reff / self.r0) ** 2

    def pair_table(self) -> dict[str, dict[str, float]]:
        """Per pair type: Reff, m_eff, k, gamma, mu, collision time, restitution (clipped and not)."""
        mu = {"SS": self.mu_ss, "SL": self.resolved.mu_sl, "LL": self.mu_ll, "SW": self.mu_sw, "LW": self.mu_lw}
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
        """mu[i, j], i, j in {S = 0, L = 1, cylinder wall = MU_CYLINDER = 2, end caps = MU_CAPS = 3};
        wall-wall entries are 0."""
        m = np.zeros((4, 4))
        m[0, 0], m[1, 1] = self.mu_ss, self.mu_ll
        m[0, 1] = m[1, 0] = self.resolved.mu_sl
        m[0, MU_CYLINDER] = m[MU_CYLINDER, 0] = self.mu_sw
        m[1, MU_CYLINDER] = m[MU_CYLINDER, 1] = self.mu_lw
        m[0, MU_CAPS] = m[MU_CAPS, 0] = self.resolved.mu_cap_s
        m[1, MU_CAPS] = m[MU_CAPS, 1] = self.resolved.mu_cap_l
        return m


def _grain_counts(cfg: RunConfig, res) -> tuple[int, int]:
    """(N_S, N_L): from n_grains if given, else from the fill; ``res`` holds the resolved radii."""
    x = cfg.small_volume_fraction
    vs, vl = 4.0 / 3.0 * math.pi * cfg.r_small**3, 4.0 / 3.0 * math.pi * res.r_large**3
    if cfg.n_grains is not None:
        # N_S vs = x V, N_L vl = (1-x) V, N_S + N_L = N
        ratio = (x / vs) / ((1 - x) / vl)  # N_S / N_L
        n_large = int(round(cfg.n_grains / (1.0 + ratio)))
        return cfg.n_grains - n_large, n_large
    solid = cfg.fill_fraction * cfg.packing_fraction * math.pi * res.drum_radius**2 * cfg.drum_length
    return int(round(x * solid / vs)), int(round((1 - x) * solid / vl))


def _resolved_to_dict(self) -> dict:
    return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}


# The resolved record: RunConfig's keys, each with the value the run uses (no None defaults left).
ResolvedConfig = dataclasses.make_dataclass(
    "ResolvedConfig", [(f.name, f.type) for f in fields(RunConfig)], frozen=True,
    namespace={"to_dict": _resolved_to_dict,
               "__doc__": "Every RunConfig key with the None defaults filled in (RunConfig.resolved); "
                          "to_dict() gives plain YAML/JSON types."})
ResolvedConfig.__module__ = __name__

# Names that once stood for a parameter (attributes of RunConfig): a config file using one is
# told the key.
RENAMED_KEYS = {"R_L": "r_large", "R_d": "drum_radius", "skin_m": "skin", "slice_width_m": "slice_width",
                "mu_small_large": "mu_sl", "mu_cap_small": "mu_cap_s", "mu_cap_large": "mu_cap_l"}


def renamed_key_error(key: str) -> str | None:
    """The message for a retired parameter name, or None when ``key`` is not one."""
    if key not in RENAMED_KEYS:
        return None
    return f"key {key!r} is not a parameter; the key is {RENAMED_KEYS[key]!r} (rename it)"


# The table, by name (RunConfig's field order), and the keys that change no result bit.
PARAMETERS: dict[str, Param] = {
    f.name: dataclasses.replace(f.metadata["param"], name=f.name) for f in fields(RunConfig)
}
BIT_NEUTRAL: frozenset[str] = frozenset(name for name, p in PARAMETERS.items() if p.bit_neutral)


def json_schema_properties(exclude=()) -> dict:
    """JSON-schema ``properties`` of every run parameter (for the ``run:`` part of a study file)."""
    return {name: p.json_schema() for name, p in PARAMETERS.items() if name not in exclude}


def markdown_table() -> str:
    """The parameter table of docs/parameters.md (`bandsim params --markdown` writes it)."""
    rows = ["| key | type | unit | default | allowed | meaning | changes results |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    for p in PARAMETERS.values():
        kind = {"floats": "list of floats", "choice": "string"}.get(p.kind, p.kind)
        if p.nullable:
            kind += " or null"
        rows.append(f"| `{p.name}` | {kind} | {p.unit or '–'} | {p.default_text()} | {p.range_text()} | "
                    f"{p.doc} | {'no' if p.bit_neutral else 'yes'} |")
    return "\n".join(rows) + "\n"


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


def read_yaml(path, what: str, error: type[Exception] = ConfigError):
    """The parsed YAML file ``path``, or ``error`` naming it (``what``: "config file", say) when
    it does not exist or is not valid YAML."""
    import yaml

    path = Path(path)
    if not path.is_file():
        raise error(f"{what} {str(path)!r} does not exist")
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise error(f"{what} {str(path)!r} is not valid YAML: {exc}") from None


def _plain(value):
    """Tuples (snapshot_revolutions) as lists, for YAML and JSON."""
    return list(value) if isinstance(value, tuple) else value


def _number(p: Param, value, where: str):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(f"{where} = {value!r} has the wrong type; expected a number ({p.range_text()})")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{where} = {value!r} is not finite; allowed: {p.range_text()}")
    return value


def _check_type(p: Param, value):
    """The value in its canonical Python type, or ConfigError naming key, value and allowed range."""
    if value is None:
        if p.nullable:
            return None
        raise ConfigError(f"{p.name} = None is not allowed; give a value ({p.range_text()})")
    if p.kind == "bool":
        if not isinstance(value, (bool, np.bool_)):
            raise ConfigError(f"{p.name} = {value!r} has the wrong type; expected true or false")
        return bool(value)
    if p.kind == "choice":
        if not isinstance(value, str) or value not in p.choices:
            raise ConfigError(f"{p.name} = {value!r} is not allowed; allowed: {p.range_text()}")
        return value
    if p.kind == "floats":
        if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
            raise ConfigError(f"{p.name} = {value!r} has the wrong type; expected {p.range_text()}")
        return tuple(_number(p, v, f"{p.name}[{k}]") for k, v in enumerate(value))
    if p.kind == "int":
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ConfigError(f"{p.name} = {value!r} has the wrong type; expected an integer ({p.range_text()})")
        return int(value)
    return _number(p, value, p.name)
