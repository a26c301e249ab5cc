"""Calibration and power of the comparative oscillation test: the table of docs/analysis.md's comparative section.

    python benchmarks/comparative_rates.py [--trials 20] [--seed 1] [--out docs/data/analysis]
        [--parts synthetic,real]

Parts (each writes one CSV under --out, through a temporary name):
* synthetic -> comparative_synthetic.csv: fields of the study's 40 cm drum over 28 rev
  (``bandsim.synthetic.moving_bands``: seven equal bands, three L-bands; edges moving as an AR(2)
  process of period 3.5 rev and Q 3, neighbours out of phase) against a still control drawn
  independently: still against still (false calls) and each motion at 1, 2, 4 and 8 mm rms
  (power). Per row the calls of ``comparative_test`` (each component and the combined call, 1 %;
  with tau^2 = 0, the synthetic fields' own error model, and with DEFAULT_TAU2, as one real run
  against one control is judged),
  of the older halves-only test ``comparative_oscillation`` (what ``bandsim analyze --control``
  reported before) and of the single-run 1 % test ``detect_oscillation`` on the moving field.
* real -> comparative_real.csv: every ordered pair of equal-friction runs of one drum kept in
  docs/data (B seeds 1-3 and B_explicit; the default study's contrast-1 runs at each length), the
  contrast runs over their controls seed for seed (C over B), and the study's contrast cells
  (``study_comparative``, tau^2 pooled over its nine cells).
About 5 minutes on one core at --trials 20.
"""

from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from bandsim import synthetic as syn
from bandsim.analysis import comparative_oscillation, detect_oscillation, open_run
from bandsim.analysis.comparative import COMPONENTS, comparative_test, run_components, study_comparative
from bandsim.atomic import writing

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data"
SIZE = syn.Size("study 40 cm", 11_600, 83, 28.0, 0.1, 0.40)
AMPLITUDES_MM = (1.0, 2.0, 4.0, 8.0)
LEVEL = 0.01
# Every edge of the synthetic fields also wanders (AR(1), 1 rev) by 2 mm rms: with it a still
# field has the band-limited variances of the study's 40 cm controls (position 5-9e-7 m^2, width
# 2.6-5.3e-6 m^2 at 2-10 rev, docs/data/study); pure bands with counting noise alone are some 20
# times quieter in rms and would make every motion trivially visible.
JITTER_MM = 2.0


def streams(seed, n):
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(int(n))]


def _field(rng, motion, rms_mm):
    cs, _ = syn.moving_bands(rng, SIZE, motion, 1e-3 * rms_mm, jitter_m=1e-3 * JITTER_MM)
    return syn.field_dataset(cs, SIZE)


def _calls(moving, still) -> dict:
    row = {}
    comps = [run_components(moving), run_components(still)]
    for name, tau2 in (("", 0.0), ("default_tau2_", None)):
        new = comparative_test(comps[:1], comps[1:], tau2=tau2)
        row.update({f"{name}{c}_called": bool(new[c]["p_value"] is not None and new[c]["p_value"] < LEVEL)
                    for c in COMPONENTS})
        row[f"{name}combined_called"] = new["combined"]["significant"]
    old = comparative_oscillation([moving], [still])  # halves at 2-10 rev over the common window
    single = detect_oscillation(moving["cs"].values, moving["rotation"].values, moving["z"].values)
    row.update(old_comparative_called=old["significant"], single_run_called=bool(single.oscillating))
    return row


def synthetic(n_trials: int, seed: int) -> pd.DataFrame:
    rows = []
    cases = [("still", 0.0)] + [(m, a) for m in syn.BAND_MOTIONS for a in AMPLITUDES_MM]
    for ci, (motion, amp) in enumerate(cases):
        calls = []
        for rng in streams([seed, ci], n_trials):
            moving = _field(rng, None if motion == "still" else motion, amp)
            calls.append(_calls(moving, _field(rng, None, 0.0)))
        df = pd.DataFrame(calls)
        rows.append(dict(motion=motion, rms_mm=amp, trials=n_trials, **{k: int(df[k].sum()) for k in df.columns}))
        print(rows[-1], file=sys.stderr)
    return pd.DataFrame(rows)


# Equal-friction runs of one drum (same drum, grains and friction; seeds or friction law differ).
EQUAL_FRICTION = {
    "40 cm (B)": {"B": "reproduce/B.nc", "B_s2": "reproduce_seeds/B_s2.nc", "B_s3": "reproduce_seeds/B_s3.nc",
                  "B_explicit": "reproduce_explicit/B_explicit.nc"},
    **{f"study {L} cm": {f"L{L}cm_c1.00_s{s}": f"study/L{L}cm_c1.00_s{s}.nc" for s in (1, 2)} for L in (10, 20, 40)},
}
CONTRASTS = {"C / B": ("reproduce/C.nc", "reproduce/B.nc"),
             "C_s2 / B_s2": ("reproduce_seeds/C_s2.nc", "reproduce_seeds/B_s2.nc"),
             "C_s3 / B_s3": ("reproduce_seeds/C_s3.nc", "reproduce_seeds/B_s3.nc"),
             "C_explicit / B_explicit": ("reproduce_explicit/C_explicit.nc", "reproduce_explicit/B_explicit.nc")}


def _row(kind, name, res, **extra) -> dict:
    row = dict(kind=kind, pair=name, **extra)
    for c in COMPONENTS:
        row[f"{c}_ratio"] = res[c]["ratio"]
        row[f"{c}_p"] = res[c]["p_value"]
    row.update(combined_p=res["combined"]["p_value"], combined_called=res["combined"]["significant"],
               component=res["combined"]["component"])
    return row


def real() -> pd.DataFrame:
    """The real pairs, each judged twice: with sampling error alone (tau^2 = 0: one run against one,
    as ``bandsim analyze --control`` does) and with the default study's pooled tau^2 (as the
    study's diagram does)."""
    comps = {}

    def comp(path):
        if path not in comps:
            comps[path] = run_components(open_run(DATA / path))
        return comps[path]

    cells, controls, by_id = {}, {}, {}
    for L in (10, 20, 40):
        for c in (0.5, 1.0, 1.5):
            ids = [f"L{L}cm_c{c:.2f}_s{s}" for s in (1, 2)]
            cells[(L, c)] = ids
            for r in ids:
                by_id[r] = comp(f"study/{r}.nc")
            if c != 1.0:
                controls[(L, c)] = [f"L{L}cm_c1.00_s{s}" for s in (1, 2)]
    study = study_comparative(cells, controls, by_id)
    rows = []
    for tau2_name, tau2 in (("0", 0.0), ("study", study["tau2"])):
        for drum, runs in EQUAL_FRICTION.items():
            for a, b in itertools.permutations(runs, 2):
                res = comparative_test([comp(runs[a])], [comp(runs[b])], tau2=tau2)
                rows.append(_row("equal friction", f"{a} / {b}", res, drum=drum, tau2=tau2_name))
        for name, (c, b) in CONTRASTS.items():
            rows.append(_row("C over B", name, comparative_test([comp(c)], [comp(b)], tau2=tau2),
                             drum="40 cm (B)", tau2=tau2_name))
    for (L, c), cell in study["cells"].items():
        rows.append(_row("study cell", f"L{L}cm_c{c:.2f} / c1.00", cell, drum=f"study {L} cm", tau2="study",
                         p_adjusted=cell["p_adjusted"], called=cell["called"]))
    print("study tau2:", study["tau2"], file=sys.stderr)
    return pd.DataFrame(rows)


def _write(df: pd.DataFrame, path: Path) -> None:
    with writing(path) as tmp:
        df.to_csv(tmp, index=False, float_format="%.4g")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=20)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", type=Path, default=DATA / "analysis")
    p.add_argument("--parts", default="synthetic,real")
    a = p.parse_args(argv)
    parts = set(a.parts.split(","))
    if "real" in parts:
        _write(real(), a.out / "comparative_real.csv")
    if "synthetic" in parts:
        _write(synthetic(a.trials, a.seed), a.out / "comparative_synthetic.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
