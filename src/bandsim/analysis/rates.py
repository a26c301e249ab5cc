"""Measured error rates of the oscillation and band calls on generated fields (docs/analysis.md).

Monte Carlo with numpy only, at the sizes the study runs. Fields are space-time counts
cs(t, z) of small beads per slice built from a band pattern (band edges in m, species
alternating), a segregation contrast a(t) (0 mixed, 1 pure bands), a radial core (the share
of the S density left inside L-bands) and the excluded volume at the caps (a small bead's
centre lies in [R_S, l - R_S]); counts are Poisson draws around the expectation, independent
per sample unless said otherwise. The scenarios (``NULL_SCENARIOS``) are the non-oscillating
evolutions the criterion must not flag; ``oscillating_field`` adds a band oscillation of known
amplitude and period. ``benchmarks/analysis_rates.py`` prints the tables of docs/analysis.md.

This module generates its own fields; the tests build theirs independently (tests/synthetic.py).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from .bands import count_bands, mixed_expectation
from .caps import cap_layers
from .oscillation import detect_oscillation

__all__ = [
    "Size",
    "SIZES",
    "NULL_SCENARIOS",
    "CRITERIA",
    "random_pattern",
    "expected_counts",
    "draw_counts",
    "null_field",
    "oscillating_field",
    "false_positive_rates",
    "detection_rates",
    "min_detectable_amplitude",
    "false_band_rates",
    "band_count_accuracy",
    "cap_layer_rates",
    "markdown_table",
    "all_tables",
]

R_SMALL = 2.4e-3  # m, the paper's R_S
SLICE = 5e-3  # m, the study's slice width


@dataclass(frozen=True)
class Size:
    """A field size: small beads, slices of 5 mm (drum length = n_slices x 5 mm), revolutions
    (rev) and the sampling step (rev)."""

    name: str
    n_small: int
    n_slices: int
    n_rev: float
    step: float = 0.1

    @property
    def drum_length(self) -> float:
        return self.n_slices * SLICE

    @property
    def rotation(self) -> np.ndarray:
        return self.step * np.arange(int(round(self.n_rev / self.step)) + 1)

    def label(self) -> str:
        return (f"{self.n_small:,} S, l = {100 * self.drum_length:g} cm ({self.n_slices} slices), "
                f"{self.n_rev:g} rev every {self.step:g} rev")


# The default study's largest run (config/sweep.yaml: l = 20 cm, 2,175 small beads, 50 rev) and
# the paper's runs B/C (l = 40 cm, 12,996 grains = 11,552 small), each at 50 and 200 revolutions.
SIZES = {
    "default": Size("default", 2175, 40, 50.0),
    "default_200": Size("default_200", 2175, 40, 200.0),
    "paper_50": Size("paper_50", 11552, 80, 50.0),
    "paper": Size("paper", 11552, 80, 200.0),
}

# The criterion in use ("new"), the earlier one ("old": straight-line detrend, >= 2 cycles, any
# bin, floor fitted over the tested bins only) and the steps between them, so that the table shows
# what each ingredient does.
CRITERIA = {
    "new": dict(detrend="median", min_cycles=4, peak="local_max", floor_low=2),
    "median, 4 cycles, local max": dict(detrend="median", min_cycles=4, peak="local_max", floor_low=0),
    "median, 4 cycles": dict(detrend="median", min_cycles=4, peak="any", floor_low=0),
    "linear, 4 cycles": dict(detrend="linear", min_cycles=4, peak="any", floor_low=0),
    "old": dict(detrend="linear", min_cycles=2, peak="any", floor_low=0),
}


def _edges(size: Size) -> np.ndarray:
    return np.linspace(0.0, size.drum_length, size.n_slices + 1)


def random_pattern(rng, size: Size, n_bands=None, min_width_slices: int = 3):
    """(boundaries (n_bands + 1,) m, s_first) of a random alternating band pattern.

    n_bands from {3, 5} on up to 40 slices and {3, 5, 7} above, unless given. Equal volumes of
    S and L at equal packing: the S-bands together cover half the drum, the L-bands the other
    half, each band at least ``min_width_slices`` wide; edges anywhere inside slices.
    """
    if n_bands is None:
        n_bands = int(rng.choice([3, 5] if size.n_slices <= 40 else [3, 5, 7]))
    s_first = bool(rng.integers(0, 2))
    species = np.array([(b % 2 == 0) == s_first for b in range(n_bands)])
    half = 0.5 * size.drum_length
    w_min = min_width_slices * SLICE
    widths = np.empty(n_bands)
    for sp in (True, False):
        k = int(np.sum(species == sp))
        if k * w_min > half:
            raise ValueError(f"{n_bands} bands of >= {min_width_slices} slices do not fit {size.n_slices} slices")
        widths[species == sp] = w_min + (half - k * w_min) * rng.dirichlet(np.ones(k))
    bounds = np.concatenate([[0.0], np.cumsum(widths)])
    bounds[-1] = size.drum_length
    return bounds, s_first


def _s_cover(bounds_t, edges, s_first: bool) -> np.ndarray:
    """Fraction of each slice covered by S-bands, per sample (n_t, n_z)."""
    bounds_t = np.atleast_2d(bounds_t)
    lo_e, hi_e = edges[:-1][None, :], edges[1:][None, :]
    cover = np.zeros((bounds_t.shape[0], edges.size - 1))
    for b in range(0 if s_first else 1, bounds_t.shape[1] - 1, 2):
        lo, hi = bounds_t[:, b : b + 1], np.maximum(bounds_t[:, b + 1 : b + 2], bounds_t[:, b : b + 1])
        cover += np.clip(np.minimum(hi_e, hi) - np.maximum(lo_e, lo), 0.0, None)
    return cover / np.diff(edges)[None, :]


def expected_counts(size: Size, bounds_t, s_first: bool, contrast=1.0, core: float = 0.0) -> np.ndarray:
    """Expected small beads per slice (n_t, n_z): mixed (1 - a) plus banded a, excluded volume at
    the caps, normalised to n_small at every sample."""
    edges = _edges(size)
    cover = _s_cover(bounds_t, edges, s_first)
    banded = cover + core * (1.0 - cover)
    a = np.broadcast_to(np.asarray(contrast, dtype=float), (cover.shape[0],))[:, None]
    acc = np.clip(np.minimum(edges[1:], size.drum_length - R_SMALL) - np.maximum(edges[:-1], R_SMALL), 0, None)
    dens = ((1.0 - a) + a * banded) * (acc / np.diff(edges))[None, :]
    return size.n_small * dens / dens.sum(axis=1, keepdims=True)


def draw_counts(rng, expected, noise: str = "poisson", tau_rev: float = 1.0, step: float = 0.1) -> np.ndarray:
    """Counts around ``expected`` (n_t, n_z): "poisson" (independent per sample), "frozen" (one
    multinomial snapshot for every sample: a bed that does not rearrange) or "ar1" (Gaussian with
    the Poisson variance and an exponential time correlation of ``tau_rev`` revolutions)."""
    expected = np.asarray(expected, dtype=float)
    if noise == "poisson":
        return rng.poisson(expected)
    if noise == "frozen":
        total = int(round(expected[0].sum()))
        snap = rng.multinomial(total, expected[0] / expected[0].sum())
        return np.broadcast_to(snap, expected.shape).copy()
    if noise == "ar1":
        rho = np.exp(-step / tau_rev)
        e = np.empty_like(expected)
        e[0] = rng.standard_normal(expected.shape[1])
        kicks = rng.standard_normal(expected.shape) * np.sqrt(1.0 - rho**2)
        for i in range(1, expected.shape[0]):
            e[i] = rho * e[i - 1] + kicks[i]
        return np.clip(np.rint(expected + np.sqrt(expected) * e), 0, None)
    raise ValueError(f"noise = {noise!r}; allowed: 'poisson', 'frozen', 'ar1'")


def _interior(bounds, s_first: bool, species: str):
    """Indices b of interior bands [bounds[b], bounds[b+1]] of a species (any interior if none)."""
    n = bounds.size - 1
    sp = ["S" if (b % 2 == 0) == s_first else "L" for b in range(n)]
    inner = [b for b in range(1, n - 1) if sp[b] == species]
    return inner or list(range(1, n - 1))


# ---- the non-oscillating evolutions -----------------------------------------------------------
NULL_SCENARIOS = {
    "still": "still bands (radial core 0-0.5 of the S density inside L-bands)",
    "growing": "contrast rising over the whole record, a = 1 - exp(-t/tau), tau = 0.3-1 record",
    "plateauing": "contrast rising linearly to a sharp plateau at 30-80 % of the record (paper Fig. 2)",
    "stepped": "contrast jumping once (0.2-0.8 to 1) at 30-90 % of the record, within 0-10 % of it",
    "merging": "an interior S-band closing within 0.5 rev to half the record, from 30-80 % of it",
    "growth+merging": "growth to a plateau (10-40 %), then an S-band closing (50-80 %): runs B/C",
    "wandering": "every inner band edge doing a random walk (0.5 slice rms per 10 rev)",
    "correlated noise": "still bands with counting noise correlated over 1 rev (AR(1))",
}


def null_field(rng, size: Size, scenario: str):
    """(cs (n_t, n_z), rotation (n_t,)) of one non-oscillating field of ``scenario``."""
    rot = size.rotation
    t = rot / size.n_rev  # 0..1 over the record
    n_bands = None
    if scenario in ("merging", "growth+merging"):
        n_bands = 5 if size.n_slices <= 40 else int(rng.choice([5, 7]))
    bounds, s_first = random_pattern(rng, size, n_bands)
    bounds_t = np.tile(bounds, (rot.size, 1))
    contrast = np.ones(rot.size)
    core = 0.0
    noise = "poisson"
    if scenario == "still":
        core = rng.uniform(0.0, 0.5)
    elif scenario == "growing":
        contrast = 1.0 - np.exp(-t / rng.uniform(0.3, 1.0))
    elif scenario == "plateauing":
        contrast = np.minimum(1.0, t / rng.uniform(0.3, 0.8))
    elif scenario == "stepped":
        a1, t_s, d = rng.uniform(0.2, 0.8), rng.uniform(0.3, 0.9), rng.uniform(0.0, 0.1)
        contrast = a1 + (1.0 - a1) * np.clip((t - t_s) / max(d, 1e-9), 0.0, 1.0)
    elif scenario in ("merging", "growth+merging"):
        if scenario == "growth+merging":
            contrast = np.minimum(1.0, t / rng.uniform(0.1, 0.4))
            t_m = rng.uniform(0.5, 0.8) * size.n_rev
        else:
            t_m = rng.uniform(0.3, 0.8) * size.n_rev
        b = int(rng.choice(_interior(bounds, s_first, "S")))
        centre, half = 0.5 * (bounds[b] + bounds[b + 1]), 0.5 * (bounds[b + 1] - bounds[b])
        shrink = np.clip((rot - t_m) / rng.uniform(0.5, 0.5 * size.n_rev), 0.0, 1.0)
        bounds_t[:, b] = centre - half * (1.0 - shrink)
        bounds_t[:, b + 1] = centre + half * (1.0 - shrink)
    elif scenario == "wandering":
        sigma = 0.5 * SLICE * np.sqrt(size.step / 10.0)  # 0.5 slice rms after 10 rev
        walk = np.cumsum(rng.normal(0.0, sigma, size=(rot.size, bounds.size - 2)), axis=0)
        bounds_t[:, 1:-1] += walk
        bounds_t[:, 1:-1] = np.clip(bounds_t[:, 1:-1], 0.0, size.drum_length)
        bounds_t = np.sort(bounds_t, axis=1)
    elif scenario == "correlated noise":
        noise = "ar1"
    else:
        raise ValueError(f"scenario = {scenario!r}; allowed: {', '.join(NULL_SCENARIOS)}")
    exp = expected_counts(size, bounds_t, s_first, contrast, core)
    return draw_counts(rng, exp, noise, step=size.step), rot


def oscillating_field(rng, size: Size, amplitude_m: float, period_rev: float, kind: str = "position",
                      noise: str = "poisson"):
    """(cs, rotation) of still pure bands with one interior band oscillating.

    kind "position": both edges of an interior L-band move by amplitude_m sin(2 pi t / T + phi)
    (constant width); "width": the edges of an interior S-band move apart and together by
    amplitude_m each (width 2 amplitude_m peak to mean, fixed centre). Random pattern and phase.
    """
    rot = size.rotation
    bounds, s_first = random_pattern(rng, size)
    b = int(rng.choice(_interior(bounds, s_first, "L" if kind == "position" else "S")))
    d = amplitude_m * np.sin(2 * np.pi * rot / period_rev + rng.uniform(0, 2 * np.pi))
    bounds_t = np.tile(bounds, (rot.size, 1))
    if kind == "position":
        bounds_t[:, b] += d
        bounds_t[:, b + 1] += d
    elif kind == "width":
        bounds_t[:, b] -= d
        bounds_t[:, b + 1] += d
    else:
        raise ValueError(f"kind = {kind!r}; allowed: 'position', 'width'")
    exp = expected_counts(size, bounds_t, s_first)
    return draw_counts(rng, exp, noise, step=size.step), rot


# ---- Monte Carlo -------------------------------------------------------------------------------
def _streams(seed, n):
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(int(n))]


def _z(size: Size) -> np.ndarray:
    e = _edges(size)
    return 0.5 * (e[1:] + e[:-1])


def false_positive_rates(sizes, scenarios=None, n_trials: int = 200, seed: int = 1, criteria=None) -> list[dict]:
    """Rows (size, scenario, criterion, trials, flagged, rate) of null fields called oscillating."""
    rows = []
    z = None
    for size in sizes:
        z = _z(size)
        for k, scenario in enumerate(scenarios or NULL_SCENARIOS):
            flagged = {name: 0 for name in (criteria or CRITERIA)}
            worst = {name: 0.0 for name in flagged}
            for rng in _streams([seed, k, size.n_slices, int(size.n_rev)], n_trials):
                cs, rot = null_field(rng, size, scenario)
                for name in flagged:
                    res = detect_oscillation(cs, rot, z, **CRITERIA[name])
                    flagged[name] += res.oscillating
                    if res.strength is not None and res.threshold:
                        worst[name] = max(worst[name], res.strength / res.threshold)
            for name, n in flagged.items():
                rows.append(dict(size=size.name, scenario=scenario, criterion=name, trials=n_trials, flagged=n,
                                 rate=n / n_trials, worst=worst[name]))
    return rows


def detection_rates(size: Size, amplitudes_m, periods_rev, kinds=("position", "width"), n_trials: int = 50,
                    seed: int = 2, criterion: str = "new", noise: str = "poisson") -> list[dict]:
    """Rows (kind, amplitude_mm, period_rev, trials, detected, rate, period_ok): detected = called
    oscillating; period_ok = detected with the period within 10 %."""
    z = _z(size)
    rows = []
    for ki, kind in enumerate(kinds):
        for ai, amp in enumerate(amplitudes_m):
            for pi, period in enumerate(periods_rev):
                det = ok = 0
                for rng in _streams([seed, ki, ai, pi, size.n_slices, int(size.n_rev)], n_trials):
                    cs, rot = oscillating_field(rng, size, amp, period, kind, noise)
                    res = detect_oscillation(cs, rot, z, **CRITERIA[criterion])
                    det += res.oscillating
                    ok += bool(res.oscillating and abs(res.period_rotations / period - 1.0) <= 0.1)
                rows.append(dict(size=size.name, kind=kind, amplitude_mm=1e3 * amp, period_rev=period,
                                 trials=n_trials, detected=det, rate=det / n_trials, period_ok=ok / n_trials))
    return rows


def min_detectable_amplitude(size: Size, period_rev: float, kind: str = "position", target: float = 0.95,
                             n_trials: int = 100, seed: int = 3, lo_m: float = 2e-5, hi_m: float = 5e-3,
                             n_steps: int = 9) -> dict:
    """Smallest edge amplitude (m) detected in >= ``target`` of the trials, by bisection on a
    log scale (``n_steps`` halvings between lo_m and hi_m), each step with fresh trials."""
    z = _z(size)

    def rate(amp, k):
        hits = 0
        for rng in _streams([seed, k, int(1e6 * amp), size.n_slices], n_trials):
            cs, rot = oscillating_field(rng, size, amp, period_rev, kind)
            hits += detect_oscillation(cs, rot, z, **CRITERIA["new"]).oscillating
        return hits / n_trials

    lo, hi = np.log(lo_m), np.log(hi_m)
    rate_hi = rate(hi_m, n_steps + 1)
    if rate_hi < target:
        return dict(size=size.name, kind=kind, period_rev=period_rev, amplitude_mm=None, rate_at=rate_hi)
    last = rate_hi
    for k in range(n_steps):
        mid = 0.5 * (lo + hi)
        r = rate(float(np.exp(mid)), k)
        if r >= target:
            hi, last = mid, r
        else:
            lo = mid
    return dict(size=size.name, kind=kind, period_rev=period_rev, amplitude_mm=1e3 * float(np.exp(hi)),
                rate_at=last, trials=n_trials)


def _final_profile(cs, rot, last_fraction=0.1):
    mask = rot >= rot.max() - last_fraction * (rot.max() - rot.min())
    return cs[mask].mean(axis=0)


def false_band_rates(sizes, n_trials: int = 1000, seed: int = 4, noises=("frozen", "poisson")) -> list[dict]:
    """Rows (size, noise, trials, false, rate): mixed beds (excluded volume at the caps) reported
    with any band. "frozen": one snapshot (the final state is a single configuration, the worst
    case); "poisson": independent samples averaged over the final 10 %."""
    rows = []
    for size in sizes:
        z = _z(size)
        for ni, noise in enumerate(noises):
            n_false = 0
            for rng in _streams([seed, ni, size.n_slices, int(size.n_rev)], n_trials):
                exp = expected_counts(size, np.array([0.0, size.drum_length]), True, contrast=0.0)
                exp = np.repeat(exp, size.rotation.size if noise == "poisson" else 1, axis=0)
                rot = size.rotation if noise == "poisson" else np.zeros(1)
                prof = _final_profile(draw_counts(rng, exp, noise), rot)
                e, _ = mixed_expectation(z, size.drum_length, prof.sum(), R_SMALL)
                n_false += count_bands(prof, expected=e)["state"] != "mixed"
            rows.append(dict(size=size.name, noise=noise, trials=n_trials, false=n_false, rate=n_false / n_trials))
    return rows


def band_count_accuracy(sizes, contrasts=(1.0, 0.5, 0.3, 0.2, 0.1), n_trials: int = 300, seed: int = 5,
                        core: float = 0.0) -> list[dict]:
    """Rows (size, contrast, trials, exact, exact_paper, mixed): random patterns of 3-7 bands of
    >= 3 slices (one snapshot of Poisson counts); exact = (n_s_bands, n_l_bands) both right;
    exact_paper = the paper's convention right; mixed = called mixed."""
    rows = []
    for size in sizes:
        z = _z(size)
        for ci, a in enumerate(contrasts):
            exact = exact_p = mixed = 0
            for rng in _streams([seed, ci, size.n_slices], n_trials):
                bounds, s_first = random_pattern(rng, size)
                n = bounds.size - 1
                sp = ["S" if (b % 2 == 0) == s_first else "L" for b in range(n)]
                true_s, true_l = sp.count("S"), sp.count("L")
                true_sp = true_s - (sp[0] == "S") - (sp[-1] == "S")
                exp = expected_counts(size, bounds[None, :], s_first, contrast=a, core=core)
                prof = draw_counts(rng, exp, "poisson")[0].astype(float)
                e, _ = mixed_expectation(z, size.drum_length, prof.sum(), R_SMALL)
                res = count_bands(prof, expected=e)
                exact += (res["n_s_bands"], res["n_l_bands"]) == (true_s, true_l)
                exact_p += (res["n_s_bands_paper"], res["n_l_bands_paper"]) == (true_sp, true_l)
                mixed += res["state"] == "mixed"
            rows.append(dict(size=size.name, contrast=a, core=core, trials=n_trials, exact=exact / n_trials,
                             exact_paper=exact_p / n_trials, mixed=mixed / n_trials))
    return rows


# ---- tables ------------------------------------------------------------------------------------
def markdown_table(rows, columns, headers=None, formats=None) -> str:
    """A markdown table of ``rows`` (dicts) with the given columns."""
    headers = headers or columns
    formats = formats or {}
    out = ["| " + " | ".join(headers) + " |", "| " + " | ".join("---" for _ in columns) + " |"]
    for r in rows:
        cells = []
        for c in columns:
            v = r.get(c)
            cells.append("-" if v is None else formats.get(c, "{}").format(v))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def cap_layer_rates(n_contact=(20, 65, 175), fractions=None, n_samples: int = 50, hold: int = 5,
                    n_trials: int = 500, seed: int = 6) -> list[dict]:
    """Rows (n_contact, s_fraction, trials, S, L, mixed): calls of ``cap_layers`` on a cap whose
    contact layer holds on average n_contact beads per sample, a fraction s_fraction of them
    small (p = 8/9 is the mixed bed's), over n_samples final-state samples; each configuration
    held for ``hold`` consecutive samples (correlation in time), counts binomial per configuration."""
    import xarray as xr

    p = 8.0 / 9.0
    fractions = fractions or (p, 0.95, 1.0, 0.5, 0.0)
    rows = []
    gap = (np.arange(16) + 0.5) * R_SMALL / 4
    for ni, n_c in enumerate(n_contact):
        for fi, frac in enumerate(fractions):
            calls = {"S": 0, "L": 0, "mixed": 0}
            for rng in _streams([seed, ni, fi], n_trials):
                n_conf = -(-n_samples // hold)
                tot = rng.poisson(n_c, size=(n_conf, 2))
                small = rng.binomial(tot, frac)
                small = np.repeat(small, hold, axis=0)[:n_samples]
                large = np.repeat(tot, hold, axis=0)[:n_samples] - small
                cap_cs = np.zeros((n_samples, 2, 16), np.int32)
                cap_cl = np.zeros((n_samples, 2, 16), np.int32)
                cap_cs[:, :, 0], cap_cl[:, :, 0] = small, large
                dims = ("time", "cap", "gap")
                ds = xr.Dataset({"cap_cs": (dims, cap_cs), "cap_cl": (dims, cap_cl)},
                                coords={"gap": ("gap", gap), "cap": ("cap", [0, 1])},
                                attrs=dict(n_small=8000, n_large=1000, r_small=R_SMALL, r_large=2 * R_SMALL))
                calls[cap_layers(ds)["cap_layer_left"]] += 1
            rows.append(dict(n_contact=n_c, s_fraction=round(frac, 3), trials=n_trials, **{k: v / n_trials
                                                                                         for k, v in calls.items()}))
    return rows


def _oscillation_tables(n, seed, say, t0) -> list[str]:
    parts = []
    # every criterion at the default study's size and the paper's; the one in use at all four
    fp = []
    for size in SIZES.values():
        crit = list(CRITERIA) if size.name in ("default", "paper") else ["new"]
        fp += false_positive_rates([size], n_trials=n(200), seed=seed, criteria=crit)
    by = {}
    for r in fp:
        by.setdefault((r["scenario"], r["size"]), {})[r["criterion"]] = r
    fp_rows = []
    order = {name: i for i, name in enumerate(SIZES)}
    keys = sorted(by, key=lambda k: (list(NULL_SCENARIOS).index(k[0]), order.get(k[1], 99)))
    for scenario, size in keys:
        d = by[(scenario, size)]
        row = dict(scenario=scenario, size=size, trials=next(iter(d.values()))["trials"])
        for name, r in d.items():
            row[name] = f'{r["flagged"]} ({r["worst"]:.2f})'
        fp_rows.append(row)
    say(f"false positives: {time.perf_counter() - t0:.0f} s")
    parts.append("False-positive oscillation: fields called oscillating, for the criterion in use (new), the "
                 "earlier one (old) and the steps between; in brackets the largest strength over the trials "
                 "in units of the threshold K (1 = called oscillating)\n\n"
                 + markdown_table(fp_rows, ["scenario", "size", "trials"] + list(CRITERIA),
                                  ["null field", "size", "trials"] + [f"flagged: {c}" for c in CRITERIA]))
    grids = ((SIZES["default"], [2.5e-4, 5e-4, 7.5e-4, 1e-3, 1.5e-3, 2e-3, 3e-3], [1.0, 2.0, 5.0, 10.0]),
             (SIZES["paper"], [1e-4, 2e-4, 3e-4, 4e-4, 5e-4, 7.5e-4, 1e-3], [1.0, 5.0, 20.0, 40.0]))
    for size, amps, periods in grids:
        det = detection_rates(size, amps, periods, n_trials=n(50), seed=seed + 1)
        table = []
        for kind in ("position", "width"):
            for a in amps:
                row = {"kind": kind, "A (mm)": f"{1e3 * a:g}"}
                for p in periods:
                    r = next(x for x in det if x["kind"] == kind and x["period_rev"] == p
                             and abs(x["amplitude_mm"] - 1e3 * a) < 1e-9)
                    row[f"T = {p:g} rev"] = f'{100 * r["rate"]:.0f} % ({100 * r["period_ok"]:.0f} %)'
                table.append(row)
        cols = ["kind", "A (mm)"] + [f"T = {p:g} rev" for p in periods]
        say(f"detection rates, {size.name}: {time.perf_counter() - t0:.0f} s")
        parts.append(f"Detection rate, {size.label()} ({n(50)} trials per cell; in brackets: with the period "
                     f"within 10 %)\n\n" + markdown_table(table, cols))
    md = []
    for size, periods, kinds in ((SIZES["default"], (2.0, 5.0, 10.0), ("position", "width")),
                                 (replace(SIZES["default"], name="default, 0.25 rev", step=0.25), (2.0, 5.0, 10.0),
                                  ("position", "width")),
                                 (SIZES["paper"], (5.0, 20.0, 40.0), ("position",))):
        for p in periods:
            for kind in kinds:
                r = min_detectable_amplitude(size, p, kind, n_trials=n(100), seed=seed + 2)
                r["sampling"] = f"{size.step:g} rev"
                md.append(r)
    say(f"smallest amplitudes: {time.perf_counter() - t0:.0f} s")
    parts.append("Smallest edge amplitude detected in 95 % of trials (bisection, "
                 f"{n(100)} trials per step)\n\n"
                 + markdown_table(md, ["size", "sampling", "kind", "period_rev", "amplitude_mm", "rate_at"],
                                  ["size", "sampling", "kind", "period (rev)", "A_95 (mm)", "rate at A_95"],
                                  {"amplitude_mm": "{:.2f}", "rate_at": "{:.2f}"}))
    return parts


def _band_tables(n, seed, say, t0) -> list[str]:
    parts = []
    fb = false_band_rates([SIZES["default"], SIZES["paper"], replace(SIZES["default"], name="default_10cm",
                                                                     n_small=1088, n_slices=20)],
                          n_trials=n(2000), seed=seed + 3)
    say(f"false bands: {time.perf_counter() - t0:.0f} s")
    parts.append("False bands on mixed beds (any band reported; level 0.01)\n\n"
                 + markdown_table(fb, ["size", "noise", "trials", "false", "rate"], formats={"rate": "{:.3f}"}))
    acc = band_count_accuracy([SIZES["default"], SIZES["paper"]], n_trials=n(300), seed=seed + 4)
    acc += band_count_accuracy([SIZES["default"], SIZES["paper"]], contrasts=(1.0, 0.5), n_trials=n(300),
                               seed=seed + 5, core=0.3)
    parts.append("Band-count accuracy on known patterns (3-7 bands of >= 3 slices, one snapshot)\n\n"
                 + markdown_table(acc, ["size", "contrast", "core", "trials", "exact", "exact_paper", "mixed"],
                                  ["size", "contrast a", "radial core", "trials", "counts exact",
                                   "paper counts exact", "called mixed"],
                                  {"exact": "{:.3f}", "exact_paper": "{:.3f}", "mixed": "{:.3f}"}))
    caps = cap_layer_rates(n_trials=n(500), seed=seed + 6)
    say(f"cap layers: {time.perf_counter() - t0:.0f} s")
    parts.append("Cap-layer calls (level 0.01 over both caps; one cap counted): contact layer of n_contact beads "
                 "per sample on average, a fraction of them small (0.889 = the mixed bed), 50 final-state "
                 "samples, each configuration held for 5 samples\n\n"
                 + markdown_table(caps, ["n_contact", "s_fraction", "trials", "S", "L", "mixed"],
                                  ["contact beads per sample", "S number fraction", "trials", "called S", "called L",
                                   "called mixed"], {"S": "{:.3f}", "L": "{:.3f}", "mixed": "{:.3f}"}))
    return parts


def all_tables(quick: bool = False, seed: int = 1, progress=None, parts=("oscillation", "bands")) -> str:
    """Every table of docs/analysis.md as markdown (``quick``: 10x fewer trials, for a smoke test).
    ``progress``: a callable given one line per finished part (e.g. print to stderr). ``parts``:
    "oscillation" (false positives, detection, smallest amplitude) and/or "bands"."""
    f = 0.1 if quick else 1.0
    n = lambda k: max(5, int(round(k * f)))  # noqa: E731
    t0 = time.perf_counter()
    say = progress or (lambda line: None)
    tables = []
    if "oscillation" in parts:
        tables += _oscillation_tables(n, seed, say, t0)
    if "bands" in parts:
        tables += _band_tables(n, seed, say, t0)
    sizes_txt = "\n".join(f"- `{s.name}`: {s.label()}" for s in SIZES.values())
    head = (f"Sizes:\n{sizes_txt}\n\nNull fields:\n"
            + "\n".join(f"- {k}: {v}" for k, v in NULL_SCENARIOS.items()))
    tail = f"\n\n(generated by benchmarks/analysis_rates.py, seed {seed}, in {time.perf_counter() - t0:.0f} s)"
    return head + "\n\n" + "\n\n".join(tables) + tail
