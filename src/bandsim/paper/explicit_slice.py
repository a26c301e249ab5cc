"""Physics or chatter (docs/reproduction.md): run C's friction in a 10 cm slice of the paper's drum
with the explicit law at t_c/30 and t_c/100 and the implicit solve at t_c/10 (config/explicit_slice.yaml).

Per run, the measures of ``bandsim.paper.experiments.run_measures``: the window before the first
merging, the partial Delta_seg halves' band-limited variance, correlation and phase, the radial
index in the L-band slices (5-10 and 10-40 rev), the cap layers; the halves' correlation with an
approximate standard error ((1 - r^2) / sqrt(nu), nu the Welch degrees of freedom of the halves'
variance at periods of 2-10 rev). Between runs, the comparative test (``comparative_oscillation``,
one run against one: its error is each estimate's own sampling error) of the halves' power,
explicit t_c/30 and t_c/100 each against the implicit run, over their common window. For the
radial index, the standard error of its 10-40 rev mean from the series' integrated
autocorrelation time. An effect of the explicit law at t_c/30 (beyond two standard errors from
the implicit run) is called numerical when less than half of it is left at t_c/100
(``remaining`` = (x_100 - x_implicit) / (x_30 - x_implicit)). The cross-section maps of the radial
core need the runs' particle snapshots; they are kept as core_map_<run>.nc. ``slice_table`` and
``doc_values`` render docs/reproduction.md's table "slice" and its values (slice.json).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import xarray as xr

from ..analysis import comparative_oscillation, core_map, halves_band_variance, radial_core_series
from ..analysis.comparative import common_window
from ..analysis.merging import has_snapshots
from ..atomic import write_text
from .experiments import core_map_index, find_run, finite, keep_core_map, open_run, run_measures
from .text import signed

# run id (config/explicit_slice.yaml) -> the friction law and time step
RUNS = {"explicit_ndt30": "explicit, t_c/30", "explicit_ndt100": "explicit, t_c/100",
        "implicit_ndt10": "implicit, t_c/10"}
REFERENCE = "implicit_ndt10"
PERIODS = ((2.0, 5.0), (2.0, 10.0))  # rev
CORE_AT = (5.0, 20.0, 40.0)  # rev
LATE = (10.0, 40.0)  # rev: the radial index's later window


def integrated_time(x) -> float:
    """Integrated autocorrelation time of a series, in samples: 1 + 2 sum of its autocorrelation
    up to the first lag where it turns negative (Sokal's window), so that the variance of the
    mean is var(x) tau / N."""
    x = np.asarray(x, float) - np.mean(x)
    n = x.size
    f = np.fft.rfft(x, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n]
    acf = acf / acf[0]
    stop = int(np.argmax(acf < 0)) if (acf < 0).any() else n
    return float(1.0 + 2.0 * acf[1:stop].sum())


def core_late(ds, window=LATE) -> dict:
    """Mean radial index in the L-band slices over ``window`` (rev) and its standard error. The
    index swings with each revolution and wanders over several: its means over each whole
    revolution are taken first, and the error of their mean is sqrt(var tau / N), tau their
    integrated autocorrelation time (in revolutions)."""
    s = radial_core_series(ds)
    rot, core = s["rotation"].to_numpy(float), s["core_l_bands"].to_numpy(float)
    starts = np.arange(window[0], window[1] - 0.5)
    x = np.array([np.nanmean(core[(rot >= a) & (rot < a + 1.0)]) for a in starts])
    x = x[np.isfinite(x)]
    tau = integrated_time(x)
    return dict(core_late_mean=finite(x.mean()), core_late_se=finite(x.std(ddof=1) * math.sqrt(tau / x.size)),
                core_late_tau_rev=finite(tau), core_late_window=[float(window[0]), float(window[1])])


def correlation_error(ds, measures: dict) -> dict:
    """Approximate standard error of the halves' band-limited correlation r over the run's window:
    (1 - r^2) / sqrt(nu), nu the degrees of freedom of the halves' variance at periods of 2-10 rev
    (Welch: the number of independent samples the band holds)."""
    nu = halves_band_variance(ds, tuple(measures["window"]), bands=((2.0, 10.0),))["delta_seg_halves_variance_dof_2_10rev"]
    r = measures["halves_correlation"]
    return dict(halves_dof_2_10rev=float(nu), halves_correlation_se=finite((1.0 - r * r) / math.sqrt(nu)))


def pair(run_ds, reference_ds) -> dict:
    """Comparative test of the halves' band power of ``run_ds`` against ``reference_ds``."""
    window = tuple(float(w) for w in common_window([run_ds, reference_ds]))
    out = dict(window=list(window))
    for periods in PERIODS:
        res = comparative_oscillation([run_ds], [reference_ds], window, periods)
        out[f"{periods[0]:g}-{periods[1]:g}"] = dict(
            ratio=res["ratio"], ci_low=res["ci_low"], ci_high=res["ci_high"], p_value=res["p_value"],
            threshold=res["threshold"], log_ratio=res["log_ratio"], standard_error=res["standard_error"])
    return out


def remaining(x30, x100, x_ref, se30) -> dict:
    """How much of the t_c/30 effect (x30 - x_ref) is left at t_c/100, and whether there is an
    effect to follow (beyond two standard errors ``se30``)."""
    effect = x30 - x_ref
    has_effect = bool(abs(effect) > 2.0 * se30)
    frac = (x100 - x_ref) / effect if effect != 0 else float("nan")
    verdict = ("no effect at t_c/30 beyond 2 standard errors" if not has_effect else
               "fades: numerical" if frac < 0.5 else "persists")
    return dict(effect=finite(effect), standard_error=finite(se30), z=finite(effect / se30), has_effect=has_effect,
                remaining=finite(frac), verdict=verdict)


def core_maps(folders, out: Path, figures: Path | None) -> None:
    """The cross-section maps of the runs whose files in ``folders`` hold snapshots, kept in ``out``."""
    for run, law in RUNS.items():
        path = find_run(run, folders)
        if path is None:
            continue
        with xr.open_dataset(path) as ds:
            if not has_snapshots(ds):
                continue
            ds = ds.load()
        keep_core_map(core_map(ds, at=CORE_AT), Path(out) / f"core_map_{run}.nc",
                      None if figures is None else figures / f"slice_core_map_{run}.png",
                      f"10 cm slice, C's friction, {law}: S volume share over the cross-section")


def figures_of(ds: dict, figures: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from ..plots import plot_spacetime_panels

    plot_spacetime_panels([(f"{r}: {law}", ds[r]) for r, law in RUNS.items()], figures / "slice_spacetime.png",
                          title="c_s(z, t), C's friction in a 10 cm slice of the paper's drum (3,263 grains)")
    fig = Figure(figsize=(7.5, 4.0), dpi=120)
    ax = fig.add_subplot()
    for run, law in RUNS.items():
        s = radial_core_series(ds[run])
        rot = s["rotation"].to_numpy(float)
        core = s["core_l_bands"].rolling(20, min_periods=5, center=True).mean().to_numpy(float)
        ax.plot(rot, core, lw=1.0, label=law)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("time (revolutions)")
    ax.set_ylabel("radial index 1 − ⟨r⟩_S/⟨r⟩_L in the L-band slices\n(dimensionless, 2-rev running mean)")
    ax.set_title("radial core against the friction law and its time step")
    ax.legend()
    fig.savefig(figures / "slice_core_index.png", bbox_inches="tight")


def compute(folders, out: Path, figures: Path | None = None) -> dict:
    """The slice's measures, pairs and verdicts from the run files in ``folders`` (module
    docstring); writes ``out``/slice.json (and the figures, unless None)."""
    ds = {r: open_run(r, folders) for r in RUNS}
    runs = {r: dict(run_measures(d), **core_late(d), solver=law) for (r, d), law in zip(ds.items(), RUNS.values())}
    for r, m in runs.items():
        m.update(correlation_error(ds[r], m))
    pairs = {r: pair(ds[r], ds[REFERENCE]) for r in RUNS if r != REFERENCE}
    a, b, ref = runs["explicit_ndt30"], runs["explicit_ndt100"], runs[REFERENCE]
    verdicts = {
        "core_10_40rev": remaining(a["core_late_mean"], b["core_late_mean"], ref["core_late_mean"],
                                   math.hypot(a["core_late_se"], ref["core_late_se"])),
    }
    verdicts["halves_correlation"] = remaining(a["halves_correlation"], b["halves_correlation"],
                                               ref["halves_correlation"],
                                               math.hypot(a["halves_correlation_se"], ref["halves_correlation_se"]))
    for band in ("2-5", "2-10"):
        p30, p100 = pairs["explicit_ndt30"][band], pairs["explicit_ndt100"][band]
        verdicts[f"power_{band}"] = remaining(p30["log_ratio"], p100["log_ratio"], 0.0, p30["standard_error"])
    measures = dict(runs=runs, pairs=pairs, verdicts=verdicts)
    folders = [Path(out), *map(Path, folders)]
    core_maps(folders[1:], out, figures)
    for run in RUNS:
        path = next((d / f"core_map_{run}.nc" for d in folders if (d / f"core_map_{run}.nc").exists()), None)
        if path is not None:
            runs[run]["core_map_index"] = core_map_index(path)
    if figures is not None:
        figures_of(ds, figures)
    write_text(Path(out) / "slice.json", json.dumps(measures, indent=1) + "\n")
    return measures


# ---- the table ----------------------------------------------------------------------------------
def _s(x, fmt="+.3f") -> str:
    return "-" if x is None else signed(x, fmt)


def _cell_verdict(v: dict, fmt: str = "+.3f") -> str:
    text = f"t_c/30 against implicit: {_s(v['effect'], fmt)} ({abs(v['z']):.1f} standard errors)"
    if not v["has_effect"]:
        return f"{text}: **{v['verdict']}**"
    return f"{text}; {100 * v['remaining']:.0f} % of it left at t_c/100: **{v['verdict']}**"


def slice_table(m: dict) -> str:
    runs, pairs, verdicts = m["runs"], m["pairs"], m["verdicts"]
    order = list(RUNS)
    head = ["measure"] + [f"{r} ({runs[r]['solver']}, {runs[r]['revolutions']:.0f} rev)" for r in order] + ["verdict"]

    def power(run, band):
        v = runs[run][f"halves_variance_{band.replace('-', '_')}rev"]
        cell = f"{1e4 * v:.2f} × 10⁻⁴"
        if run in pairs:
            p = pairs[run][band]
            cell += f"; {p['ratio']:.2f}× the implicit run's (95 %: {p['ci_low']:.2f}–{p['ci_high']:.2f})"
        return cell

    rows = [
        ["window before merging (rev)"] + [f"{runs[r]['window'][0]:.3g}–{runs[r]['window'][1]:.3g}" for r in order]
        + [""],
        ["radial index in the L-band slices, 5–10 rev (mixed bed)"]
        + [f"{_s(runs[r]['radial_core_l_bands_early'])} ({_s(runs[r]['radial_core_mixed_bed'])})" for r in order]
        + [""],
        [f"radial index in the L-band slices, {LATE[0]:g}–{LATE[1]:g} rev (± standard error; correlation time)"]
        + [f"{_s(runs[r]['core_late_mean'])} ± {runs[r]['core_late_se']:.3f} ({runs[r]['core_late_tau_rev']:.1f} rev)"
           for r in order]
        + [_cell_verdict(verdicts["core_10_40rev"])],
    ]
    for band in ("2-5", "2-10"):
        rows.append([f"Δseg halves' variance at periods of {band.replace('-', '–')} rev"]
                    + [power(r, band) for r in order] + [_cell_verdict(verdicts[f"power_{band}"], "+.2f").replace("t_c/30 against implicit: ", "t_c/30 against implicit, log ratio: ")])
    rows += [
        ["halves' correlation at periods of 2–10 rev (± approximate standard error; phase)"]
        + [f"{_s(runs[r]['halves_correlation'], '+.2f')} ± {runs[r]['halves_correlation_se']:.2f} "
           f"({_s(runs[r]['halves_phase_deg'], '.0f')}°)" for r in order]
        + [_cell_verdict(verdicts["halves_correlation"], "+.2f")],
        ["cap layers (S share)"]
        + [", ".join(f"{k} ({100 * s:.1f} % S)" for k, s in zip(runs[r]["cap_layers"], runs[r]["cap_s_shares"]))
           for r in order] + [""],
    ]
    lines = ["| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def doc_values(m: dict) -> dict:
    """The values the docs quote, from the record."""
    out = {}
    for run, r in m["runs"].items():
        out[f"slice.{run}.core_10_40rev"] = _s(r["core_late_mean"], "+.3f")
        out[f"slice.{run}.halves_correlation"] = _s(r["halves_correlation"], "+.2f")
    for run, p in m["pairs"].items():
        for band in ("2-5", "2-10"):
            out[f"slice.{run}.ratio_{band}"] = f"{p[band]['ratio']:.2f}"
    for key, v in m["verdicts"].items():
        out[f"slice.verdict.{key}"] = v["verdict"]
        out[f"slice.remaining.{key}"] = "-" if v["remaining"] is None else f"{100 * v['remaining']:.0f} %"
    return out
