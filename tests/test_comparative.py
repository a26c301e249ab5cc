"""The comparative oscillation test (bandsim.analysis.comparative_test): its error model against the
exact variance of the band power, its calls on still and moving synthetic fields, the study's
pooled between-seed variance and correction over cells."""

import numpy as np
import pytest
from scipy import signal

from bandsim import synthetic as syn
from bandsim.analysis.comparative import (COMPONENTS, comparative_test, pooled_tau2, run_components,
                                          study_comparative)
from bandsim.analysis.spectra import SEGMENT_REV, _band_bins, detrended, log_power_variance

STEP = 0.1  # rev, the study's sampling


# ---- the error model against the exact variance of a Gaussian series' band power --------------
# The band power is a quadratic form P = y^T Q y of the series (detrend, segments, Hann, DFT are
# linear), so for Gaussian y ~ N(0, S): E P = tr(Q S), var P = 2 tr(Q S Q S), exactly. The model
# (log_power_variance) predicts var P / (E P)^2 from the expected spectra alone.


def _functionals(n, periods):
    """(rows: bin -> (segments, n) complex functionals of y, bins, segments, density scale)."""
    d = np.array([detrended(col, STEP) for col in np.eye(n)]).T  # the running-mean detrend as a matrix
    nper = int(round(SEGMENT_REV / STEP))
    w = signal.get_window("hann", nper)
    f = np.fft.rfftfreq(nper, d=STEP)
    bins = np.flatnonzero(_band_bins(f, periods))
    centre = np.eye(nper) - 1.0 / nper  # Welch's per-segment mean removal
    starts = range(0, n - nper + 1, nper - nper // 2)
    rows = {k: np.array([(w * np.exp(-2j * np.pi * k * np.arange(nper) / nper)) @ (centre @ d[t:t + nper])
                         for t in starts]) for k in bins}
    n_seg = len(rows[bins[0]])
    return rows, bins, n_seg, 2.0 * STEP / np.sum(w**2) / n_seg


def _ar1(n, tau_rev):
    lag = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
    return np.exp(-STEP * lag / tau_rev)


def _ar2(n, period_rev=3.5, quality=3.0):
    """Autocovariance of the resonator of synthetic.edge_motion (unit variance)."""
    b, a = signal.iirpeak(1.0 / period_rev, quality, fs=1.0 / STEP)
    h = signal.lfilter(b, a, np.r_[1.0, np.zeros(4000)])
    acov = np.array([h[: h.size - k] @ h[k:] for k in range(n)]) / (h @ h)
    lag = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
    return acov[lag]


def _exact_over_model(covs, n, periods=(2.0, 5.0)) -> float:
    """Model var ln P / exact var P / (E P)^2 for the mean band power of the series whose
    cross-covariances are covs[a][b] (n x n)."""
    rows, bins, n_seg, scale = _functionals(n, periods)
    m = len(covs)
    a = np.concatenate([rows[k] for k in bins])
    q = np.kron(np.eye(m), scale * np.real(a.conj().T @ a)) / m
    qs = q @ np.block([[covs[i][j] for j in range(m)] for i in range(m)])
    exact = 2.0 * np.trace(qs @ qs) / np.trace(qs) ** 2

    def spectrum(i, j, k):
        return scale * np.einsum("sn,nm,sm->", rows[k].conj(), covs[i][j], rows[k])

    auto = np.array([[spectrum(i, i, k).real for k in bins] for i in range(m)])
    cross = np.array([[[abs(spectrum(i, j, k)) for k in bins] for j in range(m)] for i in range(m)])
    return log_power_variance(auto, cross, bins, n_seg) / exact


N_LONG, N_SHORT = 271, 151  # a 27-rev and a 15-rev window (the study's 40 cm control: 13-28 rev)
CASES = {
    "white noise, 27 rev": lambda: [[_ar1(N_LONG, 0.02)]],
    "red noise (1 rev), 27 rev": lambda: [[_ar1(N_LONG, 1.0)]],
    "red noise (3 rev), 15 rev": lambda: [[_ar1(N_SHORT, 3.0)]],
    # two band centres sharing one edge: x1 = (e1 + e2) / 2, x2 = (e2 + e3) / 2, edges independent
    "neighbours sharing an edge": lambda: [[0.5 * _ar1(N_LONG, 1.0), 0.25 * _ar1(N_LONG, 1.0)],
                                           [0.25 * _ar1(N_LONG, 1.0), 0.5 * _ar1(N_LONG, 1.0)]],
}
# Measured: model / exact = 0.95-1.02 over these cases. The window [0.93, 1.07] is narrower than
# a 10 % error: model x 0.9 gives <= 0.92, model x 1.1 gives >= 1.04 for the case at 0.95 and
# 1.12 for the one at 1.02 (the parametrized check below asserts that some case then fails).
TOLERANCE = (0.93, 1.07)


@pytest.fixture(scope="module")
def exact_ratios():
    return {name: _exact_over_model(make(), N_SHORT if "15 rev" in name else N_LONG) for name, make in CASES.items()}


def test_error_model_matches_the_exact_variance_at_2_to_5_rev(exact_ratios):
    for name, r in exact_ratios.items():
        assert TOLERANCE[0] <= r <= TOLERANCE[1], (name, r)


@pytest.mark.parametrize("scale", [0.9, 1.1])
def test_a_ten_percent_error_in_the_variance_breaks_the_calibration(exact_ratios, scale):
    assert any(not TOLERANCE[0] <= scale * r <= TOLERANCE[1] for r in exact_ratios.values())


# Under a moving field's series the model is low: measured model / exact = 0.647; the window
# (0.60, 0.70) is again narrower than 10 % (x 0.9: 0.58, x 1.1: 0.71 fall outside it).
MOTION_WINDOW = (0.60, 0.70)


@pytest.fixture(scope="module")
def motion_ratio():
    return _exact_over_model([[_ar2(N_LONG) + _ar1(N_LONG, 1.0)]], N_LONG)


@pytest.mark.parametrize("scale", [0.9, 1.0, 1.1])
def test_a_coherent_motion_has_more_variance_than_the_model_says(motion_ratio, scale):
    """Under a narrow-band motion (AR(2), period 3.5 rev, Q 3, over red noise of equal power) the
    ordinates of neighbouring bins and segments move together: the model's variance is some 35 %
    low. The null, still fields, is what sets the false calls, and it is calibrated; a called
    cell's interval is then too narrow (docs/analysis.md). Scaled by 0.9 or 1.1 the model leaves
    the window."""
    inside = MOTION_WINDOW[0] < scale * motion_ratio < MOTION_WINDOW[1]
    assert inside == (scale == 1.0), (scale, motion_ratio)


def test_the_2_to_10_rev_band_is_not_calibrated():
    """Why the test uses 2-5 rev: with 6-rev segments the 6-10 rev part of the band sits in the
    lowest bin, whose estimate varies far more than the spectrum says (model / exact 0.6-0.8)."""
    assert _exact_over_model([[_ar1(N_LONG, 1.0)]], N_LONG, (2.0, 10.0)) < 0.8


# ---- still and moving fields of the study's 20 cm drum -----------------------------------------
SIZE = syn.Size("study 20 cm", 5_800, 42, 28.0, STEP, 0.20)


def _components(seed, motion=None, rms_mm=0.0):
    rng = np.random.default_rng(seed)
    cs, _ = syn.moving_bands(rng, SIZE, motion, 1e-3 * rms_mm, n_bands=5, jitter_m=1e-3)
    return run_components(syn.field_dataset(cs, SIZE), window=(1.0, 28.0))


@pytest.fixture(scope="module")
def still():
    return [_components(100 + k) for k in range(8)]


def test_still_fields_are_not_called(still):
    """Eight still fields, each against the next (tau^2 = 0: their own sampling error): the
    standardised log ratios scatter as N(0, 1) (rms within 0.5-1.6 for 8 draws), no call."""
    z = []
    for a, b in zip(still, still[1:] + still[:1]):
        res = comparative_test([a], [b], tau2=0.0)
        assert not res["combined"]["significant"]
        z += [res[c]["log_ratio"] / res[c]["standard_error"] for c in COMPONENTS]
    assert 0.5 < np.sqrt(np.mean(np.square(z))) < 1.6


@pytest.mark.parametrize("motion", list(syn.BAND_MOTIONS))
def test_moving_fields_are_called_at_4_mm(still, motion):
    """Each motion at 4 mm rms against a still control: called, by Holm over the components,
    in three draws of three (measured power at 4 mm: docs/analysis.md)."""
    for k in range(3):
        res = comparative_test([_components(200 + k, motion, 4.0)], [still[k]], tau2=0.0)
        assert res["combined"]["significant"], (motion, k, res["combined"])


def test_the_study_pools_tau2_and_corrects_over_cells():
    """tau^2 pooled over cells (DerSimonian-Laird): two runs of a cell differing by 2 sampling sd's
    give tau^2 = ((y1 - y2)^2 / 2 - s^2) / ... > 0; equal runs give 0. Holm over the cells."""
    s2 = 0.04
    assert pooled_tau2([[(0.0, s2), (0.0, s2)], [(1.0, s2), (1.0, s2)]]) == 0.0
    # one cell, two runs: Q = (y1 - y2)^2 / (2 s^2), C = 1 / s^2 - ... = 1 / (2 s^2) * 2 ... -> closed form
    d = 0.8
    q, c = d**2 / (2 * s2), 2 / s2 - (2 / s2**2) / (2 / s2)
    assert pooled_tau2([[(0.0, s2), (d, s2)]]) == pytest.approx((q - 1) / c)

    def comp(y):
        return {c: (np.exp(y), s2) for c in COMPONENTS} | {"window_rev": [0.0, 1.0]}

    runs = {"c1": comp(3.0), "c2": comp(3.1), "b1": comp(0.0), "b2": comp(0.1), "n1": comp(0.05), "n2": comp(0.0)}
    res = study_comparative({"hot": ["c1", "c2"], "null": ["n1", "n2"], "ctrl": ["b1", "b2"]},
                            {"hot": ["b1", "b2"], "null": ["b1", "b2"]}, runs)
    hot, null = res["cells"]["hot"], res["cells"]["null"]
    assert hot["called"] and not null["called"] and hot["p_adjusted"] <= 2 * hot["combined"]["p_value"]
    assert null["p_adjusted"] >= null["combined"]["p_value"]
    assert hot["halves"]["ratio"] == pytest.approx(np.exp(3.0), rel=1e-9)
    with pytest.raises(ValueError, match="correction = 'bonferroni'"):
        study_comparative({}, {}, {}, correction="bonferroni")


def test_comparative_test_refuses_bad_input(still):
    with pytest.raises(ValueError, match="need at least one contrast run"):
        comparative_test([], still[:1])
    with pytest.raises(ValueError, match="tau2 = 'seeds'"):
        comparative_test(still[:1], still[1:2], tau2="seeds")
    with pytest.raises(ValueError, match="motion = 'spin'"):
        syn.moving_bands(np.random.default_rng(0), SIZE, "spin")
