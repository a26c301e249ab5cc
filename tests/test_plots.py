"""The plotting functions write readable, non-trivial PNG files."""

import matplotlib.image as mpimg
import numpy as np
import pandas as pd
import pytest

from bandsim import synthetic as syn
from bandsim import plots
from bandsim.analysis import delta_seg_mixed, delta_seg_series
from bandsim.study import band_count_table as phase_bands
from bandsim.study import oscillation_table as phase_oscillation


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
                                 oscillation_strength=20.0 if osc else 4.0 + 4 * seed, oscillation_threshold=16.0,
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
    table = phase_bands(runs_table, convention="full")
    path = plots.plot_phase_bands(table, tmp_path / "phase_bands.png")
    _check_png(path)


def test_phase_plot_with_missing_cell(runs_table, tmp_path):
    """A (length, contrast) combination without runs leaves an empty cell, not an error."""
    table = phase_oscillation(runs_table.iloc[3:])
    _check_png(plots.plot_phase_oscillation(table, tmp_path / "gap.png"))
    assert np.isfinite(table["over_threshold"]).all()


# ---- the reproduction figures -----------------------------------------------------------------------------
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
    _check_png(plots.plot_phase_bands(phase_bands(df, convention="full"), tmp_path / "full.png"))


# ---- phase diagrams over any two axes, and the end-cap layer --------------------------------------
from bandsim.analysis import phase_cap_layer  # noqa: E402


@pytest.fixture(scope="module")
def sweep_table():
    """A sweep over mu_cap x fill_fraction, 2 seeds per cell, cap layers turning from L to S with mu_cap."""
    rows = []
    for cap in (0.1, 0.5, 1.0):
        for fill in (0.2, 0.35):
            for seed in (1, 2):
                left = "L" if cap < 0.3 else "S" if cap > 0.7 else "mixed"
                rows.append(dict(mu_cap=cap, fill_fraction=fill, seed=seed, oscillating=seed == 1,
                                 oscillation_period_rotations=6.0 if seed == 1 else None,
                                 oscillation_strength=17.0 if seed == 1 else 5.0, oscillation_threshold=16.0,
                                 n_s_bands=1 + seed,
                                 n_l_bands=seed, cap_layer_left=left, cap_layer_right="mixed" if seed == 1 else left,
                                 cap_s_share_left=0.2 + 0.6 * cap, cap_s_share_right=0.5, cap_s_share_bed=0.5))
    return pd.DataFrame(rows)


def _figures(monkeypatch):
    """Every Figure the plots save, in order (the real _save still writes the file)."""
    saved, save = [], plots._save

    def keep(fig, path):
        saved.append(fig)
        return save(fig, path)

    monkeypatch.setattr(plots, "_save", keep)
    return saved


def _labels(fig):
    """(x labels, y labels, colour-bar labels) of a figure's axes."""
    heat = [ax for ax in fig.axes if ax.images]
    bars = [ax for ax in fig.axes if not ax.images]
    return [ax.get_xlabel() for ax in heat], [ax.get_ylabel() for ax in heat], [ax.get_ylabel() for ax in bars]


def test_phase_axis_labels_have_names_and_units():
    assert plots.phase_axis_label("drum_length") == "drum length l (cm)"
    assert plots.phase_axis_label("fill_fraction").endswith("(%)")
    assert plots.phase_axis_label("mu_cap").startswith("end-cap friction") and "(dimensionless)" in \
        plots.phase_axis_label("mu_cap")
    assert plots.phase_axis_label("contrast").endswith("(dimensionless)")
    assert plots.phase_axis_label("not_a_key") == "not_a_key"  # unknown: the column name
    assert plots._tick_labels("fill_fraction", [0.2, 0.35]) == ["20", "35"]
    assert plots._tick_labels("drum_length", [0.4, 1.6]) == ["40", "160"]
    assert plots._tick_labels("not_a_key", [0.25, 3]) == ["0.25", "3"]


def test_phase_plots_over_other_axes(sweep_table, tmp_path, monkeypatch):
    figs = _figures(monkeypatch)
    axes = ("mu_cap", "fill_fraction")
    _check_png(plots.plot_phase_oscillation(phase_oscillation(sweep_table, axes=axes), tmp_path / "o.png", axes=axes))
    _check_png(plots.plot_phase_bands(phase_bands(sweep_table, axes=axes, convention="full"), tmp_path / "b.png",
                                      axes=axes))
    _check_png(plots.plot_phase_cap_layer(phase_cap_layer(sweep_table, axes=axes), tmp_path / "c.png", axes=axes))
    assert len(figs) == 3
    for fig, n_maps in zip(figs, (1, 2, 1)):
        xs, ys, _ = _labels(fig)
        assert xs == [plots.phase_axis_label("mu_cap")] * n_maps and ys == [plots.phase_axis_label("fill_fraction")] * n_maps
        heat = [ax for ax in fig.axes if ax.images][0]
        assert [t.get_text() for t in heat.get_xticklabels()] == ["0.1", "0.5", "1"]
        assert [t.get_text() for t in heat.get_yticklabels()] == ["20", "35"]  # fill in %
    with pytest.raises(ValueError, match="lacks \\['drum_length', 'contrast'\\]"):
        plots.plot_phase_oscillation(phase_oscillation(sweep_table, axes=axes), tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_plot_phase_cap_layer(sweep_table, tmp_path, monkeypatch):
    figs = _figures(monkeypatch)
    axes = ("mu_cap", "fill_fraction")
    table = phase_cap_layer(sweep_table, axes=axes)
    _check_png(plots.plot_phase_cap_layer(table, tmp_path / "cap.png", title="caps", axes=axes))
    fig = figs[-1]
    _, _, bars = _labels(fig)
    assert len(bars) == 1 and "volume share" in bars[0] and "(dimensionless)" in bars[0] and "0.50" in bars[0]
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    # (0.1, fill): caps L, mixed / L, L -> 0 S, 3 L, 1 mixed; (1.0, fill): S, mixed / S, S
    assert texts.count("S 0 / L 3 / mixed 1\nshare 0.38\nn=2") == 2
    assert texts.count("S 3 / L 0 / mixed 1\nshare 0.65\nn=2") == 2
    assert fig.axes[0].get_title() == "caps"
    # a cell whose runs have no cap calls, and a table without the bed's share, still draw
    empty = sweep_table.assign(cap_layer_left=None, cap_layer_right=None, cap_s_share_left=np.nan,
                               cap_s_share_right=np.nan).drop(columns="cap_s_share_bed")
    _check_png(plots.plot_phase_cap_layer(phase_cap_layer(empty, axes=axes), tmp_path / "none.png", axes=axes),
               min_bytes=5_000)
    assert "S 0 / L 0 / mixed 0\nshare: -\nn=2\n(4 caps not called)" in [t.get_text() for t in figs[-1].axes[0].texts]


def test_default_phase_plots_keep_length_and_contrast_labels(runs_table, tmp_path, monkeypatch):
    figs = _figures(monkeypatch)
    plots.plot_phase_oscillation(phase_oscillation(runs_table), tmp_path / "o.png")
    xs, ys, bars = _labels(figs[-1])
    assert xs == ["drum length l (cm)"] and ys[0].startswith("friction contrast") and ys[0].endswith("(dimensionless)")
    assert bars == ["measure / its threshold (dimensionless; line: 1, the threshold)"]
    heat = [ax for ax in figs[-1].axes if ax.images][0]
    assert [t.get_text() for t in heat.get_xticklabels()] == ["40", "80", "160"]


# ---- the comparative test, the paper's descriptors and the core maps ------------------------------
from bandsim.analysis import core_map, descriptor_series, descriptor_spectra, ratio_spectrum  # noqa: E402


def test_plot_ratio_spectrum(tmp_path):
    contrast = [syn.oscillating_positions(period_rev=4.0, amplitude_m=0.004, n_rev=40.0, seed=0)]
    control = [syn.still_bands(n_bands=5, n_rev=40.0, seed=1)]
    ratio = ratio_spectrum(contrast, control, window=(5.0, 40.0))
    _check_png(plots.plot_ratio_spectrum(ratio, tmp_path / "ratio.png"))


def test_plot_descriptors(run, tmp_path):
    series = descriptor_series(run, (10.0, 60.0))
    _check_png(plots.plot_descriptors(series, descriptor_spectra(series), tmp_path / "desc.png"))


def test_plot_core_map(tmp_path):
    maps = core_map(syn.core_snapshots(snapshot_rotation=(5.0, 20.0)), [5.0, 20.0], span_rev=0.5)
    path = plots.plot_core_map(maps, tmp_path / "coremap.png")
    _check_png(path)
    image = mpimg.imread(path)[..., :3]
    orange = np.array([0xE8, 0xA3, 0x3D]) / 255  # an S-band slice's map is all small beads
    assert (np.abs(image - orange).sum(axis=-1) < 0.05).sum() > 500


def test_phase_plots_show_whole_bands_per_seed_and_mark_the_threshold(runs_table, tmp_path, monkeypatch):
    figs = _figures(monkeypatch)
    plots.plot_phase_bands(phase_bands(runs_table, convention="full"), tmp_path / "b.png")
    texts = [t.get_text() for ax in figs[-1].axes for t in ax.texts]
    counts = [t for t in texts if t.lstrip("-").isdigit()]
    assert len(counts) == 2 * 9 * 3  # two panels, nine cells, one column per seed
    assert not any("." in t for t in texts if t[:1].isdigit())  # whole bands only
    assert {"s0", "s1", "s2"} <= set(texts)
    plots.plot_phase_oscillation(phase_oscillation(runs_table), tmp_path / "o.png")
    heat = [ax for ax in figs[-1].axes if ax.images][0]
    outlined = [p for p in heat.patches if p.get_linewidth() >= 3]
    # at contrast 0.5 seeds 0 and 1 oscillate (20 / 16), seed 2 does not: median above 1 in 3 cells
    assert len(outlined) == 3
    labels = [t.get_text() for t in heat.texts]
    assert sum(t.endswith("\ncalled") for t in labels) == 3 and any("median 0.75" in t for t in labels)  # a near miss shows
    # the boundary between called and uncalled cells: dashed segments, none on the grid's rim
    # (the three called cells form the row at contrast 0.5, so only its top edge is a boundary)
    dashed = [ln for ln in heat.lines if ln.get_linestyle() == "--"]
    assert len(dashed) == 3 and all(np.allclose(ln.get_ydata(), [0.5, 0.5]) for ln in dashed)
