"""The paper's comparative oscillation test: a contrast run's fluctuations against its equal-friction control.

The paper calls run C oscillating because its spectrum has "a neat peak for run C and none for
run B": a comparison with the control of the same size, seeds and window, not a test of one run
against a noise model. Here:

* per run, the band-limited power P of the partial segregation functions (mean of the two
  halves' variances at periods ``periods``, ``spectra.halves_band_variance``), from a Dataset
  (over ``window``; None: the window common to all the runs, each run's own ``pre_merging_window``
  intersected) or from a run's metrics dict (metrics.json), which stores it;
* the log ratio d = mean ln P (contrast runs) - mean ln P (control runs); ``ratio`` = exp(d) is the
  ratio of the geometric means;
* its standard error from the seeds: the pooled variance of ln P about each group's mean
  (Student, df = n_contrast + n_control - 2) when some group has two runs or more; with one run in
  each group, from each estimate's own sampling error instead (var ln P = psi'(nu / 2) for an
  estimate ~ chi^2_nu / nu: Welch's degrees of freedom), df infinite;
* one-sided: ``p_value`` = P(T_df >= d / se); ``threshold`` = exp(t_{0.99, df} se), the ratio at
  which the call is significant at 1 %; ``significant`` = p_value < 0.01; ``ci_low``,
  ``ci_high``: the two-sided 95 % interval of the ratio.

``ratio_spectrum`` does the same per (frequency, wavenumber) cell of the c_s(z, t) spectra
(``spectra.cs_spectrum_2d``), each cell's ratio of group means against the F distribution of two
chi^2 means (the runs of a group add their degrees of freedom).

``comparative_test`` is the study's measure (``comparative_oscillation`` is the older per-cell
two-seed test, kept as the option ``comparative_seeds``). It sees the three motions the paper
names through three components of each run, each a band-limited variance at ``periods``
(default 2-5 rev) over the run's own window before merging (``pre_merging_window``):

* ``halves``: the partial Delta_seg halves (breathing of the halves; ``halves_band_variance``);
* ``position``: the interior bands' centres (translation: an L-band moving at constant width);
* ``width``: the interior bands' widths (an S-band breathing at a fixed position)
  (both from ``spectra.motion_series``).

Why descriptors rather than the c_s(z, t) power at the bands' wavenumbers: the counting noise
of c_s is white over every (f, k) cell and a band edge's motion puts its power into a few
wavenumbers only when the pattern is regular; the descriptors gather the motion of each edge
into one series whatever the pattern, and say which motion it is (claim 5c asks for position at
constant width).

Error model, per component: y = ln P + s^2 / 2 with the run's own sampling variance
s^2 = var ln P from its spectra and cross-spectra (``spectra.joint_band_variance``: the
spectrum's shape, the Hann bins' overlap and the correlation between the component's series,
e.g. two bands sharing an edge, all counted), plus a between-seed variance tau^2. The default
band is 2-5 rev, not 2-10: with 6-rev Welch segments the 6-10 rev part falls in the lowest bin,
which the 6-rev detrend and the segments do not resolve. Against the exact variance of a
Gaussian series' band power, the predicted one is 0.95-1.02 of it at 2-5 rev and 0.62-0.80 at
2-10 rev (tests/test_comparative.py, docs/analysis.md). tau^2 is the
method-of-moments (DerSimonian-Laird) estimate pooled over every cell given, controls included:
Q = sum over cells of sum_i w_i (y_i - ybar_w)^2 with w = 1/s^2, tau^2 = max(0, (Q - df) / C),
df = sum (n_cell - 1), C = sum (sum w - sum w^2 / sum w). A cell's d = mean y (contrast runs) -
mean y (control runs), var d = sum (s_i^2 + tau^2) / n^2 over each group; one-sided normal test
(tau^2 is pooled over the study, not the cell's df = 2). ``ratio`` = exp(d): ratio of the
geometric means. The combined call: Holm over the components (``statsmodels.stats.multitest``),
``p_value`` the smallest Holm-adjusted p; over the cells of a study ``study_comparative``
applies Holm again over the contrast cells (``p_adjusted``; ``called`` = p_adjusted <
SIGNIFICANCE).
"""

from __future__ import annotations

import re
from collections.abc import Mapping

import numpy as np
import xarray as xr
from scipy import special, stats

from .oscillation import analysis_window
from .spectra import band_key, cs_spectrum_2d, halves_band_variance, joint_band_variance, motion_series
from .timeline import pre_merging_window

__all__ = ["SIGNIFICANCE", "COMPONENTS", "DEFAULT_TAU2", "band_power", "common_window", "comparative_oscillation",
           "ratio_spectrum", "run_components", "pooled_tau2", "comparative_test", "study_comparative"]

SIGNIFICANCE = 0.01
_BAND_KEY = re.compile(r"delta_seg_halves_variance_(\d+(?:p\d+)?_\d+(?:p\d+)?rev)")


def _is_metrics(run) -> bool:
    return isinstance(run, Mapping) and not isinstance(run, xr.Dataset)


def common_window(runs) -> tuple[float, float]:
    """The window (rev) shared by every Dataset's ``pre_merging_window``: latest start, earliest end."""
    windows = [pre_merging_window(ds) for ds in runs]
    lo, hi = max(w[0] for w in windows), min(w[1] for w in windows)
    if not hi > lo:
        raise ValueError(f"the runs' windows before merging do not overlap: {windows}")
    return lo, hi


def band_power(run, periods=(2.0, 10.0), window=None) -> tuple[float, float]:
    """(P, degrees of freedom) of one run: a Dataset (over ``window``) or a metrics dict (its
    stored ``delta_seg_halves_variance_<band>`` and ``..._dof_<band>``; ``window`` must then be
    None: the metrics were computed over theirs)."""
    key = band_key(periods)
    if _is_metrics(run):
        if window is not None:
            raise ValueError("window must be None for metrics dicts: their band powers are over the window "
                             "stored with them (window_from_rev, window_to_rev)")
        name = f"delta_seg_halves_variance_{key}"
        if run.get(name) is None:
            held = sorted({m.group(1) for k in run if (m := _BAND_KEY.fullmatch(k))})
            raise ValueError(f"metrics lack {name!r} (periods = {tuple(periods)!r}); they hold the period bands "
                             f"{held or 'none'}")
        dof = run.get(f"delta_seg_halves_variance_dof_{key}")
        if dof is None:
            raise ValueError(f"metrics lack 'delta_seg_halves_variance_dof_{key}' beside {name!r}")
        return float(run[name]), float(dof)
    res = halves_band_variance(run, window, bands=(tuple(periods),))
    return res[f"delta_seg_halves_variance_{key}"], res[f"delta_seg_halves_variance_dof_{key}"]


def comparative_oscillation(contrast_runs, control_runs, window=None, periods=(2, 10)) -> dict:
    """Contrast runs against their equal-friction controls (module docstring).

    ``contrast_runs``, ``control_runs``: sequences of run Datasets or of metrics dicts (not mixed
    within a call). ``window`` (rev) for Datasets: None takes the window common to all of them.
    Returns ratio, ci_low, ci_high, p_value, threshold, significant, n_contrast, n_control, df,
    method ("seeds" or "sampling error"), log_ratio, standard_error, periods_rev, window_rev
    (None for metrics), contrast_powers, control_powers (dimensionless).
    """
    contrast_runs, control_runs = list(contrast_runs), list(control_runs)
    if not contrast_runs or not control_runs:
        raise ValueError(f"need at least one contrast run and one control run; got {len(contrast_runs)} and "
                         f"{len(control_runs)}")
    runs = contrast_runs + control_runs
    kinds = {_is_metrics(r) for r in runs}
    if len(kinds) > 1:
        raise ValueError("give either Datasets or metrics dicts, not both")
    if not _is_metrics(runs[0]) and window is None:
        window = common_window(runs)
    p_c = [band_power(r, periods, window) for r in contrast_runs]
    p_b = [band_power(r, periods, window) for r in control_runs]
    powers = np.array([p for p, _ in p_c + p_b], float)
    if not np.all(np.isfinite(powers) & (powers > 0)):
        raise ValueError(f"band powers must be finite and > 0; got {powers.tolist()}")
    x, y = np.log([p for p, _ in p_c]), np.log([p for p, _ in p_b])
    d = float(x.mean() - y.mean())
    n_c, n_b = x.size, y.size
    if n_c + n_b > 2:
        ss = np.sum((x - x.mean()) ** 2) + np.sum((y - y.mean()) ** 2)
        df = float(n_c + n_b - 2)
        se = float(np.sqrt(ss / df * (1.0 / n_c + 1.0 / n_b)))
        method = "seeds"
    else:
        se = float(np.sqrt(sum(special.polygamma(1, nu / 2.0) for _, nu in p_c + p_b)))
        df = np.inf
        method = "sampling error"
    t = stats.t(df) if np.isfinite(df) else stats.norm()
    if se > 0:
        p_value = float(t.sf(d / se))
    else:
        p_value = 0.0 if d > 0 else 1.0
    q95 = float(t.ppf(0.975))
    return dict(ratio=float(np.exp(d)), ci_low=float(np.exp(d - q95 * se)), ci_high=float(np.exp(d + q95 * se)),
                p_value=p_value, threshold=float(np.exp(t.ppf(1.0 - SIGNIFICANCE) * se)),
                significant=bool(p_value < SIGNIFICANCE), n_contrast=n_c, n_control=n_b,
                df=df if np.isfinite(df) else None, method=method, log_ratio=d, standard_error=se,
                periods_rev=[float(v) for v in periods], window_rev=None if window is None else [float(v) for v in window],
                contrast_powers=[float(p) for p, _ in p_c], control_powers=[float(p) for p, _ in p_b])


def ratio_spectrum(contrast_runs, control_runs, window=None) -> xr.Dataset:
    """Ratio of the groups' mean c_s(z, t) spectra per (frequency, wavenumber) cell.

    Datasets only, all with the same slices and sampling; ``window`` (rev) None: the common window
    before merging. Variables: ratio, power_contrast, power_control ((beads per slice)^2 rev),
    threshold (the ratio a cell reaches by chance with probability 1 %: F quantile of the two
    groups' degrees of freedom), significant (ratio >= threshold); attributes as
    ``cs_spectrum_2d`` plus n_contrast, n_control, dof_contrast, dof_control.
    """
    contrast_runs, control_runs = list(contrast_runs), list(control_runs)
    if not contrast_runs or not control_runs:
        raise ValueError("need at least one contrast run and one control run")
    if window is None:
        window = common_window(contrast_runs + control_runs)
    spectra = [cs_spectrum_2d(ds, window) for ds in contrast_runs + control_runs]
    shapes = {s["power"].shape for s in spectra}
    slices = {(s.attrs["n_slices"], round(s.attrs["slice_width_m"], 9), round(s.attrs["step_rev"], 6)) for s in spectra}
    if len(shapes) > 1 or len(slices) > 1:
        raise ValueError(f"the runs differ in slices or sampling (n_slices, slice width m, step rev): {sorted(slices)}")
    n_c = len(contrast_runs)
    pc = sum(s["power"] for s in spectra[:n_c]) / n_c
    pb = sum(s["power"] for s in spectra[n_c:]) / (len(spectra) - n_c)
    nu_c = sum(s.attrs["dof"] for s in spectra[:n_c])
    nu_b = sum(s.attrs["dof"] for s in spectra[n_c:])
    ratio = (pc / pb.where(pb > 0)).assign_attrs(units="1", long_name="contrast over control power")
    threshold = float(stats.f(nu_c, nu_b).ppf(1.0 - SIGNIFICANCE))
    out = xr.Dataset({"ratio": ratio, "power_contrast": pc, "power_control": pb,
                      "significant": ratio >= threshold})
    out.attrs.update(spectra[0].attrs)
    out.attrs.update(threshold=threshold, n_contrast=n_c, n_control=len(spectra) - n_c, dof_contrast=nu_c,
                     dof_control=nu_b)
    return out


# ---- the study's measure: three components, each run over its own window, tau^2 pooled ----------
COMPONENTS = ("halves", "position", "width")
# Between-seed variance of y (ln band power at 2-5 rev) per component, pooled over the nine cells
# of the default study kept in the repository (18 runs; benchmarks/comparative_rates.py prints
# it): what a test of one run against one control uses, since two runs cannot estimate it. The
# band motion varies between seeds far beyond its sampling error (other patterns, other bands),
# the halves hardly.
DEFAULT_TAU2 = {"halves": 0.018, "position": 0.36, "width": 0.20}


def run_components(run, periods=(2.0, 5.0), window=None) -> dict:
    """{component: (P, var ln P)} of one run Dataset over ``window`` (rev; None: its own
    ``pre_merging_window``), plus "window_rev". P (``spectra.joint_band_variance`` of the
    component's series, ``spectra.motion_series``): dimensionless for halves, m^2 for position
    and width; (nan, nan) where a run has no interior band."""
    if _is_metrics(run):
        raise ValueError("the components need the run file (a Dataset): metrics dicts store only the halves")
    window = pre_merging_window(run) if window is None else analysis_window(run["rotation"].values, window, 0.0)
    step, series = motion_series(run, window)
    out = {c: joint_band_variance(series[c], step, periods) if series[c] else (float("nan"), float("nan"))
           for c in COMPONENTS}
    out["window_rev"] = [float(window[0]), float(window[1])]
    return out


def _log_estimate(p: float, var: float) -> tuple[float, float]:
    """(ln P + var / 2, var): the log band power with its delta-method bias E[ln P] - ln E[P] =
    -var / 2 removed, so that runs of different window lengths compare; NaN when P is not a
    finite positive estimate."""
    if not (np.isfinite(p) and p > 0 and np.isfinite(var) and var > 0):
        return float("nan"), float("nan")
    return float(np.log(p) + 0.5 * var), float(var)


def pooled_tau2(groups) -> float:
    """Between-seed variance of y pooled over ``groups`` (each a list of (y, s^2) of the runs of one
    cell; module docstring: DerSimonian-Laird with one mean per cell). 0 without replicates."""
    q = c = 0.0
    df = 0
    for g in groups:
        g = [(y, v) for y, v in g if np.isfinite(y) and np.isfinite(v) and v > 0]
        if len(g) < 2:
            continue
        y = np.array([a for a, _ in g])
        w = 1.0 / np.array([b for _, b in g])
        ybar = np.sum(w * y) / np.sum(w)
        q += float(np.sum(w * (y - ybar) ** 2))
        c += float(np.sum(w) - np.sum(w**2) / np.sum(w))
        df += len(g) - 1
    if df == 0 or c <= 0:
        return 0.0
    return max(0.0, (q - df) / c)


def _component_test(contrast, control, tau2: float) -> dict:
    """One component: ``contrast``, ``control`` lists of (y, s^2); the normal test of d."""
    contrast = [(y, v) for y, v in contrast if np.isfinite(y)]
    control = [(y, v) for y, v in control if np.isfinite(y)]
    if not contrast or not control:
        return dict(ratio=None, ci_low=None, ci_high=None, p_value=None, significant=False, log_ratio=None,
                    standard_error=None, n_contrast=len(contrast), n_control=len(control))
    d = float(np.mean([y for y, _ in contrast]) - np.mean([y for y, _ in control]))
    var = (sum(v + tau2 for _, v in contrast) / len(contrast) ** 2
           + sum(v + tau2 for _, v in control) / len(control) ** 2)
    se = float(np.sqrt(var))
    q95 = float(stats.norm.ppf(0.975))
    p = float(stats.norm.sf(d / se))
    return dict(ratio=float(np.exp(d)), ci_low=float(np.exp(d - q95 * se)), ci_high=float(np.exp(d + q95 * se)),
                p_value=p, significant=bool(p < SIGNIFICANCE), log_ratio=d, standard_error=se,
                n_contrast=len(contrast), n_control=len(control))


def _combine(tests: dict) -> dict:
    """Holm over the components that have a test: each component's ``p_holm``; the combined call's
    p_value (the smallest adjusted p), significant, and the component that carries it."""
    from statsmodels.stats.multitest import multipletests

    names = [c for c in COMPONENTS if tests[c]["p_value"] is not None]
    if not names:
        return dict(p_value=None, significant=False, component=None, correction="holm over components")
    _, adj, _, _ = multipletests([tests[c]["p_value"] for c in names], method="holm")
    for c, a in zip(names, adj):
        tests[c]["p_holm"] = float(a)
    best = names[int(np.argmin(adj))]
    return dict(p_value=float(np.min(adj)), significant=bool(np.min(adj) < SIGNIFICANCE), component=best,
                correction="holm over components")


def _logs(components) -> dict:
    return {c: [_log_estimate(*r[c]) for r in components] for c in COMPONENTS}


def comparative_test(contrast_runs, control_runs, periods=(2.0, 5.0), tau2=None, windows=None) -> dict:
    """The study's comparative measure (module docstring) of contrast runs against their
    equal-friction controls (run Datasets, or ``run_components`` dicts already computed).

    ``tau2``: {component: between-seed variance of y} (e.g. ``pooled_tau2`` over a study), a
    number for every component, "pooled": pooled over the two groups given (0 with one run in
    each), or None: DEFAULT_TAU2 (the default study's). ``windows``: per run (contrast then control) a window (rev), None: each run's own
    before merging. Returns {component: ratio, ci_low, ci_high, p_value (one-sided, raw),
    p_holm, significant (raw p < SIGNIFICANCE), tau2, ...}, "combined": p_value, significant,
    component, and "windows_rev" of the runs."""
    contrast_runs, control_runs = list(contrast_runs), list(control_runs)
    if not contrast_runs or not control_runs:
        raise ValueError(f"need at least one contrast run and one control run; got {len(contrast_runs)} and "
                         f"{len(control_runs)}")
    runs = contrast_runs + control_runs
    windows = list(windows) if windows is not None else [None] * len(runs)
    comps = [r if isinstance(r, Mapping) and "halves" in r else run_components(r, periods, w)
             for r, w in zip(runs, windows)]
    logs = _logs(comps)
    n_c = len(contrast_runs)
    out = {}
    for c in COMPONENTS:
        if tau2 is None:
            t2 = DEFAULT_TAU2[c]
        elif isinstance(tau2, str):
            if tau2 != "pooled":
                raise ValueError(f"tau2 = {tau2!r}; allowed: None, 'pooled', a number >= 0 or a dict by component")
            t2 = pooled_tau2([logs[c][:n_c], logs[c][n_c:]])
        else:
            t2 = float(tau2[c] if isinstance(tau2, Mapping) else tau2)
        out[c] = {**_component_test(logs[c][:n_c], logs[c][n_c:], t2), "tau2": t2}
    out["combined"] = _combine(out)
    out["periods_rev"] = [float(v) for v in periods]
    out["windows_rev"] = [r["window_rev"] for r in comps]
    return out


def study_comparative(cells: Mapping, controls: Mapping, run_components_by_id: Mapping,
                      correction: str = "holm") -> dict:
    """The comparative measure over a study: ``cells`` {cell key: [run ids]}, ``controls``
    {cell key: [control run ids]} for the contrast cells, ``run_components_by_id`` {run id:
    ``run_components`` dict}. tau^2 per component pooled over every cell (controls included);
    the contrast cells' combined p corrected over the cells (``correction``: a
    ``statsmodels.stats.multitest.multipletests`` method, "holm" or "fdr_bh"). Returns {cell key:
    comparative_test's dict plus p_adjusted, called} for the contrast cells, and "tau2"."""
    from statsmodels.stats.multitest import multipletests

    if correction not in ("holm", "fdr_bh"):
        raise ValueError(f"correction = {correction!r}; allowed: 'holm', 'fdr_bh'")
    logs = {r: _logs([comp]) for r, comp in run_components_by_id.items()}
    tau2 = {c: pooled_tau2([[logs[r][c][0] for r in ids] for ids in cells.values()]) for c in COMPONENTS}
    out = {k: comparative_test([run_components_by_id[r] for r in cells[k]],
                               [run_components_by_id[r] for r in ids], tau2=tau2)
           for k, ids in controls.items() if ids}
    keys = [k for k in out if out[k]["combined"]["p_value"] is not None]
    if keys:
        _, adj, _, _ = multipletests([out[k]["combined"]["p_value"] for k in keys], method=correction)
        for k, a in zip(keys, adj):
            out[k]["p_adjusted"] = float(a)
            out[k]["called"] = bool(a < SIGNIFICANCE)
    for k in out:
        out[k].setdefault("p_adjusted", None)
        out[k].setdefault("called", False)
    return {"cells": out, "tau2": tau2, "correction": correction}
