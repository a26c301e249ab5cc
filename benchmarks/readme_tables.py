"""The README's speed tables, as markdown, from the files benchmarks/readme_figures.sh writes.

    python benchmarks/readme_tables.py OUT_DIR
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _load(path: Path):
    return json.loads(path.read_text()) if path.exists() else None


def peer_table(peer: dict) -> str:
    lines = ["| dt | cores | bandsim (particle-steps/s) | LAMMPS (particle-steps/s) | bandsim / LAMMPS |",
             "| --- | --- | --- | --- | --- |"]
    for r in peer["rows"]:
        b = [x["particle_steps_per_s"] for x in r["bandsim_repeats"]]
        lm = [x["particle_steps_per_s"] for x in r["lammps_repeats"]]
        lines.append(f"| t_c/{r['dt_fraction']:g} | {r['cores']} | {r['bandsim_particle_steps_per_s']:.3g} "
                     f"({min(b):.3g}–{max(b):.3g}) | {r['lammps_particle_steps_per_s']:.3g} "
                     f"({min(lm):.3g}–{max(lm):.3g}) | {r['ratio']:.2f}{' *' if r.get('busy') else ''} |")
    return "\n".join(lines)


def throughput_table(rows: list[dict]) -> str:
    lines = ["| grains | threads | wall (s) | particle-steps/s | ns per particle-step × threads | speed-up 1 → 2 threads | bytes per grain |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        cost = 1e9 * r["threads"] / r["particle_steps_per_s"]
        up = f"{r['speedup_vs_first']:.2f}" if r["threads"] > 1 else ""
        lines.append(f"| {r['n_grains']:,} | {r['threads']} | {r['wall_s']:.2f} | {r['particle_steps_per_s']:.3g} | "
                     f"{cost:.1f} | {up} | {r['memory_bytes_per_grain']:.0f} |")
    return "\n".join(lines)


def profile_table(after: list[dict], before: dict[int, dict]) -> str:
    """Parts in ns per grain-step, 1 thread, per size: before (if measured) and after."""
    sizes = sorted({p["n_grains"] for p in after if p["threads"] == 1})
    one = {p["n_grains"]: p for p in after if p["threads"] == 1}
    cols = []
    for n in sizes:
        b = next((v for k, v in before.items() if abs(k - n) / n < 0.05), None)
        if b:
            cols.append((f"{n:,} before", b))
        cols.append((f"{n:,} after", one[n]))
    head = "| part (ns per grain-step, 1 thread) | " + " | ".join(c[0] for c in cols) + " |"
    lines = [head, "| --- |" + " --- |" * len(cols)]
    parts = []
    for _, p in cols:
        for r in p["parts"]:
            if r["part"] not in parts:
                parts.append(r["part"])
    for part in parts:
        cells = []
        for _, p in cols:
            v = next((r["ns_per_grain_step"] for r in p["parts"] if r["part"] == part), None)
            cells.append("" if v is None else f"{v:.1f}")
        lines.append(f"| {part} | " + " | ".join(cells) + " |")
    lines.append("| **sum of the parts** | " + " | ".join(f"**{p['parts_ns_per_grain_step']:.1f}**" for _, p in cols) + " |")
    lines.append("| **measured step** | " + " | ".join(f"**{p['measured_ns_per_grain_step']:.1f}**" for _, p in cols) + " |")
    lines.append("| rebuild every (steps) | " + " | ".join(f"{p['rebuild_interval_steps']:.1f}" for _, p in cols) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    out = Path((argv or sys.argv[1:])[0])
    peer = _load(out / "peer_benchmark.json")
    if peer:
        print("Peer benchmark (13,000 grains, run B's drum, rotating; median of the repeats, range in brackets):\n")
        print(peer_table(peer) + "\n")
    tp = _load(out / "throughput.json")
    if tp:
        rows, profiles = (tp["throughput"], tp["profiles"]) if isinstance(tp, dict) else (tp, [])
        print("Throughput against size (dt = t_c/30):\n")
        print(throughput_table(rows) + "\n")
        before = {}
        for f in sorted(out.glob("profile_before_*.json")):
            p = json.loads(f.read_text())
            before[p["n_grains"]] = p
        if profiles:
            print("Profile:\n")
            print(profile_table(profiles, before) + "\n")
            two = [p for p in profiles if p["threads"] == 2]
            for p in two:
                print(f"2 threads, {p['n_grains']:,} grains: measured {p['measured_ns_per_grain_step']:.1f} ns per "
                      f"grain-step, parts: " + ", ".join(f"{r['part']} {r['ns_per_grain_step']:.1f}" for r in p["parts"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
