"""Tests of the comparative oscillation test, the band-limited fluctuations of the paper's
descriptors, the window before the first merging and the cross-section core maps, on fields with
known answers (bandsim.synthetic) and on the reproduction's run files (docs/data/reproduce)."""

from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from scipy import signal

from bandsim import cli
from bandsim import synthetic as syn
from bandsim.analysis import (
    analyze,
    band_count_timeline,
    comparative_oscillation,
    core_index_early,
    core_map,
    descriptor_series,
    descriptor_spectra,
    halves_band_variance,
    paper_descriptors,
    pattern_and_merging,
    pre_merging_window,
    ratio_spectrum,
)
from bandsim.analysis.spectra import band_variance

DATA = Path(__file__).resolve().parents[1] / "docs" / "data"


# ---- the quasi-periodic band-edge motion ---------------------------------------------------------


def test_quasi_periodic_edge_motion_has_the_stated_power_period_and_width():
    """Ensemble rms A / sqrt(2) (the sinusoid's), spectral peak at 1/T, and a peak Q = 5 times
    narrower than the period's frequency (half-power points 1/T (1 +- 1/(2Q)))."""
    rng = np.random.default_rng(0)
    rot = 0.1 * np.arange(6000)
    for q in (1.0, 5.0):
        x = np.array([syn.edge_motion(rng, rot, 5.0, 1e-3, q) for _ in range(40)])
        assert x.std() == pytest.approx(1e-3 / np.sqrt(2), rel=0.05)
        f, p = signal.welch(x, fs=10.0, nperseg=2000)
        p = p.mean(axis=0)
        assert f[np.argmax(p)] == pytest.approx(0.2, abs=0.02)
        half = f[p >= 0.5 * p.max()]
        assert half.max() - half.min() == pytest.approx(0.2 / q, rel=0.35)
    sine = syn.edge_motion(rng, rot, 5.0, 1e-3)
    assert np.abs(sine).max() == pytest.approx(1e-3, rel=1e-3)


# ---- band-limited variance -----------------------------------------------------------------------


def test_band_variance_of_a_sinusoid():
    """A 3-rev sinusoid of amplitude a on a bin of the 6-rev segments: variance a^2 / 2 in the
    2-10 rev band; the Hann window leaks 1/6 of it into the 6-rev bin, outside the 2-5 rev band."""
    rot = 0.1 * np.arange(401)
    y = 0.01 * np.sin(2 * np.pi * rot / 3.0) + 0.002 * rot  # plus a slow trend the detrend removes
    v210, nu = band_variance(y, 0.1, (2, 10))
    v25, _ = band_variance(y, 0.1, (2, 5))
    assert v210 == pytest.approx(0.5e-4, rel=0.05)
    assert v25 == pytest.approx(5 / 6 * 0.5e-4, rel=0.05)
    assert 30 < nu < 60  # 12 half-overlapping segments, 3 bins
    assert np.isnan(band_variance(y, 0.1, (7, 9))[0])  # no bin of the 6-rev segments in the band


def test_halves_band_variance_separates_breathing_from_still_bands():
    still = halves_band_variance(syn.still_bands(n_bands=5, n_rev=60.0, seed=1), (10.0, 60.0))
    moving = halves_band_variance(syn.oscillating_widths(period_rev=4.0, amplitude_m=0.004, n_rev=60.0, seed=1),
                                  (10.0, 60.0))
    assert moving["delta_seg_halves_variance_2_10rev"] > 5 * still["delta_seg_halves_variance_2_10rev"]
    for res in (still, moving):
        mean = 0.5 * (res["delta_seg_halves_variance_left_2_5rev"] + res["delta_seg_halves_variance_right_2_5rev"])
        assert res["delta_seg_halves_variance_2_5rev"] == pytest.approx(mean)


# ---- the comparative test ------------------------------------------------------------------------


def _pair(n_seeds=2, amplitude=0.004):
    contrast = [syn.oscillating_widths(period_rev=4.0, amplitude_m=amplitude, n_rev=60.0, seed=s) for s in range(n_seeds)]
    control = [syn.still_bands(n_bands=5, n_rev=60.0, seed=10 + s) for s in range(n_seeds)]
    return contrast, control


def test_comparative_test_calls_breathing_bands_against_still_controls():
    contrast, control = _pair()
    res = comparative_oscillation(contrast, control, window=(10.0, 60.0))
    assert res["significant"] and res["method"] == "seeds" and res["df"] == 2
    assert res["ratio"] > res["threshold"] > 1 and res["ci_low"] < res["ratio"] < res["ci_high"]
    assert res["p_value"] < 0.01 and (res["n_contrast"], res["n_control"]) == (2, 2)
    # controls against controls: no call
    null = comparative_oscillation(control[:1] + [syn.still_bands(n_bands=5, n_rev=60.0, seed=20)],
                                   control[1:] + [syn.still_bands(n_bands=5, n_rev=60.0, seed=21)], window=(10.0, 60.0))
    assert not null["significant"] and null["ratio"] < null["threshold"]


def test_comparative_test_from_metrics_equals_from_datasets():
    contrast, control = _pair(n_seeds=1)
    window = (10.0, 60.0)
    metrics = [analyze(ds, window=window) for ds in contrast + control]
    from_metrics = comparative_oscillation(metrics[:1], metrics[1:])
    from_data = comparative_oscillation(contrast, control, window=window)
    assert from_metrics["ratio"] == pytest.approx(from_data["ratio"], rel=1e-9)
    assert from_metrics["method"] == "sampling error" and from_metrics["significant"]
    with pytest.raises(ValueError, match="delta_seg_halves_variance_1_3rev"):
        comparative_oscillation(metrics[:1], metrics[1:], periods=(1, 3))
    with pytest.raises(ValueError, match="not both"):
        comparative_oscillation(metrics[:1], control)
    with pytest.raises(ValueError, match="at least one"):
        comparative_oscillation([], control)


def test_ratio_spectrum_finds_the_moving_bands_cell():
    contrast = [syn.oscillating_positions(period_rev=4.0, amplitude_m=0.004, n_rev=60.0, seed=s) for s in (0, 1)]
    control = [syn.still_bands(n_bands=5, n_rev=60.0, seed=s) for s in (2, 3)]
    res = ratio_spectrum(contrast, control, window=(10.0, 60.0))
    assert res.attrs["threshold"] > 1
    # the 4-rev period falls between the 6-rev segments' bins at 1/6 and 1/3 cycle per rev
    peak = res["ratio"].sel(frequency=slice(0.15, 0.35)).max()
    assert float(peak) > 10 * res.attrs["threshold"] and bool(res["significant"].sel(frequency=slice(0.15, 0.35)).any())
    assert float(res["ratio"].sel(frequency=slice(0.6, None)).median()) < res.attrs["threshold"]
    with pytest.raises(ValueError, match="differ in slices"):
        ratio_spectrum(contrast, [syn.still_bands(n_bands=5, n_rev=60.0, seed=2, n_slices=40)], window=(10.0, 60.0))


# ---- the paper's descriptors ---------------------------------------------------------------------


def test_descriptors_l_band_moves_s_band_breathes_neighbours_out_of_phase():
    moving = paper_descriptors(syn.oscillating_positions(period_rev=5.0, amplitude_m=0.006, n_rev=60.0, seed=2),
                               (10.0, 60.0))
    assert moving["l_band_position_rms_m"] > 5 * moving["l_band_width_rms_m"]
    assert moving["l_band_position_rms_m"] == pytest.approx(0.006 / np.sqrt(2), rel=0.25)
    (pair,) = [n for n in moving["neighbours"] if n["species"] == "L"]
    assert abs(pair["phase_deg"]) == pytest.approx(180, abs=20) and pair["correlation"] < -0.8
    breathing = paper_descriptors(syn.oscillating_widths(period_rev=5.0, amplitude_m=0.006, n_rev=60.0, seed=2),
                                  (10.0, 60.0))
    assert breathing["s_band_width_rms_m"] > 5 * breathing["s_band_position_rms_m"]
    (pair,) = [n for n in breathing["neighbours"] if n["species"] == "S"]
    assert abs(pair["phase_deg"]) == pytest.approx(180, abs=20)
    # one S-band in each half, breathing in antiphase: the halves too
    assert abs(breathing["halves"]["phase_deg"]) == pytest.approx(180, abs=20)
    assert breathing["halves"]["dominant_period_rev"] == pytest.approx(6.0)  # the bin nearest 5 rev
    in_phase = paper_descriptors(syn.oscillating_widths(period_rev=5.0, amplitude_m=0.006, n_rev=60.0, seed=2,
                                                        antiphase=False), (10.0, 60.0))
    assert abs(in_phase["halves"]["phase_deg"]) < 20


def test_descriptor_series_and_spectra_columns():
    series = descriptor_series(syn.oscillating_positions(period_rev=5.0, n_rev=40.0, seed=0), (10.0, 40.0))
    assert {"rotation", "delta_seg_left_paper", "delta_seg_right_paper", "band1_L_centre_m", "band2_S_width_m"} <= set(series)
    spectra = descriptor_spectra(series)
    assert {"frequency_per_rev", "period_rev", "band1_L_centre_m"} <= set(spectra)
    peak = spectra.loc[spectra["band1_L_centre_m"].idxmax(), "period_rev"]
    assert peak == pytest.approx(6.0)  # 5 rev on 6-rev segments


# ---- the window before the first merging ---------------------------------------------------------


def test_pre_merging_window_ends_before_a_constructed_merging():
    ds = syn.merging(t_start=60.0, duration_rev=10.0, n_rev=120.0, sample_every_rev=0.5, seed=1)
    events = pattern_and_merging(band_count_timeline(ds))
    assert events["n_bands_formed"] == 5 and events["n_bands_after"] == 3
    lo, hi = pre_merging_window(ds)
    assert lo == events["formed_rev"] == 1.0
    assert 58.0 <= hi < events["merging_rev"] <= 72.0
    assert pre_merging_window(ds, start_rev=10.0) == (10.0, hi)
    with pytest.raises(ValueError, match="start_rev"):
        pre_merging_window(ds, start_rev=100.0)
    m = analyze(ds)
    assert (m["window_from_rev"], m["window_to_rev"], m["window_source"]) == (lo, hi, "pre_merging")
    assert m["merging_rev"] == events["merging_rev"]
    still = syn.still_bands(n_bands=5, n_rev=40.0)
    assert pre_merging_window(still) == (1.0, 40.0)


def test_pre_merging_window_of_runs_b_and_c():
    """C merges at 47-49 rev, B at 51-53 rev: the windows end at 47 and 51 rev."""
    for run, expected in (("C", (7.0, 47.0)), ("B", (5.0, 51.0))):
        with xr.open_dataset(DATA / "reproduce" / f"{run}.nc") as ds:
            assert pre_merging_window(ds.load()) == expected


# ---- the radial core made visible ----------------------------------------------------------------


def test_core_map_of_a_known_core():
    """Small beads of the L-bands inside half the bed's radius: index 1 - 0.5 there, the S-band
    slices all small beads, the L-band slices' map small-rich at the centre and large at the rim."""
    ds = syn.core_snapshots(core_fraction=0.3, core_radius_ratio=0.5)
    maps = core_map(ds, [5.0], span_rev=1.0)
    assert int(maps["n_snapshots"].item()) == 3 and bool(maps["banded"].item())
    l_band = maps.sel(time=5.0, band="L")
    assert float(l_band["core_index"]) == pytest.approx(0.5, abs=0.05)
    assert np.isnan(float(maps["core_index"].sel(time=5.0, band="S")))  # no large bead there
    share = maps["s_share"].sel(time=5.0, band="S").values
    assert np.nanmin(share) == 1.0
    lmap = l_band["s_share"]
    r = np.hypot(*np.meshgrid(maps["x"].values, maps["y"].values))
    centre = float(lmap.values[(r < 0.3 * syn.BED_RADIUS) & np.isfinite(lmap.values)].mean())
    rim = float(lmap.values[(r > 0.7 * syn.BED_RADIUS) & (r < syn.BED_RADIUS) & np.isfinite(lmap.values)].mean())
    # inside half the radius (a quarter of the disc): the L-bands' 4000 x 0.3/1.3 small beads against a
    # quarter of their 500 large ones (8 times the volume each)
    n_core = 4000 * 0.3 / 1.3
    assert centre == pytest.approx(n_core / (n_core + 0.25 * 500 * 8), abs=0.05)
    assert rim == 0.0
    assert list(maps["slice_kind"].sel(time=5.0).values[:10]) == ["L"] * 10
    with pytest.raises(ValueError, match="snapshot_revolutions"):
        core_map(syn.still_bands(n_rev=10.0))


def test_core_index_early_against_the_mixed_bed():
    ds = syn.particle_run([[0.0, 0.05, 0.15, 0.2]], s_first=False, core_fraction=0.3,
                          core_radius_ratio=np.where(syn.rotations(12.0, 0.5) == 0, 1.0, 0.5),
                          rotation=syn.rotations(12.0, 0.5), seed=1)
    res = core_index_early(ds)
    assert res["radial_core_l_bands_early"] == pytest.approx(0.5, abs=0.06)
    assert abs(res["radial_core_mixed_bed"]) < 0.06


def test_cli_coremap(tmp_path, capsys):
    path = tmp_path / "core.nc"
    syn.core_snapshots().to_netcdf(path)
    out = tmp_path / "core.png"
    assert cli.main(["coremap", str(path), "--at", "5", "--span", "1", "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000
    text = capsys.readouterr().out
    assert "L-bands (20 slices): +0.5" in text
    nosnap = tmp_path / "still.nc"
    syn.to_v2(syn.still_bands(n_rev=10.0)).to_netcdf(nosnap)
    assert cli.main(["coremap", str(nosnap), "-o", str(tmp_path / "x.png")]) == 2


def test_cli_analyze_reports_the_measure(tmp_path, capsys):
    import json

    path = tmp_path / "run.nc"
    syn.oscillating_widths(period_rev=4.0, amplitude_m=0.004, n_rev=40.0, seed=1).to_netcdf(path)
    assert cli.main(["analyze", str(path), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["window_source"] == "pre_merging" and res["delta_seg_halves_variance_2_5rev"] > 0
    assert res["delta_seg_halves_variance_dof_2_10rev"] > res["delta_seg_halves_variance_dof_2_5rev"] > 0
    assert cli.main(["analyze", str(path)]) == 0
    assert "delta_seg_halves_variance_2_10rev" in capsys.readouterr().out


def test_cli_analyze_with_a_control_reports_the_comparative_test(tmp_path, capsys):
    """`bandsim analyze RUN --control CONTROL --json`: the key "comparative" holds each component
    and the combined call, each with "significant"; an L-band moving by 4 mm against still bands
    is called (by its position), still bands against other still bands are not."""
    import json

    moving, still, other = (tmp_path / f"{n}.nc" for n in ("moving", "still", "other"))
    syn.oscillating_positions(period_rev=4.0, amplitude_m=0.004, n_rev=40.0, seed=0).to_netcdf(moving)
    syn.still_bands(n_bands=5, n_rev=40.0, seed=1).to_netcdf(still)
    syn.still_bands(n_bands=5, n_rev=40.0, seed=2).to_netcdf(other)
    assert cli.main(["analyze", str(moving), "--control", str(still), "--from", "5", "--to", "40", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)["comparative"]
    assert res["windows_rev"] == [[5.0, 40.0], [5.0, 40.0]] and res["periods_rev"] == [2.0, 5.0]
    assert set(res) >= {"halves", "position", "width", "combined"}
    assert all(isinstance(res[k]["significant"], bool) for k in ("halves", "position", "width", "combined"))
    assert res["combined"]["significant"] and res["position"]["significant"] and res["position"]["ratio"] > 10
    assert cli.main(["analyze", str(other), "--control", str(still), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)["comparative"]
    assert not res["combined"]["significant"] and res["combined"]["p_value"] > 0.01
    assert cli.main(["analyze", str(moving), "--control", str(tmp_path / "missing.nc")]) == 2
