"""A stand-in for the engine that tests a study end to end in minutes: run files from a known phase map.

With ``synthetic_engine:`` in a study file, rule simulate writes each run's cs.nc from a phase map
instead of running the DEM (docs/study.md, "Adaptive studies"), in the run-file schema
(docs/schema.md, through bandsim.synthetic):

* bands: ``band_counts[i]`` alternating bands (L at both ends: every count is the same in the
  paper's convention and in full) of nearly equal widths (+-``width_jitter`` of a band), where
  ``band_steps[i-1] <= l < band_steps[i]`` (m): the counts step at the lengths l* = band_steps;
* oscillation below c*(l): a run of contrast mu_SS/mu_LL below c*(l) has one interior S-band
  whose width oscillates (period ``period_rev``, random phase), with an amplitude per edge of
  ``amplitude_m`` x min(1, ln(c*/c) / ``fade_log_contrast``): it fades to nothing at c*, so that
  cells near the boundary are hard to call, as real ones are;
  c*(l) is log-linear in l through the two points ``c_star`` ([[l_1, c*_1], [l_2, c*_2]], constant
  beyond them);
* counts per slice: Poisson around the band pattern, ``n_small`` small and n_small / 8 large beads,
  slices of ``slice_width`` (m), ``revolutions`` sampled every ``sample_every_rev``.

Each run's draws depend only on its seed, length and contrast. Units: SI (m), revolutions.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from .. import synthetic as syn
from ..atomic import writing
from ..params import RunConfig

DEFAULTS = dict(c_star=[[0.2, 0.4], [0.4, 0.8]], band_steps=[0.27, 0.34], band_counts=[3, 5, 7], n_small=4000,
                slice_width=0.005, revolutions=40.0, sample_every_rev=0.25, amplitude_m=0.003, period_rev=5.0,
                fade_log_contrast=0.2, width_jitter=0.1)


def phase_map(spec: dict | None) -> dict:
    """The phase map: ``spec`` over DEFAULTS; ValueError naming a key out of range."""
    m = {**DEFAULTS, **(spec or {})}
    if len(m["band_counts"]) != len(m["band_steps"]) + 1:
        raise ValueError(f"synthetic_engine.band_counts: {m['band_counts']} needs one count more than band_steps "
                         f"({m['band_steps']})")
    if any(int(n) % 2 == 0 or int(n) < 1 for n in m["band_counts"]):
        raise ValueError(f"synthetic_engine.band_counts: {m['band_counts']}; allowed: odd counts >= 1 (L at both ends)")
    return m


def c_star(drum_length: float, m: dict) -> float:
    """c*(l): log-linear in l between the two points of ``c_star``, constant beyond them."""
    (l1, c1), (l2, c2) = m["c_star"]
    x = min(max((drum_length - l1) / (l2 - l1), 0.0), 1.0)
    return float(c1 * (c2 / c1) ** x)


def band_count(drum_length: float, m: dict) -> int:
    """The map's band count at length l (m)."""
    return int(m["band_counts"][int(np.searchsorted(np.asarray(m["band_steps"], float), drum_length, side="right"))])


def oscillates(drum_length: float, contrast: float, m: dict) -> bool:
    return bool(contrast < c_star(drum_length, m))


def amplitude(drum_length: float, contrast: float, m: dict) -> float:
    """The oscillating edges' amplitude (m): amplitude_m x min(1, ln(c*/c) / fade_log_contrast), 0 from c* up."""
    if not oscillates(drum_length, contrast, m):
        return 0.0
    fade = float(m["fade_log_contrast"])
    x = math.log(c_star(drum_length, m) / contrast) / fade if fade > 0 else 1.0
    return float(m["amplitude_m"]) * min(1.0, x)


def synthetic_dataset(config: dict, m: dict):
    """The run Dataset of a run config (drum_length, mu_ss, mu_ll, seed) on phase map ``m``."""
    cfg = RunConfig.from_dict(config)
    length, contrast, seed = float(cfg.drum_length), float(cfg.mu_ss) / float(cfg.mu_ll), int(cfg.seed)
    rng = np.random.default_rng([seed, int(round(length * 1e4)), int(round(contrast * 1e4))])
    size = syn.Size("synthetic", int(m["n_small"]), max(8, int(round(length / m["slice_width"]))),
                    float(m["revolutions"]), float(m["sample_every_rev"]), length)
    n = band_count(length, m)
    widths = np.full(n, length / n) * (1.0 + m["width_jitter"] * rng.uniform(-1, 1, n))
    bounds = np.concatenate([[0.0], np.cumsum(widths / widths.sum() * length)])
    rot = size.rotation
    bounds_t = np.tile(bounds, (rot.size, 1))
    if oscillates(length, contrast, m) and n >= 3:
        b = int(rng.choice(syn.interior_bands(bounds, False, "S")))
        d = syn.edge_motion(rng, rot, float(m["period_rev"]), amplitude(length, contrast, m))
        bounds_t[:, b] -= d
        bounds_t[:, b + 1] += d
    cover = syn.s_cover(bounds_t, size.edges, s_first=False)
    cs, cl = syn.counts_from_cover(cover, size.n_small, size.n_small // 8, rng=rng)
    return syn.make_dataset(cs, cl, rot, drum_length=length, rotation_rate=float(cfg.rotation_rate),
                            n_small=size.n_small, n_large=size.n_small // 8, mu_ss=float(cfg.mu_ss),
                            mu_ll=float(cfg.mu_ll), seed=seed)


def run_synthetic(config_path, out_path, spec: dict | None) -> int:
    """Rule simulate's stand-in: the run's config.yaml -> cs.nc from the phase map (atomic). Exit 0."""
    from .jobs import ENDED, STARTED, _now

    print(f"{STARTED} {_now()}\nsynthetic engine (a stand-in for the DEM: phase map {spec})", flush=True)
    t0 = time.perf_counter()
    ds = synthetic_dataset(RunConfig.from_yaml(config_path).to_dict(), phase_map(spec))
    ds.attrs["wall_time_s"] = time.perf_counter() - t0
    with writing(Path(out_path)) as tmp:
        ds.to_netcdf(tmp)
    print(f"wrote {out_path}\n{ENDED} {_now()}, exit status 0", flush=True)
    return 0


def fixed_grid_runs(lengths, contrasts, n_seeds: int) -> int:
    """Runs of the fixed grid ``lengths`` x ``contrasts`` x ``n_seeds`` (the comparison of docs/study.md)."""
    return len(lengths) * len(contrasts) * int(n_seeds)


def refined(values, finest_step: float, log: bool) -> list[float]:
    """``values``' span at a uniform step no coarser than ``finest_step`` (in ln for ``log``)."""
    lo, hi = min(values), max(values)
    span = math.log(hi / lo) if log else hi - lo
    n = max(1, int(math.ceil(span / finest_step - 1e-9)))
    if log:
        return [lo * (hi / lo) ** (i / n) for i in range(n + 1)]
    return [lo + (hi - lo) * i / n for i in range(n + 1)]


# ---- an adaptive study in one process (the measurements of docs/study.md and the tests) --------
def light_metrics(ds, m: dict) -> dict:
    """What the adaptive planner reads of a run, without the full analysis: the band power of the
    partial segregation functions at 2-10 rev over the whole record (the synthetic fields are
    stationary) and the map's band count (L at both ends: (n - 1) / 2 S-bands)."""
    from ..analysis.spectra import halves_band_variance

    length = float(ds.attrs["drum_length"])
    n = band_count(length, m)
    out = halves_band_variance(ds, None, bands=((2.0, 10.0),))
    return dict(out, n_s_bands_paper=(n - 1) // 2, n_l_bands_paper=(n + 1) // 2, n_s_bands=(n - 1) // 2,
                n_l_bands=(n + 1) // 2)


def run_adaptive(st, metrics_fn=None, run_dir=None) -> dict:
    """An adaptive Study ``st`` run round by round in this process on the synthetic engine, with
    the workflow's own functions (start_round, cell_table, plan_round): {plans, table (the cell
    table after the last round with runs), metrics (run id -> metrics)}. ``metrics_fn(ds)``: the
    per-run analysis (default bandsim.analysis.analyze_dataset). ``run_dir``: a folder to keep
    the run files in, and then the calls of the study-wide test that reads them (as the
    workflow's cell table); None: the test on the metrics' band powers."""
    from . import adaptive as ad
    from .design import axes_run

    if metrics_fn is None:
        from ..analysis import analyze_dataset as metrics_fn
    s, m = ad.settings(st.spec), phase_map(st.spec.get("synthetic_engine"))
    cost, _ = ad.run_cost(st)
    plans, metrics, files = [ad.start_round(st.spec)], {}, {}
    while True:
        for r in plans[-1]["runs"]:
            if r["run_id"] not in metrics:
                run = axes_run(st.spec, {"drum_length": r["drum_length"], "contrast": r["contrast"]}, r["seed"])
                ds = synthetic_dataset(run.config, m)
                metrics[r["run_id"]] = dict(metrics_fn(ds), axes=run.axes, run_id=run.id)
                if run_dir is not None:
                    files[run.id] = Path(run_dir) / f"{run.id}.nc"
                    ds.to_netcdf(files[run.id])
        table = ad.cell_table(list(metrics.values()), s["call_level"], ad.band_suffix(st),
                              files if run_dir is not None else None)
        plan = ad.plan_round(table, plans, s, cost, len(plans))
        plans.append(plan)
        if plan["stop"]:
            return dict(plans=plans, table=ad.decision_table(table, s, plans), metrics=metrics)


def assess(result: dict, st) -> dict:
    """Where an adaptive study on the synthetic engine put its boundaries, against the map's.

    Oscillation: per length with a boundary (``oscillation_boundary``), the estimate sqrt(c_lo
    c_hi) against c*(l), as |ln(estimate / c*)|, and whether c* lies inside [c_lo, c_hi]; lengths
    whose calls do not change once are counted apart. Bands: each boundary between counts, its
    narrowest bracket of each l*, its midpoint against l* (m). The finest steps reached (ln contrast, m), and the runs
    of the fixed grid over the starting grid's span at those steps with the starting seeds."""
    from . import adaptive as ad

    m = phase_map(st.spec.get("synthetic_engine"))
    table = result["table"]
    bound = ad.oscillation_boundary(table)
    osc = []
    for length, (lo, hi) in sorted(bound.items()):
        cs = c_star(length, m)
        osc.append(dict(drum_length=length, c_lo=lo, c_hi=hi, estimate=math.sqrt(lo * hi), c_star=cs,
                        log_error=abs(math.log(math.sqrt(lo * hi) / cs)), bracketed=bool(lo <= cs <= hi),
                        log_bracket=math.log(hi / lo)))
    bands = []
    found = ad.band_boundaries(table)
    for l_star in m["band_steps"]:  # the narrowest bracket of each l* (the controls' chain is refined)
        around = [(b - a, c, a, b, na, nb) for c, a, b, na, nb in found if a <= l_star <= b]
        if around:
            _, c, a, b, na, nb = min(around)
            bands.append(dict(l_star=l_star, contrast=c, l_lo=a, l_hi=b, bands=(na, nb), estimate=0.5 * (a + b),
                              error=abs(0.5 * (a + b) - l_star)))
    lengths = sorted(set(table["drum_length"]))
    contrasts = sorted(set(table["contrast"]))
    step_l = min(b - a for a, b in zip(lengths, lengths[1:]))
    step_c = min(math.log(b / a) for a, b in zip(contrasts, contrasts[1:]))
    s = ad.settings(st.spec)
    n0 = len(s["start_seeds"])
    fixed = fixed_grid_runs(refined(s["drum_lengths"], step_l, False), refined(s["contrasts"], step_c, True), n0)
    runs = sum(len(p["runs"]) for p in result["plans"])
    calls_wrong = int(sum((r.state == "called") != oscillates(r.drum_length, r.contrast, m)
                          for r in table.itertuples(index=False) if r.state in ("called", "not called")))
    false_calls = int(sum(r.state == "called" and not oscillates(r.drum_length, r.contrast, m)
                          for r in table.itertuples(index=False)))
    return dict(runs=runs, rounds=len(result["plans"]) - 1, stop=result["plans"][-1]["stop"]["reason"],
                finest_log_contrast_step=step_c, finest_length_step=step_l, fixed_grid_runs=fixed,
                run_ratio=runs / fixed, oscillation=osc, bands=bands,
                lengths_without_one_boundary=[l for l in lengths if l not in bound],
                cells=int(len(table)), decided_cells_called_wrong=calls_wrong, false_calls=false_calls,
                undecided_cells=int((table["state"] == "undecided").sum()))
