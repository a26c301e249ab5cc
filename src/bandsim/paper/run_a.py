"""Run A of the paper (52,000 grains, 160 cm, every mu = 0.5): its claims, measured, and their rows.

What the paper says of run A (Figs. 1 and 2, and the merging section), one row each:

* A1: the final state holds 5 L-bands and 4 S-bands (the paper's count: the S-layers at the
  end caps are not counted, docs/analysis.md);
* A2: the bands next to the end walls are S-bands;
* A3: in the final state the bands are pure: the radial core has disappeared;
* A4: Δseg grows steadily until a plateau, and the transition is sharp (the evolution freezes);
* A5: the death of the radial core coincides with that arrest;
* A6: in a merging event an S-band away from the walls splits and feeds both neighbouring
  S-bands, while the L-band that vanishes goes to one neighbour only.

``a_claims(ds)`` measures A4 and A5 from c_s(z, t) and the radial profiles, the rest through
``analyze_dataset``; ``merging_events(ds)`` follows the grains between consecutive snapshots
(A6). The thresholds that turn a series into a revolution are the module constants below:
stated here, used by the rows, never tuned to a run.

A partial record (complete = 0: a run stopped before its last revolution, or ``bandsim record`` of a
run still going) is judged as far as it goes: A1-A3 describe the state at its last sample ("so far"),
and A4-A5, which need the plateau at the run's end, cannot be judged from it.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..analysis import (analyze_dataset, band_count_timeline, delta_seg_series, merging_shares, radial_core_series,
                        run_parameters)
from ..analysis.merging import has_snapshots
from .text import band_counts, pct, signed

SMOOTH_REV = 5.0  # rev: running mean of Delta_seg(t) and of the core index before reading times off them
PLATEAU_TAIL = 0.2  # the plateau is the median of Delta_seg over this last share of the run
ARREST_SHARE = 0.9  # the arrest: Delta_seg stays above this share of its rise from then on
HALF_SHARE = 0.5  # the half-rise, for the sharpness of the transition
SHARP = 0.5  # A4: sharp below this (between a linear rise with a corner, 0.44, and an exponential, 0.70)
CORE_FORMED = 0.02  # a core index (1 - <r>_S/<r>_L in the L-band slices) below this never was a core
CORE_DEAD_SHARE = 0.1  # the core is dead once its index stays below this share of its peak
COINCIDE_REV = 10.0  # A5: the two revolutions coincide within max(this, COINCIDE_SHARE x the arrest)
COINCIDE_SHARE = 0.1
SPLIT_SHARE = 0.1  # A6: an S-band feeds a side when at least this share of its grains go there
ONE_SIDE_SHARE = 0.9  # A6: an L-band goes to one side when this share of its L-grains go there
PATTERN = (5, 4)  # A1: n_l, n_s (the paper's count)


def _smooth(rotation, values, width_rev: float = SMOOTH_REV) -> np.ndarray:
    rot = np.asarray(rotation, float)
    step = float(np.median(np.diff(rot))) if rot.size > 1 else 1.0
    n = max(1, int(round(width_rev / step)))
    return pd.Series(np.asarray(values, float)).rolling(n, center=True, min_periods=1).mean().to_numpy()


def _stays_from(rotation, ok) -> float | None:
    """First revolution from which ``ok`` holds at every later sample; None when it never does."""
    ok = np.asarray(ok, bool)
    if not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return float(np.asarray(rotation, float)[bad[-1] + 1 if bad.size else 0])


def growth_arrest(rotation, delta_seg) -> dict:
    """The arrest of Delta_seg's growth (rev): the first revolution from which the smoothed Delta_seg
    stays above ARREST_SHARE of its rise (from its first value to the plateau, the median of the
    last PLATEAU_TAIL of the run); the half-rise (first reach of HALF_SHARE of the rise); the
    sharpness, (arrest - half-rise) / arrest: 0.44 for a Delta_seg that rises linearly and stops at
    a corner (the paper's sharp transition), 0.70 for an exponential approach to the plateau; the
    rows call it sharp below SHARP."""
    rot = np.asarray(rotation, float)
    smooth = _smooth(rot, delta_seg)
    tail = rot >= rot.max() - PLATEAU_TAIL * (rot.max() - rot.min())
    plateau, start = float(np.median(np.asarray(delta_seg, float)[tail])), float(smooth[0])
    rise = plateau - start
    if not rise > 0:
        return dict(plateau=plateau, start=start, arrest_rev=None, half_rise_rev=None, sharpness=None)
    arrest = _stays_from(rot, smooth >= start + ARREST_SHARE * rise)
    half = rot[np.argmax(smooth >= start + HALF_SHARE * rise)] if np.any(smooth >= start + HALF_SHARE * rise) else None
    sharp = (arrest - float(half)) / arrest if arrest and half is not None else None
    return dict(plateau=plateau, start=start, arrest_rev=arrest,
                half_rise_rev=None if half is None else float(half), sharpness=sharp)


def core_death(rotation, core_index) -> dict:
    """The radial core's life in the L-band slices: its peak (of the smoothed index) and the
    revolution of the peak, and its death, the first revolution after the peak from which the
    smoothed index stays below CORE_DEAD_SHARE of the peak (an L-band with no small bead, NaN,
    counts as no core). ``formed`` is False when the peak is below CORE_FORMED: no core to die."""
    rot = np.asarray(rotation, float)
    index = np.nan_to_num(np.asarray(core_index, float), nan=0.0)
    smooth = _smooth(rot, index)
    k = int(np.argmax(smooth))
    peak = float(smooth[k])
    if not peak >= CORE_FORMED:
        return dict(peak=peak, peak_rev=float(rot[k]), formed=False, death_rev=None, final=float(smooth[-1]))
    after = rot >= rot[k]
    death = _stays_from(rot[after], smooth[after] < CORE_DEAD_SHARE * peak)
    return dict(peak=peak, peak_rev=float(rot[k]), formed=True, death_rev=death, final=float(smooth[-1]))


def coincide(arrest_rev, death_rev) -> bool | None:
    """A5: whether the core's death and Delta_seg's arrest coincide (module constants); None when
    either is missing."""
    if arrest_rev is None or death_rev is None:
        return None
    return abs(death_rev - arrest_rev) <= max(COINCIDE_REV, COINCIDE_SHARE * arrest_rev)


def merging_events(ds) -> list[dict]:
    """The grains' moves between each pair of consecutive snapshots where the band count falls
    (``merging_shares``): per event the snapshots' revolutions, the S-bands that vanished with
    their shares to the left and right S-bands and whether they lay away from the walls, the
    L-bands that vanished with the share of their grains that went to one side."""
    if not has_snapshots(ds):
        return []
    revs = sorted(float(r) for r in ds["snapshot_rotation"].values)
    events = []
    for t0, t1 in zip(revs[:-1], revs[1:], strict=True):
        try:
            m = merging_shares(ds, t0, t1)
        except ValueError:  # a mixed bed at t0 (the first snapshots): nothing to follow
            continue
        if len(m["bands_t1"]) >= len(m["bands_t0"]):
            continue
        n0 = len(m["bands_t0"])
        s_gone = [dict(band=d["band"], n_grains=d["n_grains"], to_left=d["to_left"], to_right=d["to_right"],
                       interior=0 < d["band"] < n0 - 1,
                       feeds_both=d["to_left"] >= SPLIT_SHARE and d["to_right"] >= SPLIT_SHARE)
                  for d in m["S"]["disappeared"]]
        l_gone = []
        for d in m["L"]["disappeared"]:
            in_l = d["to_left"] + d["to_right"]
            side = max(d["to_left"], d["to_right"]) / in_l if in_l > 0 else None
            l_gone.append(dict(band=d["band"], n_grains=d["n_grains"], to_left=d["to_left"], to_right=d["to_right"],
                               one_side_share=side, one_side=side is not None and side >= ONE_SIDE_SHARE))
        events.append(dict(t0_rev=m["t0_rev"], t1_rev=m["t1_rev"], bands_t0=n0, bands_t1=len(m["bands_t1"]),
                           s_vanished=s_gone, l_vanished=l_gone))
    return events


def a_claims(ds) -> dict:
    """Everything the rows of run A quote (module docstring), JSON-serialisable."""
    m = analyze_dataset(ds)
    counts = band_count_timeline(ds)
    series = delta_seg_series(ds)
    core = radial_core_series(ds)
    arrest = growth_arrest(series.rotation, series.delta_seg)
    life = (core_death(core.rotation, core.core_l_bands) if len(core)
            else dict(peak=None, peak_rev=None, formed=None, death_rev=None, final=None))
    hit = counts[(counts.n_l_paper == PATTERN[0]) & (counts.n_s_paper == PATTERN[1])]
    planned = run_parameters(ds.attrs).get("revolutions")
    return dict(
        revolutions=float(ds.rotation.max()), engine_digest=ds.attrs.get("engine_digest"),
        complete=bool(int(ds.attrs.get("complete", 1))),
        revolutions_planned=None if planned is None else float(planned),
        n_grains=int(ds.attrs.get("n_grains", 0)),
        n_l_bands_paper=int(m["n_l_bands_paper"]), n_s_bands_paper=int(m["n_s_bands_paper"]),
        first_pattern_rev=float(hit.rotation.iloc[0]) if len(hit) else None,
        counts_timeline=[[float(r.rotation), int(r.n_l_paper), int(r.n_s_paper)] for r in counts.itertuples()],
        cap_layer_left=m["cap_layer_left"], cap_layer_right=m["cap_layer_right"], wall_bands=list(m["wall_bands"]),
        delta_seg=float(m["delta_seg"]), growth=arrest, core=life,
        s_share_l_bands_final=(float(np.nanmean(core.s_share_l_bands.to_numpy(float)[-10:])) if len(core) else None),
        coincide=coincide(arrest["arrest_rev"], life["death_rev"]),
        merging=merging_events(ds),
    )


def verdicts(a: dict) -> dict:
    """Row -> True (agrees), False (disagrees) or None (cannot be judged from this file)."""
    events = a["merging"] or []  # None: no snapshots, and no kept events
    s_interior = [s for e in events for s in e["s_vanished"] if s["interior"]]
    l_gone = [x for e in events for x in e["l_vanished"] if x["one_side_share"] is not None]
    whole = a.get("complete", True)  # A4 and A5 read the plateau at the run's end
    return {
        "A1": (a["n_l_bands_paper"], a["n_s_bands_paper"]) == PATTERN,
        "A2": a["cap_layer_left"] == "S" and a["cap_layer_right"] == "S",
        "A3": None if a["core"]["formed"] is None else (not a["core"]["formed"] or a["core"]["death_rev"] is not None),
        "A4": None if not whole or a["growth"]["arrest_rev"] is None else bool(a["growth"]["sharpness"] is not None
                                                                 and a["growth"]["sharpness"] < SHARP),
        "A5": a["coincide"] if whole else None,
        "A6": (None if not (s_interior or l_gone) else
               any(s["feeds_both"] for s in s_interior) and all(x["one_side"] for x in l_gone)),
    }


def figures_of(ds, a: dict, figures) -> None:
    """Run A's space-time plot (paper Fig. 1a) and Δseg(t) (paper Fig. 2) in ``figures``."""
    from pathlib import Path

    from ..plots import plot_delta_seg, plot_spacetime

    span = f"0-{a['revolutions']:.0f} rev" + (f" of {a['revolutions_planned']:.0f}" if not a["complete"] else "")
    plot_spacetime(ds, Path(figures) / "repro_spacetime_A.png",
                   title=f"Run A (160 cm, every μ = 0.5), {span}: c_s(z, t)")
    plot_delta_seg(delta_seg_series(ds), Path(figures) / "repro_delta_seg_A.png", title=f"Run A: Δseg, {span}")


def _verdict(v, so_far: bool = False) -> str:
    if v is None:
        return "**cannot be judged** from this file"
    return ("**agrees**" if v else "**disagrees**") + (" so far" if so_far else "")


def claims_table(a: dict) -> str:
    """The paper's claims about run A against ``a`` (``a_claims``), one row per claim."""
    v = verdicts(a)
    g, c = a["growth"], a["core"]
    partial = not a.get("complete", True)
    so_far = lambda row: _verdict(v[row], so_far=partial)  # noqa: E731
    rev = lambda x: "never" if x is None else f"{x:.0f} rev"  # noqa: E731
    rows = [
        ("A1", "the final state: 5 L-bands and 4 S-bands",
         f"{band_counts(a['n_l_bands_paper'], a['n_s_bands_paper'])} at {a['revolutions']:.0f} rev (paper's count); "
         f"5 L + 4 S first at {rev(a['first_pattern_rev'])}", so_far("A1")),
        ("A2", "the bands next to the end walls are S-bands",
         f"the layer at each cap: {a['cap_layer_left']}, {a['cap_layer_right']}; end bands {', '.join(a['wall_bands'])}",
         so_far("A2")),
        ("A3", "in the final state the bands are pure: the radial core has disappeared",
         ("no radial data in the file" if c["formed"] is None else
          f"core index in the L-band slices: peak {signed(c['peak'], '+.3f')} at {rev(c['peak_rev'])}, "
          f"{signed(c['final'], '+.3f')} at the end; " + ("it never formed" if not c["formed"] else
                                                         f"dead (below {pct(CORE_DEAD_SHARE, '.0f')} of its peak) "
                                                         f"from {rev(c['death_rev'])}")
          + (f"; S volume share in the L-band slices at the end {pct(a['s_share_l_bands_final'], '.2g')}"
             if a["s_share_l_bands_final"] is not None else "")),
         so_far("A3")),
        ("A4", "Δseg grows steadily, then plateaus, with a sharp transition (Fig. 2)",
         f"Δseg from {g['start']:.2f} to a plateau of {g['plateau']:.2f}; half the rise at {rev(g['half_rise_rev'])}, "
         f"{pct(ARREST_SHARE, '.0f')} of it for good from {rev(g['arrest_rev'])}"
         + ("" if g["sharpness"] is None else f" (sharpness (arrest − half) / arrest = {g['sharpness']:.2f}; "
                                               f"below {SHARP:g} is called sharp)"),
         _verdict(v["A4"])),
        ("A5", "the death of the radial core coincides with the arrest of the evolution",
         f"core dead from {rev(c['death_rev'])}, Δseg arrested from {rev(g['arrest_rev'])} (they coincide within "
         f"max({COINCIDE_REV:g} rev, {pct(COINCIDE_SHARE, '.0f')} of the arrest))", _verdict(v["A5"])),
        ("A6", "merging: an S-band splits and feeds both neighbours; the vanishing L-band joins one neighbour",
         "; ".join(f"{e['t0_rev']:.0f}–{e['t1_rev']:.0f} rev, {e['bands_t0']} → {e['bands_t1']} bands: "
                   + ", ".join(f"S-band {s['band']} {pct(s['to_left'], '.0f')} left / {pct(s['to_right'], '.0f')} right"
                               + ("" if s["interior"] else " (at a wall)") for s in e["s_vanished"])
                   + "".join(f", L-band {x['band']} {pct(x['one_side_share'], '.0f')} to one side"
                             for x in e["l_vanished"] if x["one_side_share"] is not None)
                   for e in a["merging"] or []) or ("no particle snapshots in the file" if a["merging"] is None
                                                    else "no merging between snapshots"),
         _verdict(v["A6"])),
    ]
    lines = []
    if partial:
        planned = a.get("revolutions_planned")
        lines += [f"A partial record (complete = 0): the run stopped at {a['revolutions']:.1f} rev"
                  + ("" if planned is None else f" of {planned:.0f}")
                  + ". A1-A3 give the state at that revolution, not the final state; A4 and A5 need the "
                  "plateau at the run's end.", ""]
    lines += ["| # | the paper says | bandsim (A) | verdict |", "| --- | --- | --- | --- |"]
    lines += [f"| {' | '.join(r)} |" for r in rows]
    return "\n".join(lines)
