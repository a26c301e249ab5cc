"""Cross-check against LAMMPS (issue 11): the same drum, the same settled beds, the same analysis.

    python benchmarks/lammps/crosscheck.py [--scenes main resolved] [--seeds 1 2 3 4] [--jobs 2]
        [--grains 3000] [--revolutions 30] [--resolved-grains 300] [--resolved-revolutions 1]
        [--out results/crosscheck]

Method (docs/crosscheck.md):
- Scenes. "main": drum radius 4.8 cm, 20 % fill, `--grains` grains (the drum length that holds
  them), `--revolutions` revolutions at dt = t_c/--dt-fraction. "resolved": the same drum
  radius and fill with few grains and a short run, where LAMMPS can also afford a time step that
  resolves its explicit friction: dt = --resolved-dt-factor * m_t/gamma_t (m_t = m_S/7 with
  spin: the S-S contact), far below the stability bound 2 m_t/gamma_t of the viscous branch.
- Per seed one bed, settled by bandsim (runner.prepare), from which every variant starts:
  bandsim (implicit friction), bandsim_explicit (`friction_solver: explicit`, skipped with a
  message while the config does not know the key), lammps (in.drum.template), lammps_resolved
  (LAMMPS at the resolved dt), bandsim_resolved (bandsim at it) and others listed by --variants /
  --resolved-variants (lammps_unclipped: no limit_damping).
- Every variant writes one run file in bandsim's schema (docs/schema.md): cs, cl per slice,
  kinetic_energy, radial_segregation and surface_angle, all from bandsim.observe's functions
  (and System.kinetic_energy) on the positions and velocities, for LAMMPS from a dump every
  sample (0.1 revolution); plus cap_cs, cap_cl by surface gap to each cap (schema version 2).
- Compared, per scene, between variants, as means over seeds with 95 % confidence intervals
  (Student t), and as the difference of two means (Welch): Delta_seg(t) sample by sample and
  over the late window, c_s(z)/cbar_s in the slices next to the caps and the S share of the
  beads touching the caps (window averages), the dynamic angle of repose, the radial index and
  the kinetic energy (window averages). Window: the last half of the run (--window-start).
- Output under --out: the run files, summary.csv (per variant), comparisons.csv (per pair of
  variants), delta_seg_series.csv, cap_profile.csv, per_run.csv (every run's numbers),
  crosscheck.json (all of it, with the options and versions), and the table printed.

Runs that exist are not rerun (--force reruns them); --analyze-only reads what exists.
A tiny try (a couple of minutes): --grains 300 --revolutions 0.2 --resolved-grains 200
--resolved-revolutions 0.05 --sample-every 0.05 --seeds 1 2 --out results/crosscheck_tiny
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lmpdrum  # noqa: E402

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
LAMMPS_ONLY_KEYS = ("limit_damping",)
# pairs of variants compared (when both ran), in the order of the table
COMPARISONS = [
    ("bandsim", "lammps"), ("bandsim_explicit", "lammps"), ("bandsim", "bandsim_explicit"),
    ("lammps_unclipped", "lammps"),
    ("lammps_resolved", "lammps"), ("bandsim", "lammps_resolved"),
    ("bandsim_explicit", "lammps_resolved"), ("bandsim_resolved", "lammps_resolved"),
    ("bandsim_explicit_resolved", "lammps_resolved"), ("bandsim_resolved", "bandsim"),
]
METRICS = ("delta_seg_window", "delta_seg_final", "surface_angle_deg", "radial_segregation",
           "kinetic_energy_J", "cap_small_share")
METRIC_TEXT = {
    "delta_seg_window": "Delta_seg, window mean",
    "delta_seg_final": "Delta_seg, last sample",
    "surface_angle_deg": "angle of repose (deg)",
    "radial_segregation": "radial index 1-<r>S/<r>L",
    "kinetic_energy_J": "kinetic energy (J)",
    "cap_small_share": "S share at the caps",
}


@dataclasses.dataclass
class Scene:
    name: str
    grains: int
    revolutions: float
    variants: list[str]


# ---- configuration -------------------------------------------------------------------------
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
    """(RunConfig of the variant, LAMMPS options) or raises ConfigError (key unknown to bandsim)."""
    engine, overrides, step = VARIANTS[variant]
    cfg = scene_config(args, scene, seed)
    lmp_opts = {k: overrides[k] for k in LAMMPS_ONLY_KEYS if k in overrides}
    keys = {k: v for k, v in overrides.items() if k not in LAMMPS_ONLY_KEYS}
    if step == "resolved":
        keys["dt_fraction"] = cfg.collision_time / resolved_dt(cfg, args.resolved_dt_factor)
    return cfg.replace(**keys), lmp_opts


# ---- observables (the same functions for both codes) ---------------------------------------
# Both codes' samples go through bandsim.runner.Recorder, the recorder of every bandsim run: the
# same observables (bandsim.observe) and the same run-file schema. A LAMMPS frame is handed to it
# as a `Frame` with the attributes the recorder reads.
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


def run_attrs(cfg, extra: dict) -> dict:
    return dict(n_small=cfg.n_small, n_large=cfg.n_large, dt=cfg.dt, collision_time=cfg.collision_time, **extra)


def _write(ds, path: Path):
    from bandsim.store import write_netcdf

    write_netcdf(ds, path)


# ---- bandsim ---------------------------------------------------------------------------------
def run_bandsim(cfg, bed: dict, extra: dict):
    """The rotating phase from ``bed``, sampled every sample_every_rev (as runner.simulate)."""
    from bandsim.runner import Recorder
    from bandsim.system import SimulationError, System

    system = System.from_config(cfg, bed["pos"], bed["radius"], bed["species"],
                                vel=bed["vel"], omega=bed["omega"])
    system.omega_drum = cfg.omega_drum
    recorder = Recorder(cfg)
    n_samples = int(math.floor(cfg.revolutions / cfg.sample_every_rev + 1e-9))
    recorder.sample(system)
    stop = ""
    t0 = time.perf_counter()
    for _ in range(n_samples):
        try:
            system.run(recorder.per_sample)
        except SimulationError as exc:
            stop = str(exc)
            break
        recorder.sample(system)
    wall = time.perf_counter() - t0
    extra = dict(extra, steps=system.steps, rotation_wall_time_s=wall,
                 particle_steps_per_s=system.n * system.steps / wall if wall > 0 else 0.0,
                 worst_overlap=system.worst_overlap,
                 friction_solver=str(getattr(cfg, "friction_solver", "implicit")))
    return recorder.dataset(system, run_attrs(cfg, extra), complete=not stop, stop_reason=stop)


def bandsim_child_main(spec_path: str) -> int:
    """Child process: one bandsim run from a bed, as described by a JSON spec."""
    from bandsim.params import RunConfig

    spec = json.loads(Path(spec_path).read_text())
    bed, _, _ = lmpdrum.load_bed(spec["bed"])
    cfg = RunConfig.from_dict(spec["config"])
    ds = run_bandsim(cfg, bed, spec["attrs"])
    _write(ds, Path(spec["out"]))
    print(json.dumps(dict(complete=int(ds.attrs["complete"]), stop_reason=ds.attrs["stop_reason"])))
    return 0


def settle_child_main(spec_path: str) -> int:
    from bandsim.params import RunConfig

    spec = json.loads(Path(spec_path).read_text())
    cfg = RunConfig.from_dict(spec["config"])
    t0 = time.perf_counter()
    bed = lmpdrum.settle_bed(cfg)
    lmpdrum.save_bed(Path(spec["out"]), bed, cfg, settle_wall_s=time.perf_counter() - t0)
    return 0


def _child(kind: str, spec: dict, workdir: Path, name: str) -> str:
    workdir.mkdir(parents=True, exist_ok=True)
    spec_path = workdir / f"{name}.spec.json"
    spec_path.write_text(json.dumps(spec))
    cmd = [sys.executable, str(Path(__file__).resolve()), f"--_{kind}", str(spec_path)]
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    res = subprocess.run(cmd, capture_output=True, text=True, env=env)
    (workdir / f"{name}.stderr").write_text(res.stderr)
    if res.returncode != 0:
        raise RuntimeError(f"{name}: {' '.join(cmd)} failed (exit {res.returncode}):\n{res.stderr[-2000:]}")
    return res.stdout


# ---- LAMMPS ----------------------------------------------------------------------------------
def run_lammps_variant(cfg, bed: dict, workdir: Path, name: str, extra: dict, limit_damping=True):
    """LAMMPS from ``bed`` with a dump every sample; the dump converted into a run Dataset."""
    from bandsim.runner import Recorder, steps_per_sample
    from bandsim.system import System

    per = steps_per_sample(cfg)
    n_samples = int(math.floor(cfg.revolutions / cfg.sample_every_rev + 1e-9))
    steps = n_samples * per
    data = lmpdrum.write_data(workdir / f"{name}.data", bed, cfg, title=name)
    dump = workdir / f"{name}.dump"
    deck = lmpdrum.render_deck(cfg, data.name, lmpdrum.dump_output(steps, per, dump.name),
                               limit_damping=limit_damping)
    t0 = time.perf_counter()
    log = lmpdrum.run_lammps(deck, workdir, name, nproc=1)
    wall = time.perf_counter() - t0
    loop = lmpdrum.loop_times(log)[-1]
    n = len(bed["radius"])
    ke_system = System.from_config(cfg, bed["pos"], bed["radius"], bed["species"])  # grain-id order
    radius = np.asarray(bed["radius"], float)
    species = np.asarray(bed["species"])
    recorder = Recorder(cfg)
    for step, a in lmpdrum.read_dump(dump, n):
        if not np.array_equal(a[:, 1].astype(np.int64) - 1, species):
            raise lmpdrum.LammpsError(f"{dump}: step {step}: atom types do not match the bed")
        pos, vel, omega = a[:, 2:5], a[:, 5:8], a[:, 8:11]
        recorder.sample(Frame(step * cfg.dt, pos, radius, species,
                              ke_system.kinetic_energy(vel=vel, omega=omega)))
    if recorder.n != n_samples + 1:
        raise lmpdrum.LammpsError(f"{dump}: {recorder.n} frames, expected {n_samples + 1}")
    extra = dict(extra, steps=steps, rotation_wall_time_s=loop["wall_s"], wall_time_s=wall,
                 particle_steps_per_s=loop["particle_steps_per_s"],
                 friction_solver="explicit (LAMMPS linear_nohistory)",
                 lammps_limit_damping=int(limit_damping))
    ds = recorder.dataset(ke_system, run_attrs(cfg, extra))
    dump.unlink()  # converted: the run file holds what the analysis reads
    return ds


# ---- the runs ---------------------------------------------------------------------------------
def run_path(out: Path, scene: str, variant: str, seed: int) -> Path:
    return out / scene / f"{variant}_s{seed}.nc"


def bed_path(out: Path, scene: str, seed: int) -> Path:
    return out / scene / f"bed_s{seed}.npz"


def start_check(args, sc: Scene) -> dict:
    """contact_check.py's drum start check (both codes from the scene's first bed, a small dt:
    every grain's change of velocity and spin must agree to 1 %), in its own process."""
    work = args.out / sc.name / "work" / "start_check"
    out = work / "start_check.json"
    cmd = [sys.executable, str(Path(__file__).resolve().parent / "contact_check.py"), "--bed",
           str(bed_path(args.out, sc.name, args.seeds[0])), "--workdir", str(work), "--json", str(out)]
    res = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, NUMBA_NUM_THREADS="1"))
    if res.returncode not in (0, 1) or not out.exists():
        raise RuntimeError(f"{' '.join(cmd)} failed (exit {res.returncode}):\n{res.stderr[-2000:]}")
    print(f"[{sc.name}] " + res.stdout.strip(), flush=True)
    return json.loads(out.read_text())


def plan(args, scenes: list[Scene]):
    """Beds and runs to make; variants that bandsim's config refuses are skipped with a message."""
    from bandsim.params import ConfigError

    beds, runs, skipped = [], [], []
    for sc in scenes:
        for seed in args.seeds:
            beds.append((sc, seed))
        for v in sc.variants:
            try:
                variant_config(args, sc, args.seeds[0], v)
            except ConfigError as exc:
                reason = str(exc).split("; allowed keys")[0]
                skipped.append((sc.name, v, reason))
                print(f"[{sc.name}] variant {v} skipped: bandsim's config refuses it ({reason})")
                continue
            for seed in args.seeds:
                runs.append((sc, v, seed))
    return beds, runs, skipped


def make_bed(args, sc: Scene, seed: int) -> Path:
    path = bed_path(args.out, sc.name, seed)
    if path.exists() and not args.force:
        return path
    cfg = scene_config(args, sc, seed)
    _child("settle", dict(config=cfg.to_dict(), out=str(path)), args.out / sc.name / "work",
           f"bed_s{seed}")
    return path


def make_run(args, sc: Scene, variant: str, seed: int) -> dict:
    from bandsim import __version__

    path = run_path(args.out, sc.name, variant, seed)
    if path.exists() and not args.force:
        return dict(scene=sc.name, variant=variant, seed=seed, status="exists", path=str(path))
    engine, _, _ = VARIANTS[variant]
    cfg, lmp_opts = variant_config(args, sc, seed, variant)
    bpath = bed_path(args.out, sc.name, seed)
    attrs = dict(engine=engine, variant=variant, scene=sc.name, bed_file=str(bpath),
                 crosscheck_version=1, bed_bandsim_version=__version__)
    work = args.out / sc.name / "work"
    name = f"{variant}_s{seed}"
    t0 = time.perf_counter()
    status = "ran"
    try:
        if engine == "bandsim":
            res = json.loads(_child("bandsim", dict(bed=str(bpath), config=cfg.to_dict(), attrs=attrs,
                                                    out=str(path)), work, name).strip().splitlines()[-1])
            if not res["complete"]:
                status = f"stopped ({res['stop_reason']}); the samples before the stop are kept"
        else:
            bed, _, _ = lmpdrum.load_bed(bpath)
            info = lmpdrum.ensure_lammps(log=lambda m: print(m, flush=True))
            attrs["lammps_version"] = info["version"]
            ds = run_lammps_variant(cfg, bed, work, name, attrs, **lmp_opts)
            _write(ds, path)
    except Exception as exc:  # one failed run must not lose the others
        return dict(scene=sc.name, variant=variant, seed=seed, status="failed", error=str(exc),
                    wall_s=time.perf_counter() - t0)
    return dict(scene=sc.name, variant=variant, seed=seed, status=status, path=str(path),
                wall_s=time.perf_counter() - t0)


# ---- statistics ----------------------------------------------------------------------------
def mean_ci(values, level=0.95):
    """(n, mean, half-width of the Student-t confidence interval); NaN half-width for n < 2."""
    from scipy import stats

    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    n = v.size
    if n == 0:
        return 0, float("nan"), float("nan")
    if n < 2:
        return 1, float(v[0]), float("nan")
    half = stats.t.ppf(0.5 + level / 2, n - 1) * v.std(ddof=1) / math.sqrt(n)
    return n, float(v.mean()), float(half)


def welch_ci(a, b, level=0.95):
    """(difference of means a - b, half-width of its Welch confidence interval)."""
    from scipy import stats

    a = np.asarray([x for x in a if np.isfinite(x)], dtype=float)
    b = np.asarray([x for x in b if np.isfinite(x)], dtype=float)
    if a.size == 0 or b.size == 0:
        return float("nan"), float("nan")
    diff = float(a.mean() - b.mean())
    if a.size < 2 or b.size < 2:
        return diff, float("nan")
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    se = math.sqrt(va + vb)
    if se == 0:
        return diff, 0.0
    df = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    return diff, float(stats.t.ppf(0.5 + level / 2, df) * se)


# ---- analysis ----------------------------------------------------------------------------------
def run_metrics(ds, window_start: float, cap_width: float) -> dict:
    """Per-run numbers: window means (rotation >= window_start * last rotation) and series."""
    from bandsim.analysis.segregation import delta_seg

    rot = ds["rotation"].values
    late = rot >= window_start * rot[-1] - 1e-9
    length = float(ds.attrs["drum_length"])
    cs = ds["cs"].transpose("time", "z").values
    z = ds["z"].values
    dseg = np.atleast_1d(delta_seg(cs, z, length))
    width = np.diff(np.concatenate([[0.0], 0.5 * (z[1:] + z[:-1]), [length]]))
    # c_s / cbar_s per slice (beads per m over the mean), averaged over the window
    cbar = cs.sum(axis=1, keepdims=True) / length
    profile = np.mean((cs / width) / cbar, axis=0, where=late[:, None])
    k = max(1, int(round(cap_width / float(np.median(width)))))
    cap_profile = 0.5 * (profile[:k] + profile[::-1][:k])  # both caps folded: slice 0 at the cap
    cap_cs = ds["cap_cs"].values[late]  # (time, cap, gap)
    cap_cl = ds["cap_cl"].values[late]
    touching = ds["gap"].values < float(ds.attrs["r_large"])  # surface within R_L of the cap
    s = cap_cs[:, :, touching].sum()
    t = s + cap_cl[:, :, touching].sum()
    return dict(
        rotation=rot, delta_seg=dseg, cap_profile=cap_profile,
        cap_profile_z=np.cumsum(width[:k]) - 0.5 * width[:k],
        delta_seg_window=float(np.mean(dseg[late])), delta_seg_final=float(dseg[-1]),
        surface_angle_deg=float(np.nanmean(ds["surface_angle"].values[late])),
        radial_segregation=float(np.mean(ds["radial_segregation"].values[late])),
        kinetic_energy_J=float(np.mean(ds["kinetic_energy"].values[late])),
        cap_small_share=float(s / t) if t else float("nan"),
        particle_steps_per_s=float(ds.attrs.get("particle_steps_per_s", float("nan"))),
        complete=int(ds.attrs.get("complete", 1)),
    )


def analyze(args, scenes: list[Scene]) -> dict:
    import pandas as pd
    import xarray as xr

    summary, comparisons, series_rows, cap_rows, per_run = [], [], [], [], []
    for sc in scenes:
        metrics = {}
        for v in sc.variants:
            ms = []
            for seed in args.seeds:
                path = run_path(args.out, sc.name, v, seed)
                if not path.exists():
                    continue
                with xr.open_dataset(path) as ds:
                    m = run_metrics(ds.load(), args.window_start, args.cap_width)
                if not m["complete"]:
                    print(f"[{sc.name}] {v} seed {seed}: incomplete run ({path}); left out")
                    continue
                ms.append(m)
                per_run.append(dict(scene=sc.name, variant=v, seed=seed,
                                    **{k: m[k] for k in METRICS + ("particle_steps_per_s",)}))
            if ms:
                metrics[v] = ms
        for v, ms in metrics.items():
            for key in METRICS + ("particle_steps_per_s",):
                n, mean, half = mean_ci([m[key] for m in ms])
                summary.append(dict(scene=sc.name, variant=v, metric=key, n=n, mean=mean,
                                    ci95=half, low=mean - half, high=mean + half))
            nt = min(len(m["delta_seg"]) for m in ms)
            for i in range(nt):
                n, mean, half = mean_ci([m["delta_seg"][i] for m in ms])
                series_rows.append(dict(scene=sc.name, variant=v, sample=i,
                                        rotation=float(np.mean([m["rotation"][i] for m in ms])),
                                        n=n, delta_seg=mean, ci95=half))
            nk = min(len(m["cap_profile"]) for m in ms)
            for i in range(nk):
                n, mean, half = mean_ci([m["cap_profile"][i] for m in ms])
                cap_rows.append(dict(scene=sc.name, variant=v, slice_from_cap=i,
                                     z_from_cap_m=float(ms[0]["cap_profile_z"][i]), n=n,
                                     cs_over_mean=mean, ci95=half))
        for a, b in COMPARISONS:
            if a not in metrics or b not in metrics:
                continue
            for key in METRICS:
                diff, half = welch_ci([m[key] for m in metrics[a]], [m[key] for m in metrics[b]])
                comparisons.append(dict(scene=sc.name, a=a, b=b, metric=key, diff=diff, ci95=half,
                                        consistent=_consistent(diff, half)))
            # Delta_seg(t): at how many samples the difference's interval excludes 0
            nt = min(len(m["delta_seg"]) for m in metrics[a] + metrics[b])
            out_of = [not _consistent(*welch_ci([m["delta_seg"][i] for m in metrics[a]],
                                                [m["delta_seg"][i] for m in metrics[b]]))
                      for i in range(1, nt)]
            worst = max((abs(float(np.mean([m["delta_seg"][i] for m in metrics[a]])
                                   - np.mean([m["delta_seg"][i] for m in metrics[b]])))
                         for i in range(nt)), default=float("nan"))
            comparisons.append(dict(scene=sc.name, a=a, b=b, metric="delta_seg_series",
                                    diff=worst, ci95=float("nan"),
                                    consistent=f"{sum(out_of)}/{len(out_of)} samples differ",
                                    ))
            nk = min(len(m["cap_profile"]) for m in metrics[a] + metrics[b])
            for i in range(nk):
                diff, half = welch_ci([m["cap_profile"][i] for m in metrics[a]],
                                      [m["cap_profile"][i] for m in metrics[b]])
                comparisons.append(dict(scene=sc.name, a=a, b=b, metric=f"cap_profile_slice{i}",
                                        diff=diff, ci95=half, consistent=_consistent(diff, half)))
    warnings = no_effect_warnings(args, scenes)
    out = args.out
    frames = dict(summary=pd.DataFrame(summary), comparisons=pd.DataFrame(comparisons),
                  delta_seg_series=pd.DataFrame(series_rows), cap_profile=pd.DataFrame(cap_rows),
                  per_run=pd.DataFrame(per_run))
    for name, df in frames.items():
        tmp = out / f".{name}.csv.tmp"
        df.to_csv(tmp, index=False)
        os.replace(tmp, out / f"{name}.csv")
    frames["warnings"] = warnings
    return frames


def no_effect_warnings(args, scenes) -> list[str]:
    """A bandsim variant whose every run equals plain bandsim's bit for bit did not take its
    key (e.g. System.from_config not passing friction_solver on): say so."""
    import xarray as xr

    out = []
    for sc in scenes:
        for v in sc.variants:
            engine, overrides, step = VARIANTS[v]
            if engine != "bandsim" or v == "bandsim" or step != "base" or "bandsim" not in sc.variants:
                continue
            same, n = True, 0
            for seed in args.seeds:
                a, b = run_path(args.out, sc.name, v, seed), run_path(args.out, sc.name, "bandsim", seed)
                if not (a.exists() and b.exists()):
                    continue
                with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
                    n += 1
                    same &= bool(np.array_equal(da["kinetic_energy"].values, db["kinetic_energy"].values))
            if n and same:
                msg = (f"[{sc.name}] WARNING: {v} ({overrides}) equals bandsim bit for bit in all {n} "
                       "seeds: the engine did not apply the setting")
                print(msg)
                out.append(msg)
    return out


def _consistent(diff, half):
    if not np.isfinite(diff):
        return "n/a"
    if not np.isfinite(half):
        return "n/a (1 seed)"
    return "yes" if abs(diff) <= half else "NO"


def print_tables(frames, scenes, out=print):
    summary, comp = frames["summary"], frames["comparisons"]
    for sc in scenes:
        s = summary[summary.scene == sc.name] if len(summary) else summary
        if not len(s):
            out(f"\n[{sc.name}] no runs to analyse")
            continue
        variants = [v for v in sc.variants if v in set(s.variant)]
        out(f"\n[{sc.name}] {sc.grains} grains, {sc.revolutions:g} revolutions; mean +- 95 % CI over seeds")
        out(f"{'metric':<27}" + "".join(f"{v:>32}" for v in variants))
        for key in METRICS + ("particle_steps_per_s",):
            cells = []
            for v in variants:
                r = s[(s.variant == v) & (s.metric == key)].iloc[0]
                cells.append(f"{_fmt(r['mean'])} +- {_fmt(r['ci95'])} (n={int(r['n'])})")
            out(f"{METRIC_TEXT.get(key, key):<27}" + "".join(f"{c:>32}" for c in cells))
        c = comp[comp.scene == sc.name] if len(comp) else comp
        if len(c):
            out(f"\n[{sc.name}] differences a - b, 95 % CI (Welch); consistent = the interval holds 0")
            out(f"{'a - b':<38} {'metric':<27} {'difference':>12} {'CI half':>10} {'consistent':>22}")
            for _, r in c.iterrows():
                if r["metric"].startswith("cap_profile_slice") and r["metric"] not in (
                        "cap_profile_slice0", "cap_profile_slice1"):
                    continue
                label = METRIC_TEXT.get(r["metric"], r["metric"])
                if r["metric"] == "delta_seg_series":
                    label = "Delta_seg(t): max |diff|"
                out(f"{r['a'] + ' - ' + r['b']:<38} {label:<27} {_fmt(r['diff']):>12} "
                    f"{_fmt(r['ci95']):>10} {str(r['consistent']):>22}")


def _fmt(x):
    if x is None or not np.isfinite(x):
        return "n/a"
    return f"{x:.3g}"


# ---- command line ------------------------------------------------------------------------------
def parse(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", nargs="+", default=["main", "resolved"], choices=["main", "resolved"])
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4])
    p.add_argument("--jobs", type=int, default=2, help="runs at a time, each on one core (default 2)")
    p.add_argument("--grains", type=int, default=3000, help="main scene: grains (default 3000)")
    p.add_argument("--revolutions", type=float, default=30.0, help="main scene (default 30)")
    p.add_argument("--variants", nargs="+", default=["bandsim", "bandsim_explicit", "lammps"],
                   choices=sorted(VARIANTS), help="main scene (default bandsim bandsim_explicit lammps)")
    p.add_argument("--resolved-grains", type=int, default=300, help="resolved scene (default 300)")
    p.add_argument("--resolved-revolutions", type=float, default=1.0, help="resolved scene (default 1)")
    p.add_argument("--resolved-variants", nargs="+", choices=sorted(VARIANTS),
                   default=["bandsim", "bandsim_explicit", "lammps", "lammps_resolved",
                            "bandsim_resolved"],
                   help="resolved scene (default: these five)")
    p.add_argument("--resolved-dt-factor", type=float, default=0.5,
                   help="resolved dt = factor * m_t/gamma_t of the S-S contact (default 0.5: 4.1e-7 s)")
    p.add_argument("--drum-radius", type=float, default=0.048, help="m (default 0.048)")
    p.add_argument("--fill", type=float, default=0.20, help="fill fraction (default 0.20)")
    p.add_argument("--dt-fraction", type=float, default=30.0, help="dt = t_c/N (default 30, the paper's)")
    p.add_argument("--mu-ss", type=float, default=0.5)
    p.add_argument("--mu-ll", type=float, default=0.5)
    p.add_argument("--mu-sw", type=float, default=0.5)
    p.add_argument("--mu-lw", type=float, default=0.5)
    p.add_argument("--sample-every", type=float, default=0.1, help="revolutions (default 0.1)")
    p.add_argument("--slice-width", type=float, default=0.005, help="m (default 0.005)")
    p.add_argument("--window-start", type=float, default=0.5,
                   help="window averages over rotation >= this fraction of the run (default 0.5)")
    p.add_argument("--cap-width", type=float, default=0.03,
                   help="c_s(z) profile over this distance from each cap, m (default 0.03)")
    p.add_argument("--out", type=Path, default=Path("results/crosscheck"))
    p.add_argument("--force", action="store_true", help="rerun runs and beds that exist")
    p.add_argument("--analyze-only", action="store_true")
    p.add_argument("--skip-start-check", action="store_true",
                   help="leave out the drum start check on each scene's first bed")
    return p.parse_args(argv)


def check_args(args) -> list[str]:
    bad = []
    for name, lo in (("jobs", 1), ("grains", 2), ("resolved_grains", 2)):
        if getattr(args, name) < lo:
            bad.append(f"--{name.replace('_', '-')} = {getattr(args, name)} must be >= {lo}")
    for name in ("revolutions", "resolved_revolutions", "resolved_dt_factor", "sample_every",
                 "slice_width", "cap_width"):
        if not getattr(args, name) > 0:
            bad.append(f"--{name.replace('_', '-')} = {getattr(args, name)} must be > 0")
    if not 0 <= args.window_start < 1:
        bad.append(f"--window-start = {args.window_start} must be in [0, 1)")
    for name in ("revolutions", "resolved_revolutions"):
        if getattr(args, name) < args.sample_every:
            bad.append(f"--{name.replace('_', '-')} = {getattr(args, name)} is shorter than one "
                       f"sample (--sample-every = {args.sample_every})")
    return bad


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    for kind, fn in (("--_bandsim", bandsim_child_main), ("--_settle", settle_child_main)):
        if argv[:1] == [kind]:
            return fn(argv[1])
    args = parse(argv)
    bad = check_args(args)
    if bad:
        print("error: " + "; ".join(bad), file=sys.stderr)
        return 2
    from bandsim.params import ConfigError

    all_scenes = dict(main=Scene("main", args.grains, args.revolutions, args.variants),
                      resolved=Scene("resolved", args.resolved_grains, args.resolved_revolutions,
                                     args.resolved_variants))
    scenes = [all_scenes[s] for s in args.scenes]
    for sc in scenes:
        try:
            cfg = scene_config(args, sc, args.seeds[0])
        except ConfigError as exc:
            opt = "--grains" if sc.name == "main" else "--resolved-grains"
            print(f"error: [{sc.name}] {opt} {sc.grains} with the drum options: {exc}", file=sys.stderr)
            return 2
        line = (f"[{sc.name}] drum {cfg.R_d * 100:.1f} cm x {cfg.drum_length * 100:.1f} cm, "
                f"{cfg.n_small} S + {cfg.n_large} L grains, {sc.revolutions:g} rev, "
                f"dt = t_c/{cfg.dt_fraction:g} = {cfg.dt:.3g} s")
        if any(VARIANTS[v][2] == "resolved" for v in sc.variants):
            line += f"; resolved dt = {resolved_dt(cfg, args.resolved_dt_factor):.3g} s"
        print(line)
    args.out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    results, skipped, start_checks = [], [], {}
    if not args.analyze_only:
        if any(VARIANTS[v][0] == "lammps" for sc in scenes for v in sc.variants):
            info = lmpdrum.ensure_lammps()
            print(f"LAMMPS {info['version']} ({info['lmp']})")
        beds, runs, skipped = plan(args, scenes)
        with cf.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            for f in cf.as_completed([pool.submit(make_bed, args, sc, seed) for sc, seed in beds]):
                f.result()
            print(f"{len(beds)} beds ready ({time.perf_counter() - t_start:.0f} s)", flush=True)
            if not args.skip_start_check and any(VARIANTS[v][0] == "lammps" for sc in scenes
                                                 for v in sc.variants):
                for sc in scenes:
                    start_checks[sc.name] = start_check(args, sc)
            futures = [pool.submit(make_run, args, sc, v, seed) for sc, v, seed in runs]
            for f in cf.as_completed(futures):
                r = f.result()
                results.append(r)
                msg = r.get("error", "").splitlines()[:1]
                print(f"[{r['scene']}] {r['variant']} seed {r['seed']}: {r['status']}"
                      + (f" in {r['wall_s']:.0f} s" if "wall_s" in r else "")
                      + (f": {msg[0]}" if msg else ""), flush=True)
    frames = analyze(args, scenes)
    print_tables(frames, scenes)
    from bandsim import __version__

    report = dict(bandsim_version=__version__, arguments={k: str(v) if isinstance(v, Path) else v
                                                          for k, v in vars(args).items()},
                  run_status=results, skipped_variants=skipped, start_checks=start_checks,
                  wall_s=time.perf_counter() - t_start,
                  **{k: df.to_dict(orient="records") for k, df in frames.items() if k != "warnings"},
                  warnings=frames["warnings"])
    lmpdrum.atomic_json(args.out / "crosscheck.json", report)
    print(f"\nwritten under {args.out}: run files, summary.csv, comparisons.csv, "
          f"delta_seg_series.csv, cap_profile.csv, per_run.csv, crosscheck.json")
    failed = [r for r in results if r["status"] == "failed"]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
