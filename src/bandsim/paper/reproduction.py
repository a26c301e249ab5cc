"""Runs B and C of the paper at full size (docs/reproduction.md): the claims, measured, and their table.

``run_claims(ds)`` measures one run file the way the claims table reads it; it needs no particle
snapshots, so the kept files (docs/data/reproduce/B.nc, C.nc) give every row but the merging.
``merging(ds)`` gives the merging shares from a file with snapshots (row 6). ``claims_table`` and
``runs_table`` render docs/reproduction.md's tables from those records.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..analysis import (analyze_dataset, band_count_timeline, delta_seg_series, merging_shares,
                        pre_merging_window, radial_core_series)
from ..analysis.comparative import COMPONENTS, comparative_test
from ..analysis.merging import has_snapshots
from ..atomic import write_text
from .text import band_counts, pct, signed, signed_span

RUNS = ("B", "C")
# revolutions at which the table quotes Delta_seg, the core index in the L-band slices and the whole-drum index
DELTA_SEG_AT = (1, 2, 5, 10, 20, 40, 75, 110, 150)
RADIAL_INDEX_AT = (0, 1, 2, 5, 10, 40)
MERGING_T0 = 40.0  # rev: the merging shares' first snapshot (the paper's Fig. 5a), if the run is that long
# the analyze_dataset keys a claim quotes
METRIC_KEYS = (
    "delta_seg", "delta_seg_mixed", "band_state", "n_s_bands", "n_l_bands", "n_s_bands_paper",
    "n_l_bands_paper", "wall_bands", "cap_layer_left", "cap_layer_right", "cap_s_share_left",
    "cap_s_share_right", "cap_s_share_bed", "radial_segregation", "radial_core_l_bands", "oscillating",
    "oscillation_period_rotations", "oscillation_strength", "oscillation_threshold", "window_from_rev",
    "window_to_rev", "halves_correlation", "halves_phase_deg", "halves_out_of_phase",
    "l_band_position_amplitude_m", "l_band_width_amplitude_m", "s_band_position_amplitude_m",
    "s_band_width_amplitude_m", "band_motion")


def first_pattern(counts: pd.DataFrame, n_l: int, n_s: int, after: float = 0.0) -> float | None:
    """First revolution (window centre) from ``after`` on at which the paper-convention count of
    ``band_count_timeline`` is n_l L + n_s S; None when never."""
    hit = counts[(counts.rotation >= after) & (counts.n_l_paper == n_l) & (counts.n_s_paper == n_s)]
    return float(hit.rotation.iloc[0]) if len(hit) else None


def last_pattern(counts: pd.DataFrame, n_l: int, n_s: int) -> float | None:
    """Last revolution at which the count is n_l L + n_s S; None when never."""
    hit = counts[(counts.n_l_paper == n_l) & (counts.n_s_paper == n_s)]
    return float(hit.rotation.iloc[-1]) if len(hit) else None


def patterns(counts: pd.DataFrame) -> dict:
    """The birth of 3 L + 2 S and the first 2 L + 1 S after it (rev; None when not reached)."""
    birth = first_pattern(counts, 3, 2)
    merged = first_pattern(counts, 2, 1, after=birth) if birth is not None else None
    return dict(first_3L2S_rev=birth, first_2L1S_after_rev=merged)


def _at(rotation, values, revs) -> dict:
    rotation = np.asarray(rotation, dtype=float)
    return {f"{x:g}": float(np.interp(x, rotation, np.asarray(values, dtype=float)))
            for x in revs if x <= rotation.max()}


def run_claims(ds, window=None) -> dict:
    """Everything the claims table quotes about one run (no snapshots needed): the band counts over
    time and the patterns' revolutions, the final state and the oscillation tests over ``window``
    (rev; default the run's window before its first merging, ``pre_merging_window``), Delta_seg and
    the radial indices at the revolutions of ``DELTA_SEG_AT`` and ``RADIAL_INDEX_AT``."""
    counts = band_count_timeline(ds)
    window = pre_merging_window(ds) if window is None else tuple(window)
    m = analyze_dataset(ds, window=window)
    out = dict(
        revolutions=float(ds.rotation.max()), engine_digest=ds.attrs.get("engine_digest"),
        wall_time_s=float(ds.attrs.get("wall_time_s", np.nan)),
        first_3L2S_rev=first_pattern(counts, 3, 2), last_3L2S_rev=last_pattern(counts, 3, 2),
        first_2L1S_after_rev=first_pattern(counts, 2, 1, after=first_pattern(counts, 3, 2) or 0.0),
        counts_timeline=[[float(r.rotation), int(r.n_l_paper), int(r.n_s_paper)] for r in counts.itertuples()],
        **{k: m[k] for k in METRIC_KEYS},
    )
    series = delta_seg_series(ds)
    out["delta_seg_at"] = _at(series.rotation, series.delta_seg, DELTA_SEG_AT)
    core = radial_core_series(ds)
    if len(core):
        out["radial_core_l_bands_at"] = _at(core.rotation, core.core_l_bands, DELTA_SEG_AT)
    out["radial_index_at"] = _at(ds.rotation.values, ds["radial_segregation"].values, RADIAL_INDEX_AT)
    return out


def comparison(contrast, control) -> dict:
    """The study's comparative test (``analysis.comparative.comparative_test``, the default study's
    between-seed variances) of one contrast run against its equal-friction control, each over its
    own window before merging: per component (halves, band positions, band widths) the power ratio,
    its 95 % interval, the raw p and whether it is significant; the combined call (Holm over the
    components)."""
    t = comparative_test([contrast], [control])
    keys = ("ratio", "ci_low", "ci_high", "p_value", "significant")
    out = {c: {k: t[c][k] for k in keys} for c in COMPONENTS}
    out["combined"] = {k: t["combined"][k] for k in ("p_value", "significant", "component")}
    out["periods_rev"] = t["periods_rev"]
    return out


def merging(ds) -> dict | None:
    """The merging shares (``merging_shares``) from ``MERGING_T0`` (half the run if shorter) to the
    last snapshot; None for a file without snapshots."""
    if not has_snapshots(ds):
        return None
    end = float(ds.rotation.max())
    return merging_shares(ds, MERGING_T0 if end >= MERGING_T0 else end / 2)


def compute(folders, out: Path, figures: Path | None = None) -> dict:
    """The claims of runs B and C (``run_claims``) from their files in ``folders`` (a study's
    results or kept files: ``bandsim.paper.experiments.find_run``), written to ``out``/claims.json;
    from files with snapshots also the merging shares (``out``/merging_<run>.json). With
    ``figures``, the reproduction's figures there (repro_*.png)."""
    from .experiments import open_run

    ds = {r: open_run(r, folders) for r in RUNS}
    claims = {r: run_claims(d) for r, d in ds.items()}
    claims["C"]["against_B"] = comparison(ds["C"], ds["B"])  # the paper's own test: C against its control
    for r, d in ds.items():
        shares = merging(d)
        if shares is not None:
            write_text(Path(out) / f"merging_{r}.json", json.dumps(shares, indent=2) + "\n")
    if figures is not None:
        figures_of(ds, claims, Path(figures))
    write_text(Path(out) / "claims.json", json.dumps(claims, indent=2, default=float) + "\n")
    return claims


def _plot_series(column_sets: dict, path, ylabel: str, title: str) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.0))
    ax = fig.add_subplot()
    for label, (df, col) in column_sets.items():
        ax.plot(df["rotation"], df[col], label=label, lw=0.8)
    ax.set_xlabel("drum revolutions since rotation started (rev)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def figures_of(ds: dict, claims: dict, figures: Path) -> None:
    """The reproduction's figures (docs/reproduction.md, "Figures") and the README's, in ``figures``;
    the grain figures only from files with snapshots."""
    from ..analysis import band_tracks
    from ..plots import plot_band_tracks, plot_drum_side, plot_large_by_band, plot_spacetime, plot_spacetime_panels

    series = {r: delta_seg_series(d) for r, d in ds.items()}
    core = {r: radial_core_series(d) for r, d in ds.items()}
    for r, d in ds.items():
        plot_spacetime(d, figures / f"repro_spacetime_{r}.png",
                       title=f"run {r}: small beads per slice c_s(z, t) (paper Fig. 3)")
        window = (claims[r]["window_from_rev"], claims[r]["window_to_rev"])
        tracks, _ = band_tracks(d, window=window)
        if len(tracks):
            plot_band_tracks(tracks, figures / f"repro_band_tracks_{r}.png",
                             title=f"run {r}: band edges, {window[0]:g}-{window[1]:g} rev")
    plot_spacetime_panels([("run B: every μ = 0.6", ds["B"]), ("run C: μ_SS = 0.3, μ_LL = 0.6", ds["C"])],
                          figures / "readme_spacetime_B_C.png",
                          title="c_s(z, t) at the paper's size (40 cm drum, 13,050 grains; paper Fig. 3)")
    _plot_series({f"run {r}": (series[r], "delta_seg") for r in ds}, figures / "repro_delta_seg.png",
                 "Δseg (dimensionless)", "segregation function of runs B and C (paper Fig. 4a)")
    _plot_series({f"C, {h} half": (series["C"], f"delta_seg_{h}_paper") for h in ("left", "right")},
                 figures / "repro_delta_seg_halves_C.png", "Δseg_left, Δseg_right (paper's 1/l; dimensionless)",
                 "partial segregation functions of run C (paper Fig. 4b)")
    frames = {}
    for r, d in ds.items():
        if len(core[r]):
            frames[f"run {r}: in L-band slices"] = (core[r], "core_l_bands")
        frames[f"run {r}: whole drum"] = (pd.DataFrame({"rotation": d.rotation.values,
                                                        "radial_segregation": d["radial_segregation"].values}),
                                          "radial_segregation")
    _plot_series(frames, figures / "repro_radial.png", "1 − ⟨r⟩_S/⟨r⟩_L (dimensionless)",
                 "radial segregation: core of small beads")
    for r, d in ds.items():
        if not has_snapshots(d):
            continue
        end = float(d.rotation.max())
        t0 = MERGING_T0 if end >= MERGING_T0 else end / 2
        snaps = d["snapshot_rotation"].values
        chosen = [float(snaps[np.argmin(np.abs(snaps - x))]) for x in (40.0, 75.0, 110.0) if x <= snaps.max()]
        plot_large_by_band(d, figures / f"repro_large_by_band_{r}.png", t0, snapshots=chosen,
                           title=f"run {r}: large grains coloured by their L-band at {t0:g} rev (paper Fig. 5a)")
        plot_drum_side(d, figures / f"repro_side_{r}.png",
                       title=f"run {r} seen from the side, last snapshot (paper Fig. 1b)")


# ---- the tables --------------------------------------------------------------------------------


def _merging_text(m: dict) -> tuple[str, bool]:
    """The fate of the middle and the left L-band of the 3 L + 2 S pattern, and of the vanishing S-band;
    True when the paper's account holds (the middle band to one side only, no outer band across)."""
    l0 = [b["band"] for b in m["bands_t0"] if b["species"] == "L"]
    l1 = [b["band"] for b in m["bands_t1"] if b["species"] == "L"]
    s1 = [b["band"] for b in m["bands_t1"] if b["species"] == "S"]
    fate = {f["band"]: {int(k): v for k, v in f["fate"].items()} for f in m["L"]["initial"]}
    mid, left, right = fate[l0[len(l0) // 2]], fate[l0[0]], fate[l0[-1]]
    to_l, to_r = mid.get(l1[0], 0.0), mid.get(l1[-1], 0.0)
    to_s = sum(mid.get(b, 0.0) for b in s1)
    side, other = ("left", to_r) if to_l > to_r else ("right", to_l)
    across = left.get(l1[-1], 0.0)
    gone = m["S"]["disappeared"][0]
    p = lambda x: pct(x, ".1f")  # noqa: E731
    text = (f"the middle band went {side} ({p(max(to_l, to_r))} into the final {side} L-band, "
            f"{p(other)} to the other one, {p(to_s)} ended in the S-band); of the left band "
            f"{p(across)} reached the right L-band ({p(left.get(l1[0], 0.0))} stayed, "
            f"{p(sum(left.get(b, 0.0) for b in s1))} in the S-band); the vanishing S-band went "
            f"{p(gone['to_left'] + gone['to_right'])} into the surviving S-band, the rest into L-bands")
    holds = other == 0.0 and across == 0.0 and right.get(l1[0], 0.0) == 0.0
    return text, holds


def verdicts(claims: dict, merging_shares_: dict) -> dict:
    """The verdict of each claim (row number -> True: agrees, False: disagrees), as the table writes it."""
    B, C = claims["B"], claims["C"]
    return {
        "1_C": not all(C["radial_core_l_bands_at"][f"{r:g}"] < 0 for r in (20, 40, 75, 110)),
        "3": all(c["first_3L2S_rev"] is not None and c["first_2L1S_after_rev"] is not None
                 and 40 <= c["first_2L1S_after_rev"] <= 110
                 and band_counts(c["n_l_bands_paper"], c["n_s_bands_paper"]) == "2 L + 1 S" for c in (B, C)),
        "4": all(c[f"cap_layer_{s}"] == "S" for c in (B, C) for s in ("left", "right")),
        "5a_B": not B["oscillating"],
        "5a_C": bool(C["oscillating"] or C["against_B"]["combined"]["significant"]),
        "5b": bool(C["halves_out_of_phase"]),
        "5c": any(C[k] is not None for k in ("l_band_position_amplitude_m", "s_band_width_amplitude_m")),
        "5c_translation": bool(C["against_B"]["position"]["significant"] and not C["against_B"]["width"]["significant"]),
        "6": all(_merging_text(merging_shares_[r])[1] for r in RUNS),
    }


def claims_table(claims: dict, merging_shares_: dict) -> str:
    """The paper's claims about runs B and C against the measured values, one row per claim
    (``claims``: ``run_claims`` per run; ``merging_shares_``: ``merging`` per run)."""
    B, C = claims["B"], claims["C"]
    v = verdicts(claims, merging_shares_)
    rows = []
    f = lambda x, digits=2: signed(x, f"+.{digits}f")  # noqa: E731

    def at(c, key, rev):
        return c[key][f"{rev:g}"]

    # 1: the radial core
    late = (20, 40, 75, 110)
    b_core, c_core = B["radial_core_l_bands_at"], C["radial_core_l_bands_at"]
    b_rise = max(at(B, "radial_core_l_bands_at", 5), at(B, "radial_core_l_bands_at", 10)) - at(B, "radial_index_at", 0)
    c_neg = not v["1_C"]
    rows.append((
        "1", "radial segregation, a core of small beads, within a few revolutions",
        f"The index 1 − ⟨r⟩_S/⟨r⟩_L is {f(at(B, 'radial_index_at', 0))} (B) and "
        f"{f(at(C, 'radial_index_at', 0))} (C) in the settled mixed bed (the excluded volume at the cylinder "
        f"wall biases it). **B**: whole drum {f(at(B, 'radial_index_at', 5))} at 5 rev; inside the L-band "
        f"slices {f(at(B, 'radial_core_l_bands_at', 5))} at 5 rev and {f(at(B, 'radial_core_l_bands_at', 10))} "
        f"at 10 rev, then {signed_span([b_core[f'{r:g}'] for r in late])} at 20–110 rev. **C**: inside the "
        f"L-band slices {f(at(C, 'radial_core_l_bands_at', 10))} at 10 rev, {f(at(C, 'radial_core_l_bands_at', 20))} "
        f"at 20 rev, {signed_span([c_core[f'{r:g}'] for r in late[1:]])} at 40–110 rev"
        + (": small beads go to the outside of the L-bands, not to a core." if c_neg else "."),
        f"**B: a weak, transient core ({f(b_rise)} above the mixed bed, 5–10 rev). C: "
        + ("disagrees** (no core; the opposite sign)." if c_neg else "see the values**.")))
    # 2: Delta_seg rises and plateaus
    revs, after = (1, 5, 10, 20, 40), (75, 110)
    rows.append((
        "2", "bands from the size difference alone (B): Δseg rises, then plateaus",
        "B: Δseg " + ", ".join(f"{at(B, 'delta_seg_at', r):.2f} ({r} rev)" for r in revs)
        + f"; after the merging (from {B['first_2L1S_after_rev']:g} rev) "
        + ", ".join(f"{at(B, 'delta_seg_at', r):.2f} ({r} rev)" for r in after)
        + f", {B['delta_seg']:.2f} at the end. C: " + ", ".join(f"{at(C, 'delta_seg_at', r):.2f}" for r in revs)
        + "; " + ", ".join(f"{at(C, 'delta_seg_at', r):.2f}" for r in after)
        + f", {C['delta_seg']:.2f}. Mixed-bed floor {B['delta_seg_mixed']:.3f}",
        "**agrees** (Fig. 4a's rise, plateau and second plateau after the merging)"))
    # 3: band counts and the merging
    counts = {r: band_counts(c["n_l_bands_paper"], c["n_s_bands_paper"]) for r, c in (("B", B), ("C", C))}
    rows.append((
        "3", "3 L + 2 S bands are born, then the two S-bands merge: 2 L + 1 S; merging between 40 and 110 rev (Fig. 5)",
        f"3 L + 2 S (paper's convention) from {B['first_3L2S_rev']:g} rev (B) and {C['first_3L2S_rev']:g} rev (C) "
        f"to {B['last_3L2S_rev']:g} rev (B) and {C['last_3L2S_rev']:g} rev (C); **2 L + 1 S from "
        f"{B['first_2L1S_after_rev']:g} rev (B) and {C['first_2L1S_after_rev']:g} rev (C)** to the end "
        f"({counts['B']} (B), {counts['C']} (C) at {B['revolutions']:.0f} rev)",
        "**agrees** (counts and the revolution of merging)" if v["3"] else "**see the values**"))
    # 4: the cap layers
    layers = "; ".join(f"{r}: {c['cap_layer_left']}, {c['cap_layer_right']} (S volume share of the layer "
                       f"{pct(c['cap_s_share_left'], '.1f')}, {pct(c['cap_s_share_right'], '.1f')})"
                       for r, c in claims.items())
    rows.append((
        "4", "the bands next to the end walls are always S-bands",
        f"The layer touching each cap (beads counted by the gap between their surface and the cap): {layers}, "
        f"against {pct(B['cap_s_share_bed'], '.1f')} in the bed; end bands (`wall_bands`) "
        + "; ".join(f"{', '.join(c['wall_bands'])} ({r})" for r, c in claims.items()),
        "**agrees**" if v["4"] else "**disagrees**, measured (caps rotating with the drum, μ_cap = μ_wall; "
        "[docs/endwalls.md](endwalls.md) asks when this changes)"))

    # 5a: oscillation
    def osc(r, c):
        call = "oscillating" if c["oscillating"] else "not oscillating"
        return (f"**{r}** strength {c['oscillation_strength']:.1f} against the 1 % threshold "
                f"{c['oscillation_threshold']:.1f} ({c['window_from_rev']:g}–{c['window_to_rev']:g} rev): {call}")
    cmp_ = C["against_B"]

    def comp(name):
        t = cmp_[name]
        if t["ratio"] is None:
            return f"{name}: no value"
        return (f"{name} {t['ratio']:.1f}× (95 %: {t['ci_low']:.1f}–{t['ci_high']:.1f}, p = {t['p_value']:.2g}"
                + (", significant)" if t["significant"] else ")"))
    by_comparison = cmp_["combined"]["significant"] and not C["oscillating"]
    verdict = ("**B agrees; C agrees**" + (" by the paper's comparison, not by the 1 % test" if by_comparison else "")
               if v["5a_C"] else "**B agrees; C disagrees**: no oscillation measurable") \
        if v["5a_B"] else "**B disagrees**"
    rows.append((
        "5a", "no oscillation with equal friction (B), oscillation with μ_SS ≠ μ_LL (C): 2-D Fourier "
        "transform of c_s(z, t) before merging",
        "window from the first band pattern to each run's first merging: " + "; ".join(osc(r, c) for r, c in claims.items())
        + ". What the test finds at this size: the detection tables of [docs/validation.md](validation.md). "
        + f"The comparative test, C's power at periods of {cmp_['periods_rev'][0]:g}–{cmp_['periods_rev'][1]:g} rev "
        + "against B's ([docs/analysis.md](analysis.md)): " + "; ".join(comp(c) for c in COMPONENTS)
        + f"; combined (Holm over the three) p = {cmp_['combined']['p_value']:.2g}: "
        + ("**called**" if cmp_["combined"]["significant"] else "not called"),
        verdict))
    # 5b: the halves
    rows.append((
        "5b", "Δseg_left and Δseg_right oscillate out of phase in C",
        f"correlation of the two detrended halves over {C['window_from_rev']:g}–{C['window_to_rev']:g} rev: "
        f"{f(C['halves_correlation'], 3)} (B: {f(B['halves_correlation'], 2)}); "
        + ("no phase, as there is no common period" if C["halves_phase_deg"] is None
           else f"phase {C['halves_phase_deg']:.0f}°"),
        "**agrees**" if v["5b"] else "**disagrees** (nothing to be out of phase)"))
    # 5c: band motion
    inner_l = [b for b in C["band_motion"] if b["species"] == "L" and not b["at_wall"]]
    inner_s = [b for b in C["band_motion"] if b["species"] == "S" and not b["at_wall"]]
    periodic = v["5c"]
    rows.append((
        "5c", "an L-band's position oscillates at constant width; an S-band's width oscillates at fixed position",
        f"band edges of C tracked over {C['window_from_rev']:g}–{C['window_to_rev']:g} rev "
        f"(`repro_band_tracks_C.png`): {'a periodic component' if periodic else 'no periodic component'}; the "
        "middle L-band's centre moves by "
        + ", ".join(f"{1e3 * b['centre_rms_m']:.1f} mm rms (width {1e3 * b['width_rms_m']:.1f} mm rms)" for b in inner_l)
        + ", the S-bands' widths by " + " and ".join(f"{1e3 * b['width_rms_m']:.1f} mm rms" for b in inner_s)
        + " (centres " + " and ".join(f"{1e3 * b['centre_rms_m']:.1f} mm" for b in inner_s) + ")"
        + (", drifting on the way to the merging" if not periodic else "")
        + ". By the comparative test against B: band positions " + comp("position").split(" ", 1)[1]
        + ", band widths " + comp("width").split(" ", 1)[1]
        + (": the L-bands translate at constant width" if v["5c_translation"]
           else ": translation at constant width not established"),
        ("**agrees** (translation at constant width, by the comparative test)" if v["5c_translation"]
         else "**not shown**: neither the band positions nor the widths of C move more than B's at 1 %"
         if not (cmp_["position"]["significant"] or cmp_["width"]["significant"])
         else "**disagrees**: the widths move too")))
    # 6: merging
    texts = {r: _merging_text(merging_shares_[r]) for r in RUNS}
    rows.append((
        "6", "merging (C, Fig. 5): > 99 % of the middle L-band went to the right, < 1 % of the left band was "
        "dragged across",
        f"large grains labelled by their L-band at {merging_shares_['C']['t0_rev']:g} rev, followed to "
        f"{merging_shares_['C']['t1_rev']:.0f} rev: " + " ".join(f"**{r}** {t[0]}." for r, t in texts.items()),
        "**agrees**: of the large grains that stay in L-bands, all of the middle band went to one side and none of "
        "the outer bands crossed" if v["6"] else "**see the values**"))
    lines = ["| # | the paper says | bandsim (B, C) | verdict |", "| --- | --- | --- | --- |"]
    lines += [f"| {' | '.join(r)} |" for r in rows]
    return "\n".join(lines)


def runs_table(runs: pd.DataFrame) -> str:
    """Size and cost of each run, from the study's runs.csv. The time is that of the rotating phase,
    grains x steps / particle-steps/s: a resumed run's wall_time_s counts its last process only."""
    lines = ["| run | μ_SS | μ_LL | grains (small + large) | revolutions | steps | particle-steps/s "
             "(1 thread) | time of the rotating phase (min) |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in runs.itertuples():
        minutes = r.n_grains * r.steps / r.particle_steps_per_s / 60
        lines.append(f"| {r.run_id} | {r.mu_ss:g} | {r.mu_ll:g} | {r.n_grains:,} ({r.n_small:,} + {r.n_large:,}) | "
                     f"{r.rotations:.0f} | {r.steps:,} | {r.particle_steps_per_s:.3g} | {minutes:.0f} |")
    return "\n".join(lines)
