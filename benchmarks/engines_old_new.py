"""Today's engine against an earlier one on the same flowing bed, in one run (dt = t_c/10 by default).

    python benchmarks/engines_old_new.py --old-commit 291e7d3 [--grains 13000] [--repeats 3]
        [--dt-fraction 10] [--steps 2000] [--json FILE]

The earlier engine is today's package with the ``src/bandsim/kernels/`` of ``--old-commit`` in
place of today's (the kernels are the engine: the digest in every run file is theirs), so both
are driven by the same harness from the same bed. The bed is made once, by today's engine,
turned half a revolution so that it flows as a study's runs do (`lammps_best.py --_flowing-bed`).
Each repeat times, in this order and never two timings at once except where said:

- each engine alone on 1 thread, then each alone on 2 threads;
- the study's way of using two cores, two single-thread runs at once: old beside old, then new
  beside new (the sum of the pair's rates), and one old beside one new (each's rate under the
  same contention).

Every figure is the median of the repeats, with their range. Run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHILD = ROOT / "benchmarks" / "lammps" / "lammps_best.py"  # its hidden --_flowing-bed / --_bandsim-point modes


def old_tree(commit: str, dest: Path) -> Path:
    """A copy of today's src/ with the kernels of ``commit``; returns the src folder."""
    src = dest / "src"
    subprocess.run(["cp", "-r", str(ROOT / "src"), str(src)], check=True)
    kernels = src / "bandsim" / "kernels"
    subprocess.run(["rm", "-rf", str(kernels)], check=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit, "src/bandsim/kernels"],
                             check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    return src


def children(runs: list[tuple[list[str], str | None, int]]) -> list[dict]:
    """Start every (arguments, PYTHONPATH or None, threads) at once; their JSON lines."""
    procs = []
    for extra, pythonpath, threads in runs:
        env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
        if pythonpath:
            env["PYTHONPATH"] = pythonpath
        procs.append(subprocess.Popen([sys.executable, str(CHILD)] + extra, stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True, env=env))
    out = []
    for proc in procs:
        stdout, stderr = proc.communicate()
        if proc.returncode != 0:
            raise RuntimeError(f"{proc.args} failed (exit {proc.returncode}):\n{stderr[-3000:]}")
        out.append(json.loads(stdout.strip().splitlines()[-1]))
    return out


def cpu() -> str:
    """The CPU as /proc/cpuinfo names it, with its family and model (the virtual machine is not
    always on the same hardware, and the rates differ by it)."""
    try:
        info = dict(line.split(":", 1) for line in Path("/proc/cpuinfo").read_text().splitlines()[:30] if ":" in line)
    except OSError:
        return platform.processor()
    info = {k.strip(): v.strip() for k, v in info.items()}
    return f"{info.get('model name', '?')}, family {info.get('cpu family', '?')} model {info.get('model', '?')}"


def summary(values: list[float]) -> dict:
    return dict(median=statistics.median(values), low=min(values), high=max(values), repeats=values)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--old-commit", required=True, help="the commit whose kernels are the earlier engine")
    p.add_argument("--grains", type=int, default=13000)
    p.add_argument("--dt-fraction", type=float, default=10.0)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--warmup", type=int, default=200)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--flow-rev", type=float, default=0.5)
    p.add_argument("--json", default=None)
    args = p.parse_args(argv)
    for key, value, lo in (("grains", args.grains, 2), ("steps", args.steps, 1), ("repeats", args.repeats, 1),
                           ("dt-fraction", args.dt_fraction, 5)):
        if value < lo:
            print(f"error: --{key} = {value} must be >= {lo}", file=sys.stderr)
            return 2
    try:
        old_sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", args.old_commit],
                                 check=True, capture_output=True, text=True).stdout.strip()
    except subprocess.CalledProcessError:
        print(f"error: --old-commit {args.old_commit}: not a commit of this repository", file=sys.stderr)
        return 2
    new_sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True).stdout.strip()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        old_src = str(old_tree(args.old_commit, tmp))
        bed = str(tmp / "bed.npz")
        common = ["--dt-fraction", str(args.dt_fraction), "--grains", str(args.grains)]
        print(f"{args.grains} grains, dt = t_c/{args.dt_fraction:g}: the bed turns {args.flow_rev:g} rev ...",
              flush=True)
        children([(["--_flowing-bed", "--_bed", bed, "--flow-rev", str(args.flow_rev)] + common, None, 2)])

        def point(threads: int) -> list[str]:
            return ["--_bandsim-point", "--_bed", bed, "--_threads", str(threads), "--steps", str(args.steps),
                    "--warmup", str(args.warmup)] + common

        engines = {"old": old_src, "new": None}
        for name, path in engines.items():  # compile each engine's kernels once, untimed
            children([(point(1) + ["--steps", "10"], path, 1)])
        rates: dict[str, list[float]] = {}
        for rep in range(args.repeats):
            for threads in (1, 2):
                for name, path in engines.items():
                    r = children([(point(threads), path, threads)])[0]
                    rates.setdefault(f"{name}_{threads}t", []).append(r["particle_steps_per_s"])
            for name, path in engines.items():
                pair = children([(point(1), path, 1), (point(1), path, 1)])
                rates.setdefault(f"{name}_2x1_sum", []).append(sum(x["particle_steps_per_s"] for x in pair))
            mixed = children([(point(1), old_src, 1), (point(1), None, 1)])
            rates.setdefault("old_beside_new", []).append(mixed[0]["particle_steps_per_s"])
            rates.setdefault("new_beside_old", []).append(mixed[1]["particle_steps_per_s"])
            print(f"  repeat {rep + 1}: " + ", ".join(f"{k} {v[-1]:.3g}" for k, v in rates.items()), flush=True)
    rows = {k: summary(v) for k, v in rates.items()}
    ratios = {
        "1_thread": rows["new_1t"]["median"] / rows["old_1t"]["median"],
        "2_threads": rows["new_2t"]["median"] / rows["old_2t"]["median"],
        "2x1_side_by_side": rows["new_2x1_sum"]["median"] / rows["old_2x1_sum"]["median"],
        "new_beside_old": rows["new_beside_old"]["median"] / rows["old_beside_new"]["median"],
    }
    per_repeat = [n / o for n, o in zip(rates["new_beside_old"], rates["old_beside_new"], strict=True)]
    report = dict(old_commit=old_sha, new_commit=new_sha, grains=args.grains, dt_fraction=args.dt_fraction,
                  steps=args.steps, warmup=args.warmup, flow_rev=args.flow_rev, machine=platform.platform(), cpu=cpu(),
                  cpus=os.cpu_count(), particle_steps_per_s=rows, new_over_old=ratios,
                  new_over_old_beside_per_repeat=per_repeat)
    print(f"particle-steps/s, median (range) of {args.repeats}; old = kernels of {old_sha}, new = {new_sha}:")
    for k, v in rows.items():
        print(f"  {k:>16}: {v['median']:.3g} ({v['low']:.3g}-{v['high']:.3g})")
    print("new / old: " + ", ".join(f"{k} {v:.3f}" for k, v in ratios.items()))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
