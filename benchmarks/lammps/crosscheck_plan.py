"""The cross-check's plan: its scenes and variants, each variant's config, and where each file goes.

A variant is one code at one time step with its own settings (VARIANTS); a scene is a drum with a
grain count, a run length and the variants run in it. Every variant of a scene and seed starts
from the same settled bed.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

# name: (engine, config overrides, time step: "base" = dt_fraction of the scene, "resolved")
VARIANTS = {
    "bandsim": ("bandsim", {}, "base"),
    "bandsim_explicit": ("bandsim", {"friction_solver": "explicit"}, "base"),
    "bandsim_resolved": ("bandsim", {}, "resolved"),
    "bandsim_explicit_resolved": ("bandsim", {"friction_solver": "explicit"}, "resolved"),
    "lammps": ("lammps", {}, "base"),
    "lammps_unclipped": ("lammps", {"limit_damping": False}, "base"),
    "lammps_resolved": ("lammps", {}, "resolved"),
}
LAMMPS_ONLY_KEYS = ("limit_damping",)  # deck options, not bandsim keys
# pairs of variants compared (when both ran), in the order of the table
COMPARISONS = [
    ("bandsim", "lammps"), ("bandsim_explicit", "lammps"), ("bandsim", "bandsim_explicit"),
    ("lammps_unclipped", "lammps"),
    ("lammps_resolved", "lammps"), ("bandsim", "lammps_resolved"),
    ("bandsim_explicit", "lammps_resolved"), ("bandsim_resolved", "lammps_resolved"),
    ("bandsim_explicit_resolved", "lammps_resolved"), ("bandsim_resolved", "bandsim"),
]


@dataclasses.dataclass
class Scene:
    name: str
    grains: int
    revolutions: float
    variants: list[str]


def scenes_of(args) -> list[Scene]:
    """The scenes the options ask for (--scenes), in that order."""
    every = dict(main=Scene("main", args.grains, args.revolutions, args.variants),
                 resolved=Scene("resolved", args.resolved_grains, args.resolved_revolutions,
                                args.resolved_variants))
    return [every[s] for s in args.scenes]


def scene_config(args, scene: Scene, seed: int):
    """The scene's RunConfig (paper's contact law; drum radius, fill, dt from the options)."""
    from bandsim.bench import drum_length_for
    from bandsim.params import RunConfig

    base = RunConfig(drum_radius=args.drum_radius, fill_fraction=args.fill, mu_ss=args.mu_ss,
                     mu_ll=args.mu_ll, mu_sw=args.mu_sw, mu_lw=args.mu_lw,
                     dt_fraction=args.dt_fraction, sample_every_rev=args.sample_every,
                     slice_width=args.slice_width, revolutions=scene.revolutions, seed=seed)
    return base.replace(drum_length=drum_length_for(scene.grains, base), n_grains=scene.grains)


def resolved_dt(cfg, factor: float) -> float:
    """factor * m_t/gamma_t (s) for the S-S contact, m_t = (2/7) m_eff = m_S/7 (solid spheres,
    spin included): the relaxation time of the viscous friction branch; explicit updates of it
    are stable for dt < 2 m_t/gamma_t on an isolated contact, less with several contacts."""
    return factor * (cfg.mass_small / 7.0) / cfg.gamma_t


def variant_config(args, scene: Scene, seed: int, variant: str):
    """(RunConfig of the variant, LAMMPS deck options)."""
    engine, overrides, step = VARIANTS[variant]
    cfg = scene_config(args, scene, seed)
    lmp_opts = {k: overrides[k] for k in LAMMPS_ONLY_KEYS if k in overrides}
    keys = {k: v for k, v in overrides.items() if k not in LAMMPS_ONLY_KEYS}
    if step == "resolved":
        keys["dt_fraction"] = cfg.collision_time / resolved_dt(cfg, args.resolved_dt_factor)
    return cfg.replace(**keys), lmp_opts


def config_attrs(cfg) -> dict:
    """A run file's attributes that follow from its config, written first (as bandsim runs do)."""
    return dict(n_small=cfg.n_small, n_large=cfg.n_large, dt=cfg.dt, collision_time=cfg.collision_time)


def plan(args, scenes: list[Scene]) -> tuple[list, list]:
    """(beds, runs) to make: (scene, seed) for every bed, (scene, variant, seed) for every run."""
    beds = [(sc, seed) for sc in scenes for seed in args.seeds]
    runs = [(sc, v, seed) for sc in scenes for v in sc.variants for seed in args.seeds]
    return beds, runs


def uses_lammps(scenes: list[Scene]) -> bool:
    return any(VARIANTS[v][0] == "lammps" for sc in scenes for v in sc.variants)


def run_path(out: Path, scene: str, variant: str, seed: int) -> Path:
    return out / scene / f"{variant}_s{seed}.nc"


def bed_path(out: Path, scene: str, seed: int) -> Path:
    return out / scene / f"bed_s{seed}.npz"
