"""The plotting functions write readable, non-trivial PNG files."""

import matplotlib.image as mpimg
import numpy as np
import pandas as pd
import pytest

import synthetic as syn
from bandsim import plots
from bandsim.analysis import delta_seg_mixed, delta_seg_series, phase_bands, phase_oscillation


def _check_png(path, min_bytes=8_000):
    assert path.exists() and path.stat().st_size > min_bytes
    image = mpimg.imread(path)
    assert image.ndim == 3 and image.shape[0] > 200 and image.shape[1] > 200
    assert float(image[..., :3].std()) > 0.02  # not a blank canvas


@pytest.fixture(scope="module")
def run():
    return syn.oscillating_positions(period_rev=8.0, n_rev=60.0, seed=0)


@pytest.fixture(scope="module")
def runs_table():
    rows = []
    for length in (0.4, 0.8, 1.6):
        for contrast in (0.5, 0.75, 1.0):
            for seed in range(3):
                osc = contrast < 1 and seed <= (contrast < 0.6)
                rows.append(dict(drum_length=length, contrast=contrast, seed=seed, oscillating=osc,
                                 oscillation_period_rotations=8.0 + seed if osc else None,
                                 n_s_bands=1 + int(4 * length) // 2 + seed % 2, n_l_bands=int(4 * length) // 2 + 1))
    return pd.DataFrame(rows)


def test_plot_spacetime(run, tmp_path):
    path = plots.plot_spacetime(run, tmp_path / "st.png")
    _check_png(path)


def test_plot_spacetime_binary(run, tmp_path):
    path = plots.plot_spacetime_binary(run, tmp_path / "sub" / "binary.png")
    _check_png(path)


def test_plot_delta_seg(run, tmp_path):
    series = delta_seg_series(run)
    path = plots.plot_delta_seg(series, tmp_path / "dseg.png", delta_seg_mixed=delta_seg_mixed(syn.N_SMALL, syn.N_SLICES))
    _check_png(path)
    _check_png(plots.plot_delta_seg(series, tmp_path / "dseg_nofloor.png"))


def test_plot_phase_oscillation(runs_table, tmp_path):
    table = phase_oscillation(runs_table)
    path = plots.plot_phase_oscillation(table, tmp_path / "phase_osc.png")
    _check_png(path)


def test_plot_phase_bands(runs_table, tmp_path):
    table = phase_bands(runs_table)
    path = plots.plot_phase_bands(table, tmp_path / "phase_bands.png")
    _check_png(path)


def test_phase_plot_with_missing_cell(runs_table, tmp_path):
    """A (length, contrast) combination without runs leaves an empty cell, not an error."""
    table = phase_oscillation(runs_table.iloc[3:])
    _check_png(plots.plot_phase_oscillation(table, tmp_path / "gap.png"))
    assert np.isfinite(table["fraction_oscillating"]).all()


# ---- issue 11 figures -----------------------------------------------------------------------------
from bandsim.analysis import band_tracks, radial_core_series  # noqa: E402


@pytest.fixture(scope="module")
def merging_run():
    return syn.merging_snapshots()


def test_plot_drum_side(merging_run, tmp_path):
    """Every grain drawn to scale: the image of the first snapshot differs from the last one's."""
    first = plots.plot_drum_side(merging_run, tmp_path / "side0.png", snapshot=0)
    last = plots.plot_drum_side(merging_run, tmp_path / "side1.png", snapshot=110.0)
    _check_png(first)
    _check_png(last)
    assert not np.array_equal(mpimg.imread(first), mpimg.imread(last))
    with pytest.raises(ValueError, match="snapshot"):
        plots.plot_drum_side(merging_run, tmp_path / "bad.png", snapshot=7)


def test_plot_large_by_band(merging_run, tmp_path):
    path = plots.plot_large_by_band(merging_run, tmp_path / "fig5a.png", t0=40.0)
    _check_png(path)
    image = mpimg.imread(path)[..., :3]
    yellow = np.array([0xE6, 0xC2, 0x29]) / 255  # the first L-band's colour (Fig. 5a)
    assert (np.abs(image - yellow).sum(axis=-1) < 0.05).sum() > 100


def test_plot_band_tracks_and_radial_core(tmp_path):
    tracks, _ = band_tracks(syn.oscillating_positions(period_rev=8.0, n_rev=60.0, seed=0))
    _check_png(plots.plot_band_tracks(tracks, tmp_path / "tracks.png"))
    ds = syn.particle_run([[0.0, 0.05, 0.15, 0.2]], s_first=False, core_fraction=0.3, core_radius_ratio=0.5,
                          rotation=syn.rotations(10.0, 0.5), seed=1)
    _check_png(plots.plot_radial_core(radial_core_series(ds), tmp_path / "core.png"), min_bytes=5_000)


def test_plot_phase_bands_says_its_convention(runs_table, tmp_path):
    df = runs_table.assign(n_s_bands_paper=runs_table["n_s_bands"] - 2, n_l_bands_paper=runs_table["n_l_bands"])
    _check_png(plots.plot_phase_bands(phase_bands(df, convention="paper"), tmp_path / "paper.png"))
