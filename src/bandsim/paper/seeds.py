"""Runs B and C with three seeds (docs/reproduction.md, "Three seeds"): the record's length, and the
paper's comparison of C with B with its error from the seeds.

Seed 1 is the records B and C (config/reproduce.yaml, 150 rev); seeds 2 and 3 are B_s2, B_s3,
C_s2, C_s3 (config/reproduce_seeds.yaml: C to 80 rev, B to 60), all with the implicit friction
solve at t_c/10. Each run's measures (its own window before its first merging, the 1 % test, the
halves, the radial index and its cross-section maps, the caps) are ``bandsim.paper.experiments``'s.
Here: the comparative test of C against B (``bandsim.analysis.comparative_oscillation``, periods
2-5 and 2-10 rev)
* seed for seed, one run against one (its error from each estimate's sampling: the experiments' pairs);
* over the three seeds, its error from their spread (Student, 4 degrees of freedom), once over
  the window common to all six runs and once with each run over its own window.
``seeds_table``, ``comparative_table`` and ``doc_values`` render docs/reproduction.md's tables
"seeds" and "seeds_comparative" and their values from the result (seeds.json).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..analysis import comparative_oscillation, halves_band_variance
from ..analysis.comparative import common_window
from ..atomic import write_text
from .experiments import PERIODS, finite, open_run
from .text import signed

SEEDS = {"B": 1, "B_s2": 2, "B_s3": 3, "C": 1, "C_s2": 2, "C_s3": 3}  # run -> seed; C's control is B of its seed

CONTRAST, CONTROL = ("C", "C_s2", "C_s3"), ("B", "B_s2", "B_s3")


def _test(res: dict) -> dict:
    keys = ("ratio", "ci_low", "ci_high", "p_value", "threshold", "significant", "method", "df", "window_rev",
            "contrast_powers", "control_powers")
    return {k: (bool(res[k]) if k == "significant" else res[k] if isinstance(res[k], (str, int, list))
                or res[k] is None else finite(res[k])) for k in keys}


def own_window_powers(ds, window) -> dict:
    """The halves' band powers of one run over its own window, in the metrics-dict form that
    ``comparative_oscillation`` takes (so that each run of a group keeps its own window)."""
    return halves_band_variance(ds, tuple(window), bands=PERIODS)


def comparisons(ds: dict, measures: dict, pairs: dict) -> dict:
    """The comparative test of C against B: seed for seed (``pairs``: the experiments' pairs, C
    against B of its seed over their common window) and over the three seeds (module docstring)."""
    out = {f"seed {SEEDS[c]}": {band: dict(pairs[c][band], window_rev=pairs[c]["window"]) for band in ("2-5", "2-10")}
           for c in CONTRAST}
    window = common_window([ds[r] for r in CONTRAST + CONTROL])
    out["three seeds, common window"] = {
        f"{p[0]:g}-{p[1]:g}": _test(comparative_oscillation([ds[r] for r in CONTRAST], [ds[r] for r in CONTROL],
                                                            window, p)) for p in PERIODS}
    own = {r: own_window_powers(ds[r], measures[r]["window"]) for r in CONTRAST + CONTROL}
    out["three seeds, own windows"] = {
        f"{p[0]:g}-{p[1]:g}": _test(comparative_oscillation([own[r] for r in CONTRAST], [own[r] for r in CONTROL],
                                                            None, p)) for p in PERIODS}
    return out


def figures_of(ds: dict, result: dict, figures: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from ..plots import plot_spacetime_panels

    new = [r for r in SEEDS if SEEDS[r] > 1]
    plot_spacetime_panels([(f"{r} (seed {SEEDS[r]})", ds[r]) for r in new], figures / "seeds_spacetime.png",
                          title="c_s(z, t) of B and C with seeds 2 and 3 (implicit, t_c/10; 40 cm drum, 13,050 grains)")
    fig = Figure(figsize=(8.5, 4.6), dpi=120)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, (band, label) in zip(axes, (("2-5", "periods 2-5 rev"), ("2-10", "periods 2-10 rev"))):
        for name, marker in (("three seeds, own windows", "o"), ("three seeds, common window", "s")):
            t = result["comparative"][name][band]
            for x, powers in ((0, t["control_powers"]), (1, t["contrast_powers"])):
                shift = -0.08 if marker == "o" else 0.08
                ax.scatter(np.full(len(powers), x + shift), 1e4 * np.asarray(powers), marker=marker,
                           facecolors="none" if marker == "s" else None,
                           edgecolors="k", color="k" if marker == "o" else None,
                           label=name if x == 0 else None)
        ax.set_yscale("log")
        ax.set_xticks([0, 1], ["B\n(μ_SS/μ_LL = 1)", "C\n(μ_SS/μ_LL = 0.5)"])
        ax.set_xlim(-0.5, 1.5)
        t = result["comparative"]["three seeds, own windows"][band]
        ax.set_title(f"{label}\nC/B, own windows: {t['ratio']:.1f}× (95 %: {t['ci_low']:.1f}-{t['ci_high']:.1f})",
                     fontsize=10)
    axes[0].set_ylabel("halves' band power of Δseg (× 10⁻⁴, dimensionless)")
    axes[0].legend(loc="upper left", fontsize=8)
    fig.suptitle("band power of the partial segregation functions, one point per seed (implicit, t_c/10)", fontsize=11, y=1.02)
    fig.savefig(figures / "seeds_band_power.png", bbox_inches="tight")


def compute(experiments: dict, folders, out: Path, figures: Path | None = None) -> dict:
    """The seeds' record from the experiments' measures (``bandsim.paper.experiments.compute``) and
    the run files in ``folders``; writes ``out``/seeds.json (and the figures, unless None)."""
    missing = [r for r in SEEDS if r not in experiments["runs"]] + [c for c in CONTRAST if c not in experiments["pairs"]]
    if missing:
        raise ValueError(f"the experiments' measures lack {missing}")
    ds = {r: open_run(r, folders) for r in SEEDS}
    for r, d in ds.items():
        if int(d.attrs.get("seed", -1)) != SEEDS[r]:
            raise ValueError(f"run {r}: seed {d.attrs.get('seed')}, expected {SEEDS[r]}")
    measures = {r: dict(experiments["runs"][r], seed=SEEDS[r]) for r in SEEDS}
    result = {"runs": measures, "comparative": comparisons(ds, measures, experiments["pairs"])}
    if figures is not None:
        figures_of(ds, result, figures)
    write_text(Path(out) / "seeds.json", json.dumps(result, indent=1) + "\n")
    return result


# ---- the tables ---------------------------------------------------------------------------------
def _maps(m) -> str:
    maps = m.get("core_map_index")
    if not maps:
        return "-"
    return ", ".join(f"{signed(v['L'], '+.2f')} ({t})" for t, v in maps.items() if v.get("L") is not None)


def seeds_table(result: dict) -> str:
    head = ["run", "seed", "revolutions", "bands (paper's count)", "window before merging (rev)",
            "1 % test (strength / threshold)", "halves' variance at 2–5, 2–10 rev (× 10⁻⁴)",
            "halves' correlation (phase)", "radial index in L-band slices, 10–40 rev",
            "cross-section maps, L-band slices (rev)", "cap layers (S share)"]
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    for r in CONTROL + CONTRAST:
        m = result["runs"][r]
        birth, merged = m["first_3L2S_rev"], m["first_2L1S_after_rev"]
        bands = f"3 L + 2 S from {birth:g}" if birth is not None else "no 3 L + 2 S"
        bands += f", 2 L + 1 S from {merged:g}" if merged is not None else f", not merged by {m['revolutions']:.0f}"
        caps = ", ".join(f"{k} ({100 * s:.1f} %)" for k, s in zip(m["cap_layers"], m["cap_s_shares"]))
        lines.append("| " + " | ".join([
            r, str(m["seed"]), f"{m['revolutions']:.0f}", bands, f"{m['window'][0]:.3g}–{m['window'][1]:.3g}",
            f"{m['oscillation_strength']:.1f} / {m['oscillation_threshold']:.1f}"
            f"{' (oscillating)' if m['oscillating'] else ''}",
            f"{1e4 * m['halves_variance_2_5rev']:.2f}, {1e4 * m['halves_variance_2_10rev']:.2f}",
            f"{signed(m['halves_correlation'], '+.2f')} ({signed(m['halves_phase_deg'], '.0f')}°)",
            signed(m["core_l_bands_10_40rev"], "+.3f"), _maps(m), caps]) + " |")
    return "\n".join(lines)


def comparative_table(result: dict) -> str:
    head = ["C against B", "window (rev)", "error from", "periods 2–5 rev: ratio (95 %), 1 % threshold, p",
            "periods 2–10 rev: ratio (95 %), 1 % threshold, p", "call"]
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    for name, t in result["comparative"].items():
        a, b = t["2-5"], t["2-10"]
        window = "each run's own" if a["window_rev"] is None else f"{a['window_rev'][0]:.3g}–{a['window_rev'][1]:.3g}"
        source = "the seeds' spread (4 degrees of freedom)" if a["method"] == "seeds" else "each estimate's sampling"
        cells = [f"{x['ratio']:.1f}× ({x['ci_low']:.1f}–{x['ci_high']:.1f}), {x['threshold']:.1f}, {x['p_value']:.1g}"
                 for x in (a, b)]
        call = "C oscillates, B not" if (a["significant"] or b["significant"]) else "no difference at 1 %"
        lines.append("| " + " | ".join([name, window, source, *cells, f"**{call}**"]) + " |")
    return "\n".join(lines)


def doc_values(result: dict) -> dict:
    """The values docs/reproduction.md and the README quote (``seeds.*``)."""
    out = {}
    for run, m in result["runs"].items():
        merged = m["first_2L1S_after_rev"]
        out[f"seeds.{run}.merging"] = f"{merged:g}" if merged is not None else f"not by {m['revolutions']:.0f}"
        out[f"seeds.{run}.core_10_40rev"] = signed(m["core_l_bands_10_40rev"], "+.2f")
        out[f"seeds.{run}.halves_correlation"] = signed(m["halves_correlation"], "+.2f")
    for name, key in (("three seeds, own windows", "own"), ("three seeds, common window", "common")):
        for band, t in result["comparative"][name].items():
            out[f"seeds.{key}.ratio_{band}"] = f"{t['ratio']:.1f}"
            out[f"seeds.{key}.ci_{band}"] = f"{t['ci_low']:.1f}–{t['ci_high']:.1f}"
            out[f"seeds.{key}.threshold_{band}"] = f"{t['threshold']:.1f}"
            out[f"seeds.{key}.p_{band}"] = f"{t['p_value']:.1g}"
    shares = [100 * x for r, m in result["runs"].items() if m["seed"] > 1 for x in m["cap_s_shares"]]
    out["seeds.new.cap_s_share_range"] = f"{min(shares):.1f}–{max(shares):.1f} %"
    merged = [result["runs"][r]["first_2L1S_after_rev"] for r in CONTRAST]
    if None not in merged:
        out["seeds.C.merging_range"] = f"{min(merged):g}–{max(merged):g}"
    w = result["comparative"]["three seeds, common window"]["2-5"]["window_rev"]
    out["seeds.common.window"] = f"{w[0]:.3g}–{w[1]:.3g}"
    return out
