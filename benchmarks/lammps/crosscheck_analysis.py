"""The cross-check's analysis: every run file's numbers, their means over seeds per variant, the
differences between variants, and the tables (CSV files and the printed summary).

Every run file, of either code, is read the same way (bandsim.analysis.segregation.delta_seg
and the schema's variables).

Two shares of small beads near an end cap exist in bandsim; this file reports the first only:
- `cap_small_number_share` (here): the number share of small beads among the beads whose surface
  is within R_L of a cap (the gap counts cap_cs, cap_cl). A mixed bed gives its number fraction
  N_S/(N_S + N_L): 8/9 for the paper's equal volumes with R_L = 2 R_S.
- the analysis' `cap_s_share_*` (bandsim.analysis.caps): the volume share of small beads in the
  contact layer (surface within R_S/2 of the cap). A mixed bed gives 0.5.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from crosscheck_plan import COMPARISONS, VARIANTS, Scene, run_path  # noqa: E402
from crosscheck_stats import consistent, mean_ci, welch_ci  # noqa: E402

METRICS = ("delta_seg_window", "delta_seg_final", "surface_angle_deg", "radial_segregation",
           "kinetic_energy_J", "cap_small_number_share")
METRIC_TEXT = {
    "delta_seg_window": "Delta_seg, window mean",
    "delta_seg_final": "Delta_seg, last sample",
    "surface_angle_deg": "angle of repose (deg)",
    "radial_segregation": "radial index 1-<r>S/<r>L",
    "kinetic_energy_J": "kinetic energy (J)",
    "cap_small_number_share": "S number share, R_L of cap",  # mixed bed: N_S/N = 8/9
}
TABLES = ("summary", "comparisons", "delta_seg_series", "cap_profile", "per_run")


# ---- one run --------------------------------------------------------------------------------------
def run_metrics(ds, window_start: float, cap_width: float) -> dict:
    """Per-run numbers: window means (rotation >= window_start * last rotation) and series."""
    from bandsim.analysis.segregation import delta_seg

    rot = ds["rotation"].values
    late = rot >= window_start * rot[-1] - 1e-9
    length = float(ds.attrs["drum_length"])
    cs = ds["cs"].transpose("time", "z").values
    z = ds["z"].values
    dseg = np.atleast_1d(delta_seg(cs, z, length))
    width = np.diff(np.concatenate([[0.0], 0.5 * (z[1:] + z[:-1]), [length]]))
    # c_s / cbar_s per slice (beads per m over the mean), averaged over the window
    cbar = cs.sum(axis=1, keepdims=True) / length
    profile = np.mean((cs / width) / cbar, axis=0, where=late[:, None])
    k = max(1, int(round(cap_width / float(np.median(width)))))
    cap_profile = 0.5 * (profile[:k] + profile[::-1][:k])  # both caps folded: slice 0 at the cap
    near = ds["gap"].values < float(ds.attrs["r_large"])  # surface within R_L of the cap
    small = ds["cap_cs"].values[late][:, :, near].sum()  # (time, cap, gap) summed
    beads = small + ds["cap_cl"].values[late][:, :, near].sum()
    return dict(
        rotation=rot, delta_seg=dseg, cap_profile=cap_profile,
        cap_profile_z=np.cumsum(width[:k]) - 0.5 * width[:k],
        delta_seg_window=float(np.mean(dseg[late])), delta_seg_final=float(dseg[-1]),
        surface_angle_deg=float(np.nanmean(ds["surface_angle"].values[late])),
        radial_segregation=float(np.mean(ds["radial_segregation"].values[late])),
        kinetic_energy_J=float(np.mean(ds["kinetic_energy"].values[late])),
        cap_small_number_share=float(small / beads) if beads else float("nan"),
        particle_steps_per_s=float(ds.attrs.get("particle_steps_per_s", float("nan"))),
        complete=int(ds.attrs.get("complete", 1)),
    )


def scene_metrics(args, sc: Scene) -> dict[str, list[dict]]:
    """run_metrics of every complete run of the scene, per variant (variants without any left out)."""
    import xarray as xr

    metrics = {}
    for v in sc.variants:
        ms = []
        for seed in args.seeds:
            path = run_path(args.out, sc.name, v, seed)
            if not path.exists():
                continue
            with xr.open_dataset(path) as ds:
                m = run_metrics(ds.load(), args.window_start, args.cap_width)
            if not m["complete"]:
                print(f"[{sc.name}] {v} seed {seed}: incomplete run ({path}); left out")
                continue
            ms.append(dict(m, seed=seed))
        if ms:
            metrics[v] = ms
    return metrics


# ---- over seeds ----------------------------------------------------------------------------------
def _per_sample(ms: list[dict], key: str) -> list[list[float]]:
    """The series ``key`` of every run, sample by sample, over the samples all runs have."""
    n = min(len(m[key]) for m in ms)
    return [[m[key][i] for m in ms] for i in range(n)]


def variant_rows(sc: Scene, v: str, ms: list[dict]) -> dict[str, list[dict]]:
    """A variant's rows of summary.csv, delta_seg_series.csv, cap_profile.csv and per_run.csv."""
    rows = {name: [] for name in TABLES}
    for key in METRICS + ("particle_steps_per_s",):
        n, mean, half = mean_ci([m[key] for m in ms])
        rows["summary"].append(dict(scene=sc.name, variant=v, metric=key, n=n, mean=mean, ci95=half,
                                    low=mean - half, high=mean + half))
    rotation = _per_sample(ms, "rotation")
    for i, values in enumerate(_per_sample(ms, "delta_seg")):
        n, mean, half = mean_ci(values)
        rows["delta_seg_series"].append(dict(scene=sc.name, variant=v, sample=i,
                                             rotation=float(np.mean(rotation[i])), n=n, delta_seg=mean, ci95=half))
    for i, values in enumerate(_per_sample(ms, "cap_profile")):
        n, mean, half = mean_ci(values)
        rows["cap_profile"].append(dict(scene=sc.name, variant=v, slice_from_cap=i,
                                        z_from_cap_m=float(ms[0]["cap_profile_z"][i]), n=n,
                                        cs_over_mean=mean, ci95=half))
    rows["per_run"] = [dict(scene=sc.name, variant=v, seed=m["seed"],
                            **{k: m[k] for k in METRICS + ("particle_steps_per_s",)}) for m in ms]
    return rows


def comparison_rows(sc: Scene, a: str, b: str, ma: list[dict], mb: list[dict]) -> list[dict]:
    """Rows of comparisons.csv for variants a - b: every metric, Delta_seg(t) as a whole (the
    largest difference of the means, and at how many samples after the first the interval
    excludes 0), and the c_s profile slice by slice."""
    rows = []

    def row(metric, diff, half, verdict=None):
        rows.append(dict(scene=sc.name, a=a, b=b, metric=metric, diff=diff, ci95=half,
                         consistent=consistent(diff, half) if verdict is None else verdict))

    for key in METRICS:
        row(key, *welch_ci([m[key] for m in ma], [m[key] for m in mb]))
    n = len(_per_sample(ma + mb, "delta_seg"))
    sa, sb = _per_sample(ma, "delta_seg")[:n], _per_sample(mb, "delta_seg")[:n]
    out_of = [consistent(*welch_ci(x, y)) == "NO" for x, y in zip(sa[1:], sb[1:])]
    worst = max((abs(float(np.mean(x) - np.mean(y))) for x, y in zip(sa, sb)), default=float("nan"))
    row("delta_seg_series", worst, float("nan"), f"{sum(out_of)}/{len(out_of)} samples differ")
    n = len(_per_sample(ma + mb, "cap_profile"))
    for i, (x, y) in enumerate(zip(_per_sample(ma, "cap_profile")[:n], _per_sample(mb, "cap_profile")[:n])):
        row(f"cap_profile_slice{i}", *welch_ci(x, y))
    return rows


def analyze(args, scenes: list[Scene]) -> dict:
    """Every table (pandas DataFrames, also written as CSV under --out) and the warnings."""
    import pandas as pd
    from bandsim.atomic import writing

    tables = {name: [] for name in TABLES}
    for sc in scenes:
        metrics = scene_metrics(args, sc)
        for v, ms in metrics.items():
            for name, rows in variant_rows(sc, v, ms).items():
                tables[name] += rows
        for a, b in COMPARISONS:
            if a in metrics and b in metrics:
                tables["comparisons"] += comparison_rows(sc, a, b, metrics[a], metrics[b])
    frames = {name: pd.DataFrame(rows) for name, rows in tables.items()}
    for name, df in frames.items():
        with writing(args.out / f"{name}.csv") as tmp:
            df.to_csv(tmp, index=False)
    frames["warnings"] = no_effect_warnings(args, scenes)
    return frames


def no_effect_warnings(args, scenes) -> list[str]:
    """A bandsim variant whose every run equals plain bandsim's bit for bit did not take its key
    (the engine ignoring friction_solver, say): say so."""
    import xarray as xr

    out = []
    for sc in scenes:
        for v in sc.variants:
            engine, overrides, step = VARIANTS[v]
            if engine != "bandsim" or v == "bandsim" or step != "base" or "bandsim" not in sc.variants:
                continue
            same, n = True, 0
            for seed in args.seeds:
                a, b = run_path(args.out, sc.name, v, seed), run_path(args.out, sc.name, "bandsim", seed)
                if not (a.exists() and b.exists()):
                    continue
                with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
                    n += 1
                    same &= bool(np.array_equal(da["kinetic_energy"].values, db["kinetic_energy"].values))
            if n and same:
                msg = (f"[{sc.name}] WARNING: {v} ({overrides}) equals bandsim bit for bit in all {n} "
                       "seeds: the engine did not apply the setting")
                print(msg)
                out.append(msg)
    return out


# ---- the printed tables --------------------------------------------------------------------------
def print_tables(frames, scenes, out=print):
    summary, comp = frames["summary"], frames["comparisons"]
    for sc in scenes:
        s = summary[summary.scene == sc.name] if len(summary) else summary
        if not len(s):
            out(f"\n[{sc.name}] no runs to analyse")
            continue
        variants = [v for v in sc.variants if v in set(s.variant)]
        out(f"\n[{sc.name}] {sc.grains} grains, {sc.revolutions:g} revolutions; mean +- 95 % CI over seeds")
        out(f"{'metric':<27}" + "".join(f"{v:>32}" for v in variants))
        for key in METRICS + ("particle_steps_per_s",):
            cells = []
            for v in variants:
                r = s[(s.variant == v) & (s.metric == key)].iloc[0]
                cells.append(f"{_fmt(r['mean'])} +- {_fmt(r['ci95'])} (n={int(r['n'])})")
            out(f"{METRIC_TEXT.get(key, key):<27}" + "".join(f"{c:>32}" for c in cells))
        c = comp[comp.scene == sc.name] if len(comp) else comp
        if len(c):
            out(f"\n[{sc.name}] differences a - b, 95 % CI (Welch); consistent = the interval holds 0")
            out(f"{'a - b':<38} {'metric':<27} {'difference':>12} {'CI half':>10} {'consistent':>22}")
            for _, r in c.iterrows():
                if r["metric"].startswith("cap_profile_slice") and r["metric"] not in (
                        "cap_profile_slice0", "cap_profile_slice1"):
                    continue
                label = METRIC_TEXT.get(r["metric"], r["metric"])
                if r["metric"] == "delta_seg_series":
                    label = "Delta_seg(t): max |diff|"
                out(f"{r['a'] + ' - ' + r['b']:<38} {label:<27} {_fmt(r['diff']):>12} "
                    f"{_fmt(r['ci95']):>10} {str(r['consistent']):>22}")


def _fmt(x):
    if x is None or not np.isfinite(x):
        return "n/a"
    return f"{x:.3g}"
