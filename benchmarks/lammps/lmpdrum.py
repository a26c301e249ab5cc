"""The bandsim drum in LAMMPS: the input deck, the bed as a data file, running and reading LAMMPS.

Shared by peer_benchmark.py, contact_check.py and the cross-check (crosscheck*.py). bandsim is
used only through its public API: RunConfig (pair_table, dt, geometry), runner.prepare (a settled
bed), System (pos, vel, omega, radius, species, by_id, kinetic_energy), observe and store.

The deck is in.drum.template beside this file; render_deck() fills its @KEY@ fields (the names
in capitals); `python benchmarks/lammps/lmpdrum.py --grains 13000` prints it filled. LAMMPS is
Debian's package (`apt-get install lammps openmpi-bin`, version 29 Sep 2021), run with MPI ranks
(it has no OPENMP package): `mpirun --allow-run-as-root -np N lmp -in FILE`.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
TEMPLATE = HERE / "in.drum.template"
PAIRS = ("SS", "SL", "LL", "SW", "LW")


class LammpsError(RuntimeError):
    """LAMMPS could not be installed, or a LAMMPS run failed (the message holds the log's tail)."""


# ---- installation --------------------------------------------------------------------------
def ensure_lammps(log=print) -> dict:
    """Path and version of `lmp` and `mpirun`; installs Debian's lammps and openmpi-bin with
    apt-get when either is missing (and says so)."""
    if shutil.which("lmp") is None or shutil.which("mpirun") is None:
        log("lmp or mpirun not found: installing Debian's lammps and openmpi-bin with apt-get")
        prefix = [] if os.geteuid() == 0 else (["sudo"] if shutil.which("sudo") else None)
        if prefix is None:
            raise LammpsError("lmp is missing and apt-get needs root; run "
                              "`apt-get install -y lammps openmpi-bin` as root")
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        for cmd in (["apt-get", "update"], ["apt-get", "install", "-y", "lammps", "openmpi-bin"]):
            res = subprocess.run(prefix + cmd, env=env, capture_output=True, text=True)
            if res.returncode != 0:
                raise LammpsError(f"{' '.join(cmd)} failed (exit {res.returncode}):\n{res.stderr[-2000:]}")
        if shutil.which("lmp") is None:
            raise LammpsError("apt-get installed lammps, but `lmp` is still not on PATH")
        log(f"installed LAMMPS: {shutil.which('lmp')}")
    out = subprocess.run([shutil.which("lmp"), "-h"], capture_output=True, text=True).stdout
    m = re.search(r"Large-scale Atomic/Molecular Massively Parallel Simulator - (.+)", out)
    version = m.group(1).strip() if m else "unknown"
    if "GRANULAR" not in out:
        raise LammpsError("this lmp has no GRANULAR package (pair granular, wall/gran/region)")
    return dict(lmp=shutil.which("lmp"), mpirun=shutil.which("mpirun"), version=version)


# ---- the deck --------------------------------------------------------------------------------
def _num(x) -> str:
    """The shortest text that reads back as the same float (exact, and readable in the deck)."""
    return repr(float(x))


def law_fields(cfg) -> dict[str, str]:
    """@K_xx@, @ETA_xx@, @X_xx@, @MU_xx@ for every pair type of cfg.pair_table().

    k (N/m) and eta_n (kg/s) are the table's k and gamma; x = gamma_t / eta_n makes
    pair granular's tangential damping x eta_n equal to the paper's gamma_t (kg/s)."""
    table = cfg.pair_table()
    out = {}
    for name in PAIRS:
        p = table[name]
        if not p["gamma"] > 0:
            raise ValueError(f"gamma0 = {cfg.gamma0!r}: LAMMPS's linear_nohistory scales the tangential "
                             "damping by eta_n, so eta_n must be > 0 (allowed: gamma0 > 0)")
        out[f"K_{name}"] = _num(p['k'])
        out[f"ETA_{name}"] = _num(p['gamma'])
        out[f"X_{name}"] = _num(cfg.gamma_t / p['gamma'])
        out[f"MU_{name}"] = _num(p['mu'])
    return out


def render_deck(cfg, data_file: str, output: str, *, nproc: int = 1, dt: float | None = None,
                skin: float | None = None, rotation_rate: float | None = None,
                gravity: float | None = None, limit_damping: bool = True) -> str:
    """The drum deck for ``cfg``: every @KEY@ field of in.drum.template filled.

    dt (s; default cfg.dt), skin (m; default cfg.resolved.skin, bandsim's skin), rotation_rate (rev/s)
    and gravity (m/s^2) default to the config's; ``output`` is the block of output/run commands.
    limit_damping (default True) clips the normal force at zero as bandsim does; False gives the
    LAMMPS default, where the dashpot may pull at the end of a contact."""
    fields = dict(
        NPROC=str(int(nproc)), DATA_FILE=str(data_file),
        SKIN=_num(cfg.resolved.skin if skin is None else skin),
        DT=_num(cfg.dt if dt is None else dt),
        GRAVITY=_num(cfg.gravity if gravity is None else gravity),
        ROTATION_RATE=_num(cfg.rotation_rate if rotation_rate is None else rotation_rate),
        DRUM_RADIUS=_num(cfg.resolved.drum_radius), DRUM_LENGTH=_num(cfg.drum_length),
        OUTPUT=output.rstrip("\n"), LIMIT_DAMPING="limit_damping" if limit_damping else "",
        **law_fields(cfg),
    )
    text = TEMPLATE.read_text()
    for key, value in fields.items():
        text = text.replace(f"@{key}@", value)
    body = "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("#"))
    left = sorted(set(re.findall(r"@([A-Z_]+)@", body)))
    if left:
        raise KeyError(f"in.drum.template fields not filled: {left}")
    return text


def benchmark_output(warmup: int, steps: int, thermo_every: int = 1000) -> str:
    """Output block of a timing run: two runs, the second one timed from its `Loop time` line."""
    return (f"thermo_style    custom step time atoms ke\n"
            f"thermo_modify   lost error norm no flush yes\n"
            f"thermo          {int(thermo_every)}\n"
            f"run             {int(warmup)}\n"
            f"run             {int(steps)}\n")


DUMP_COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz")


def dump_output(steps: int, every: int, dump_file: str, thermo_every: int | None = None) -> str:
    """Output block of a cross-check run: one run of ``steps`` steps, a dump of positions and
    velocities (sorted by id) every ``every`` steps, the first at step 0."""
    thermo_every = thermo_every or every
    return (f"thermo_style    custom step time atoms ke\n"
            f"thermo_modify   lost error norm no flush yes\n"
            f"thermo          {int(thermo_every)}\n"
            f"dump            grains all custom {int(every)} {dump_file} {' '.join(DUMP_COLUMNS)}\n"
            f"dump_modify     grains sort id format float %.10g\n"
            f"run             {int(steps)}\n")


# ---- the bed -------------------------------------------------------------------------------
def bed_from_system(system) -> dict[str, np.ndarray]:
    """The state of a bandsim System in grain-id order (the original fill order), and
    ``memory_order``: the grain ids in the System's memory order (sorted by cell)."""
    return dict(pos=system.by_id(system.pos), vel=system.by_id(system.vel),
                omega=system.by_id(system.omega), radius=system.by_id(system.radius),
                species=system.by_id(system.species), memory_order=np.array(system.grain_id))


def settle_bed(cfg) -> dict[str, np.ndarray]:
    """bandsim's settled bed for cfg (runner.prepare: rain, settle), in grain-id order."""
    from bandsim.runner import prepare

    return bed_from_system(prepare(cfg))


def save_bed(path: Path, bed: dict, cfg, **meta) -> Path:
    """The bed as .npz (arrays plus the resolved config as JSON), written atomically."""
    from bandsim.atomic import writing

    path = Path(path)
    with writing(path) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, **bed, config_json=json.dumps(cfg.to_dict(), sort_keys=True),
                 meta_json=json.dumps(meta, sort_keys=True))
    return path


def load_bed(path: Path) -> tuple[dict, dict, dict]:
    """(bed arrays, config dict, meta dict) of a file written by save_bed."""
    with np.load(path) as z:
        bed = {k: z[k] for k in ("pos", "vel", "omega", "radius", "species", "memory_order")
               if k in z.files}
        return bed, json.loads(str(z["config_json"])), json.loads(str(z["meta_json"]))


def box_bounds(cfg) -> list[tuple[float, float]]:
    """The LAMMPS box (m): the drum with a margin of 2 R_L on every side."""
    m = 2.0 * cfg.resolved.r_large
    rd = cfg.resolved.drum_radius
    return [(-rd - m, rd + m), (-rd - m, rd + m), (-m, cfg.drum_length + m)]


def write_data(path: Path, bed: dict, cfg, title: str = "bandsim bed") -> Path:
    """The bed as a LAMMPS data file (atom_style sphere: id type diameter density x y z, and
    Velocities: id vx vy vz wx wy wz). Atom id = bandsim grain id + 1, type = species + 1.
    Lines follow bed["memory_order"] when the bed has it (bandsim's cell order), so that LAMMPS,
    which keeps atoms in file order until its first spatial sort (step 1000), starts as
    cache-friendly as bandsim does."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = len(bed["radius"])
    ids = np.arange(1, n + 1)
    types = np.asarray(bed["species"], dtype=np.int64) + 1
    lines = [f"LAMMPS data file: {title}", "", f"{n} atoms", "2 atom types", ""]
    for (lo, hi), ax in zip(box_bounds(cfg), "xyz", strict=True):
        lines.append(f"{_num(lo)} {_num(hi)} {ax}lo {ax}hi")
    lines += ["", "Atoms # sphere", ""]
    pos, rad = np.asarray(bed["pos"], float), np.asarray(bed["radius"], float)
    order = np.asarray(bed.get("memory_order", np.arange(n)), dtype=np.int64)
    if not np.array_equal(np.sort(order), np.arange(n)):
        raise ValueError("bed['memory_order'] is not a permutation of the grain ids")
    for k in order:
        lines.append(f"{ids[k]} {types[k]} {_num(2.0 * rad[k])} {_num(cfg.density)} "
                     f"{_num(pos[k, 0])} {_num(pos[k, 1])} {_num(pos[k, 2])}")
    lines += ["", "Velocities", ""]
    vel, om = np.asarray(bed["vel"], float), np.asarray(bed["omega"], float)
    for k in order:
        lines.append(f"{ids[k]} " + " ".join(_num(v) for v in (*vel[k], *om[k])))
    from bandsim.atomic import write_text

    return write_text(path, "\n".join(lines) + "\n")


# ---- running ---------------------------------------------------------------------------------
def run_lammps(deck: str, workdir: Path, name: str, nproc: int = 1, timeout: float | None = None) -> str:
    """Run a deck with `mpirun --allow-run-as-root --bind-to none -np nproc lmp` in workdir; return
    the log text. Ranks are not pinned to cores, as bandsim's threads are not (and so that
    concurrent single-rank runs do not all land on core 0, OpenMPI's default binding)."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    deck_path = workdir / f"in.{name}"
    log_path = workdir / f"log.{name}"
    deck_path.write_text(deck)
    cmd = [shutil.which("mpirun") or "mpirun", "--allow-run-as-root", "--bind-to", "none",
           "-np", str(int(nproc)), shutil.which("lmp") or "lmp",
           "-in", deck_path.name, "-log", log_path.name, "-screen", "none"]
    # OpenMPI's shared-memory transport only: no network is needed on one machine
    env = dict(os.environ, OMPI_MCA_btl="self,vader", OMPI_MCA_btl_vader_single_copy_mechanism="none")
    res = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, timeout=timeout, env=env)
    log = log_path.read_text() if log_path.exists() else ""
    if res.returncode != 0 or "Loop time" not in log:
        tail = "\n".join((log + res.stdout + res.stderr).splitlines()[-25:])
        raise LammpsError(f"LAMMPS run {name!r} in {workdir} failed (exit {res.returncode}):\n{tail}")
    return log


LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def loop_times(log: str) -> list[dict]:
    """Every `Loop time of T on P procs for S steps with N atoms` line of a log, with N S / T."""
    out = []
    for m in LOOP_RE.finditer(log):
        t, p, s, n = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
        out.append(dict(wall_s=t, procs=p, steps=s, atoms=n,
                        particle_steps_per_s=n * s / t if t > 0 else float("nan")))
    return out


def time_breakdown(log: str) -> dict[str, float]:
    """The %total column of the last `MPI task timing breakdown` table (Pair, Neigh, Modify...)."""
    blocks = log.split("MPI task timing breakdown")
    if len(blocks) < 2:
        return {}
    out = {}
    for line in blocks[-1].splitlines():
        parts = [p.strip() for p in line.split("|")]
        if len(parts) == 6 and parts[0] in ("Pair", "Neigh", "Comm", "Output", "Modify", "Other"):
            try:
                out[parts[0]] = float(parts[5])
            except ValueError:
                pass
    return out


def thermo_rows(log: str, first_column: str = "Step") -> list[dict]:
    """The thermo tables of a log as rows of floats (every `run` of it, in order)."""
    rows, header = [], None
    for line in log.splitlines():
        words = line.split()
        if words and words[0] == first_column:
            header = words
            continue
        if header is None:
            continue
        if line.startswith("Loop time"):
            header = None
            continue
        if len(words) == len(header):
            try:
                rows.append(dict(zip(header, map(float, words), strict=True)))
            except ValueError:
                header = None
    return rows


def read_dump(path: Path, n_atoms: int):
    """Frames of a `dump custom` file written by dump_output (sorted by id): yields
    (timestep, array of shape (n_atoms, len(DUMP_COLUMNS)))."""
    ncol = len(DUMP_COLUMNS)
    with open(path) as fh:
        while True:
            line = fh.readline()
            if not line:
                return
            if not line.startswith("ITEM: TIMESTEP"):
                raise LammpsError(f"{path}: unexpected line {line!r}")
            step = int(fh.readline())
            fh.readline()  # ITEM: NUMBER OF ATOMS
            n = int(fh.readline())
            if n != n_atoms:
                raise LammpsError(f"{path}: step {step} holds {n} atoms, expected {n_atoms} (atoms lost)")
            for _ in range(4):  # box bounds
                fh.readline()
            cols = fh.readline().split()[2:]
            if tuple(cols) != DUMP_COLUMNS:
                raise LammpsError(f"{path}: dump columns {cols}, expected {list(DUMP_COLUMNS)}")
            block = "".join(fh.readline() for _ in range(n))
            data = np.array(block.split(), dtype=np.float64).reshape(n, ncol)
            yield step, data


def busy_cores(window: float = 1.0) -> float:
    """Cores kept busy by other processes (while this one waits): from /proc/stat over
    ``window`` seconds; NaN where /proc/stat is missing. A clean timing wants ~0."""
    def read():
        with open("/proc/stat") as fh:
            v = [float(x) for x in fh.readline().split()[1:]]
        return sum(v), v[3] + (v[4] if len(v) > 4 else 0.0)  # total, idle + iowait

    try:
        t0, i0 = read()
        time.sleep(window)
        t1, i1 = read()
    except OSError:
        return float("nan")
    return (1.0 - (i1 - i0) / (t1 - t0)) * (os.cpu_count() or 1) if t1 > t0 else float("nan")


def atomic_json(path: Path, obj) -> Path:
    """Write JSON atomically (temporary file beside the target, then rename)."""
    from bandsim.atomic import write_text

    return write_text(path, json.dumps(obj, indent=2, default=_json_default))


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return None if not math.isfinite(float(o)) else float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o)}")


def main(argv=None) -> int:
    """Print the deck for the benchmark drum of N grains (bandsim.bench.bench_config)."""
    import argparse

    from bandsim.bench import bench_config

    p = argparse.ArgumentParser(description="print the LAMMPS deck of bandsim's benchmark drum")
    p.add_argument("--grains", type=int, default=13000)
    p.add_argument("--dt-fraction", type=float, default=30.0)
    p.add_argument("--nproc", type=int, default=1)
    p.add_argument("--data", default="bed.data", help="the data file the deck reads")
    args = p.parse_args(argv)
    cfg = bench_config(args.grains, dt_fraction=args.dt_fraction)
    sys.stdout.write(render_deck(cfg, args.data, benchmark_output(200, 2000), nproc=args.nproc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
