"""The README's reproduction section (runs B and C at full size): numbers and figures from the run
files, through bandsim.analysis only.

    python docs/data/reproduction.py [--runs results/runs] [--out docs]

Reads B/cs.nc and C/cs.nc under --runs (the study's files, with particle snapshots: the merging
analysis and the grain figures need them; docs/data/reproduce/ holds copies without snapshots,
enough for everything else). The oscillation tests run over each run's own window before its
first merging (``pre_merging_window``). Writes docs/data/reproduce/claims.json (every number the README
quotes) and the figures docs/figures/repro_*.png.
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
