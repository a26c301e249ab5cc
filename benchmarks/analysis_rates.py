"""Measured error rates of the analysis's calls on generated fields: the tables of docs/validation.md.

    python benchmarks/analysis_rates.py [--parts oscillation,bands] [--trials-scale F] [--seed N]
        [--out docs/data/analysis] [--docs docs/validation.md]

Monte Carlo on the fields of ``bandsim.synthetic`` at the sizes of the reproduction and of the
study drums (``SIZES``). Each part writes CSV files under --out (one a table, every number the
docs quote); --docs then rewrites the tables of docs/validation.md between their
``<!-- table: NAME -->`` and ``<!-- /table -->`` markers from those files (``--docs`` alone, with
--parts none, only re-renders). Both written through a temporary name. About 10 minutes on one
core at --trials-scale 1 (the oscillation part nearly all of it).

Parts:
* oscillation: the 1 % test (``detect_oscillation``) on non-oscillating fields (false positives)
  and on one interior band moving as a sinusoid or as a narrow-band random process of quality
  factor Q (detection rates), with the band-limited variance of the partial Delta_seg halves
  measured on the same fields;
* bands: false bands on mixed beds, band-count accuracy on known patterns, cap-layer calls.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from bandsim import synthetic as syn
from bandsim.analysis import cap_layers, count_bands, delta_seg_halves, detect_oscillation, mixed_expectation
from bandsim.analysis.spectra import band_variance

# The sizes the rates are measured at: the reproduction (runs B and C, 40 cm, 83 slices of
# 4.8 mm, a window of 40 rev before the merging) and the study drums (28 rev, the window after the
# first 6 rev).
SIZES = {
    "reproduction": syn.Size("reproduction", 11_600, 83, 40.0, 0.1, 0.40),
    "study 40 cm": syn.Size("study 40 cm", 11_600, 83, 22.0, 0.1, 0.40),
    "study 20 cm": syn.Size("study 20 cm", 5_800, 42, 22.0, 0.1, 0.20),
}
MOTIONS = {"sinusoid": None, "Q = 5": 5.0, "Q = 2": 2.0, "Q = 1": 1.0}
AMPLITUDES_MM = (0.5, 1.0, 2.0, 4.0)
PERIODS_REV = (2.0, 3.0, 5.0, 10.0)
KINDS = ("position", "width")
MEASURE_BANDS = ((2.0, 5.0), (2.0, 10.0))


def streams(seed, n):
    """``n`` independent generators spawned from ``seed`` (an int or a list of ints)."""
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(int(n))]


def halves_variance(cs, size: syn.Size, periods) -> float:
    """The measure of docs/analysis.md on a generated field: mean over the two paper's partial
    Delta_seg halves of their band-limited variance (dimensionless)."""
    left, right = delta_seg_halves(cs, size.z, size.drum_length, "paper")
    return 0.5 * (band_variance(left, size.step, periods)[0] + band_variance(right, size.step, periods)[0])


def _call(cs, size):
    res = detect_oscillation(cs, size.rotation, size.z, window=(0.0, None))
    ratio = res.strength / res.threshold if res.strength is not None and res.threshold else None
    return res, ratio


def false_positive_rates(sizes, n_trials: int, seed: int) -> list[dict]:
    """Rows (size, scenario, trials, flagged, rate, worst strength / threshold, median measures)."""
    rows = []
    for si, size in enumerate(sizes):
        for k, scenario in enumerate(syn.NULL_SCENARIOS):
            flagged, worst, measure = 0, 0.0, {p: [] for p in MEASURE_BANDS}
            for rng in streams([seed, si, k], n_trials):
                cs, _ = syn.null_field(rng, size, scenario)
                res, ratio = _call(cs, size)
                flagged += res.oscillating
                worst = max(worst, ratio or 0.0)
                for p in MEASURE_BANDS:
                    measure[p].append(halves_variance(cs, size, p))
            rows.append(dict(size=size.name, scenario=scenario, trials=n_trials, flagged=flagged,
                             rate=flagged / n_trials, worst_strength_over_threshold=worst,
                             **{f"median_variance_{p[0]:g}_{p[1]:g}rev": float(np.median(measure[p]))
                                for p in MEASURE_BANDS}))
    return rows


def detection_rates(sizes, n_trials: int, seed: int) -> list[dict]:
    """Rows (size, kind, motion, amplitude_mm, period_rev, trials, detected, rate, period_ok,
    median measures): one interior band moving (``syn.oscillating_field``), the 1 % test's
    calls; period_ok = called with the period within 10 %."""
    rows = []
    for si, size in enumerate(sizes):
        for ki, kind in enumerate(KINDS):
            for mi, (motion, q) in enumerate(MOTIONS.items()):
                for ai, amp in enumerate(AMPLITUDES_MM):
                    for pi, period in enumerate(PERIODS_REV):
                        det = ok = 0
                        measure = {p: [] for p in MEASURE_BANDS}
                        for rng in streams([seed, si, ki, mi, ai, pi], n_trials):
                            cs, _ = syn.oscillating_field(rng, size, 1e-3 * amp, period, kind, quality=q)
                            res, _ = _call(cs, size)
                            det += res.oscillating
                            ok += bool(res.oscillating and abs(res.period_rotations / period - 1.0) <= 0.1)
                            for p in MEASURE_BANDS:
                                measure[p].append(halves_variance(cs, size, p))
                        rows.append(dict(size=size.name, kind=kind, motion=motion, amplitude_mm=amp,
                                         period_rev=period, trials=n_trials, detected=det, rate=det / n_trials,
                                         period_ok=ok / n_trials,
                                         **{f"median_variance_{p[0]:g}_{p[1]:g}rev": float(np.median(measure[p]))
                                            for p in MEASURE_BANDS}))
    return rows


def false_band_rates(sizes, n_trials: int, seed: int, noises=("frozen", "poisson")) -> list[dict]:
    """Rows (size, noise, trials, false, rate): mixed beds (excluded volume at the caps) called
    banded. "frozen": one snapshot (the worst case); "poisson": independent samples averaged over
    the final 10 %."""
    rows = []
    for si, size in enumerate(sizes):
        for ni, noise in enumerate(noises):
            n_false = 0
            rot = size.rotation
            final = rot >= rot.max() - 0.1 * (rot.max() - rot.min())
            for rng in streams([seed, si, ni], n_trials):
                bounds = np.tile([0.0, size.drum_length], (rot.size if noise == "poisson" else 1, 1))
                cs = syn.size_counts(rng, size, bounds, True, contrast=0.0, noise=noise)
                prof = cs[final].mean(axis=0) if noise == "poisson" else cs[0].astype(float)
                e, _ = mixed_expectation(size.z, size.drum_length, prof.sum(), syn.R_S)
                n_false += count_bands(prof, expected=e)["state"] != "mixed"
            rows.append(dict(size=size.name, noise=noise, trials=n_trials, false=n_false, rate=n_false / n_trials))
    return rows


def band_count_accuracy(sizes, n_trials: int, seed: int, contrasts=(1.0, 0.5, 0.3, 0.2, 0.1),
                        core: float = 0.0) -> list[dict]:
    """Rows (size, contrast, core, trials, exact, exact_paper, mixed): random patterns of 3-7 bands
    of >= 3 slices (one snapshot of Poisson counts), counts exact in both conventions, or called mixed."""
    rows = []
    for si, size in enumerate(sizes):
        for ci, a in enumerate(contrasts):
            exact = exact_p = mixed = 0
            for rng in streams([seed, si, ci, int(100 * core)], n_trials):
                bounds, s_first = syn.random_pattern(rng, size)
                sp = ["S" if (b % 2 == 0) == s_first else "L" for b in range(bounds.size - 1)]
                true_s, true_l = sp.count("S"), sp.count("L")
                true_sp = true_s - (sp[0] == "S") - (sp[-1] == "S")
                prof = syn.size_counts(rng, size, bounds[None, :], s_first, contrast=a, core=core)[0].astype(float)
                e, _ = mixed_expectation(size.z, size.drum_length, prof.sum(), syn.R_S)
                res = count_bands(prof, expected=e)
                exact += (res["n_s_bands"], res["n_l_bands"]) == (true_s, true_l)
                exact_p += (res["n_s_bands_paper"], res["n_l_bands_paper"]) == (true_sp, true_l)
                mixed += res["state"] == "mixed"
            rows.append(dict(size=size.name, contrast=a, core=core, trials=n_trials, exact=exact / n_trials,
                             exact_paper=exact_p / n_trials, mixed=mixed / n_trials))
    return rows


def cap_layer_rates(n_trials: int, seed: int, n_contact=(20, 65, 175), fractions=None, n_samples: int = 50,
                    hold: int = 5) -> list[dict]:
    """Rows (n_contact, s_fraction, trials, S, L, mixed): ``cap_layers`` on a cap whose contact
    layer holds n_contact beads per sample on average, a fraction s_fraction of them small (8/9 is
    the mixed bed's), over n_samples final-state samples, each configuration held ``hold`` samples."""
    p = 8.0 / 9.0
    fractions = fractions or (p, 0.95, 1.0, 0.5, 0.0)
    rows = []
    gap = (np.arange(16) + 0.5) * syn.R_S / 4
    for ni, n_c in enumerate(n_contact):
        for fi, frac in enumerate(fractions):
            calls = {"S": 0, "L": 0, "mixed": 0}
            for rng in streams([seed, ni, fi], n_trials):
                n_conf = -(-n_samples // hold)
                tot = rng.poisson(n_c, size=(n_conf, 2))
                small = np.repeat(rng.binomial(tot, frac), hold, axis=0)[:n_samples]
                large = np.repeat(tot, hold, axis=0)[:n_samples] - small
                cap_cs = np.zeros((n_samples, 2, 16), np.int32)
                cap_cl = np.zeros((n_samples, 2, 16), np.int32)
                cap_cs[:, :, 0], cap_cl[:, :, 0] = small, large
                dims = ("time", "cap", "gap")
                ds = xr.Dataset({"cap_cs": (dims, cap_cs), "cap_cl": (dims, cap_cl)},
                                coords={"gap": ("gap", gap), "cap": ("cap", [0, 1])},
                                attrs=dict(n_small=8000, n_large=1000, r_small=syn.R_S, r_large=syn.R_L))
                calls[cap_layers(ds)["cap_layer_left"]] += 1
            rows.append(dict(n_contact=n_c, s_fraction=round(frac, 3), trials=n_trials,
                             **{k: v / n_trials for k, v in calls.items()}))
    return rows


# ---- tables ------------------------------------------------------------------------------------


def _percent(x) -> str:
    return f"{100 * x:.0f} %"


def sizes_table() -> str:
    rows = [dict(name=s.name, size=s.label()) for s in SIZES.values()]
    return pd.DataFrame(rows).to_markdown(index=False)


def false_positive_table(df: pd.DataFrame) -> str:
    out = df.assign(flagged=[f"{f} of {t} ({w:.2f})" for f, t, w in
                             zip(df.flagged, df.trials, df.worst_strength_over_threshold)],
                    v25=[f"{1e4 * v:.3f}" for v in df["median_variance_2_5rev"]],
                    v210=[f"{1e4 * v:.3f}" for v in df["median_variance_2_10rev"]])
    out = out[["scenario", "size", "flagged", "v25", "v210"]]
    out.columns = ["null field", "size", "called oscillating (largest strength / threshold)",
                   "halves' variance 2-5 rev (x 1e-4, median)", "2-10 rev (x 1e-4, median)"]
    return out.to_markdown(index=False)


def detection_table(df: pd.DataFrame, size: str, kind: str) -> str:
    d = df[(df["size"] == size) & (df["kind"] == kind)]
    rows = []
    for (motion, amp), g in d.groupby(["motion", "amplitude_mm"], sort=False):
        row = {"motion": motion, "A (mm)": f"{amp:g}"}
        for r in g.itertuples():
            row[f"T = {r.period_rev:g} rev"] = f"{_percent(r.rate)} ({_percent(r.period_ok)})"
        rows.append(row)
    order = {m: i for i, m in enumerate(MOTIONS)}
    rows.sort(key=lambda r: (order[r["motion"]], float(r["A (mm)"])))
    return pd.DataFrame(rows).to_markdown(index=False)


def measure_table(fp: pd.DataFrame, det: pd.DataFrame) -> str:
    """The halves' band-limited variance (x 1e-4, median over the trials) per size: still bands,
    the two null fields with the largest values, and the largest over every moving-band cell."""
    rows = []
    for size in SIZES:
        f = fp[fp["size"] == size].set_index("scenario")
        d = det[det["size"] == size]
        row = {"size": size}
        for scenario in ("still", "stepped", "growth+merging"):
            row[scenario] = " / ".join(f"{1e4 * f.loc[scenario, f'median_variance_{b}rev']:.3f}" for b in ("2_5", "2_10"))
        row["one band moving (largest cell)"] = " / ".join(f"{1e4 * d[f'median_variance_{b}rev'].max():.3f}"
                                                           for b in ("2_5", "2_10"))
        rows.append(row)
    return pd.DataFrame(rows).to_markdown(index=False)


def breathing_table(det: pd.DataFrame, size: str) -> str:
    """The halves' variance at 2-5 rev (x 1e-4, median) with one S-band breathing, per motion,
    amplitude and period."""
    d = det[(det["size"] == size) & (det["kind"] == "width")]
    rows = []
    for (motion, amp), g in d.groupby(["motion", "amplitude_mm"], sort=False):
        row = {"motion": motion, "A (mm)": f"{amp:g}"}
        for r in g.itertuples():
            row[f"T = {r.period_rev:g} rev"] = f"{1e4 * r.median_variance_2_5rev:.3f}"
        rows.append(row)
    order = {m: i for i, m in enumerate(MOTIONS)}
    rows.sort(key=lambda r: (order[r["motion"]], float(r["A (mm)"])))
    return pd.DataFrame(rows).to_markdown(index=False)


def band_tables(out: Path) -> dict:
    fb = pd.read_csv(out / "false_bands.csv")
    acc = pd.read_csv(out / "band_count_accuracy.csv")
    caps = pd.read_csv(out / "cap_layer_rates.csv")
    acc = acc.rename(columns={"contrast": "contrast a", "core": "radial core", "exact": "counts exact",
                              "exact_paper": "paper counts exact", "mixed": "called mixed"})
    caps = caps.rename(columns={"n_contact": "contact beads per sample", "s_fraction": "S number fraction",
                                "S": "called S", "L": "called L", "mixed": "called mixed"})
    return {"false_bands": fb.to_markdown(index=False, floatfmt=".3f"),
            "band_count_accuracy": acc.to_markdown(index=False, floatfmt=".3f"),
            "cap_layer_rates": caps.to_markdown(index=False, floatfmt=".3f")}


def oscillation_tables(out: Path) -> dict:
    fp = pd.read_csv(out / "false_positive_oscillation.csv")
    det = pd.read_csv(out / "detection_rates.csv")
    tables = {"rate_sizes": sizes_table(), "false_positive_oscillation": false_positive_table(fp)}
    for size in SIZES:
        slug = size.replace(" ", "_")
        for kind in KINDS:
            tables[f"detection_{slug}_{kind}"] = detection_table(det, size, kind)
        tables[f"breathing_{slug}"] = breathing_table(det, size)
    tables["measure_on_generated_fields"] = measure_table(fp, det)
    return tables


def render_docs(doc: Path, tables: dict) -> list[str]:
    """Replace each ``<!-- table: NAME -->`` ... ``<!-- /table -->`` block of ``doc`` whose NAME is in
    ``tables``; returns the names replaced. Written through a temporary name."""
    text = doc.read_text()
    done = []

    def sub(m):
        name = m.group(1)
        if name not in tables:
            return m.group(0)
        done.append(name)
        return f"<!-- table: {name} -->\n{tables[name]}\n<!-- /table -->"

    text = re.sub(r"<!-- table: ([\w.-]+) -->\n.*?<!-- /table -->", sub, text, flags=re.S)
    tmp = doc.with_name(f".{doc.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, doc)
    return done


def write_csv(rows, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    pd.DataFrame(rows).to_csv(tmp, index=False, float_format="%.6g")
    os.replace(tmp, path)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--parts", default="oscillation,bands",
                   help="comma-separated: oscillation, bands, or none (only --docs); default both")
    p.add_argument("--trials-scale", type=float, default=1.0, help="multiply every number of trials (default 1)")
    p.add_argument("--seed", type=int, default=1, help="master seed (default 1)")
    p.add_argument("--out", default="docs/data/analysis", help="folder of the CSV files")
    p.add_argument("--docs", help="markdown file whose marked tables are rewritten from the CSV files")
    a = p.parse_args(argv)
    parts = {x.strip() for x in a.parts.split(",") if x.strip()} - {"none"}
    unknown = sorted(parts - {"oscillation", "bands"})
    if unknown:
        p.error(f"--parts {a.parts!r}: unknown {unknown}; allowed: oscillation, bands, none")
    if not a.trials_scale > 0:
        p.error(f"--trials-scale {a.trials_scale!r}: allowed: > 0")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    n = lambda k: max(3, int(round(k * a.trials_scale)))  # noqa: E731
    t0 = time.perf_counter()
    sizes = list(SIZES.values())
    if "oscillation" in parts:
        write_csv(false_positive_rates(sizes, n(50), a.seed), out / "false_positive_oscillation.csv")
        print(f"false positives: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
        write_csv(detection_rates(sizes, n(20), a.seed + 1), out / "detection_rates.csv")
        print(f"detection rates: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    if "bands" in parts:
        band_sizes = [SIZES["reproduction"], SIZES["study 20 cm"]]
        write_csv(false_band_rates(band_sizes, n(1000), a.seed + 2), out / "false_bands.csv")
        write_csv(band_count_accuracy(band_sizes, n(300), a.seed + 3)
                  + band_count_accuracy(band_sizes, n(300), a.seed + 4, contrasts=(1.0, 0.5), core=0.3),
                  out / "band_count_accuracy.csv")
        write_csv(cap_layer_rates(n(500), a.seed + 5), out / "cap_layer_rates.csv")
        print(f"bands: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    if a.docs:
        tables = {}
        if (out / "detection_rates.csv").exists() and (out / "false_positive_oscillation.csv").exists():
            tables.update(oscillation_tables(out))
        if (out / "false_bands.csv").exists():
            tables.update(band_tables(out))
        done = render_docs(Path(a.docs), tables)
        print(f"{a.docs}: rewrote {', '.join(done) or 'no table'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
