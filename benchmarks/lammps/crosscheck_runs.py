"""The cross-check's runs: each seed's bed, then every variant from it, each in its own process.

bandsim's beds and runs go to a child process of this file (`python crosscheck_runs.py settle|
bandsim SPEC.json`, one Numba thread), LAMMPS to its own `lmp` process (crosscheck_lammps.py);
the drum start check to contact_check.py. A run file that exists is kept unless --force.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lmpdrum  # noqa: E402
from crosscheck_lammps import run_lammps  # noqa: E402
from crosscheck_plan import (VARIANTS, Scene, bed_path, config_attrs, run_path, scene_config,  # noqa: E402
                             variant_config)

ONE_THREAD = {"NUMBA_NUM_THREADS": "1"}  # each run on one core; runs side by side (--jobs)


# ---- bandsim, in a child process ------------------------------------------------------------
def run_bandsim(cfg, bed: dict, attrs: dict):
    """The rotating phase from ``bed``: the loop of every bandsim run (runner.rotate), sampled by
    its Recorder; a stop of the engine keeps the samples before it (complete = 0)."""
    from bandsim.recorder import Recorder, n_sampling_intervals
    from bandsim.runner import rotate
    from bandsim.system import SimulationError, System

    system = System(cfg, bed["pos"], bed["radius"], bed["species"], vel=bed["vel"], omega=bed["omega"])
    system.omega_drum = cfg.omega_drum
    recorder = Recorder(cfg)
    recorder.sample(system)
    stop = ""
    t0 = time.perf_counter()
    try:
        rotate(system, recorder, n_sampling_intervals(cfg) * recorder.per_sample)
    except SimulationError as exc:
        stop = str(exc)
    wall = time.perf_counter() - t0
    attrs = dict(config_attrs(cfg), **attrs, steps=system.steps, rotation_wall_time_s=wall,
                 particle_steps_per_s=system.n * system.steps / wall if wall > 0 else 0.0,
                 worst_overlap=system.worst_overlap, friction_solver=cfg.friction_solver)
    return recorder.dataset(system, attrs, complete=not stop, stop_reason=stop)


def bandsim_child(spec: dict) -> None:
    """One bandsim run from a bed into its run file; prints whether it completed (JSON)."""
    from bandsim.params import RunConfig
    from bandsim.store import write_netcdf

    bed, _, _ = lmpdrum.load_bed(spec["bed"])
    ds = run_bandsim(RunConfig.from_dict(spec["config"]), bed, spec["attrs"])
    write_netcdf(ds, Path(spec["out"]))
    print(json.dumps(dict(complete=int(ds.attrs["complete"]), stop_reason=ds.attrs["stop_reason"])))


def settle_child(spec: dict) -> None:
    """One settled bed (bandsim's fill and settle) into its .npz."""
    from bandsim.params import RunConfig

    cfg = RunConfig.from_dict(spec["config"])
    t0 = time.perf_counter()
    bed = lmpdrum.settle_bed(cfg)
    lmpdrum.save_bed(Path(spec["out"]), bed, cfg, settle_wall_s=time.perf_counter() - t0)


CHILDREN = {"bandsim": bandsim_child, "settle": settle_child}


def _child(kind: str, spec: dict, workdir: Path, name: str) -> str:
    """Run CHILDREN[kind] on ``spec`` in a process of its own; its stdout (stderr to NAME.stderr)."""
    workdir.mkdir(parents=True, exist_ok=True)
    spec_path = workdir / f"{name}.spec.json"
    spec_path.write_text(json.dumps(spec))
    cmd = [sys.executable, str(Path(__file__).resolve()), kind, str(spec_path)]
    res = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, **ONE_THREAD))
    (workdir / f"{name}.stderr").write_text(res.stderr)
    if res.returncode != 0:
        raise RuntimeError(f"{name}: {' '.join(cmd)} failed (exit {res.returncode}):\n{res.stderr[-2000:]}")
    return res.stdout


# ---- beds and runs ------------------------------------------------------------------------------
def make_bed(args, sc: Scene, seed: int) -> Path:
    path = bed_path(args.out, sc.name, seed)
    if path.exists() and not args.force:
        return path
    cfg = scene_config(args, sc, seed)
    _child("settle", dict(config=cfg.to_dict(), out=str(path)), args.out / sc.name / "work", f"bed_s{seed}")
    return path


def make_run(args, sc: Scene, variant: str, seed: int) -> dict:
    """One variant from the seed's bed into its run file; its status (a failure is reported in
    it, not raised, so that the other runs go on)."""
    from bandsim import __version__
    from bandsim.store import write_netcdf

    path = run_path(args.out, sc.name, variant, seed)
    row = dict(scene=sc.name, variant=variant, seed=seed)
    if path.exists() and not args.force:
        return dict(row, status="exists", path=str(path))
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
            write_netcdf(run_lammps(cfg, bed, work, name, attrs, **lmp_opts), path)
    except Exception as exc:  # one failed run must not lose the others
        return dict(row, status="failed", error=str(exc), wall_s=time.perf_counter() - t0)
    return dict(row, status=status, path=str(path), wall_s=time.perf_counter() - t0)


def start_check(args, sc: Scene) -> dict:
    """contact_check.py's drum start check (both codes from the scene's first bed, a small dt:
    every grain's change of velocity and spin must agree to 1 %), in its own process."""
    work = args.out / sc.name / "work" / "start_check"
    out = work / "start_check.json"
    cmd = [sys.executable, str(Path(__file__).resolve().parent / "contact_check.py"), "--bed",
           str(bed_path(args.out, sc.name, args.seeds[0])), "--workdir", str(work), "--json", str(out)]
    res = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, **ONE_THREAD))
    if res.returncode not in (0, 1) or not out.exists():
        raise RuntimeError(f"{' '.join(cmd)} failed (exit {res.returncode}):\n{res.stderr[-2000:]}")
    print(f"[{sc.name}] " + res.stdout.strip(), flush=True)
    return json.loads(out.read_text())


if __name__ == "__main__":
    kind, spec_file = sys.argv[1:3]
    CHILDREN[kind](json.loads(Path(spec_file).read_text()))
