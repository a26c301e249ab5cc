"""The reproduction of runs B and C at full size (docs/reproduction.md): numbers and figures from the
run files, through bandsim.analysis only, and the doc's tables from those numbers.

    python docs/data/reproduction.py [--runs results/runs] [--out docs]

Reads B/cs.nc and C/cs.nc under --runs (the study's files, with particle snapshots: the merging
analysis and the grain figures need them; docs/data/reproduce/ holds copies without snapshots,
enough for everything else). The oscillation tests run over each run's own window before its
first merging (``pre_merging_window``). Writes docs/data/reproduce/claims.json (every number docs/reproduction.md
quotes), merging_B.json, merging_C.json and the figures docs/figures/repro_*.png. ``doc_tables``
renders the doc's tables from those files and runs.csv (docs/data/tables.py writes and checks them).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from bandsim.analysis import (analyze_dataset, band_count_timeline, band_tracks, delta_seg_series, merging_shares,
                              pre_merging_window, radial_core_series)
from bandsim.analysis.merging import has_snapshots
from bandsim.plots import plot_band_tracks, plot_drum_side, plot_large_by_band, plot_spacetime

def first_pattern(counts: pd.DataFrame, n_l: int, n_s: int, after: float = 0.0):
    """First revolution (window centre) from which the paper-convention count is n_l L + n_s S."""
    hit = counts[(counts.rotation >= after) & (counts.n_l_paper == n_l) & (counts.n_s_paper == n_s)]
    return float(hit.rotation.iloc[0]) if len(hit) else None


def last_pattern(counts: pd.DataFrame, n_l: int, n_s: int):
    hit = counts[(counts.n_l_paper == n_l) & (counts.n_s_paper == n_s)]
    return float(hit.rotation.iloc[-1]) if len(hit) else None


def _plot_series(frames: dict, column_sets, path, ylabel: str, title: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    for label, (df, col) in column_sets.items():
        ax.plot(df["rotation"], df[col], label=label, lw=0.8)
    ax.set_xlabel("drum revolutions since rotation started (rev)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ---- the doc's tables, from claims.json, merging_*.json and runs.csv (no run file needed) ----------


def _f(x: float, digits: int = 2) -> str:
    """A signed number with a true minus sign, as the doc writes it."""
    return f"{x:+.{digits}f}".replace("-", "−")


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def _span(values, digits: int = 2) -> str:
    lo, hi = min(values), max(values)
    return _f(lo, digits) if round(lo, digits) == round(hi, digits) else f"{_f(lo, digits)} to {_f(hi, digits)}"


def _counts_text(c: dict) -> str:
    return f"{c['n_l_bands_paper']} L + {c['n_s_bands_paper']} S"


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
    text = (f"the middle band went {side} ({_pct(max(to_l, to_r))} into the final {side} L-band, "
            f"{_pct(other)} to the other one, {_pct(to_s)} ended in the S-band); of the left band "
            f"{_pct(across)} reached the right L-band ({_pct(left.get(l1[0], 0.0))} stayed, "
            f"{_pct(sum(left.get(b, 0.0) for b in s1))} in the S-band); the vanishing S-band went "
            f"{_pct(gone['to_left'] + gone['to_right'])} into the surviving S-band, the rest into L-bands")
    holds = other == 0.0 and across == 0.0 and right.get(l1[0], 0.0) == 0.0
    return text, holds


def claims_table(claims: dict, merging: dict) -> str:
    """The paper's claims about runs B and C against the measured values, one row per claim."""
    B, C = claims["B"], claims["C"]
    rows = []

    def at(c, key, rev):
        return c[key][f"{rev:g}"]

    # 1: the radial core
    late = (20, 40, 75, 110)
    b_core, c_core = B["radial_core_l_bands_at"], C["radial_core_l_bands_at"]
    b_rise = max(at(B, "radial_core_l_bands_at", 5), at(B, "radial_core_l_bands_at", 10)) - at(B, "radial_index_at", 0)
    c_neg = all(c_core[f"{r:g}"] < 0 for r in late)
    rows.append((
        "1", "radial segregation, a core of small beads, within a few revolutions",
        f"The index 1 − ⟨r⟩_S/⟨r⟩_L is {_f(at(B, 'radial_index_at', 0))} (B) and "
        f"{_f(at(C, 'radial_index_at', 0))} (C) in the settled mixed bed (the excluded volume at the cylinder "
        f"wall biases it). **B**: whole drum {_f(at(B, 'radial_index_at', 5))} at 5 rev; inside the L-band "
        f"slices {_f(at(B, 'radial_core_l_bands_at', 5))} at 5 rev and {_f(at(B, 'radial_core_l_bands_at', 10))} "
        f"at 10 rev, then {_span([b_core[f'{r:g}'] for r in late])} at 20–110 rev. **C**: inside the "
        f"L-band slices {_f(at(C, 'radial_core_l_bands_at', 10))} at 10 rev, {_f(at(C, 'radial_core_l_bands_at', 20))} "
        f"at 20 rev, {_span([c_core[f'{r:g}'] for r in late[1:]])} at 40–110 rev"
        + (": small beads go to the outside of the L-bands, not to a core." if c_neg else "."),
        f"**B: a weak, transient core ({_f(b_rise)} above the mixed bed, 5–10 rev). C: "
        + ("disagrees** (no core; the opposite sign)." if c_neg else "see the values**.")))
    # 2: Delta_seg rises and plateaus
    revs = (1, 5, 10, 20, 40)
    after = (75, 110)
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
    agree3 = all(c["first_3L2S_rev"] is not None and c["first_2L1S_after_rev"] is not None
                 and 40 <= c["first_2L1S_after_rev"] <= 110 and _counts_text(c) == "2 L + 1 S" for c in (B, C))
    rows.append((
        "3", "3 L + 2 S bands are born, then the two S-bands merge: 2 L + 1 S; merging between 40 and 110 rev (Fig. 5)",
        f"3 L + 2 S (paper's convention) from {B['first_3L2S_rev']:g} rev (B) and {C['first_3L2S_rev']:g} rev (C) "
        f"to {B['last_3L2S_rev']:g} rev (B) and {C['last_3L2S_rev']:g} rev (C); **2 L + 1 S from "
        f"{B['first_2L1S_after_rev']:g} rev (B) and {C['first_2L1S_after_rev']:g} rev (C)** to the end "
        f"({_counts_text(B)} (B), {_counts_text(C)} (C) at {B['revolutions']:.0f} rev)",
        "**agrees** (counts and the revolution of merging)" if agree3 else "**see the values**"))
    # 4: the cap layers
    s_caps = all(c[f"cap_layer_{s}"] == "S" for c in (B, C) for s in ("left", "right"))
    layers = "; ".join(f"{r}: {c['cap_layer_left']}, {c['cap_layer_right']} (S volume share of the layer "
                       f"{_pct(c['cap_s_share_left'])}, {_pct(c['cap_s_share_right'])})" for r, c in claims.items())
    rows.append((
        "4", "the bands next to the end walls are always S-bands",
        f"The layer touching each cap (beads counted by the gap between their surface and the cap): {layers}, "
        f"against {_pct(B['cap_s_share_bed'])} in the bed; end bands (`wall_bands`) "
        + "; ".join(f"{', '.join(c['wall_bands'])} ({r})" for r, c in claims.items()),
        "**agrees**" if s_caps else "**disagrees**, measured (caps rotating with the drum, μ_cap = μ_wall; "
        "[docs/endwalls.md](endwalls.md) asks when this changes)"))
    # 5a: oscillation
    def osc(r, c):
        call = "oscillating" if c["oscillating"] else "not oscillating"
        return (f"**{r}** strength {c['oscillation_strength']:.1f} against the 1 % threshold "
                f"{c['oscillation_threshold']:.1f} ({c['window_from_rev']:g}–{c['window_to_rev']:g} rev): {call}")
    verdict = ("**B agrees; C agrees**" if C["oscillating"] else "**B agrees; C disagrees**: no oscillation measurable") \
        if not B["oscillating"] else "**B disagrees**"
    rows.append((
        "5a", "no oscillation with equal friction (B), oscillation with μ_SS ≠ μ_LL (C): 2-D Fourier "
        "transform of c_s(z, t) before merging",
        "window from 10 rev to each run's first merging: " + "; ".join(osc(r, c) for r, c in claims.items())
        + ". What the test finds at this size: the detection tables of [docs/analysis.md](analysis.md).",
        verdict))
    # 5b: the halves
    rows.append((
        "5b", "Δseg_left and Δseg_right oscillate out of phase in C",
        f"correlation of the two detrended halves over {C['window_from_rev']:g}–{C['window_to_rev']:g} rev: "
        f"{_f(C['halves_correlation'], 3)} (B: {_f(B['halves_correlation'], 2)}); "
        + ("no phase, as there is no common period" if C["halves_phase_deg"] is None
           else f"phase {C['halves_phase_deg']:.0f}°"),
        "**disagrees** (nothing to be out of phase)" if not C["halves_out_of_phase"] else "**agrees**"))
    # 5c: band motion
    inner_l = [b for b in C["band_motion"] if b["species"] == "L" and not b["at_wall"]]
    inner_s = [b for b in C["band_motion"] if b["species"] == "S" and not b["at_wall"]]
    periodic = any(C[k] is not None for k in ("l_band_position_amplitude_m", "s_band_width_amplitude_m"))
    rows.append((
        "5c", "an L-band's position oscillates at constant width; an S-band's width oscillates at fixed position",
        f"band edges of C tracked over {C['window_from_rev']:g}–{C['window_to_rev']:g} rev "
        f"(`repro_band_tracks_C.png`): {'a periodic component' if periodic else 'no periodic component'}; the "
        "middle L-band's centre moves by "
        + ", ".join(f"{1e3 * b['centre_rms_m']:.1f} mm rms (width {1e3 * b['width_rms_m']:.1f} mm rms)" for b in inner_l)
        + ", the S-bands' widths by " + " and ".join(f"{1e3 * b['width_rms_m']:.1f} mm rms" for b in inner_s)
        + " (centres " + " and ".join(f"{1e3 * b['centre_rms_m']:.1f} mm" for b in inner_s) + ")"
        + (", drifting on the way to the merging" if not periodic else ""),
        "**disagrees** (drift toward the merging, no oscillation)" if not periodic else "**see the values**"))
    # 6: merging
    texts = {r: _merging_text(merging[r]) for r in ("B", "C")}
    rows.append((
        "6", "merging (C, Fig. 5): > 99 % of the middle L-band went to the right, < 1 % of the left band was "
        "dragged across",
        f"large grains labelled by their L-band at {C['merging_t0_rev']:g} rev, followed to "
        f"{C['revolutions']:.0f} rev: " + " ".join(f"**{r}** {t[0]}." for r, t in texts.items()),
        "**agrees**: of the large grains that stay in L-bands, all of the middle band went to one side and none of "
        "the outer bands crossed" if all(t[1] for t in texts.values()) else "**see the values**"))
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


def doc_tables(folder: Path) -> dict:
    """The tables of docs/reproduction.md from docs/data/reproduce (``folder``)."""
    claims = json.loads((folder / "claims.json").read_text())
    merging = {r: json.loads((folder / f"merging_{r}.json").read_text()) for r in ("B", "C")}
    return {"claims": claims_table(claims, merging), "runs": runs_table(pd.read_csv(folder / "runs.csv"))}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", default="results/runs", help="folder with B/cs.nc and C/cs.nc")
    p.add_argument("--out", default="docs", help="docs folder (figures/ and data/reproduce/ below it)")
    p.add_argument("--window-c", type=float, nargs=2, default=None, metavar=("FROM", "TO"),
                   help="oscillation window of run C (rev); default: the run's own window before its first merging "
                        "(bandsim.analysis.pre_merging_window)")
    args = p.parse_args(argv)
    out = Path(args.out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    (out / "data" / "reproduce").mkdir(parents=True, exist_ok=True)
    ds = {r: xr.open_dataset(Path(args.runs) / r / "cs.nc").load() for r in ("B", "C")}
    claims = {}
    counts = {r: band_count_timeline(d) for r, d in ds.items()}
    series = {r: delta_seg_series(d) for r, d in ds.items()}
    core = {r: radial_core_series(d) for r, d in ds.items()}
    for r, d in ds.items():
        c = counts[r]
        birth = first_pattern(c, 3, 2)
        merged = first_pattern(c, 2, 1, after=birth or 0.0)
        claims[r] = dict(
            revolutions=float(d.rotation.max()), engine_digest=d.attrs.get("engine_digest"),
            wall_time_s=float(d.attrs.get("wall_time_s", np.nan)),
            first_3L2S_rev=birth, last_3L2S_rev=last_pattern(c, 3, 2), first_2L1S_after_rev=merged,
            counts_timeline=[(float(row.rotation), int(row.n_l_paper), int(row.n_s_paper))
                             for row in c.itertuples()],
        )
    for r, d in ds.items():
        window = tuple(args.window_c) if (r == "C" and args.window_c) else pre_merging_window(d)
        m = analyze_dataset(d, window=window)
        claims[r].update({k: m[k] for k in (
            "delta_seg", "delta_seg_mixed", "band_state", "n_s_bands", "n_l_bands", "n_s_bands_paper",
            "n_l_bands_paper", "wall_bands", "cap_layer_left", "cap_layer_right", "cap_s_share_left",
            "cap_s_share_right", "cap_s_share_bed", "radial_segregation", "radial_core_l_bands", "oscillating",
            "oscillation_period_rotations", "oscillation_strength", "oscillation_threshold", "window_from_rev",
            "window_to_rev", "halves_correlation", "halves_phase_deg", "halves_out_of_phase",
            "l_band_position_amplitude_m", "l_band_width_amplitude_m", "s_band_position_amplitude_m",
            "s_band_width_amplitude_m")})
        claims[r]["band_motion"] = m["band_motion"]
        s = series[r]
        rot = s.rotation.to_numpy()
        claims[r]["delta_seg_at"] = {f"{x:g}": float(np.interp(x, rot, s.delta_seg)) for x in (1, 2, 5, 10, 20, 40, 75, 110, 150)
                                     if x <= rot.max()}
        k = core[r]
        if len(k):
            claims[r]["radial_core_l_bands_at"] = {f"{x:g}": float(np.interp(x, k.rotation, k.core_l_bands))
                                                   for x in (1, 2, 5, 10, 20, 40, 75, 110, 150) if x <= k.rotation.max()}
        rad = d["radial_segregation"].to_series()
        claims[r]["radial_index_at"] = {f"{x:g}": float(np.interp(x, d.rotation.values, rad.values))
                                        for x in (0, 1, 2, 5, 10, 40) if x <= float(d.rotation.max())}
        plot_spacetime(d, out / "figures" / f"repro_spacetime_{r}.png",
                       title=f"run {r}: small beads per slice c_s(z, t) (paper Fig. 3)")
        tracks, _ = band_tracks(d, window=window)
        if len(tracks):
            plot_band_tracks(tracks, out / "figures" / f"repro_band_tracks_{r}.png",
                             title=f"run {r}: band edges, {window[0]:g}-{window[1]:g} rev")
    _plot_series(series, {f"run {r}": (series[r], "delta_seg") for r in ds},
                 out / "figures" / "repro_delta_seg.png", "Δseg (dimensionless)",
                 "segregation function of runs B and C (paper Fig. 4a)")
    _plot_series(series, {f"C, {h} half": (series["C"], f"delta_seg_{h}_paper") for h in ("left", "right")},
                 out / "figures" / "repro_delta_seg_halves_C.png", "Δseg_left, Δseg_right (paper's 1/l; dimensionless)",
                 "partial segregation functions of run C (paper Fig. 4b)")
    frames = {}
    for r in ds:
        if len(core[r]):
            frames[f"run {r}: in L-band slices"] = (core[r], "core_l_bands")
        frames[f"run {r}: whole drum"] = (ds[r]["radial_segregation"].to_dataframe().reset_index()
                                          .assign(rotation=ds[r].rotation.values), "radial_segregation")
    _plot_series(None, frames, out / "figures" / "repro_radial.png", "1 − ⟨r⟩_S/⟨r⟩_L (dimensionless)",
                 "radial segregation: core of small beads")
    for r, d in ds.items():
        if not has_snapshots(d):
            continue
        t0 = 40.0 if float(d.rotation.max()) >= 40 else float(d.rotation.max()) / 2
        shares = merging_shares(d, t0)
        claims[r]["merging_t0_rev"] = t0
        claims[r]["merging"] = shares
        (out / "data" / "reproduce" / f"merging_{r}.json").write_text(json.dumps(shares, indent=2) + "\n")
        snaps = d["snapshot_rotation"].values
        chosen = [float(snaps[np.argmin(np.abs(snaps - x))]) for x in (40.0, 75.0, 110.0) if x <= snaps.max()]
        plot_large_by_band(d, out / "figures" / f"repro_large_by_band_{r}.png", t0, snapshots=chosen,
                           title=f"run {r}: large grains coloured by their L-band at {t0:g} rev (paper Fig. 5a)")
        plot_drum_side(d, out / "figures" / f"repro_side_{r}.png",
                       title=f"run {r} seen from the side, last snapshot (paper Fig. 1b)")
    (out / "data" / "reproduce" / "claims.json").write_text(json.dumps(claims, indent=2, default=float) + "\n")
    print(json.dumps({r: {k: v for k, v in c.items() if k not in ("counts_timeline", "band_motion", "merging")}
                      for r, c in claims.items()}, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
