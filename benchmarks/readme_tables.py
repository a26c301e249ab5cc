"""The speed tables of docs/speed.md, as markdown, from the files benchmarks/readme_figures.sh writes.

    python benchmarks/readme_tables.py OUT_DIR      # prints them

OUT_DIR holds peer_benchmark.json, throughput.json ({"throughput": rows, "profiles": profiles}) and,
when the earlier engine was timed too, throughput_before.json in the same form; throughput_tc10.json
(the same at dt = t_c/10, with repeats), engines_old_new.json (benchmarks/engines_old_new.py), in_situ_tc10.json (the same again, whose profiles hold the
step timed in place, bandsim.bench.in_situ_steps) and lammps_best.json (benchmarks/lammps/lammps_best.py) where
they were measured. A folder of the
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


def _with_spread(value: float, values, fmt: str) -> str:
    """``value`` in ``fmt``, and the range of ``values`` (the repeats) in brackets when there are several."""
    text = format(value, fmt)
    if values and len(values) > 1:
        text += f" ({format(min(values), fmt)}–{format(max(values), fmt)})"
    return text


def throughput_table(rows: list[dict]) -> str:
    lines = ["| grains | threads | wall (s) | particle-steps/s | ns per particle-step × threads | speed-up 1 → 2 threads | bytes per grain |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        cost = 1e9 * r["threads"] / r["particle_steps_per_s"]
        up = f"{r['speedup_vs_first']:.2f}" if r["threads"] > 1 else ""
        lines.append(f"| {r['n_grains']:,} | {r['threads']} | {r['wall_s']:.2f} | "
                     f"{_with_spread(r['particle_steps_per_s'], r.get('repeats_particle_steps_per_s'), '.3g')} | "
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

    def cell(r):
        return _with_spread(r["ns_per_grain_step"], r.get("ns_range"), ".1f")

    for part in names:
        lines.append(f"| {part} | " + " | ".join(
            next((cell(r) for r in p["parts"] if r["part"] == part), "") for _, p in cols) + " |")
    lines.append("| **sum of the parts** | " + " | ".join(
        f"**{_with_spread(p['parts_ns_per_grain_step'], p.get('repeats_parts_ns_per_grain_step'), '.1f')}**"
        for _, p in cols) + " |")
    lines.append("| **measured step** | " + " | ".join(
        f"**{_with_spread(p['measured_ns_per_grain_step'], p.get('repeats_measured_ns_per_grain_step'), '.1f')}**"
        for _, p in cols) + " |")
    probes = []
    for _, p in cols:
        for r in p.get("probes", []):
            if r["part"] not in probes:
                probes.append(r["part"])
    for part in probes:
        lines.append(f"| {part} | " + " | ".join(
            next((cell(r) for r in p.get("probes", []) if r["part"] == part), "") for _, p in cols) + " |")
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


LAMMPS_STAGES = ("Pair", "Neigh", "Modify", "Comm", "Other")
SETUP_TEXT = {
    "bandsim": "bandsim",
    "bandsim_2x1_side_by_side": "bandsim, two single-thread runs at once (sum)",
    "region_skin0.4": "LAMMPS, region walls, skin 0.4 R_S (the peer benchmark's)",
    "region_skin0.8": "LAMMPS, region walls, skin 0.8 R_S",
    "region_skin1.2": "LAMMPS, region walls, skin 1.2 R_S",
    "wallgran": "LAMMPS, fix wall/gran primitives at rest (timing only)",
    "granhooke": "LAMMPS, pair gran/hooke (timing only)",
}


def lammps_best_table(best: dict) -> str:
    """Every set-up of benchmarks/lammps/lammps_best.py, per core count: median and range of the
    repeats, steps between rebuilds, LAMMPS's stages in ns per grain-step per rank, and bandsim's
    rate over the set-up's."""
    rows = best["rows"]
    bs = {r["cores"]: r["median"] for r in rows if r["setup"] == "bandsim"}
    lines = ["| set-up | cores | particle-steps/s | steps per rebuild | " + " | ".join(LAMMPS_STAGES)
             + " (ns per grain-step per rank) | bandsim / this |", "| --- |" + " --- |" * (4 + len(LAMMPS_STAGES))]
    for r in sorted(rows, key=lambda r: (r["cores"], list(SETUP_TEXT).index(r["setup"]) if r["setup"] in SETUP_TEXT else 99)):
        ns = r.get("ns_per_grain_step_per_rank")
        stages = " | ".join(f"{ns[k]:.0f}" for k in LAMMPS_STAGES) if ns else " | ".join("" for _ in LAMMPS_STAGES)
        spr = f"{r['steps_per_rebuild']:.1f}" if r.get("steps_per_rebuild") else ""
        ratio = "" if r["setup"].startswith("bandsim") or r["cores"] not in bs else f"{bs[r['cores']] / r['median']:.2f}"
        lines.append(f"| {SETUP_TEXT.get(r['setup'], r['setup'])} | {r['cores']} | {r['median']:.3g} "
                     f"({r['low']:.3g}–{r['high']:.3g}) | {spr} | {stages} | {ratio} |")
    return "\n".join(lines)


# bandsim's profile parts grouped as LAMMPS's stages (one thread)
BANDSIM_AS_LAMMPS = {"Pair": ("pair pass",), "Neigh": ("rebuild",), "Modify": ("walls", "kick-drift"),
                     "Other": ("sampling",)}


def stages_table(best: dict) -> str:
    """bandsim's stages (its profile on the same bed, one thread, grouped as LAMMPS's) beside
    LAMMPS's on one rank, ns per grain-step."""
    prof = best.get("bandsim_profile")
    one = {r["setup"]: r for r in best["rows"] if r["cores"] == 1 and r.get("ns_per_grain_step_per_rank")}
    cols = [s for s in ("region_skin0.4", "region_skin0.8", "region_skin1.2", "wallgran", "granhooke") if s in one]
    lines = ["| stage (ns per grain-step, 1 core) | bandsim |" + "".join(f" {SETUP_TEXT[c].replace('LAMMPS, ', 'LAMMPS: ')} |"
                                                                     for c in cols),
             "| --- | --- |" + " --- |" * len(cols)]
    for stage in ("Pair", "Neigh", "Modify", "Comm", "Other"):
        mine = "" if prof is None else sum(r["ns_per_grain_step"] for r in prof["parts"]
                                           if r["part"].startswith(BANDSIM_AS_LAMMPS.get(stage, ("-",))))
        mine = f"{mine:.0f}" if mine != "" else ""
        lines.append(f"| {stage} | {mine} |" + "".join(f" {one[c]['ns_per_grain_step_per_rank'][stage]:.0f} |"
                                                       for c in cols))
    total = f"{prof['measured_ns_per_grain_step']:.0f}" if prof else ""
    lines.append(f"| **measured step** | **{total}** |" + "".join(
        f" **{one[c]['ns_per_grain_step_per_rank_total']:.0f}** |" for c in cols))
    return "\n".join(lines)


def in_situ_table(profiles: list[dict]) -> str:
    """The whole step split where it runs (bandsim.bench.in_situ_steps) beside the same parts timed
    alone, per size and thread count, ns per grain-step: median repeat, range in brackets."""
    cols = sorted(profiles, key=lambda p: (p["threads"], p["n_grains"]))
    head = "| ns per grain-step | " + " | ".join(
        f"{p['n_grains']:,}, {p['threads']} thread{'s' if p['threads'] > 1 else ''}" for p in cols) + " |"
    lines = [head, "| --- |" + " --- |" * len(cols)]

    def situ(key, fmt=".1f"):
        return [_with_spread(p["in_situ"][key], p.get("in_situ_range", {}).get(key), fmt) for p in cols]

    def part(p, names):
        return sum(r["ns_per_grain_step"] for r in p["parts"] + p.get("probes", []) if r["part"] in names)

    step_parts = {"pair pass: filter (branch-free distance test)", "pair pass: gather",
                  "pair pass: contact law (vectorised)", "pair pass: scatter", "walls (cylinder, caps)", "kick-drift"}
    rebuild_parts = {"rebuild: cell sort", "rebuild: list search", "rebuild: memory carried over, blocks, wall flags"}
    fused = {"fused step alone (contacts, walls and kick in one pass)"}
    per_rebuild = [1.0 / p["rebuild_interval_steps"] for p in cols]
    rows = [
        ("**the step, timed in one call of all the steps**",
         [_with_spread(p["measured_ns_per_grain_step"], p.get("repeats_measured_ns_per_grain_step"), ".1f") for p in cols]),
        ("**the step, each step timed alone where it runs** (call overhead subtracted)", situ("step_ns_per_grain_step")),
        ("in situ: a step without a rebuild (contacts, walls, kick-drift)", situ("plain_step_ns_per_grain")),
        ("in situ: a step without a rebuild, 5th / 50th / 95th percentile",
         [" / ".join(f"{v:.0f}" for v in p["in_situ"]["plain_step_percentiles_ns_per_grain"]) for p in cols]),
        ("in situ: the rebuild's extra (sort, search, the rest), per grain-step", situ("rebuild_extra_ns_per_grain_step")),
        ("in situ: the rebuild's extra per rebuild, ns per grain",
         [f"{p['in_situ']['rebuild_step_ns_per_grain'] - p['in_situ']['plain_step_ns_per_grain']:.0f}" for p in cols]),
        ("alone: the fused step (best of five rounds on a bed at rest)", [f"{part(p, fused):.1f}" for p in cols]),
        ("alone: pair pass + walls + kick-drift, each part by itself", [f"{part(p, step_parts):.1f}" for p in cols]),
        ("alone: the rebuild's three parts, per grain-step", [f"{part(p, rebuild_parts):.1f}" for p in cols]),
        ("alone: the rebuild's three parts per rebuild, ns per grain",
         [f"{part(p, rebuild_parts) / f:.0f}" for p, f in zip(cols, per_rebuild, strict=True)]),
        ("call overhead of timing one step at a time, ns per grain", situ("call_overhead_ns_per_grain", ".2f")),
        ("rebuild every (steps, in situ)", [f"{p['in_situ']['steps'] / max(1, p['in_situ']['rebuilds']):.1f}" for p in cols]),
    ]
    for name, cells in rows:
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def old_new_table(report: dict) -> str:
    """benchmarks/engines_old_new.py: each way of running, the earlier engine against today's."""
    ps = report["particle_steps_per_s"]
    modes = [("1 thread, alone", "old_1t", "new_1t"), ("2 threads, alone", "old_2t", "new_2t"),
             ("two single-thread runs at once (sum of the two)", "old_2x1_sum", "new_2x1_sum"),
             ("one run of each at once (each's rate)", "old_beside_new", "new_beside_old")]
    lines = [f"| way of running ({report['grains']:,} grains, t_c/{report['dt_fraction']:g}) | "
             f"kernels of {report['old_commit']} (particle-steps/s) | today's, {report['new_commit']} | today's / earlier |",
             "| --- | --- | --- | --- |"]
    for name, old, new in modes:
        o, n = ps[old], ps[new]
        lines.append(f"| {name} | {_with_spread(o['median'], o['repeats'], '.3g')} | "
                     f"{_with_spread(n['median'], n['repeats'], '.3g')} | {n['median'] / o['median']:.2f} |")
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
    tc10 = _load(folder / "throughput_tc10.json")
    rows10, profiles10 = _split(tc10) if tc10 else ([], [])
    situ = _load(folder / "in_situ_tc10.json")
    return dict(old_new=_load(folder / "engines_old_new.json"), in_situ=_split(situ)[1] if situ else [], peer=_load(folder / "peer_benchmark.json"), rows=rows, profiles=profiles,
                old_rows=old_rows, old_profiles=old_profiles, rows_tc10=rows10, profiles_tc10=profiles10,
                lammps_best=_load(folder / "lammps_best.json"))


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
        tables[f"{name}_tc10"] = (profile_table(d["profiles_tc10"], [], threads)
                                  if any(p["threads"] == threads for p in d["profiles_tc10"])
                                  else _missing(f"a {threads}-thread profile in throughput_tc10.json"))
    tables["throughput_tc10"] = throughput_table(d["rows_tc10"]) if d["rows_tc10"] else _missing("throughput_tc10.json")
    tables["old_new"] = old_new_table(d["old_new"]) if d["old_new"] else _missing("engines_old_new.json")
    tables["in_situ_tc10"] = (in_situ_table(d["in_situ"]) if any("in_situ" in p for p in d["in_situ"])
                              else _missing("in_situ_tc10.json"))
    best = d["lammps_best"]
    tables["lammps_best"] = lammps_best_table(best) if best else _missing("lammps_best.json")
    tables["lammps_stages"] = stages_table(best) if best else _missing("lammps_best.json")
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
