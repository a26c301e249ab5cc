"""The oscillation experiments (docs/reproduction.md): runs B and C with bandsim's implicit friction
at t_c/10 and with the paper's explicit friction at t_c/30, claim by claim, from their run files.

Runs (``RUNS``): B, C (implicit, 150 rev: config/reproduce.yaml), B_explicit, C_explicit (explicit:
config/reproduce_explicit.yaml; a record that ends before its configured revolutions says so in its
``complete`` and ``stop_reason``) and B_s2, B_s3, C_s2, C_s3 (implicit, seeds 2 and 3:
config/reproduce_seeds.yaml; the table shows C's, B's are their controls; ``bandsim.paper.seeds``
pools the seeds). ``find_run`` looks each one up in a list of folders: a study's results
(``<folder>/runs/<id>/cs.nc``) or kept files (``<folder>/<id>.nc``, docs/data/reproduce*).
The cross-section maps of the radial core and a merged run's merging shares need particle
snapshots (``SNAPSHOT_RUNS``: the explicit and seed runs themselves, and for B and C the 40-rev
reruns of config/reproduce_core.yaml, since the kept implicit records have none); they are kept
small beside the records (core_map_<run>.nc, merging_<run>.json), so later renders need no snapshots.
Everything goes through bandsim.analysis: each run's window before its first merging
(``pre_merging_window``), the 1 % test, the comparative test of each contrast run against its
control of the same solver (periods 2-5 and 2-10 rev, over the pair's common window), the partial
Delta_seg halves, the band descriptors, the radial index in the L-band slices, the cap layers.
``experiments_table`` and ``doc_values`` render docs/reproduction.md's table "experiments" and its
values from the measures (experiments.json).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import xarray as xr

from ..analysis import (analyze_dataset, band_count_timeline, comparative_oscillation, core_index_early, core_map,
                        delta_seg_series, halves_band_variance, merging_shares, paper_descriptors,
                        pre_merging_window, radial_core_series, ratio_spectrum)
from ..analysis.comparative import common_window
from ..analysis.merging import has_snapshots
from ..atomic import write_bytes, write_text
from .reproduction import MERGING_T0, patterns
from .text import mm, signed

# run -> (the friction law and time step, its control for the comparative test)
RUNS = {
    "B": ("implicit, t_c/10", None),
    "C": ("implicit, t_c/10", "B"),
    "B_explicit": ("explicit, t_c/30", None),
    "C_explicit": ("explicit, t_c/30", "B_explicit"),
    # seeds 2 and 3 (config/reproduce_seeds.yaml); C's control is B of the same seed
    "B_s2": ("implicit, t_c/10, seed 2", None),
    "B_s3": ("implicit, t_c/10, seed 3", None),
    "C_s2": ("implicit, t_c/10, seed 2", "B_s2"),
    "C_s3": ("implicit, t_c/10, seed 3", "B_s3"),
}
CORE_AT = (5.0, 20.0, 40.0)  # rev: the cross-section maps
# run -> the id of its snapshot-bearing run file, and what that file is
SNAPSHOT_RUNS = {"B": ("B_core", "rerun to 40 rev"), "C": ("C_core", "rerun to 40 rev"),
                 **{r: (r, "the run") for r in ("B_explicit", "C_explicit", "B_s2", "B_s3", "C_s2", "C_s3")}}
PERIODS = ((2.0, 5.0), (2.0, 10.0))  # rev: the comparative test's bands


def finite(x):
    """A float, or None for None, NaN and infinity (JSON has no NaN)."""
    return None if x is None or not math.isfinite(float(x)) else float(x)


def find_run(run_id: str, folders) -> Path | None:
    """The run file of ``run_id`` in the first of ``folders`` that holds it: a study's results
    (``runs/<id>/cs.nc``) or kept files (``<id>.nc``); None when none does."""
    for d in map(Path, folders):
        for path in (d / "runs" / run_id / "cs.nc", d / f"{run_id}.nc"):
            if path.exists():
                return path
    return None


def open_run(run_id: str, folders) -> xr.Dataset:
    """The run file of ``run_id`` (``find_run``), loaded; FileNotFoundError naming the folders."""
    path = find_run(run_id, folders)
    if path is None:
        raise FileNotFoundError(f"no run file of {run_id!r} in {', '.join(map(str, folders))} "
                                f"(runs/{run_id}/cs.nc or {run_id}.nc)")
    with xr.open_dataset(path) as ds:
        return ds.load()


def core_10_40rev(ds) -> float:
    """The radial index in the L-band slices, mean over 10-40 rev (or to the end of a shorter record)."""
    core = radial_core_series(ds)
    rot = core["rotation"].to_numpy(float)
    late = (rot >= 10.0) & (rot <= min(40.0, float(rot.max())))
    return float(np.nanmean(core["core_l_bands"].to_numpy(float)[late]))


def run_measures(ds) -> dict:
    """Every measure of one run the table quotes (module docstring)."""
    window = tuple(float(w) for w in pre_merging_window(ds))
    m = analyze_dataset(ds, window=window)
    desc = paper_descriptors(ds, window)
    var = halves_band_variance(ds, window)
    out = dict(
        revolutions=float(ds["rotation"].max()), complete=bool(int(ds.attrs.get("complete", 1))),
        engine_digest=str(ds.attrs.get("engine_digest", "")), window=list(window),
        **patterns(band_count_timeline(ds)),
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
    return {k: (finite(v) if isinstance(v, (float, np.floating)) else v) for k, v in out.items()}


def pair_measures(contrast, control) -> dict:
    """The comparative test of ``contrast`` against ``control`` over their common window, at the
    periods of ``PERIODS``."""
    window = tuple(float(w) for w in common_window([contrast, control]))
    out = dict(window=list(window))
    for periods in PERIODS:
        res = comparative_oscillation([contrast], [control], window, periods)
        out[f"{periods[0]:g}-{periods[1]:g}"] = {k: (bool(res[k]) if k == "significant" else
                                                    (res[k] if isinstance(res[k], (str, int)) else finite(res[k])))
                                                for k in ("ratio", "ci_low", "ci_high", "p_value", "threshold",
                                                          "significant", "method")}
    return out


def keep_core_map(maps: xr.Dataset, path: Path, figure: Path | None, title: str) -> None:
    """Write ``core_map``'s Dataset to ``path`` (zlib, through a temporary name) and draw it to
    ``figure`` (None: not drawn)."""
    from ..plots import plot_core_map

    data = maps.to_netcdf(encoding={v: {"zlib": True, "complevel": 4} for v in maps.data_vars
                                    if maps[v].dtype != object})
    write_bytes(path, bytes(data))
    if figure is not None:
        plot_core_map(maps, figure, title=title)


def core_map_index(path: Path) -> dict:
    """{time (rev): {band kind: index}} of a kept core map."""
    with xr.open_dataset(path) as maps:
        return {f"{float(t):g}": {str(b): finite(maps["core_index"].sel(time=t, band=b).item())
                                  for b in maps["band"].values} for t in maps["time"].values}


def merging_t0(ds, merged: float) -> float:
    """The merging shares' first snapshot: ``MERGING_T0``, or the last snapshot 5 rev or more
    before an earlier merging (rev)."""
    revs = np.asarray(ds["snapshot_rotation"].values, float)
    return MERGING_T0 if merged >= MERGING_T0 + 5.0 else float(revs[revs <= merged - 5.0].max())


def from_snapshots(folders, out: Path, figures: Path | None, measures: dict, runs=None) -> None:
    """Cross-section maps of the radial core (core_map_<run>.nc in ``out``), and the merging shares
    of a run of its own that merged (merging_<run>.json), from the snapshot-bearing files of
    ``SNAPSHOT_RUNS`` (those of ``runs``, default all) found in ``folders``."""
    for run, (run_id, what) in SNAPSHOT_RUNS.items():
        path = find_run(run_id, folders) if runs is None or run in runs else None
        if path is None:
            continue
        with xr.open_dataset(path) as ds:
            ds = ds.load()
        if not has_snapshots(ds):
            continue  # a kept file: its maps are kept beside it
        at = [a for a in CORE_AT if a <= float(ds["snapshot_rotation"].max()) + 0.5]
        maps = core_map(ds, at=at).assign_attrs(source=f"{run_id}: {what}",
                                                 engine_digest=str(ds.attrs.get("engine_digest", "")))
        keep_core_map(maps, out / f"core_map_{run}.nc",
                      figures / f"core_map_{run}.png" if run in ORDER and figures is not None else None,
                      f"{run} ({RUNS[run][0]}; {what}): S volume share over the cross-section")
        merged = measures["runs"][run]["first_2L1S_after_rev"] if run in measures.get("runs", {}) else None
        if what == "the run" and merged is not None:
            write_text(out / f"merging_{run}.json", json.dumps(merging_shares(ds, merging_t0(ds, merged)),
                                                               indent=2) + "\n")


def figures_of(ds: dict, measures: dict, figures: Path) -> None:
    """The experiments' figures (explicit_*.png, oscillation_ratio_explicit_C_B.png) in ``figures``."""
    from ..plots import plot_ratio_spectrum, plot_spacetime_panels

    plot_spacetime_panels([(f"{r}: {RUNS[r][0]}", ds[r]) for r in ("B_explicit", "C_explicit")],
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
        ax.set_title(f"{run} ({RUNS[run][0]})\ncorrelation of the halves "
                     f"{signed(measures['runs'][run]['halves_correlation'], '+.2f')}", fontsize=10)
        ax.set_xlabel("time (revolutions)")
    axes[0].set_ylabel("partial segregation function (dimensionless)")
    axes[0].legend(loc="lower right")
    fig.savefig(figures / "explicit_delta_seg_halves_C.png", bbox_inches="tight")


def compute(folders, out: Path, figures: Path | None = None) -> dict:
    """Every run's measures and every pair's comparison (the module docstring), with the maps and
    merging shares kept in ``folders`` or made in ``out`` from snapshots; writes
    ``out``/experiments.json (and the figures in ``figures``, unless None)."""
    folders = [Path(out), *map(Path, folders)]
    ds = {r: open_run(r, folders[1:]) for r in RUNS}
    measures = {"runs": {r: dict(run_measures(d), solver=RUNS[r][0]) for r, d in ds.items()},
                "pairs": {r: pair_measures(ds[r], ds[c]) for r, (_, c) in RUNS.items() if c}}
    from_snapshots(folders[1:], out, figures, measures)
    for r in RUNS:
        for key, name in (("merging", f"merging_{r}.json"), ("core_map", f"core_map_{r}.nc")):
            path = next((Path(d) / name for d in folders if (Path(d) / name).exists()), None)
            if path is None:
                continue
            if key == "merging":
                measures["runs"][r]["merging"] = json.loads(path.read_text())
            else:
                with xr.open_dataset(path) as maps:
                    measures["runs"][r]["core_map_source"] = str(maps.attrs.get("source", ""))
                measures["runs"][r]["core_map_index"] = core_map_index(path)
    # the 40-rev reruns behind the implicit records' maps (config/reproduce_core.yaml)
    for r, (run_id, what) in SNAPSHOT_RUNS.items():
        if what == "rerun to 40 rev":
            measures["runs"][r]["rerun_core_l_bands_10_40rev"] = core_10_40rev(open_run(run_id, folders[1:]))
    if figures is not None:
        figures_of(ds, measures, figures)
    write_text(Path(out) / "experiments.json", json.dumps(measures, indent=1) + "\n")
    return measures


# ---- the table ----------------------------------------------------------------------------------
ORDER = ("B", "C", "B_explicit", "C_explicit", "C_s2", "C_s3")  # the table's columns (B_s2, B_s3: controls only)


def _cell_core(m) -> str:
    rise = (m["radial_core_l_bands_early"] or math.nan) - (m["radial_core_mixed_bed"] or math.nan)
    late = m["core_l_bands_10_40rev"]
    kind = "a core" if late > 0.02 else ("the opposite: S at the cylinder wall" if late < -0.02 else "none measurable")
    maps = m.get("core_map_index")
    extra = ""
    if maps:
        rerun = " (40-rev rerun)" if m.get("core_map_source", "").endswith("rerun to 40 rev") else ""
        extra = f"; cross-section maps{rerun}, L-band slices: " + ", ".join(
            f"{signed(v['L'], '+.2f')} ({t} rev)" for t, v in maps.items() if v.get("L") is not None)
    f = lambda x: signed(x, "+.3f")  # noqa: E731
    return (f"5–10 rev: {f(m['radial_core_l_bands_early'])} against the mixed bed's "
            f"{f(m['radial_core_mixed_bed'])} ({f(rise)}); 10–40 rev: {f(late)}{extra}: **{kind}**")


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
    text = (f"variance at 2–10 rev {1e4 * m['halves_variance_2_10rev']:.2f} × 10⁻⁴; correlation {signed(corr, '+.2f')}, "
            f"phase {signed(phase, '.0f')}° (coherence {m['halves_coherence']:.2f})")
    if not run.startswith("C"):
        return text
    out_of_phase = corr < -0.3 and abs(phase) > 120
    return f"{text}: **{'agrees: out of phase' if out_of_phase else 'disagrees'}**"


def _cell_motion(run, m) -> str:
    lp, lw, sp, sw = (m[k] for k in ("l_band_position_rms_m", "l_band_width_rms_m", "s_band_position_rms_m",
                                     "s_band_width_rms_m"))
    text = f"L-bands: position {mm(lp)}, width {mm(lw)} mm rms; S-bands: position {mm(sp)}, width {mm(sw)} mm rms"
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


def doc_values(measures: dict) -> dict:
    """The headline values docs/reproduction.md and the README quote (``experiments.*``)."""
    runs, pairs = measures["runs"], measures["pairs"]
    out = {}
    for run, m in runs.items():
        out[f"experiments.{run}.revolutions"] = f"{m['revolutions']:.0f}"
        out[f"experiments.{run}.window"] = f"{m['window'][0]:.3g}–{m['window'][1]:.3g}"
        out[f"experiments.{run}.test_1pc"] = f"{m['oscillation_strength']:.1f} / {m['oscillation_threshold']:.1f}"
        out[f"experiments.{run}.halves_correlation"] = signed(m["halves_correlation"], "+.2f")
        out[f"experiments.{run}.halves_phase_deg"] = signed(m["halves_phase_deg"], ".0f")
        out[f"experiments.{run}.core_10_40rev"] = signed(m["core_l_bands_10_40rev"], "+.2f")
        if "rerun_core_l_bands_10_40rev" in m:
            out[f"experiments.{run}.rerun_core_10_40rev"] = signed(m["rerun_core_l_bands_10_40rev"], "+.2f")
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
