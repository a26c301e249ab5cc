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
"""

from __future__ import annotations

import re
from collections.abc import Mapping

import numpy as np
import xarray as xr
from scipy import special, stats

from .spectra import band_key, cs_spectrum_2d, halves_band_variance
from .timeline import pre_merging_window

__all__ = ["SIGNIFICANCE", "band_power", "common_window", "comparative_oscillation", "ratio_spectrum"]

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
