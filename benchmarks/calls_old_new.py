"""Old and new calls on the same run files: an earlier analysis beside today's, and the 1 % oscillation test beside the comparative one.

    python benchmarks/calls_old_new.py --old-src OLD/src RUN.nc ... [--out calls.csv]
    python benchmarks/calls_old_new.py --oscillation [--data docs/data] [--docs docs/analysis.md]

First form: OLD/src is the `src` folder of a checkout of an earlier analysis, for example
    git worktree add /tmp/old-analysis 927e568     (then --old-src /tmp/old-analysis/src)
The old calls run in a subprocess with that folder first on PYTHONPATH, so that the two versions
of `bandsim.analysis` never meet in one interpreter. Each row: the run, the old and the new
oscillation call (with period and strength/threshold) and the old and new band counts (the new
ones in both conventions, with the band state).

Second form (--oscillation): the reproduction (runs C and B, docs/data/reproduce) and the 2 x 2
study (docs/data/study_2x2: contrast 0.5 against 1 at each drum length, seeds 1 and 2). Per run:
the 1 % test's call (strength / threshold) and the band-limited variance of the partial Delta_seg
halves; per contrast-control pair: the comparative test at periods of 2-5 and 2-10 rev; each over
the runs' common window before merging and over the fixed windows 10-47 rev (reproduction) and
6-28 rev (study). Also each run's radial index in the L-band slices at 5-10 rev against the
mixed bed's (``core_index_early``). Writes docs/data/analysis/oscillation_runs.csv,
oscillation_calls.csv and radial_core_early.csv, the
figures docs/figures/oscillation_ratio_*.png (each pair) and oscillation_descriptors_{C,B}.png, and with --docs
the tables of that file between their markers (benchmarks/analysis_rates.py's ``render_docs``).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys

import pandas as pd

OLD_CALL = """
import json, sys
from bandsim.analysis.metrics import analyze_file
out = {}
for path in sys.argv[1:]:
    m = analyze_file(path)
    out[path] = {k: m[k] for k in ("oscillating", "oscillation_period_rotations", "oscillation_strength",
                                   "oscillation_threshold", "n_s_bands", "n_l_bands", "wall_bands")}
print(json.dumps(out))
"""


def old_calls(paths: list[str], old_src: str) -> dict:
    env = dict(os.environ, PYTHONPATH=old_src)
    done = subprocess.run([sys.executable, "-c", OLD_CALL, *paths], env=env, capture_output=True, text=True)
    if done.returncode:
        raise SystemExit(f"the old analysis failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def new_calls(path: str, window=None) -> dict:
    from bandsim.analysis import analyze_file

    m = analyze_file(path, window=window)
    return {k: m.get(k) for k in ("oscillating", "oscillation_period_rotations", "oscillation_strength",
                                  "oscillation_threshold", "band_state", "n_s_bands", "n_l_bands",
                                  "n_s_bands_paper", "n_l_bands_paper", "cap_layer_left", "cap_layer_right")}


def _cut(paths: list[str], window, tmp: str) -> list[str]:
    """Copies of the run files holding only the samples inside ``window`` (rev): the old analysis
    has no window option, it analyses the whole record after its first 20 %."""
    import xarray as xr

    out = []
    for k, path in enumerate(paths):
        with xr.open_dataset(path) as ds:
            rot = ds["rotation"].values
            lo = -float("inf") if window[0] is None else window[0]
            hi = float("inf") if window[1] is None else window[1]
            part = ds.isel(time=(rot >= lo) & (rot <= hi)).load()
        dst = os.path.join(tmp, f"{k}.nc")
        part.to_netcdf(dst)
        out.append(dst)
    return out


def table(paths: list[str], old_src: str, window=None) -> pd.DataFrame:
    if window is None:
        old = old_calls(paths, old_src)
    else:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            cut = _cut(paths, window, tmp)
            by_cut = old_calls(cut, old_src)
            old = {path: by_cut[c] for path, c in zip(paths, cut)}
    rows = []
    for path in paths:
        o, n = old[path], new_calls(path, window)
        rows.append({
            "run": pathlib.Path(path).parent.name if pathlib.Path(path).name == "cs.nc" else pathlib.Path(path).stem,
            "old_oscillating": o["oscillating"], "old_period_rev": o["oscillation_period_rotations"],
            "old_strength_over_threshold": (o["oscillation_strength"] / o["oscillation_threshold"]
                                            if o["oscillation_threshold"] else None),
            "new_oscillating": n["oscillating"], "new_period_rev": n["oscillation_period_rotations"],
            "new_strength_over_threshold": (n["oscillation_strength"] / n["oscillation_threshold"]
                                            if n["oscillation_threshold"] and n["oscillation_strength"] is not None
                                            else None),
            "old_bands_S_L": f"{o['n_s_bands']} S + {o['n_l_bands']} L",
            "new_band_state": n["band_state"],
            "new_bands_S_L": f"{n['n_s_bands']} S + {n['n_l_bands']} L",
            "new_bands_paper_S_L": f"{n['n_s_bands_paper']} S + {n['n_l_bands_paper']} L",
            "new_cap_layers": f"{n['cap_layer_left']}/{n['cap_layer_right']}",
        })
    return pd.DataFrame(rows)


# The oscillation calls: (group, contrast runs, control runs, fixed window in rev), paths under docs/data.
OSCILLATION_GROUPS = (
    ("reproduction C vs B", ["reproduce/C.nc"], ["reproduce/B.nc"], (10.0, 47.0)),
    ("study 40 cm, contrast 0.5 vs 1", ["study_2x2/L40cm_c0.50_s1.nc", "study_2x2/L40cm_c0.50_s2.nc"],
     ["study_2x2/L40cm_c1.00_s1.nc", "study_2x2/L40cm_c1.00_s2.nc"], (6.0, 28.0)),
    ("study 20 cm, contrast 0.5 vs 1", ["study_2x2/L20cm_c0.50_s1.nc", "study_2x2/L20cm_c0.50_s2.nc"],
     ["study_2x2/L20cm_c1.00_s1.nc", "study_2x2/L20cm_c1.00_s2.nc"], (6.0, 28.0)),
)


def _write_csv(df: pd.DataFrame, path: pathlib.Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    df.to_csv(tmp, index=False, float_format="%.4g")
    os.replace(tmp, path)


def oscillation_tables(data: pathlib.Path, figures: pathlib.Path | None = None):
    """(per-run rows, per-pair rows) of the oscillation calls (module docstring), figures under ``figures``."""
    import xarray as xr

    from bandsim.analysis import (comparative_oscillation, descriptor_series, descriptor_spectra,
                                  detect_oscillation, halves_band_variance, paper_descriptors, ratio_spectrum)
    from bandsim.analysis.comparative import common_window
    from bandsim.plots import plot_descriptors, plot_ratio_spectrum

    from bandsim.analysis import core_index_early

    runs, calls, cores = [], [], []
    for group, contrast, control, fixed in OSCILLATION_GROUPS:
        ds = {name: xr.open_dataset(data / name).load() for name in contrast + control}
        for name, d in ds.items():
            cores.append({"run": pathlib.Path(name).stem, "group": group, **core_index_early(d)})
        windows = {"before merging": common_window(list(ds.values())), "fixed": fixed}
        for which, window in windows.items():
            for name, d in ds.items():
                osc = detect_oscillation(d["cs"].transpose("time", "z").values, d["rotation"].values, d["z"].values,
                                         window=window)
                fl = halves_band_variance(d, window)
                desc = paper_descriptors(d, window)
                runs.append({"group": group, "window": which, "from_rev": window[0], "to_rev": window[1],
                             "run": pathlib.Path(name).stem, "role": "contrast" if name in contrast else "control",
                             "test_1pc_strength": osc.strength, "test_1pc_threshold": osc.threshold,
                             "test_1pc_oscillating": osc.oscillating,
                             "variance_2_5rev_1e-4": 1e4 * fl["delta_seg_halves_variance_2_5rev"],
                             "variance_2_10rev_1e-4": 1e4 * fl["delta_seg_halves_variance_2_10rev"],
                             "halves_correlation": desc["halves"]["correlation"],
                             "halves_phase_deg": desc["halves"]["phase_deg"],
                             "halves_coherence": desc["halves"]["coherence"],
                             "l_band_position_rms_mm": _mm(desc["l_band_position_rms_m"]),
                             "l_band_width_rms_mm": _mm(desc["l_band_width_rms_m"]),
                             "s_band_position_rms_mm": _mm(desc["s_band_position_rms_m"]),
                             "s_band_width_rms_mm": _mm(desc["s_band_width_rms_m"])})
            for periods in ((2.0, 5.0), (2.0, 10.0)):
                res = comparative_oscillation([ds[n] for n in contrast], [ds[n] for n in control], window, periods)
                calls.append({"group": group, "window": which, "from_rev": window[0], "to_rev": window[1],
                              "periods_rev": f"{periods[0]:g}-{periods[1]:g}",
                              **{k: res[k] for k in ("ratio", "ci_low", "ci_high", "p_value", "threshold",
                                                     "significant", "n_contrast", "n_control", "method")},
                              "test_1pc_any_contrast_run": any(r["test_1pc_oscillating"] for r in runs
                                                               if r["group"] == group and r["window"] == which
                                                               and r["role"] == "contrast")})
        if figures is not None:
            slug = group.split(",")[0].replace(" ", "_").replace("_vs_", "_")
            window = windows["before merging"]
            ratio = ratio_spectrum([ds[n] for n in contrast], [ds[n] for n in control], window)
            plot_ratio_spectrum(ratio, figures / f"oscillation_ratio_{slug}.png",
                                title=f"{group}: c_s(z, t) power, contrast runs over controls, "
                                      f"{window[0]:.3g}-{window[1]:.3g} rev\n(outlined: above the 1 % threshold "
                                      f"{ratio.attrs['threshold']:.2f}; shaded: periods 2-10 rev)")
            for name in (contrast[0], control[0]) if group.startswith("reproduction") else ():
                series = descriptor_series(ds[name], window)
                stem = pathlib.Path(name).stem
                plot_descriptors(series, descriptor_spectra(series), figures / f"oscillation_descriptors_{stem}.png",
                                 title=f"{stem}: the paper's descriptors, {window[0]:.3g}-{window[1]:.3g} rev, and their "
                                       "spectra (shaded: periods 2-10 rev)")
    cores = pd.DataFrame(cores)
    cores["radial_core_early_rev"] = [f"{a:g}-{b:g}" for a, b in cores.pop("radial_core_early_rev")]
    return pd.DataFrame(runs), pd.DataFrame(calls), cores


def cores_markdown(df: pd.DataFrame) -> str:
    out = pd.DataFrame({"run": df["run"], "runs": df["group"],
                        "index in the L-band slices, 5-10 rev": [f"{v:+.3f}" for v in df.radial_core_l_bands_early],
                        "index of the mixed bed (every slice, first sample)": [f"{v:+.3f}" for v in
                                                                               df.radial_core_mixed_bed]})
    return out.to_markdown(index=False)


def _mm(v):
    return None if v is None else 1e3 * v


def _yes(v) -> str:
    return "yes" if bool(v) else "no"


def runs_markdown(df: pd.DataFrame) -> str:
    out = pd.DataFrame({
        "runs": df["group"], "window (rev)": [f"{a:.3g}-{b:.3g}" for a, b in zip(df.from_rev, df.to_rev)],
        "run": df["run"], "role": df["role"],
        "1 % test: strength / threshold (call)": [f"{s:.1f} / {t:.1f} ({_yes(o)})" for s, t, o in
                                                   zip(df.test_1pc_strength, df.test_1pc_threshold,
                                                       df.test_1pc_oscillating)],
        "halves' variance 2-5 rev (x 1e-4)": [f"{v:.3f}" for v in df["variance_2_5rev_1e-4"]],
        "2-10 rev (x 1e-4)": [f"{v:.3f}" for v in df["variance_2_10rev_1e-4"]],
        "halves' correlation": [f"{v:+.2f}" for v in df["halves_correlation"]],
        "L-band rms: position / width (mm)": [f"{a:.2f} / {b:.2f}" if pd.notna(a) and pd.notna(b) else "-"
                                              for a, b in zip(df.l_band_position_rms_mm, df.l_band_width_rms_mm)],
        "S-band rms: position / width (mm)": [f"{a:.2f} / {b:.2f}" if pd.notna(a) and pd.notna(b) else "-"
                                              for a, b in zip(df.s_band_position_rms_mm, df.s_band_width_rms_mm)],
    })
    return out.to_markdown(index=False)


def calls_markdown(df: pd.DataFrame) -> str:
    out = pd.DataFrame({
        "runs": df["group"], "window (rev)": [f"{a:.3g}-{b:.3g}" for a, b in zip(df.from_rev, df.to_rev)],
        "periods (rev)": df["periods_rev"],
        "1 % test: any contrast run called": [_yes(v) for v in df["test_1pc_any_contrast_run"]],
        "comparative: ratio (95 % interval)": [f"{r:.2g} ({a:.2g}-{b:.2g})" for r, a, b in
                                               zip(df.ratio, df.ci_low, df.ci_high)],
        "threshold at 1 %": [f"{t:.2g}" for t in df.threshold],
        "p": [f"{p:.2g}" for p in df.p_value],
        "call": ["oscillating" if s else "not significant" for s in df.significant],
        "error from": [f"{m} ({a} vs {b} runs)" for m, a, b in zip(df.method, df.n_contrast, df.n_control)],
    })
    return out.to_markdown(index=False)


def doc_tables(folder: pathlib.Path) -> dict:
    """The markdown tables of docs/analysis.md from the CSV files under ``folder`` (docs/data/analysis)."""
    return {"oscillation_runs": runs_markdown(pd.read_csv(folder / "oscillation_runs.csv")),
            "oscillation_calls": calls_markdown(pd.read_csv(folder / "oscillation_calls.csv")),
            "radial_core_early": cores_markdown(pd.read_csv(folder / "radial_core_early.csv"))}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="*", help="run files (netCDF, docs/schema.md)")
    p.add_argument("--old-src", help="src/ of a checkout of the earlier analysis")
    p.add_argument("--oscillation", action="store_true", help="the oscillation calls (second form)")
    p.add_argument("--data", default="docs/data", help="docs/data folder (second form)")
    p.add_argument("--figures", default="docs/figures", help="where the figures go (second form)")
    p.add_argument("--docs", help="markdown file whose oscillation_runs / oscillation_calls tables are rewritten")
    p.add_argument("--from", dest="t0", type=float, help="window start (rev); the old analysis gets the "
                   "samples inside the window and skips its first 20 %%, as it always did")
    p.add_argument("--to", dest="t1", type=float, help="window end (rev)")
    p.add_argument("--out", help="CSV to write (else printed as markdown; first form)")
    a = p.parse_args(argv)
    if a.oscillation:
        data = pathlib.Path(a.data)
        out = data / "analysis"
        out.mkdir(parents=True, exist_ok=True)
        figures = pathlib.Path(a.figures)
        figures.mkdir(parents=True, exist_ok=True)
        runs, calls, cores = oscillation_tables(data, figures)
        _write_csv(runs, out / "oscillation_runs.csv")
        _write_csv(calls, out / "oscillation_calls.csv")
        _write_csv(cores, out / "radial_core_early.csv")
        print(calls_markdown(calls))
        if a.docs:
            sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
            from analysis_rates import render_docs

            done = render_docs(pathlib.Path(a.docs), doc_tables(out))
            print(f"{a.docs}: rewrote {', '.join(done) or 'no table'}", file=sys.stderr)
        return 0
    if not a.runs or not a.old_src:
        p.error("the first form needs run files and --old-src; the second, --oscillation")
    window = (a.t0, a.t1) if a.t0 is not None or a.t1 is not None else None
    df = table(a.runs, a.old_src, window)
    if a.out:
        df.to_csv(a.out, index=False, float_format="%.3g")
    print(df.to_markdown(index=False, floatfmt=".3g"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
