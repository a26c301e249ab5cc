"""The oscillation experiments (docs/reproduction.md): runs B and C with bandsim's implicit friction
at t_c/10 and with the paper's explicit friction at t_c/30, claim by claim, from their run files.

    python docs/data/oscillation_experiments.py [--snapshots DIR] [--out docs]

Reads docs/data/reproduce/{B,C}.nc (implicit, 150 rev), docs/data/reproduce_explicit/
{B,C}_explicit.nc (explicit; a record that ends before its configured revolutions says so in its
``complete`` and ``stop_reason``) and docs/data/reproduce_seeds/{B,C}_s{2,3}.nc (implicit, seeds 2
and 3; the table shows C's, B's are their controls; docs/data/reproduce_seeds.py pools the seeds).
``--snapshots DIR [DIR ...]``: folders holding run files with
particle snapshots (DIR/<id>.nc or a study's DIR/runs/<id>/cs.nc; ids in ``SNAPSHOT_RUNS``: the
explicit and seed runs themselves, and for B and C the 40-rev reruns of config/reproduce_core.yaml,
since the kept implicit records have none) for the cross-section maps of the radial core and, for a
run itself that merged, the merging shares; the maps and shares are kept in
docs/data/reproduce_explicit/ (core_map_<run>.nc, merging_<run>.json), so later renders need no
snapshots.
Everything goes through bandsim.analysis: each run's window before its first merging
(``pre_merging_window``), the 1 % test, the comparative test of each contrast run against its
control of the same solver (periods 2-5 and 2-10 rev, over the pair's common window), the partial
Δseg halves, the band descriptors, the radial index in the L-band slices, the cap layers. Writes
docs/data/reproduce_explicit/experiments.json and the figures docs/figures/explicit_*.png;
``doc_tables`` renders docs/reproduction.md's table "experiments" from the JSON (docs/data/tables.py).
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path

import numpy as np
import xarray as xr

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "docs" / "data"

# run -> (file under docs/data, the friction law and time step, its control for the comparative test)
RUNS = {
    "B": ("reproduce/B.nc", "implicit, t_c/10", None),
    "C": ("reproduce/C.nc", "implicit, t_c/10", "B"),
    "B_explicit": ("reproduce_explicit/B_explicit.nc", "explicit, t_c/30", None),
    "C_explicit": ("reproduce_explicit/C_explicit.nc", "explicit, t_c/30", "B_explicit"),
    # seeds 2 and 3 (config/reproduce_seeds.yaml); C's control is B of the same seed
    "B_s2": ("reproduce_seeds/B_s2.nc", "implicit, t_c/10, seed 2", None),
    "B_s3": ("reproduce_seeds/B_s3.nc", "implicit, t_c/10, seed 3", None),
    "C_s2": ("reproduce_seeds/C_s2.nc", "implicit, t_c/10, seed 2", "B_s2"),
    "C_s3": ("reproduce_seeds/C_s3.nc", "implicit, t_c/10, seed 3", "B_s3"),
}
CORE_AT = (5.0, 20.0, 40.0)  # rev: the cross-section maps
# run -> the id of its snapshot-bearing run file, and what that file is
SNAPSHOT_RUNS = {"B": ("B_core", "rerun to 40 rev"), "C": ("C_core", "rerun to 40 rev"),
                 **{r: (r, "the run") for r in ("B_explicit", "C_explicit", "B_s2", "B_s3", "C_s2", "C_s3")}}
MERGING_T0 = 40.0  # rev: the merging shares' first snapshot, as docs/data/reproduction.py (when it precedes the merging)
PERIODS = ((2.0, 5.0), (2.0, 10.0))  # rev: the comparative test's bands


def _float(x):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else float(x)


def _patterns(ds) -> dict:
    """First revolution of 3 L + 2 S and first of 2 L + 1 S after it (paper's convention), as
    docs/data/reproduction.py counts them (``first_pattern``); None when not reached."""
    import importlib.util

    from bandsim.analysis import band_count_timeline

    spec = importlib.util.spec_from_file_location("_reproduction", DATA / "reproduction.py")
    reproduction = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reproduction)
    c = band_count_timeline(ds)
    birth = reproduction.first_pattern(c, 3, 2)
    merged = reproduction.first_pattern(c, 2, 1, after=birth) if birth is not None else None
    return dict(first_3L2S_rev=birth, first_2L1S_after_rev=merged)


def core_10_40rev(ds) -> float:
    """The radial index in the L-band slices, mean over 10-40 rev (or to the end of a shorter record)."""
    from bandsim.analysis import radial_core_series

    core = radial_core_series(ds)
    rot = core["rotation"].to_numpy(float)
    late = (rot >= 10.0) & (rot <= min(40.0, float(rot.max())))
    return float(np.nanmean(core["core_l_bands"].to_numpy(float)[late]))


def run_measures(ds) -> dict:
    """Every measure of one run the table quotes (module docstring)."""
    from bandsim.analysis import (analyze_dataset, core_index_early, halves_band_variance, paper_descriptors,
                                  pre_merging_window)

    window = tuple(float(w) for w in pre_merging_window(ds))
    m = analyze_dataset(ds, window=window)
    desc = paper_descriptors(ds, window)
    var = halves_band_variance(ds, window)
    out = dict(
        revolutions=float(ds["rotation"].max()), complete=bool(int(ds.attrs.get("complete", 1))),
        engine_digest=str(ds.attrs.get("engine_digest", "")), window=list(window), **_patterns(ds),
        oscillation_strength=m["oscillation_strength"], oscillation_threshold=m["oscillation_threshold"],
        oscillating=bool(m["oscillating"]),
        halves_correlation=desc["halves"]["correlation"], halves_phase_deg=desc["halves"]["phase_deg"],
        halves_coherence=desc["halves"]["coherence"], halves_period_rev=desc["halves"]["dominant_period_rev"],
        halves_variance_2_5rev=var["delta_seg_halves_variance_2_5rev"],
        halves_variance_2_10rev=var["delta_seg_halves_variance_2_10rev"],
        **{k: desc[k] for k in ("l_band_position_rms_m", "l_band_width_rms_m", "s_band_position_rms_m",
                                "s_band_width_rms_m")},
        core_l_bands_10_40rev=core_10_40rev(ds),
        **core_index_early(ds),
        cap_layers=[m["cap_layer_left"], m["cap_layer_right"]],
        cap_s_shares=[m["cap_s_share_left"], m["cap_s_share_right"]], cap_s_share_bed=m["cap_s_share_bed"],
    )
    return {k: (_float(v) if isinstance(v, (float, np.floating)) else v) for k, v in out.items()}


def pair_measures(contrast, control) -> dict:
    from bandsim.analysis import comparative_oscillation
    from bandsim.analysis.comparative import common_window

    window = tuple(float(w) for w in common_window([contrast, control]))
    out = dict(window=list(window))
    for periods in PERIODS:
        res = comparative_oscillation([contrast], [control], window, periods)
        out[f"{periods[0]:g}-{periods[1]:g}"] = {k: (bool(res[k]) if k == "significant" else
                                                    (res[k] if isinstance(res[k], (str, int)) else _float(res[k])))
                                                for k in ("ratio", "ci_low", "ci_high", "p_value", "threshold",
                                                          "significant", "method")}
    return out


def _snapshot_file(dirs, run_id: str) -> Path | None:
    for d in dirs:
        for path in (d / f"{run_id}.nc", d / "runs" / run_id / "cs.nc"):
            if path.exists():
                return path
    return None


def keep_core_map(maps: xr.Dataset, path: Path, figure: Path, title: str) -> None:
    """Write ``core_map``'s Dataset to ``path`` (zlib, through a temporary name) and draw it to
    ``figure`` (None: not drawn)."""
    from bandsim.plots import plot_core_map

    tmp = path.with_name(f".{path.name}.tmp")
    maps.to_netcdf(tmp, encoding={v: {"zlib": True, "complevel": 4} for v in maps.data_vars
                                  if maps[v].dtype != object})
    os.replace(tmp, path)
    if figure is not None:
        plot_core_map(maps, figure, title=title)


def core_map_index(path: Path) -> dict:
    """{time (rev): {band kind: index}} of a kept core map."""
    with xr.open_dataset(path) as maps:
        return {f"{float(t):g}": {str(b): _float(maps["core_index"].sel(time=t, band=b).item())
                                  for b in maps["band"].values} for t in maps["time"].values}


def from_snapshots(dirs, folder: Path, figures: Path, measures: dict) -> None:
    """Cross-section maps of the radial core, and the merging shares of an explicit run that merged,
    from the snapshot-bearing files, kept small."""
    from bandsim.analysis import core_map, merging_shares

    for run, (run_id, what) in SNAPSHOT_RUNS.items():
        path = _snapshot_file(dirs, run_id)
        if path is None:
            continue
        with xr.open_dataset(path) as ds:
            ds = ds.load()
        at = [a for a in CORE_AT if a <= float(ds["snapshot_rotation"].max()) + 0.5]
        maps = core_map(ds, at=at).assign_attrs(source=f"{run_id}: {what}",
                                                 engine_digest=str(ds.attrs.get("engine_digest", "")))
        keep_core_map(maps, folder / f"core_map_{run}.nc",
                      figures / f"core_map_{run}.png" if run in ORDER else None,
                      f"{run} ({RUNS[run][1]}; {what}): S volume share over the cross-section")
        merged = measures["runs"][run]["first_2L1S_after_rev"]
        if what == "the run" and merged is not None:
            # from 40 rev, or from the last snapshot 5 rev or more before an earlier merging
            revs = np.asarray(ds["snapshot_rotation"].values, float)
            t0 = MERGING_T0 if merged >= MERGING_T0 + 5.0 else float(revs[revs <= merged - 5.0].max())
            shares = merging_shares(ds, t0)
            tmp = folder / f".merging_{run}.json.tmp"
            tmp.write_text(json.dumps(shares, indent=2) + "\n")
            os.replace(tmp, folder / f"merging_{run}.json")


def figures_of(ds: dict, measures: dict, figures: Path) -> None:
    from bandsim.analysis import delta_seg_series, ratio_spectrum
    from bandsim.plots import plot_ratio_spectrum, plot_spacetime_panels

    plot_spacetime_panels([(f"{r}: {RUNS[r][1]}", ds[r]) for r in ("B_explicit", "C_explicit")],
                          figures / "explicit_spacetime_B_C.png",
                          title="c_s(z, t) with the paper's explicit friction at t_c/30 (40 cm drum, 13,050 grains)")
    pair = measures["pairs"]["C_explicit"]
    ratio = ratio_spectrum([ds["C_explicit"]], [ds["B_explicit"]], tuple(pair["window"]))
    plot_ratio_spectrum(ratio, figures / "oscillation_ratio_explicit_C_B.png",
                        title=f"explicit C over explicit B: c_s(z, t) power, {pair['window'][0]:.3g}-"
                              f"{pair['window'][1]:.3g} rev\n(outlined: above the 1 % threshold "
                              f"{ratio.attrs['threshold']:.2f}; shaded: periods 2-10 rev)")
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 4.2), dpi=120)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, run in zip(axes, ("C", "C_explicit")):
        s = delta_seg_series(ds[run])
        w = measures["runs"][run]["window"]
        keep = (s["rotation"] >= w[0]) & (s["rotation"] <= w[1])
        ax.plot(s["rotation"][keep], s["delta_seg_left_paper"][keep], lw=0.8, label="Δseg_left")
        ax.plot(s["rotation"][keep], s["delta_seg_right_paper"][keep], lw=0.8, label="Δseg_right")
        ax.set_title(f"{run} ({RUNS[run][1]})\ncorrelation of the halves "
                     f"{_s(measures['runs'][run]['halves_correlation'], '+.2f')}", fontsize=10)
        ax.set_xlabel("time (revolutions)")
    axes[0].set_ylabel("partial segregation function (dimensionless)")
    axes[0].legend(loc="lower right")
    fig.savefig(figures / "explicit_delta_seg_halves_C.png", bbox_inches="tight")


def compute(out: Path, snapshot_dirs) -> dict:
    folder, figures = out / "data" / "reproduce_explicit", out / "figures"
    ds = {r: xr.open_dataset(DATA / f).load() for r, (f, _, _) in RUNS.items()}
    measures = {"runs": {r: dict(run_measures(d), solver=RUNS[r][1]) for r, d in ds.items()},
                "pairs": {r: pair_measures(ds[r], ds[c]) for r, (_, _, c) in RUNS.items() if c}}
    if snapshot_dirs:
        from_snapshots(snapshot_dirs, folder, figures, measures)
    for r in RUNS:
        # the kept implicit records' shares are docs/data/reproduction.py's; the others' come from their snapshots
        merging = DATA / "reproduce" / f"merging_{r}.json" if r in ("B", "C") else folder / f"merging_{r}.json"
        if merging.exists():
            measures["runs"][r]["merging"] = json.loads(merging.read_text())
        path = folder / f"core_map_{r}.nc"
        if path.exists():
            with xr.open_dataset(path) as maps:
                measures["runs"][r]["core_map_source"] = str(maps.attrs.get("source", ""))
            measures["runs"][r]["core_map_index"] = core_map_index(path)
    # the 40-rev reruns behind the implicit records' maps (config/reproduce_core.yaml)
    for r, (run_id, what) in SNAPSHOT_RUNS.items():
        if what == "rerun to 40 rev":
            with xr.open_dataset(DATA / "reproduce_core" / f"{run_id}.nc") as rerun:
                measures["runs"][r]["rerun_core_l_bands_10_40rev"] = core_10_40rev(rerun.load())
    figures_of(ds, measures, figures)
    tmp = folder / ".experiments.json.tmp"
    tmp.write_text(json.dumps(measures, indent=1) + "\n")
    os.replace(tmp, folder / "experiments.json")
    return measures


# ---- the table ----------------------------------------------------------------------------------
ORDER = ("B", "C", "B_explicit", "C_explicit", "C_s2", "C_s3")  # the table's columns (B_s2, B_s3: controls only)


def _s(x: float, fmt: str = "+.3f") -> str:
    """A signed number with a true minus."""
    return format(x, fmt).replace("-", "−")


def _mm(x) -> str:
    return "-" if x is None else f"{1e3 * x:.1f}"


def _cell_core(m) -> str:
    rise = (m["radial_core_l_bands_early"] or math.nan) - (m["radial_core_mixed_bed"] or math.nan)
    late = m["core_l_bands_10_40rev"]
    kind = "a core" if late > 0.02 else ("the opposite: S at the cylinder wall" if late < -0.02 else "none measurable")
    maps = m.get("core_map_index")
    extra = ""
    if maps:
        rerun = " (40-rev rerun)" if m.get("core_map_source", "").endswith("rerun to 40 rev") else ""
        extra = f"; cross-section maps{rerun}, L-band slices: " + ", ".join(
            f"{_s(v['L'], '+.2f')} ({t} rev)" for t, v in maps.items() if v.get("L") is not None)
    return (f"5–10 rev: {_s(m['radial_core_l_bands_early'])} against the mixed bed's "
            f"{_s(m['radial_core_mixed_bed'])} ({_s(rise)}); 10–40 rev: {_s(late)}{extra}: **{kind}**")


def _cell_bands(m) -> str:
    birth, merged = m["first_3L2S_rev"], m["first_2L1S_after_rev"]
    text = f"3 L + 2 S from {birth:g} rev" if birth is not None else "no 3 L + 2 S"
    if merged is not None:
        text += f", 2 L + 1 S from {merged:g} rev"
        verdict = "agrees" if 40 <= merged <= 110 else "merges outside 40–110 rev"
    else:
        text += f", not merged by {m['revolutions']:.0f} rev (end of {'run' if m['complete'] else 'record so far'})"
        verdict = "agrees so far" if birth is not None else "disagrees"
    return f"{text}: **{verdict}**"


def _cell_caps(m) -> str:
    layers = ", ".join(f"{k} ({100 * s:.1f} % S)" for k, s in zip(m["cap_layers"], m["cap_s_shares"]))
    return f"{layers}: **{'agrees' if all(k == 'S' for k in m['cap_layers']) else 'disagrees'}**"


def _cell_test(run, m) -> str:
    contrast = run.startswith("C")
    called = m["oscillating"]
    verdict = "agrees" if called == contrast else "disagrees"
    return (f"{m['oscillation_strength']:.1f} / {m['oscillation_threshold']:.1f} over {m['window'][0]:.3g}–"
            f"{m['window'][1]:.3g} rev: {'oscillating' if called else 'no'}: **{verdict}**")


def _cell_comparative(p) -> str:
    a, b = p["2-5"], p["2-10"]
    call = a["significant"] or b["significant"]
    return (f"C over B, {p['window'][0]:.3g}–{p['window'][1]:.3g} rev: {a['ratio']:.1f}× at 2–5 rev (95 %: "
            f"{a['ci_low']:.1f}–{a['ci_high']:.1f}; threshold {a['threshold']:.1f}), {b['ratio']:.1f}× at 2–10 rev "
            f"(threshold {b['threshold']:.1f}): **{'agrees: C oscillates, B not' if call else 'disagrees'}**")


def _cell_halves(run, m) -> str:
    corr, phase = m["halves_correlation"], m["halves_phase_deg"]
    text = (f"variance at 2–10 rev {1e4 * m['halves_variance_2_10rev']:.2f} × 10⁻⁴; correlation {_s(corr, '+.2f')}, "
            f"phase {_s(phase, '.0f')}° (coherence {m['halves_coherence']:.2f})")
    if not run.startswith("C"):
        return text
    out_of_phase = corr < -0.3 and abs(phase) > 120
    return f"{text}: **{'agrees: out of phase' if out_of_phase else 'disagrees'}**"


def _cell_motion(run, m) -> str:
    lp, lw, sp, sw = (m[k] for k in ("l_band_position_rms_m", "l_band_width_rms_m", "s_band_position_rms_m",
                                     "s_band_width_rms_m"))
    text = f"L-bands: position {_mm(lp)}, width {_mm(lw)} mm rms; S-bands: position {_mm(sp)}, width {_mm(sw)} mm rms"
    if not run.startswith("C") or None in (lp, lw, sp, sw):
        return text
    holds = lp > lw and sw > sp
    return f"{text}: **{'agrees' if holds else 'disagrees: the widths move more than the positions' if lw > lp else 'partly'}**"


def _cell_merging(m) -> str:
    mg = m.get("merging")
    if not mg:
        return "-" if m["first_2L1S_after_rev"] is None else "merged; no snapshots kept for the shares"
    l0 = [b["band"] for b in mg["bands_t0"] if b["species"] == "L"]
    l1 = [b["band"] for b in mg["bands_t1"] if b["species"] == "L"]
    fate = {f["band"]: {int(k): v for k, v in f["fate"].items()} for f in mg["L"]["initial"]}
    mid = fate[l0[len(l0) // 2]]
    to_l, to_r = mid.get(l1[0], 0.0), mid.get(l1[-1], 0.0)
    across = fate[l0[0]].get(l1[-1], 0.0) + fate[l0[-1]].get(l1[0], 0.0)
    side = "left" if to_l > to_r else "right"
    # the paper's own tolerances (Fig. 5): > 99 % of the middle band's grains in L-bands to one side,
    # < 1 % of an outer band dragged across
    holds = min(to_l, to_r) < 0.01 * (to_l + to_r) and across < 0.01
    return (f"middle L-band {100 * max(to_l, to_r):.1f} % to the {side}, {100 * min(to_l, to_r):.1f} % to the other "
            f"side; outer bands across: {100 * across:.1f} %: **{'agrees' if holds else 'disagrees'}**")


def experiments_table(measures: dict) -> str:
    runs, pairs = measures["runs"], measures["pairs"]
    head = ["claim (the paper)"] + [f"{r} ({runs[r]['solver']}, {runs[r]['revolutions']:.0f} rev"
                                    f"{'' if runs[r]['complete'] else ' so far'})" for r in ORDER]
    rows = [
        ["1: a radial core of small beads within a few revolutions (index 1 − ⟨r⟩_S/⟨r⟩_L in the L-band slices)"]
        + [_cell_core(runs[r]) for r in ORDER],
        ["3: 3 L + 2 S, then the S-bands merge into 2 L + 1 S between 40 and 110 rev"]
        + [_cell_bands(runs[r]) for r in ORDER],
        ["4: S-bands at the end caps (layer touching each cap)"] + [_cell_caps(runs[r]) for r in ORDER],
        ["5a: the 1 % test before the merging: C oscillates, B does not (strength / threshold)"]
        + [_cell_test(r, runs[r]) for r in ORDER],
        ["5a: the paper's comparison, C's spectrum against B's (\"a neat peak for run C and none for run B\")"]
        + [_cell_comparative(pairs[r]) if r in pairs else "(control)" for r in ORDER],
        ["5b: Δseg_left and Δseg_right oscillate out of phase in C (detrended, periods 2–10 rev)"]
        + [_cell_halves(r, runs[r]) for r in ORDER],
        ["5c: an L-band moves at constant width, an S-band breathes at fixed position (band-limited rms)"]
        + [_cell_motion(r, runs[r]) for r in ORDER],
        ["6: at the merging the middle L-band goes to one side (> 99 % of it in L-bands), no outer band crosses (< 1 %)"]
        + [_cell_merging(runs[r]) for r in ORDER],
    ]
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def doc_values(folder: Path) -> dict:
    """The headline values docs/reproduction.md and the README quote (``experiments.*``)."""
    path = folder / "experiments.json"
    if not path.exists():
        return {}
    measures = json.loads(path.read_text())
    runs, pairs = measures["runs"], measures["pairs"]
    out = {}
    for run, m in runs.items():
        out[f"experiments.{run}.revolutions"] = f"{m['revolutions']:.0f}"
        out[f"experiments.{run}.window"] = f"{m['window'][0]:.3g}–{m['window'][1]:.3g}"
        out[f"experiments.{run}.test_1pc"] = f"{m['oscillation_strength']:.1f} / {m['oscillation_threshold']:.1f}"
        out[f"experiments.{run}.halves_correlation"] = _s(m["halves_correlation"], "+.2f")
        out[f"experiments.{run}.halves_phase_deg"] = _s(m["halves_phase_deg"], ".0f")
        out[f"experiments.{run}.core_10_40rev"] = _s(m["core_l_bands_10_40rev"], "+.2f")
        if "rerun_core_l_bands_10_40rev" in m:
            out[f"experiments.{run}.rerun_core_10_40rev"] = _s(m["rerun_core_l_bands_10_40rev"], "+.2f")
        merged = m["first_2L1S_after_rev"]
        out[f"experiments.{run}.merging"] = (f"{merged:g} rev" if merged is not None
                                             else f"not by {m['revolutions']:.0f} rev")
    shares = [100 * x for m in runs.values() for x in m["cap_s_shares"]]
    out["experiments.cap_s_share_range"] = f"{min(shares):.1f}–{max(shares):.1f} %"
    for run, p in pairs.items():
        for band in ("2-5", "2-10"):
            out[f"experiments.{run}.ratio_{band}"] = f"{p[band]['ratio']:.1f}"
            out[f"experiments.{run}.threshold_{band}"] = f"{p[band]['threshold']:.1f}"
    return out


def doc_tables(folder: Path) -> dict:
    """docs/reproduction.md's table of the experiments, from ``folder``/experiments.json."""
    path = folder / "experiments.json"
    return {"experiments": experiments_table(json.loads(path.read_text()))} if path.exists() else {}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--snapshots", type=Path, nargs="+", help="folders with snapshot-bearing run files (SNAPSHOT_RUNS)")
    p.add_argument("--out", type=Path, default=ROOT / "docs", help="docs folder (data/ and figures/ below it)")
    args = p.parse_args(argv)
    measures = compute(args.out, args.snapshots)
    print(experiments_table(measures))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
