"""Every table of measured figures in the docs, and every headline value their prose quotes, made from
the kept files under docs/data/ (and the pair table from bandsim.params): ``bandsim docs``.

    bandsim docs --check    # exit 1, listing each table or value that differs from its data
    bandsim docs --write    # rewrite them in place from the data (``make docs``)
    bandsim docs --list     # the marker names, by doc

Two markers, in README.md and docs/*.md:

* a table: the lines between ``<!-- table: NAME -->`` and ``<!-- /table -->`` (each marker on a line
  of its own). NAME is one of the tables ``TABLES`` makes for that doc; every table it makes must
  appear there.
* a value in prose: ``<!-- value: NAME -->TEXT<!-- /value -->`` on one line, NAME one of ``values()``
  (dotted: ``speed.bandsim_tc30_1core``). A value may be quoted in any doc, the README included. It
  must not open a line: markdown takes a line that opens with an HTML comment for raw HTML.

Nothing here simulates or writes under docs/data: each table is rendered from the CSV and JSON
files kept there (the reproduction's by ``bandsim paper``, the speed tables' by
benchmarks/readme_figures.sh, the accuracy and end-cap studies' summaries, benchmarks/analysis_rates.py
and benchmarks/calls_old_new.py, whose table functions are read from benchmarks/). Only the
marked docs are rewritten, each through a temporary name. tests/test_docs_tables.py runs the check.
"""

from __future__ import annotations

import argparse
import difflib
import importlib.util
import json
import math
import re
import sys
from pathlib import Path
from typing import Callable

import pandas as pd

from ..atomic import write_text
from . import experiments, explicit_slice, reproduction, run_a, seeds
from .text import band_counts, pct, sci, signed, span

ROOT = Path.cwd()  # the repository (``bandsim docs --root``)
DATA = ROOT / "docs" / "data"

TABLE = re.compile(r"<!-- table: ([\w.-]+) -->\n(.*?)\n?<!-- /table -->", re.S)
VALUE = re.compile(r"<!-- value: ([\w.-]+) -->(.*?)<!-- /value -->")


def set_root(root) -> None:
    """Render the docs of the repository at ``root``."""
    global ROOT, DATA
    ROOT = Path(root).resolve()
    DATA = ROOT / "docs" / "data"


def _module(path: Path):
    """A script of benchmarks/ as a module (benchmarks/ first on the path, as the scripts expect)."""
    if str(ROOT / "benchmarks") not in sys.path:
        sys.path.insert(0, str(ROOT / "benchmarks"))
    spec = importlib.util.spec_from_file_location(f"_docs_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ---- the tables, by doc -------------------------------------------------------------------------


def analysis_tables() -> dict:
    """docs/analysis.md: the calls of the kept runs, old and new (benchmarks/calls_old_new.py)."""
    return _module(ROOT / "benchmarks" / "calls_old_new.py").doc_tables(DATA / "analysis")


def validation_tables() -> dict:
    """docs/validation.md: the analysis's measured error rates (benchmarks/analysis_rates.py)."""
    rates = _module(ROOT / "benchmarks" / "analysis_rates.py")
    folder = DATA / "analysis"
    return {**rates.oscillation_tables(folder), **rates.band_tables(folder)}


def speed_tables() -> dict:
    return _module(ROOT / "benchmarks" / "readme_tables.py").doc_tables(DATA / "speed")


def _json(path: Path):
    return json.loads(path.read_text())


def reproduction_tables() -> dict:
    folder = DATA / "reproduce"
    merging = {r: _json(folder / f"merging_{r}.json") for r in reproduction.RUNS}
    result = _json(DATA / "reproduce_seeds" / "seeds.json")
    return {"claims": reproduction.claims_table(_json(folder / "claims.json"), merging),
            "runs": reproduction.runs_table(pd.read_csv(folder / "runs.csv")),
            "experiments": experiments.experiments_table(_json(DATA / "reproduce_explicit" / "experiments.json")),
            "slice": explicit_slice.slice_table(_json(DATA / "explicit_slice" / "slice.json")),
            "seeds": seeds.seeds_table(result), "seeds_comparative": seeds.comparative_table(result),
            "run_a": _run_a_table(DATA / "reproduce_A")}


def _run_a_table(folder: Path) -> str:
    """Run A's rows from its kept claims and merging events (``bandsim paper claims``)."""
    events = _json(folder / "merging_A.json") if (folder / "merging_A.json").exists() else None
    return run_a.claims_table({**_json(folder / "claims_A.json"), "merging": events})


def _accuracy_table(df: pd.DataFrame) -> str:
    lines = ["| setting | status | wall s/rev (1 core) | particle-steps/s | speed vs N_dt = 30 | max e error | "
             "max t_c error | oblique error / impact speed | Δ angle of repose (deg) | Δ radial index | Δ Δseg |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in df.itertuples():
        tc = pct(r.contact_time_rel_error)
        if r.stiffness_scale != 1:  # a softer or stiffer spring changes t_c on purpose
            tc += f" (t_c × {1 / math.sqrt(r.stiffness_scale):g}, by design)"
        diffs = [f"{signed(d, '+.2g')} ± {c:.2g}" for d, c in (
            (r.surface_angle_deg_diff, r.surface_angle_deg_diff_ci95),
            (r.radial_segregation_diff, r.radial_segregation_diff_ci95),
            (r.delta_seg_mean_diff, r.delta_seg_mean_diff_ci95))]
        lines.append(f"| {r.setting} | {r.status} | {r.wall_s_per_rev:.3g} | {r.particle_steps_per_s:.3g} | "
                     f"{r.speedup_vs_ndt30:.3g} | {pct(r.e_rel_error)} | {tc} | {r.tangential_error:.2g} | "
                     + " | ".join(diffs) + " |")
    return "\n".join(lines)


def accuracy_tables() -> dict:
    folder = DATA / "accuracy"
    return {f"speed_vs_error_{size}": _accuracy_table(pd.read_csv(folder / f"speed_vs_error_{size}.csv"))
            for size in ("reduced", "full")}


def _layer(kind, share) -> str:
    text = f"{kind} ({pct(share, '.1f')})" if isinstance(kind, str) else "none"
    return f"**{text}**" if kind == "S" else text


def endwalls_tables() -> dict:
    runs = pd.read_csv(DATA / "endwalls" / "runs.csv").sort_values(["fill_fraction", "mu_cap"])
    lines = ["| μ_cap | fill | grains | cap layer left (S volume share) | cap layer right (S volume share) | "
             "bed's S volume share | end bands | bands (paper's convention) | Δseg | Δseg / mixed bed |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in runs.itertuples():
        ends = "(mixed bed)" if r.band_state == "mixed" else f"{r.wall_band_left}, {r.wall_band_right}"
        lines.append(f"| {r.mu_cap:g} | {pct(r.fill_fraction, '.0f')} | {r.n_grains:,} | "
                     f"{_layer(r.cap_layer_left, r.cap_s_share_left)} | {_layer(r.cap_layer_right, r.cap_s_share_right)} | "
                     f"{pct(r.cap_s_share_bed, '.1f')} | {ends} | {band_counts(r.n_l_bands_paper, r.n_s_bands_paper)} | "
                     f"{r.delta_seg:.3f} | {r.delta_seg_ratio:.1f} |")
    return {"cap_sweep": "\n".join(lines)}


def model_tables() -> dict:
    """The pair constants of the paper's parameters, from the one place the engine takes them."""
    from bandsim.params import RunConfig

    cfg = RunConfig()
    names = {"SS": "S–S", "SL": "S–L", "LL": "L–L", "SW": "S–wall", "LW": "L–wall"}
    lines = ["| pair | R_eff (mm) | m_eff (kg) | k = k0 R_eff/R0 (N/m) | γ = γ0 (R_eff/R0)² (kg/s) | t_c (ms) | e | "
             "e with F_n clipped at 0 (bandsim) | k as printed, k0 R0/R_eff (N/m) | t_c with it (ms) | e with it |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    from bandsim.params import spring_dashpot

    for key, p in cfg.pair_table().items():
        printed_k = cfg.k0 * cfg.r0 / p["reff"]
        printed = spring_dashpot(printed_k, p["gamma"], p["m_eff"])
        lines.append(f"| {names[key]} | {1e3 * p['reff']:.2f} | {p['m_eff']:.4g} | {p['k']:.0f} | {p['gamma']:.4g} | "
                     f"{1e3 * p['t_c']:.3f} | {p['e']:.4f} | {p['e_clipped']:.4f} | {printed_k:.0f} | "
                     f"{1e3 * printed['t_c']:.3f} | {printed['e']:.3f} |")
    return {"pair_constants": "\n".join(lines)}


def study_tables() -> dict:
    """docs/study.md's table of the default study: its summary.md as the study wrote it
    (docs/data/study/summary.md, kept by bandsim keep), below its title."""
    path = DATA / "study" / "summary.md"
    if not path.exists():
        return {"default_summary": "*(not kept yet: run `make study`, then `bandsim keep study "
                                   "--study default`)*"}
    lines = path.read_text().strip().splitlines()
    return {"default_summary": "\n".join(lines[1:]).strip()}


def _round_files(folder: Path, pattern: str) -> list[Path]:
    """rounds/<pattern>_<k>.* of a kept adaptive study, in round order."""
    return sorted((folder / "rounds").glob(f"{pattern}_*"), key=lambda p: int(p.stem.rsplit("_", 1)[1]))


def _reused(folder: Path) -> set[str]:
    """The run ids of a kept adaptive study seeded from kept runs (reused.txt, scripts/reuse_kept_runs.py)."""
    path = folder / "reused.txt"
    return {line.split(":")[0] for line in path.read_text().splitlines() if ": reused" in line} if path.exists() else set()


def adaptive_rounds_table(folder: Path) -> str:
    """One row per round of a kept adaptive study: runs added by kind, estimated and measured cost."""
    import yaml

    rounds, runs = pd.read_csv(folder / "rounds.csv"), pd.read_csv(folder / "runs.csv").set_index("run_id")
    reused = _reused(folder)
    lines = ["| round | runs added | of which | estimated core-hours | simulated here | measured core-hours "
             "(wall time × threads) |", "| --- | --- | --- | --- | --- | --- |"]
    for k, group in rounds.groupby("round"):
        kinds = ", ".join(f"{n} {kind}" for kind, n in group["kind"].value_counts().sort_index().items())
        new = [r for r in group["run_id"] if r not in reused]
        hours = float((runs.loc[new, "wall_time_s"] * runs.loc[new, "threads"]).sum()) / 3600
        lines.append(f"| {k} | {len(group)} | {kinds} | {group['estimated_core_hours'].sum():.2f} | "
                     f"{len(new)} | {hours:.2f} |")
    stop = yaml.safe_load(_round_files(folder, "round")[-1].read_text()).get("stop")
    lines.append(f"\nStopped: {stop['text'] if isinstance(stop, dict) else stop}." if stop else "\nNot stopped yet: the last round's plan names more runs.")
    return "\n".join(lines)


def adaptive_cells_table(folder: Path) -> str:
    """The cell table after a kept adaptive study's last round, with the round that added each cell and
    two calls: at p_adjusted < call level (one look, the summary's) and the planner's (the spending rule
    over looks: the cells the last round's plan lists as called)."""
    import yaml

    cells = pd.read_csv(_round_files(folder, "summary")[-1])
    added = pd.read_csv(folder / "rounds.csv").groupby(["drum_length", "contrast"])["round"].min()
    plan = yaml.safe_load(_round_files(folder, "round")[-1].read_text())
    called_by_rule = {(round(float(l), 6), round(float(c), 6)) for l, c in plan.get("called") or []}
    lines = ["| length (cm) | μ_SS/μ_LL | added in round | seeds | oscillation ratio (95 %) | p_adjusted | "
             "called at 0.01 (one look) | called by the planner (spending rule) | bands (L + S) over seeds |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for c in cells.itertuples():
        if c.is_control:
            ratio, p_adj, plain, rule = "control", "–", "–", "–"
        else:
            ratio = f"{c.ratio:.2f} ({c.ci_low:.2f}–{c.ci_high:.2f})"
            p_adj, plain = f"{c.p_adjusted:.2g}", "**yes**" if c.called else "no"
            rule = "**yes**" if (round(c.drum_length, 6), round(c.contrast, 6)) in called_by_rule else "no"
        bands = f"{c.n_bands_min}" if c.n_bands_min == c.n_bands_max else f"{c.n_bands_min}–{c.n_bands_max}"
        lines.append(f"| {100 * c.drum_length:g} | {c.contrast:g} | {added.get((c.drum_length, c.contrast), '?')} | "
                     f"{c.n_seeds} ({c.seeds}) | {ratio} | {p_adj} | {plain} | {rule} | {bands} |")
    return "\n".join(lines)


def study_adaptive_tables() -> dict:
    folder = DATA / "adaptive"
    if not (folder / "rounds.csv").exists():
        text = "*(not kept yet: run the adaptive study, then `bandsim keep adaptive`)*"
        return {"adaptive_rounds": text, "adaptive_cells": text}
    return {"adaptive_rounds": adaptive_rounds_table(folder), "adaptive_cells": adaptive_cells_table(folder)}


TABLES: dict[str, Callable[[], dict]] = {
    "docs/analysis.md": analysis_tables,
    "docs/validation.md": validation_tables,
    "docs/speed.md": speed_tables,
    "docs/accuracy.md": accuracy_tables,
    "docs/reproduction.md": reproduction_tables,
    "docs/endwalls.md": endwalls_tables,
    "docs/model.md": model_tables,
    "docs/study.md": lambda: {**study_tables(), **study_adaptive_tables()},
}


# ---- the values ---------------------------------------------------------------------------------


def _speed_values() -> dict:
    d = _module(ROOT / "benchmarks" / "readme_tables.py").load(DATA / "speed")
    out = {}
    if d["peer"]:
        rows = d["peer"]["rows"]
        out["speed.peer_grains"] = f"{rows[0]['n_grains']:,}"
        for r in rows:
            key = f"tc{r['dt_fraction']:g}_{r['cores']}core{'s' if r['cores'] > 1 else ''}"
            out[f"speed.bandsim_{key}"] = sci(r["bandsim_particle_steps_per_s"])
            out[f"speed.lammps_{key}"] = sci(r["lammps_particle_steps_per_s"])
        out["speed.ratio_range"] = span([r["ratio"] for r in rows], ".2f")
    if d["rows"]:
        rows = d["rows"]
        for r in rows:
            out[f"speed.throughput_{r['n_grains']}_{r['threads']}t"] = sci(r["particle_steps_per_s"])
        out["speed.bytes_per_grain"] = span([r["memory_bytes_per_grain"] for r in rows], ",.0f")
        one = [1e9 / r["particle_steps_per_s"] for r in rows if r["threads"] == 1]
        out["speed.ns_per_step_1t"] = span(one, ".0f")
        out["speed.cost_ratio_1t"] = f"{max(one) / min(one):.2f}"
        out["speed.grains_range"] = span([r["n_grains"] for r in rows], ",d")
        up = [r["speedup_vs_first"] for r in rows if r["threads"] == 2]
        if up:
            out["speed.two_thread_speedup"] = span(up, ".2f")
    # the profile's largest part at the peer benchmark's size (13,000 grains), one thread
    prof = [p for p in d["profiles"] if p["threads"] == 1]
    if prof:
        p = min(prof, key=lambda p: abs(p["n_grains"] - 13000))
        top = max(p["parts"], key=lambda r: r["ns_per_grain_step"])
        out["speed.profile_grains"] = f"{p['n_grains']:,}"
        out["speed.profile_top_part"] = top["part"]
        out["speed.profile_top_ns"] = f"{top['ns_per_grain_step']:.0f}"
        out["speed.profile_step_ns"] = f"{p['measured_ns_per_grain_step']:.0f}"
        out["speed.profile_top_share"] = pct(top["ns_per_grain_step"] / p["measured_ns_per_grain_step"], ".0f")
        # the pair pass by stage, its probes and the list's statistics (profiles that have them)
        stages = {"filter": "pair pass: filter", "gather": "pair pass: gather", "law": "pair pass: contact law",
                  "scatter": "pair pass: scatter", "walls": "walls", "kick": "kick-drift",
                  "probe_loads": "probe: loads only", "probe_branchy": "probe: branchy filter"}
        rows = p["parts"] + p.get("probes", [])
        for key, prefix in stages.items():
            hit = [r for r in rows if r["part"].startswith(prefix)]
            if hit:
                out[f"speed.{key}_ns"] = f"{hit[0]['ns_per_grain_step']:.0f}"
        if "list" in p:
            out["speed.touch_fraction"] = f"{p['list']['touch_fraction']:.2f}"
            out["speed.flip_rate"] = f"{p['list']['flip_rate']:.2f}"
    return out


def _accuracy_values() -> dict:
    out = {}
    for size in ("reduced", "full"):
        df = pd.read_csv(DATA / "accuracy" / f"speed_vs_error_{size}.csv").set_index("setting")
        for setting in ("ndt5", "ndt10"):
            r = df.loc[setting]
            key = f"accuracy.{size}.{setting}"
            out[f"{key}.speedup"] = f"{r.speedup_vs_ndt30:.2g}"
            out[f"{key}.e_error"] = pct(r.e_rel_error)
            out[f"{key}.t_c_error"] = pct(r.contact_time_rel_error)
            out[f"{key}.oblique_error"] = pct(r.tangential_error, ".1g")
            out[f"{key}.angle_diff"] = f"{signed(r.surface_angle_deg_diff)} ± {r.surface_angle_deg_diff_ci95:.2g}°"
            out[f"{key}.radial_diff"] = f"{signed(r.radial_segregation_diff)} ± {r.radial_segregation_diff_ci95:.2g}"
            out[f"{key}.delta_seg_diff"] = f"{signed(r.delta_seg_mean_diff, '+.1g')} ± {r.delta_seg_mean_diff_ci95:.2g}"
        out[f"accuracy.{size}.angle_mean"] = f"{df.loc['ndt60'].surface_angle_deg:.1f}°"
        out[f"accuracy.{size}.ci_angle"] = span(df.surface_angle_deg_diff_ci95, ".2g")
    return out


def _reproduction_values() -> dict:
    claims = json.loads((DATA / "reproduce" / "claims.json").read_text())
    runs = pd.read_csv(DATA / "reproduce" / "runs.csv").set_index("run_id")
    out = {}
    for r in ("B", "C"):
        out[f"reproduction.{r}.first_pattern_rev"] = f"{claims[r]['first_3L2S_rev']:g}"
        out[f"reproduction.{r}.merged_rev"] = f"{claims[r]['first_2L1S_after_rev']:g}"
        out[f"reproduction.{r}.particle_steps_per_s"] = sci(runs.loc[r, "particle_steps_per_s"])
        row = runs.loc[r]
        out[f"reproduction.{r}.rotation_min"] = f"{row.n_grains * row.steps / row.particle_steps_per_s / 60:.0f}"
    import xarray as xr

    worst = []
    for r in ("B", "C"):
        with xr.open_dataset(DATA / "reproduce" / f"{r}.nc") as d:
            worst.append(float(d.attrs["worst_overlap"]))
    out["reproduction.worst_overlap"] = f"{max(worst):.2f}"
    shares = [claims[r][f"cap_s_share_{s}"] for r in ("B", "C") for s in ("left", "right")]
    out["reproduction.cap_s_share"] = span([100 * x for x in shares], ".1f") + " %"
    out["reproduction.grains"] = f"{int(runs.n_grains.iloc[0]):,}"
    out["reproduction.revolutions"] = f"{runs.rotations.max():.0f}"
    return out


def _endwalls_values() -> dict:
    runs = pd.read_csv(DATA / "endwalls" / "runs.csv")
    caps = pd.concat([runs[["fill_fraction", "mu_cap", f"cap_layer_{s}", f"cap_s_share_{s}"]]
                      .set_axis(["fill", "mu_cap", "layer", "share"], axis=1) for s in ("left", "right")])
    low = caps[caps.fill == caps.fill.min()]
    s_layers = caps[caps.layer == "S"]
    out = {"endwalls.low_fill_s_share": span(100 * low.share, ".0f") + " %"}
    if len(s_layers):
        out["endwalls.s_layer_share"] = span(100 * s_layers.share, ".0f") + " %"
    return out


def _model_values() -> dict:
    from bandsim.params import RunConfig

    cfg = RunConfig()
    table = cfg.pair_table()
    return {"model.t_c_min_ms": f"{1e3 * cfg.collision_time:.3f}",
            "model.dt_s": sci(cfg.dt, 3),
            "model.steps_per_rev": f"{1 / cfg.rotation_rate / cfg.dt:,.0f}",
            "model.e_grains": f"{table['SS']['e']:.4f}",
            "model.e_walls": f"{table['SW']['e']:.4f}"}


def _study_values() -> dict:
    """The default study's measured wall time and size, from docs/data/study/ (runs.csv, and
    wall_time.json written from the `make study` log when the run files were kept); before they
    are kept, the study file's own estimate, said to be one."""
    runs, timing = DATA / "study" / "runs.csv", DATA / "study" / "wall_time.json"
    if not runs.exists() or not timing.exists():
        estimate = "about 1 h 28 min by the study file's estimate (the measured time is kept with its run files)"
        return {"study.wall_time": estimate,
                "study.measured": "The measured wall time is written here when the study's run files are kept "
                                  "in `docs/data/study/` (`bandsim keep study --study default`)."}
    df = pd.read_csv(runs)
    t = json.loads(timing.read_text())
    wall = _hours_minutes(t["wall_time_s"])
    steps = float((df["n_small"] + df["n_large"]).mul(df["steps"]).sum())
    rate = span(df["particle_steps_per_s"] / 1e6, ".1f") + " × 10⁶"
    return {"study.wall_time": wall,
            "study.measured": f"`make study` ran it end to end here, on a 2-core x86 virtual machine, in {wall}: "
                              f"{len(df)} simulations ({sci(steps)} particle-steps, two single-thread runs at a "
                              f"time at {rate} particle-steps/s each), their analyses, the summary and the "
                              f"report. {t['note']}", **_fresh_clone_values()}


def _hours_minutes(seconds: float) -> str:
    minutes = seconds / 60
    return f"{int(minutes // 60)} h {round(minutes % 60):02d} min" if minutes >= 60 else f"{minutes:.0f} min"


def _fresh_clone_values() -> dict:
    """`make study` on a fresh clone with nothing else running (docs/data/study/fresh_clone.json),
    and how its results compare with the kept ones."""
    path = DATA / "study" / "fresh_clone.json"
    if not path.exists():
        return {"study.fresh_clone": "not measured on a fresh clone (docs/data/study/fresh_clone.json is missing)"}
    f = json.loads(path.read_text())
    same = f["same_as_kept"]
    lo, hi = f["particle_steps_per_s_each"]
    return {"study.fresh_clone": (
        f"{_hours_minutes(f['wall_time_s'])} on a fresh clone of {f['commit']} with nothing else running "
        f"({f['simulations']} simulations, two single-thread runs at a time at {lo / 1e6:.1f}–{hi / 1e6:.1f} × 10⁶ "
        f"particle-steps/s each, {f['simulated_core_hours']:.2f} core-hours of simulation; the time includes the "
        f"install and the kernels' compilation)"),
        "study.fresh_clone_same": (
        f"Its {same['summary']}; {same['run_files_identical_in_all_15_variables']} of its {f['simulations']} run files "
        f"equal the kept ones in all 15 variables, bit for bit, and the other {len(same['run_files_differing'])} "
        f"differ only in the last bit of one or two samples of surface_angle")}


def values() -> dict:
    return {**_speed_values(), **_accuracy_values(), **_reproduction_values(), **_endwalls_values(),
            **_model_values(), **_study_values(),
            **experiments.doc_values(_json(DATA / "reproduce_explicit" / "experiments.json")),
            **explicit_slice.doc_values(_json(DATA / "explicit_slice" / "slice.json")),
            **seeds.doc_values(_json(DATA / "reproduce_seeds" / "seeds.json"))}


# ---- check and write ----------------------------------------------------------------------------


def docs() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def render(text: str, tables: dict, vals: dict) -> str:
    """``text`` with every marked table and value replaced by the generated one (unknown names kept)."""
    text = TABLE.sub(lambda m: (f"<!-- table: {m[1]} -->\n{tables[m[1]]}\n<!-- /table -->"
                                if m[1] in tables else m[0]), text)
    return VALUE.sub(lambda m: f"<!-- value: {m[1]} -->{vals[m[1]]}<!-- /value -->" if m[1] in vals else m[0], text)


def problems(name: str, text: str, tables: dict, vals: dict, diff: bool = False) -> list[str]:
    """What differs in one doc: stale or unknown tables and values, and generated tables without a marker."""
    out = []
    found = {}
    for m in TABLE.finditer(text):
        found[m[1]] = m[2]
        if m[1] not in tables:
            out.append(f"{name}: table {m[1]!r} has no generator (known here: {', '.join(sorted(tables)) or 'none'})")
        elif m[2] != tables[m[1]]:
            out.append(f"{name}: table {m[1]!r} differs from its data")
            if diff:
                out.extend(difflib.unified_diff(m[2].splitlines(), tables[m[1]].splitlines(), "doc", "data",
                                                lineterm="", n=0))
    out += [f"{name}: table {t!r} is generated but has no marker" for t in tables if t not in found]
    for n, line in enumerate(text.splitlines(), 1):
        if re.match(r"\s*<!-- value:", line):  # an HTML comment that opens a line opens an HTML block
            out.append(f"{name}:{n}: a value marker starts the line, so the line would show as raw HTML: "
                       "put some text before it")
    for m in VALUE.finditer(text):
        if m[1] not in vals:
            out.append(f"{name}: value {m[1]!r} has no generator")
        elif m[2] != vals[m[1]]:
            out.append(f"{name}: value {m[1]!r} is {m[2]!r} in the doc, {vals[m[1]]!r} from the data")
    return out


def run(write: bool = False, diff: bool = False) -> list[str]:
    """Check (or rewrite) every doc; the problems found (after a write: those a write cannot fix)."""
    vals = values()
    out = []
    for path in docs():
        rel = path.relative_to(ROOT).as_posix()
        tables = TABLES[rel]() if rel in TABLES else {}
        text = path.read_text()
        if write:
            new = render(text, tables, vals)
            if new != text:
                write_text(path, new)
                print(f"{rel}: rewritten", file=sys.stderr)
            text = new
        out += problems(rel, text, tables, vals, diff)
    missing = [d for d in TABLES if not (ROOT / d).exists()]
    return out + [f"{d}: has tables but the file is missing" for d in missing]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="bandsim docs", description=__doc__.splitlines()[0])
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--check", action="store_true", help="exit 1 if a table or value differs from its data")
    what.add_argument("--write", action="store_true", help="rewrite every marked table and value from the data")
    what.add_argument("--list", action="store_true", help="print the marker names by doc")
    p.add_argument("--diff", action="store_true", help="with --check: show how each stale table differs")
    p.add_argument("--root", default=".", help="the repository (default: the current folder)")
    a = p.parse_args(argv)
    set_root(a.root)
    if a.list:
        for doc, make in TABLES.items():
            print(f"{doc}: tables {', '.join(make())}")
        print("values (any doc): " + ", ".join(sorted(values())))
        return 0
    found = run(write=a.write, diff=a.diff)
    for line in found:
        print(line)
    if found and a.check:
        print("run: make docs (bandsim docs --write)", file=sys.stderr)
    return 1 if found else 0
