"""The speed tables of docs/speed.md, as markdown, from the files benchmarks/readme_figures.sh writes.

    python benchmarks/readme_tables.py OUT_DIR      # prints them

OUT_DIR holds peer_benchmark.json, throughput.json ({"throughput": rows, "profiles": profiles}) and,
when the earlier engine was timed too, throughput_before.json in the same form. A folder of the
older layout, with the earlier engine's profiles alone as profile_before_<grains>.json, gives the
profile's "before" columns from those and no before/after table. bandsim docs (make docs) writes these
tables into docs/speed.md (``doc_tables``) from docs/data/speed/.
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
    if any("neighbour_slots_per_grain" in p for _, p in cols):
        lines.append("| list slots per grain | " + " | ".join(f"{p['neighbour_slots_per_grain']:.2f}"
                                                           if "neighbour_slots_per_grain" in p else ""
                                                           for _, p in cols) + " |")
    for key, label, fmt in (("touching_per_grain", "touching pairs per grain", "{:.2f}"),
                            ("touch_fraction", "touch fraction of the slots", "{:.2f}"),
                            ("flip_rate", "flip rate (touching changes between neighbouring slots)", "{:.2f}")):
        if any("list" in p for _, p in cols):  # the list statistics of a newer profile only
            lines.append(f"| {label} | " + " | ".join(fmt.format(p["list"][key]) if "list" in p else ""
                                                      for _, p in cols) + " |")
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


def load(folder: Path) -> dict:
    """peer, rows, profiles, old_rows, old_profiles from ``folder`` (either layout, module docstring);
    what is missing is None or empty."""
    tp = _load(folder / "throughput.json")
    old = _load(folder / "throughput_before.json")
    rows, profiles = _split(tp) if tp else ([], [])
    old_rows, old_profiles = _split(old) if old else ([], [])
    if not old_profiles:
        old_profiles = [json.loads(f.read_text()) for f in sorted(folder.glob("profile_before_*.json"))]
    return dict(peer=_load(folder / "peer_benchmark.json"), rows=rows, profiles=profiles,
                old_rows=old_rows, old_profiles=old_profiles)


def _missing(what: str) -> str:
    return f"*(not measured: {what} is not in docs/data/speed)*"


def doc_tables(folder: Path) -> dict:
    """The tables of docs/speed.md by marker name: peer, throughput, before_after, profile_1_thread,
    profile_2_threads; a table whose file is missing is a one-line note saying so."""
    d = load(folder)
    tables = {"peer": peer_table(d["peer"]) if d["peer"] else _missing("peer_benchmark.json"),
              "throughput": throughput_table(d["rows"]) if d["rows"] else _missing("throughput.json"),
              "before_after": (speedup_table(d["rows"], d["old_rows"]) if d["rows"] and d["old_rows"]
                               else _missing("throughput_before.json"))}
    for threads in (1, 2):
        name = f"profile_{threads}_thread{'s' if threads > 1 else ''}"
        tables[name] = (profile_table(d["profiles"], d["old_profiles"], threads)
                        if any(p["threads"] == threads for p in d["profiles"])
                        else _missing(f"a {threads}-thread profile in throughput.json"))
    return tables


def main(argv=None) -> int:
    args = argv if argv is not None else sys.argv[1:]
    if len(args) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    for name, table in doc_tables(Path(args[0])).items():
        print(f"{name}:\n\n{table}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
