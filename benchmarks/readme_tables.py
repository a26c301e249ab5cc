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


def profile_table(after: list[dict], before: list[dict], threads: int = 1) -> str:
    """Parts in ns per grain-step at one thread count, per size: before (if measured) and after.
    Rows are each engine's own parts; the probes and the list statistics follow."""
    one = {p["n_grains"]: p for p in after if p["threads"] == threads}
    old = {p["n_grains"]: p for p in before if p["threads"] == threads}
    cols = []
    for n in sorted(one):
        if n in old:
            cols.append((f"{n:,} before", old[n]))
        cols.append((f"{n:,} after", one[n]))
    head = f"| part (ns per grain-step, {threads} thread{'s' if threads > 1 else ''}) | " + " | ".join(c[0] for c in cols) + " |"
    lines = [head, "| --- |" + " --- |" * len(cols)]
    names = []
    for _, p in cols:
        for r in p["parts"]:
            if r["part"] not in names:
                names.append(r["part"])

    def cells(key, fmt):
        return " | ".join(fmt(p) if key(p) is not None else "" for _, p in cols)

    for part in names:
        lines.append(f"| {part} | " + " | ".join(
            next((f"{r['ns_per_grain_step']:.1f}" for r in p["parts"] if r["part"] == part), "") for _, p in cols) + " |")
    lines.append("| **sum of the parts** | " + " | ".join(f"**{p['parts_ns_per_grain_step']:.1f}**" for _, p in cols) + " |")
    lines.append("| **measured step** | " + " | ".join(f"**{p['measured_ns_per_grain_step']:.1f}**" for _, p in cols) + " |")
    probes = []
    for _, p in cols:
        for r in p.get("probes", []):
            if r["part"] not in probes:
                probes.append(r["part"])
    for part in probes:
        lines.append(f"| {part} | " + " | ".join(
            next((f"{r['ns_per_grain_step']:.1f}" for r in p.get("probes", []) if r["part"] == part), "") for _, p in cols) + " |")
    lines.append("| rebuild every (steps) | " + " | ".join(f"{p['rebuild_interval_steps']:.1f}" for _, p in cols) + " |")
    lines.append("| list slots per grain | " + " | ".join(f"{p['neighbour_slots_per_grain']:.2f}" for _, p in cols) + " |")
    for key, label, fmt in (("touching_per_grain", "touching pairs per grain", "{:.2f}"),
                            ("touch_fraction", "touch fraction of the slots", "{:.2f}"),
                            ("flip_rate", "flip rate (touching changes between neighbouring slots)", "{:.2f}")):
        lines.append(f"| {label} | " + " | ".join(fmt.format(p["list"][key]) if "list" in p else "" for _, p in cols) + " |")
    return "\n".join(lines)


def speedup_table(after: list[dict], before: list[dict]) -> str:
    """Throughput of the engine before and after, the same sizes and thread counts, one run of
    readme_figures.sh (each engine on its own bed of the same size)."""
    old = {(r["n_grains"], r["threads"]): r for r in before}
    lines = ["| grains | threads | before (particle-steps/s) | after (particle-steps/s) | after / before |",
             "| --- | --- | --- | --- | --- |"]
    for r in after:
        b = old.get((r["n_grains"], r["threads"]))
        if b:
            lines.append(f"| {r['n_grains']:,} | {r['threads']} | {b['particle_steps_per_s']:.3g} | "
                         f"{r['particle_steps_per_s']:.3g} | {r['particle_steps_per_s'] / b['particle_steps_per_s']:.2f} |")
    return "\n".join(lines)


def _split(tp):
    return (tp["throughput"], tp["profiles"]) if isinstance(tp, dict) else (tp, [])


def main(argv=None) -> int:
    out = Path((argv or sys.argv[1:])[0])
    peer = _load(out / "peer_benchmark.json")
    if peer:
        print("Peer benchmark (13,000 grains, run B's drum, rotating; median of the repeats, range in brackets):\n")
        print(peer_table(peer) + "\n")
    tp = _load(out / "throughput.json")
    old = _load(out / "throughput_before.json")
    if tp:
        rows, profiles = _split(tp)
        old_rows, old_profiles = _split(old) if old else ([], [])
        print("Throughput against size (dt = t_c/30):\n")
        print(throughput_table(rows) + "\n")
        if old_rows:
            print("Before and after:\n")
            print(speedup_table(rows, old_rows) + "\n")
        for threads in (1, 2):
            if any(p["threads"] == threads for p in profiles):
                print(f"Profile, {threads} thread(s):\n")
                print(profile_table(profiles, old_profiles, threads) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
