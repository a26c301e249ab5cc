"""Tests of bandsim.analysis on synthetic fields with known answers (bandsim.synthetic)."""

import ast
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.stats import binom

import bandsim
from bandsim import synthetic as syn
from bandsim.analysis import (
    analyze,
    analyze_file,
    band_runs,
    binomial_mean_abs_deviation,
    count_bands,
    delta_seg,
    delta_seg_halves,
    delta_seg_mixed,
    delta_seg_series,
    detect_oscillation,
    final_profile,
    oscillation_from_dataset,
    phase_bands,
    phase_cap_layer,
    phase_oscillation,
    runs_frame,
    validate_schema,
)

# Bound on the false-positive rate for still bands + Poisson noise (docs/analysis.md: measured 0 / 1000).
FPR_BOUND = 0.05


# ---- segregation function -----------------------------------------------------------------------


def test_pure_bands_give_delta_seg_one():
    """Pure S-bands covering half the drum, edges on slice boundaries: Delta_seg = 1 to 1e-12
    whatever the Poisson counts in the S slices (they all stay above the mean). The halves are 1
    exactly without noise and within 3 % with it (the halves' bead counts fluctuate)."""
    ds = syn.still_bands(n_bands=8, s_first=True, noise="poisson", seed=3)  # 10 slices per band
    series = delta_seg_series(ds)
    assert np.allclose(series["delta_seg"], 1.0, atol=1e-12)
    assert np.allclose(series[["delta_seg_left", "delta_seg_right"]], 1.0, atol=0.03)
    exact = delta_seg_series(syn.still_bands(n_bands=8, s_first=True, noise="none", n_rev=5.0))
    assert np.allclose(exact[["delta_seg", "delta_seg_left", "delta_seg_right"]], 1.0, atol=1e-12)


def test_pure_bands_general_fraction():
    """A pure-band state with S covering a fraction f of the length gives 2 (1 - f)."""
    edges, z = syn.slice_grid()
    bounds = np.array([[0.0, 0.1, 0.4]])  # S on [0, 0.1]: f = 1/4
    cs, _ = syn.counts_from_cover(syn.s_cover(bounds, edges), noise="none")
    assert delta_seg(cs[0], z, 0.4) == pytest.approx(1.5, abs=1e-9)


def test_mixed_state_matches_noise_floor():
    """Multinomial random placement: mean Delta_seg within 3 % of the exact expectation."""
    ds = syn.mixed(n_rev=200.0, seed=5)
    expected = delta_seg_mixed(syn.N_SMALL, syn.N_SLICES, syn.DRUM_LENGTH)
    mean = delta_seg_series(ds)["delta_seg"].mean()
    assert 0.0 < expected < 0.2
    assert mean == pytest.approx(expected, rel=0.03)


def test_uniform_profile_is_zero_and_halves_average():
    edges, z = syn.slice_grid()
    assert delta_seg(np.full(z.size, 200), z, syn.DRUM_LENGTH) == pytest.approx(0.0, abs=1e-12)
    rng = np.random.default_rng(0)
    cs = rng.poisson(100, size=(5, z.size))
    left, right = delta_seg_halves(cs, z, syn.DRUM_LENGTH)
    assert np.allclose(delta_seg(cs, z, syn.DRUM_LENGTH), 0.5 * (left + right))


@pytest.mark.parametrize("n,p", [(1, 0.5), (7, 1 / 7), (40, 0.3), (16000, 1 / 80), (10**5, 1 / 400)])
def test_binomial_mad_exact(n, p):
    k = np.arange(n + 1)
    assert binomial_mean_abs_deviation(n, p) == pytest.approx(np.sum(binom.pmf(k, n, p) * np.abs(k - n * p)), rel=1e-9)


def test_delta_seg_mixed_small_case_by_enumeration():
    """2 beads in 2 slices: counts (2,0),(1,1),(0,2) with prob 1/4,1/2,1/4 -> Delta = 1,0,1 -> 1/2."""
    assert delta_seg_mixed(2, 2) == pytest.approx(0.5)
    assert delta_seg_mixed(2, 2, drum_length=1.0, z_range=(0.0, 0.5)) == pytest.approx(0.5)


# ---- bands ----------------------------------------------------------------------------------------


def test_count_bands_known_pattern():
    """S L S L S L S with Poisson noise: 4 S-bands, 3 L-bands, S at both walls, found exactly."""
    for seed in range(3):
        ds = syn.still_bands(n_bands=7, s_first=True, seed=seed)
        result = count_bands(final_profile(ds))
        assert (result["n_s_bands"], result["n_l_bands"]) == (4, 3)
        assert result["wall_bands"] == ["S", "S"]


def test_count_bands_with_radial_core_and_l_at_wall():
    """L S L S L S with a radial core (L-bands hold 30 % of the S density): 3 S, 3 L, walls L/S."""
    ds = syn.still_bands(n_bands=6, s_first=False, core_fraction=0.3, seed=1)
    result = count_bands(final_profile(ds))
    assert (result["n_s_bands"], result["n_l_bands"], result["wall_bands"]) == (3, 3, ["L", "S"])


def test_min_width_merges_thin_runs_and_wall_rule():
    s, l = True, False
    # a 1-slice S spike inside an L-band and a 1-slice L at the right wall are merged away
    profile = [s] * 5 + [l] * 3 + [s] + [l] * 4 + [s] * 6 + [l]
    bands = band_runs(np.array(profile), min_width=2)
    assert [b.species for b in bands] == ["S", "L", "S"]
    assert [b.width for b in bands] == [5, 8, 7]
    # a 2-slice wall band is counted (wall rule); with min_width=3 it is merged
    profile = [l] * 2 + [s] * 6 + [l] * 6
    assert [b.species for b in band_runs(np.array(profile), 2)] == ["L", "S", "L"]
    assert [b.species for b in band_runs(np.array(profile), 3)] == ["S", "L"]


def test_count_bands_threshold_is_mean():
    """Slice "S" only when count > N_s / #slices (a count equal to the mean is "L"); the paper's
    plain rule, without the significance test (6 slices this sparse would be called mixed)."""
    result = count_bands(np.array([3.0, 3.0, 1.0, 1.0, 2.0, 2.0]), significance=False)  # mean 2
    assert result["bands"] == [("S", 0, 2), ("L", 2, 6)]


# ---- oscillations ---------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1])
def test_detects_oscillating_positions(seed):
    ds = syn.oscillating_positions(period_rev=8.0, amplitude_m=0.012, seed=seed)
    res = oscillation_from_dataset(ds)
    assert res.oscillating
    assert res.period_rotations == pytest.approx(8.0, rel=0.10)
    assert res.strength > res.threshold


@pytest.mark.parametrize("seed", [0, 1])
def test_detects_oscillating_widths(seed):
    ds = syn.oscillating_widths(period_rev=12.0, amplitude_m=0.008, seed=seed)
    res = oscillation_from_dataset(ds)
    assert res.oscillating
    assert res.period_rotations == pytest.approx(12.0, rel=0.10)


def test_detects_weak_and_fast_oscillation():
    """A 1 mm (1/5 slice) position oscillation and a 1.3-revolution one are still found."""
    weak = oscillation_from_dataset(syn.oscillating_positions(period_rev=8.0, amplitude_m=0.001, seed=2))
    assert weak.oscillating and weak.period_rotations == pytest.approx(8.0, rel=0.10)
    fast = oscillation_from_dataset(syn.oscillating_positions(period_rev=1.3, seed=2))
    assert fast.oscillating and fast.period_rotations == pytest.approx(1.3, rel=0.10)


@pytest.mark.parametrize("seed", range(4))
def test_still_bands_with_poisson_noise_not_flagged(seed):
    ds = syn.still_bands(n_bands=5, n_rev=200.0, seed=seed)
    res = oscillation_from_dataset(ds)
    assert not res.oscillating
    assert res.period_rotations is None
    assert res.strength < res.threshold


def test_transient_is_skipped():
    """Oscillation in the first half of the record only: found with the default 20 % transient,
    ignored once ``transient_fraction`` skips past it (and a 15 % burst is ignored by default)."""
    osc = syn.oscillating_positions(period_rev=4.0, seed=3)
    still = syn.still_bands(n_bands=5, n_rev=200.0, seed=3)
    rot = still["rotation"].values
    for frac, found, skip in [(0.5, True, 0.2), (0.5, False, 0.6), (0.15, False, 0.2)]:
        cs = still["cs"].values.copy()
        n = int(frac * cs.shape[0])
        cs[:n] = osc["cs"].values[:n]
        assert detect_oscillation(cs, rot, transient_fraction=skip).oscillating is found, (frac, skip)


def _false_positive_rate(field, n_trials: int, seed: int) -> float:
    """Fraction of the fields ``field(rng) -> (cs, rotation)`` called oscillating."""
    streams = np.random.SeedSequence(seed).spawn(n_trials)
    return float(np.mean([detect_oscillation(*field(np.random.default_rng(ss))).oscillating for ss in streams]))


def test_false_positive_rate_below_bound():
    """Still random band patterns with Poisson noise (40 slices, 400 samples every 0.5 rev)."""
    size = syn.Size("test", 10_000, 40, 200.0, 0.5, 0.2)
    assert _false_positive_rate(lambda rng: syn.null_field(rng, size, "still"), 100, 2024) <= FPR_BOUND


def test_false_positive_rate_worst_case_noise():
    """One slice of white noise (two degrees of freedom per bin, the case K is set for): ~alpha."""

    def one_slice(rng):
        return rng.normal(100.0, 10.0, size=(300, 1)), 0.5 * np.arange(300)

    assert _false_positive_rate(one_slice, 150, 7) <= FPR_BOUND


def test_short_record_not_tested():
    rot = 0.5 * np.arange(12)
    res = detect_oscillation(np.random.default_rng(0).poisson(50, size=(12, 20)), rot)
    assert res.oscillating is False and res.strength is None and res.period_rotations is None


# ---- metrics --------------------------------------------------------------------------------------

EXPECTED_TYPES = {
    "delta_seg": float,
    "delta_seg_left": float,
    "delta_seg_right": float,
    "delta_seg_mixed": float,
    "n_s_bands": int,
    "n_l_bands": int,
    "wall_bands": list,
    "oscillating": bool,
    "oscillation_strength": float,
    "rotations": float,
    "drum_length": float,
    "rotation_rate": float,
    "n_small": int,
    "n_large": int,
    "seed": int,
    "contrast": float,
    "params": dict,
}


def _check_plain(value):
    assert value is None or isinstance(value, (bool, int, float, str, list, dict)), type(value)
    if isinstance(value, dict):
        for v in value.values():
            _check_plain(v)
    if isinstance(value, list):
        for v in value:
            _check_plain(v)


def test_analyze_keys_types_json():
    ds = syn.oscillating_widths(period_rev=12.0, seed=4)
    result = analyze(ds)
    for key, typ in EXPECTED_TYPES.items():
        assert isinstance(result[key], typ), (key, type(result[key]))
    assert isinstance(result["oscillation_period_rotations"], float)
    assert result["oscillating"] is True
    assert result["oscillation_period_rotations"] == pytest.approx(12.0, rel=0.1)
    assert (result["n_s_bands"], result["n_l_bands"], result["wall_bands"]) == (2, 3, ["L", "L"])
    assert result["rotations"] == pytest.approx(200.0)
    assert result["contrast"] == pytest.approx(0.5)
    assert result["params"]["filling_fraction"] is None
    assert all(isinstance(w, str) for w in result["wall_bands"])
    _check_plain(result)
    assert json.loads(json.dumps(result, allow_nan=False)) == result


def test_analyze_still_run_and_without_config_json():
    ds = syn.still_bands(n_bands=7, seed=2)
    del ds.attrs["config_json"]
    result = analyze(ds)
    assert result["oscillating"] is False and result["oscillation_period_rotations"] is None
    assert result["params"]["mu_ss"] == pytest.approx(0.3)
    assert result["params"]["filling_fraction"] is None  # "none" attribute -> None
    assert result["delta_seg"] > 10 * result["delta_seg_mixed"]
    json.dumps(result, allow_nan=False)


def test_analyze_file_roundtrip(tmp_path):
    ds = syn.still_bands(n_bands=7, seed=0)
    path = tmp_path / "run.nc"
    ds.to_netcdf(path, format="NETCDF4")
    from_file = analyze_file(path)
    assert from_file == analyze(ds)
    path.unlink()  # the file was closed


@pytest.mark.parametrize("missing", ["cs", "cl", "rotation", "z"])
def test_validate_schema_rejects_missing_variable(missing):
    ds = syn.still_bands(n_rev=10.0)
    bad = ds.drop_vars(missing)
    with pytest.raises(ValueError, match=repr(missing)):
        validate_schema(bad)
    with pytest.raises(ValueError, match=repr(missing)):
        analyze(bad)


def test_validate_schema_names_every_missing_attribute():
    ds = syn.still_bands(n_rev=10.0)
    for key in ("drum_length", "n_small"):
        del ds.attrs[key]
    with pytest.raises(ValueError) as err:
        validate_schema(ds)
    assert "'drum_length'" in str(err.value) and "'n_small'" in str(err.value)
    validate_schema(syn.still_bands(n_rev=10.0))  # a complete file passes


ENGINE = ("bandsim.kernels", "bandsim.simulate", "bandsim.params")


def _imported_modules(path, package):
    """Absolute names of every module imported by a source file (relative imports resolved)."""
    tree = ast.parse(path.read_text())
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            names += [base] + [f"{base}.{a.name}" for a in node.names]
    return names


def test_analysis_never_imports_the_engine():
    src = Path(bandsim.__file__).parent
    files = [(f, "bandsim.analysis") for f in (src / "analysis").glob("*.py")] + [(src / "plots.py", "bandsim")]
    assert len(files) >= 7
    for path, package in files:
        for name in _imported_modules(path, package):
            assert not name.startswith(ENGINE), f"{path.name} imports {name}"


# ---- summary tables -------------------------------------------------------------------------------


def _runs_table():
    rows = []
    for length in (0.4, 0.8):
        for contrast in (0.5, 1.0):
            for seed in range(4):
                osc = contrast < 1 and seed < (3 if length == 0.4 else 1)
                rows.append(
                    dict(drum_length=length, contrast=contrast, seed=seed, oscillating=osc,
                         oscillation_period_rotations=10.0 + seed if osc else None,
                         n_s_bands=2 + seed % 2 + int(length == 0.8), n_l_bands=1 + seed % 2)
                )
    return pd.DataFrame(rows)


def test_phase_oscillation_table():
    table = phase_oscillation(_runs_table()).set_index(["drum_length", "contrast"])
    assert table.loc[(0.4, 0.5), "n_seeds"] == 4
    assert table.loc[(0.4, 0.5), "fraction_oscillating"] == pytest.approx(0.75)
    assert table.loc[(0.4, 0.5), "median_period_rotations"] == pytest.approx(11.0)
    assert table.loc[(0.8, 0.5), "fraction_oscillating"] == pytest.approx(0.25)
    assert table.loc[(0.4, 1.0), "fraction_oscillating"] == 0.0
    assert np.isnan(table.loc[(0.4, 1.0), "median_period_rotations"])


def test_phase_bands_table():
    table = phase_bands(_runs_table(), convention="full").set_index(["drum_length", "contrast"])
    row = table.loc[(0.8, 1.0)]
    assert (row["n_s_bands_min"], row["n_s_bands_mode"], row["n_s_bands_max"]) == (3, 3, 4)  # a tie: the smaller
    assert (row["n_l_bands_min"], row["n_l_bands_max"], row["n_seeds"]) == (1, 2, 4)


def _sweep_table():
    """A sweep study's run table over mu_cap x fill_fraction (drum_length and contrast constant):
    cells (0.1, 0.2) with seeds 1-3, (1.0, 0.2) with seeds 1-2, (0.1, 0.35) with seed 1."""
    rows = [
        # mu_cap, fill, seed, oscillating, period, n_s, n_l, cap calls (left, right), S shares (left, right)
        (0.1, 0.20, 1, True, 6.0, 2, 1, ("S", "S"), (0.9, 0.8)),
        (0.1, 0.20, 2, True, 8.0, 3, 2, ("S", "mixed"), (0.7, 0.5)),
        (0.1, 0.20, 3, False, None, 4, 2, ("L", "S"), (0.2, 0.6)),
        (1.0, 0.20, 1, False, None, 1, 1, ("mixed", "L"), (0.5, 0.1)),
        (1.0, 0.20, 2, False, None, 1, 2, ("L", "mixed"), (0.3, 0.4)),
        (0.1, 0.35, 1, False, 9.0, 5, 4, (None, None), (None, None)),  # no cap histograms
    ]
    return pd.DataFrame([
        dict(drum_length=0.1, contrast=1.0, mu_cap=cap, fill_fraction=fill, seed=seed, oscillating=osc,
             oscillation_period_rotations=period, n_s_bands=n_s, n_l_bands=n_l,
             cap_layer_left=calls[0], cap_layer_right=calls[1], cap_s_share_left=shares[0],
             cap_s_share_right=shares[1], cap_s_share_bed=0.5)
        for cap, fill, seed, osc, period, n_s, n_l, calls, shares in rows])


SWEEP_AXES = ("mu_cap", "fill_fraction")


def test_phase_tables_over_other_axes():
    df = _sweep_table()
    osc = phase_oscillation(df, axes=SWEEP_AXES)
    assert list(osc.columns[:2]) == list(SWEEP_AXES) and list(osc.columns[2:7]) == [
        "n_seeds", "n_runs", "n_oscillating", "fraction_oscillating", "median_period_rotations"]
    assert list(zip(osc["mu_cap"], osc["fill_fraction"])) == [(0.1, 0.2), (0.1, 0.35), (1.0, 0.2)]
    cell = osc.set_index(list(SWEEP_AXES))
    assert cell.loc[(0.1, 0.2), "n_seeds"] == 3 and cell.loc[(0.1, 0.2), "n_oscillating"] == 2
    assert cell.loc[(0.1, 0.2), "fraction_oscillating"] == pytest.approx(2 / 3)
    assert cell.loc[(0.1, 0.2), "median_period_rotations"] == pytest.approx(7.0)
    assert np.isnan(cell.loc[(0.1, 0.35), "median_period_rotations"])  # a period without oscillation is ignored
    bands = phase_bands(df, convention="full", axes=SWEEP_AXES).set_index(list(SWEEP_AXES))
    assert list(bands.columns[:2]) == ["n_seeds", "n_runs"]
    row = bands.loc[(0.1, 0.2)]
    assert (row["n_s_bands_min"], row["n_s_bands_mode"], row["n_s_bands_max"]) == (2, 2, 4)
    assert (row["n_l_bands_mode"], bands.loc[(1.0, 0.2), "n_l_bands_mode"]) == (2, 1)
    # the default axes still give one cell here: every run has the same length and contrast
    assert len(phase_oscillation(df)) == 1 and list(phase_bands(df, "full").columns[:2]) == ["drum_length", "contrast"]
    # axes in the other order: the same cells, the first axis first
    swapped = phase_oscillation(df, axes=SWEEP_AXES[::-1])
    assert list(swapped.columns[:2]) == list(SWEEP_AXES[::-1]) and len(swapped) == 3


def test_phase_cap_layer_table():
    table = phase_cap_layer(_sweep_table(), axes=SWEEP_AXES)
    assert list(table.columns) == list(SWEEP_AXES) + [
        "n_seeds", "n_runs", "n_caps_s", "n_caps_l", "n_caps_mixed", "n_caps_none", "cap_layer_majority",
        "cap_s_share_mean", "cap_s_share_bed"]
    cell = table.set_index(list(SWEEP_AXES))
    a, b, c = cell.loc[(0.1, 0.2)], cell.loc[(1.0, 0.2)], cell.loc[(0.1, 0.35)]
    # (0.1, 0.2): caps S S / S mixed / L S -> 4 S, 1 L, 1 mixed; shares (0.9+0.8+0.7+0.5+0.2+0.6)/6
    assert (a["n_seeds"], a["n_runs"], a["n_caps_s"], a["n_caps_l"], a["n_caps_mixed"], a["n_caps_none"]) == (
        3, 3, 4, 1, 1, 0)
    assert a["cap_layer_majority"] == "S" and a["cap_s_share_mean"] == pytest.approx(3.7 / 6)
    # (1.0, 0.2): mixed L / L mixed -> a tie of L and mixed
    assert (b["n_caps_s"], b["n_caps_l"], b["n_caps_mixed"], b["cap_layer_majority"]) == (0, 2, 2, "L/mixed")
    assert b["cap_s_share_mean"] == pytest.approx(0.325) and b["cap_s_share_bed"] == 0.5
    # (0.1, 0.35): no calls, no shares
    assert (c["n_caps_s"], c["n_caps_l"], c["n_caps_mixed"], c["n_caps_none"]) == (0, 0, 0, 2)
    assert pd.isna(c["cap_layer_majority"]) and np.isnan(c["cap_s_share_mean"])
    # from a CSV (empty cells for no call) the same table; without cap_s_share_bed its column is NaN
    import io

    buffer = io.StringIO()
    _sweep_table().drop(columns="cap_s_share_bed").to_csv(buffer, index=False)
    again = phase_cap_layer(pd.read_csv(io.StringIO(buffer.getvalue())), axes=SWEEP_AXES)
    assert (again["n_caps_s"] == table["n_caps_s"]).all() and again["cap_s_share_bed"].isna().all()
    assert np.allclose(again["cap_s_share_mean"], table["cap_s_share_mean"], equal_nan=True)


def test_phase_tables_refuse_bad_input():
    df = _sweep_table()
    with pytest.raises(ValueError, match="lacks columns \\['mu_cap_s'\\]"):
        phase_oscillation(df, axes=("mu_cap_s", "fill_fraction"))
    for axes in (("mu_cap",), ("mu_cap", "mu_cap"), ("mu_cap", "fill_fraction", "seed")):
        with pytest.raises(ValueError, match="axes = "):
            phase_bands(df, axes=axes)
    with pytest.raises(ValueError, match="cap_layer_right holds \\['X'\\]; allowed: S, L, mixed"):
        phase_cap_layer(df.assign(cap_layer_right="X"), axes=SWEEP_AXES)
    with pytest.raises(ValueError, match="cap_s_share_left"):
        phase_cap_layer(df.drop(columns="cap_s_share_left"), axes=SWEEP_AXES)


def test_runs_frame_from_analyze():
    records = [analyze(syn.still_bands(n_rev=40.0, seed=s)) for s in range(2)]
    df = runs_frame(records)
    assert {"drum_length", "contrast", "seed", "oscillating", "n_s_bands", "params.mu_ss"} <= set(df.columns)
    table = phase_oscillation(df)
    assert len(table) == 1 and table["n_seeds"].iloc[0] == 2


# ==== calls that survive growth, plateaus, steps, merging and counting noise =====================
# Fields at 0.1-revolution sampling (the study's), 80 slices of 5 mm, 16,000 small beads.

from bandsim import cli  # noqa: E402
from bandsim.analysis import (  # noqa: E402
    band_critical_value,
    band_motion_summary,
    band_tracks,
    cap_layers,
    final_window,
    halves_phase,
    merging_shares,
    mixed_expectation,
    open_run,
    radial_core_series,
    RunFileError,
)


@pytest.mark.parametrize("seed", [0, 1])
def test_growth_then_plateau_is_not_an_oscillation(seed):
    """The shape of the paper's Fig. 2 (a rise, then a sharp plateau) is not oscillating."""
    ds = syn.growth_then_plateau(t_plateau=100.0, sample_every_rev=0.1, seed=seed)
    res = oscillation_from_dataset(ds)
    assert not res.oscillating and res.strength < 0.25 * res.threshold


@pytest.mark.parametrize("make", [
    lambda s: syn.contrast_step(t_step=70.0, sample_every_rev=0.1, seed=s),
    lambda s: syn.contrast_step(t_step=150.0, before=0.2, sample_every_rev=0.1, seed=s),
    lambda s: syn.merging(t_start=80.0, duration_rev=40.0, sample_every_rev=0.1, seed=s),
    lambda s: syn.merging(t_start=120.0, duration_rev=1.0, sample_every_rev=0.1, seed=s),
    lambda s: syn.evolving_bands(syn.equal_boundaries(5), s_first=False, sample_every_rev=0.1, seed=s,
                                 contrast=lambda r: 1.0 - np.exp(-r / 120.0)),
], ids=["step-early", "step-late", "slow-merging", "fast-merging", "growing"])
def test_steps_merging_growth_are_not_oscillations(make):
    for seed in (0, 1):
        res = oscillation_from_dataset(make(seed))
        assert not res.oscillating and res.strength < 0.25 * res.threshold, (seed, res)


def test_oscillation_found_in_the_window_before_merging():
    """Run C's story: a band oscillates (period 5 rev) until a merging at 100 rev. The window
    before the merging finds it; the window after it does not; the whole record still does."""
    ds = syn.merging(t_start=100.0, duration_rev=10.0, sample_every_rev=0.1, oscillation=(5.0, 0.004), seed=3)
    before = oscillation_from_dataset(ds, window=(10.0, 100.0))
    assert before.oscillating and before.period_rotations == pytest.approx(5.0, rel=0.03)
    assert (before.window_from_rev, before.window_to_rev) == (10.0, 100.0)
    after = oscillation_from_dataset(ds, window=(115.0, 200.0))
    assert not after.oscillating
    result = analyze(ds, window=(10.0, 100.0))
    assert result["oscillating"] and (result["window_from_rev"], result["window_to_rev"]) == (10.0, 100.0)
    assert analyze(ds, window=(115.0, None))["oscillating"] is False


def test_window_errors_name_the_value():
    ds = syn.still_bands(n_rev=20.0)
    with pytest.raises(ValueError, match="from < to"):
        analyze(ds, window=(15.0, 5.0))
    with pytest.raises(ValueError, match="outside the record"):
        analyze(ds, window=(30.0, 40.0))


def test_a_periodicity_needs_four_cycles():
    """A strong band motion of period 50 rev in a 160-rev window (3.2 cycles) is not called an
    oscillation; the same motion at 30 rev (5.3 cycles) is."""
    slow = oscillation_from_dataset(syn.oscillating_positions(period_rev=50.0, amplitude_m=0.01, seed=1))
    assert not slow.oscillating
    fast = oscillation_from_dataset(syn.oscillating_positions(period_rev=30.0, amplitude_m=0.01, seed=1))
    assert fast.oscillating and fast.period_rotations == pytest.approx(30.0, rel=0.1)


# ---- band significance ---------------------------------------------------------------------------


def test_mixed_bed_reports_mixed_and_no_band():
    for seed in range(5):
        ds = syn.mixed(n_rev=20.0, seed=seed)
        result = analyze(ds)
        assert result["band_state"] == "mixed"
        assert (result["n_s_bands"], result["n_l_bands"]) == (0, 0)
        assert (result["n_s_bands_paper"], result["n_l_bands_paper"]) == (0, 0)
        assert result["wall_bands"] == [None, None]


def test_false_band_rate_is_the_level():
    """400 single snapshots of a mixed bed (multinomial, 2,000 beads in 40 slices): bands are
    reported in a fraction consistent with the level of 1 % (at most 12 of 400: P < 1e-3)."""
    rng = np.random.default_rng(11)
    false = sum(count_bands(rng.multinomial(2000, np.full(40, 1 / 40)).astype(float))["state"] != "mixed"
                for _ in range(400))
    assert false <= 12


def test_critical_value_is_reproducible_and_grows_with_slices():
    c40 = band_critical_value(40)
    assert c40 == band_critical_value(40)
    assert 2.5 < band_critical_value(20) < c40 < band_critical_value(80) < 5.0


def test_weak_bands_are_found_and_noise_bands_are_not():
    """Bands at 30 % contrast over a uniform mixture (16,000 beads) are counted exactly; the same
    pattern at 1 % contrast is within counting noise and called mixed."""
    edges, _ = syn.slice_grid()
    cover = syn.s_cover(syn.equal_boundaries(5), edges, s_first=False)
    strong, _ = syn.counts_from_cover(cover, contrast=0.3, rng=2)
    res = count_bands(strong[0].astype(float))
    assert res["state"] == "banded" and (res["n_s_bands"], res["n_l_bands"]) == (2, 3)
    faint, _ = syn.counts_from_cover(cover, contrast=0.01, rng=2)
    assert count_bands(faint[0].astype(float))["state"] == "mixed"


def test_mixed_expectation_removes_excluded_volume():
    """A small bead's centre lies in [R_S, l - R_S]: the end slices of 5 mm expect (5 - 2.4)/5 of
    a full slice, and the probabilities add up to 1."""
    _, z = syn.slice_grid(0.2, 40)
    e, p = mixed_expectation(z, 0.2, 1000.0, 2.4e-3)
    assert p.sum() == pytest.approx(1.0)
    assert e[0] / e[1] == pytest.approx(2.6 / 5.0) and e[-1] == pytest.approx(e[0])
    assert np.allclose(e[1:-1], e[1])


# ---- the paper's counting convention -------------------------------------------------------------


def test_paper_convention_leaves_out_wall_s_bands():
    """Run A's final state in the paper's words, 5 L-bands and 4 S-bands with S-bands next to both
    walls: S L S L S L S L S L S, 6 S + 5 L in full, 4 S + 5 L in the paper's convention."""
    result = analyze(syn.still_bands(n_bands=11, s_first=True, n_rev=20.0, seed=4))
    assert (result["n_s_bands"], result["n_l_bands"]) == (6, 5)
    assert (result["n_s_bands_paper"], result["n_l_bands_paper"]) == (4, 5)
    assert result["wall_bands"] == ["S", "S"]
    runs_bc = analyze(syn.still_bands(n_bands=5, s_first=False, n_rev=20.0, seed=4))  # L S L S L: 3 L + 2 S
    assert (runs_bc["n_s_bands_paper"], runs_bc["n_l_bands_paper"]) == (2, 3) == (
        runs_bc["n_s_bands"], runs_bc["n_l_bands"])


def test_phase_bands_in_either_convention():
    df = pd.DataFrame(dict(drum_length=[0.4] * 2, contrast=[0.5] * 2, seed=[1, 2], n_s_bands=[3, 4],
                           n_l_bands=[2, 3], n_s_bands_paper=[1, 2], n_l_bands_paper=[2, 3]))
    full, paper = phase_bands(df, convention="full"), phase_bands(df)  # the paper's convention by default
    assert full["n_s_bands_by_seed"].iloc[0] == "s1:3, s2:4" and full.attrs["convention"] == "full"
    assert paper["n_s_bands_by_seed"].iloc[0] == "s1:1, s2:2" and paper.attrs["convention"] == "paper"
    assert "convention" not in full.columns  # phase_bands.csv keeps its columns


# ---- partial Delta_seg ---------------------------------------------------------------------------


def test_partial_delta_seg_paper_and_half_normalised():
    """S pure on [0, l/4] (c_s = 4 cbar there): Delta_seg = 2 (1 - 1/4) = 1.5. Paper's literal
    partial functions (1/l): left = (1/l)(3 l/4 + l/4) = 1, right = (1/l)(l/2) = 0.5, adding up
    to 1.5; half-normalised (2/l): 2 and 1, averaging to 1.5."""
    edges, z = syn.slice_grid()
    cs, _ = syn.counts_from_cover(syn.s_cover(np.array([[0.0, 0.1, 0.4]]), edges), noise="none")
    ds = syn.make_dataset(np.repeat(cs, 3, axis=0), rotation=np.array([0.0, 0.5, 1.0]))
    row = delta_seg_series(ds).iloc[0]
    assert row["delta_seg"] == pytest.approx(1.5, abs=1e-9)
    assert (row["delta_seg_left_paper"], row["delta_seg_right_paper"]) == (pytest.approx(1.0), pytest.approx(0.5))
    assert (row["delta_seg_left"], row["delta_seg_right"]) == (pytest.approx(2.0), pytest.approx(1.0))
    assert not any(c.endswith("_halfnorm") for c in delta_seg_series(ds).columns)  # one name per half
    left, right = delta_seg_halves(cs, z, syn.DRUM_LENGTH, normalise="paper")
    assert float(left[0] + right[0]) == pytest.approx(float(delta_seg(cs, z, syn.DRUM_LENGTH)[0]))
    for old in ("drum", "halfnorm"):  # the earlier vocabularies: an error naming the allowed ones
        with pytest.raises(ValueError, match="allowed: 'range', 'paper'"):
            delta_seg_halves(cs, z, syn.DRUM_LENGTH, normalise=old)


# ---- schema v2: cap layers and the radial core ---------------------------------------------------


@pytest.fixture(scope="module")
def mixed_particles():
    """A mixed bed placed bead by bead (excluded volume at the caps), 100 rev every 0.5 rev."""
    return syn.particle_run([[0.0, 0.2]], mixed=True, rotation=syn.rotations(100.0, 0.5), seed=21)


def test_cap_layer_of_a_mixed_bed_is_mixed(mixed_particles):
    """Centre counts are biased at a flat cap (the end slices hold more small-bead volume than the
    bed), but by surface gap the contact layer has the bed's mixture: both caps "mixed"."""
    ds = mixed_particles
    final = final_profile(ds)
    cl_end = ds["cl"].values[-21:, [0, -1]].mean(axis=0)
    share_end = final[[0, -1]] * syn.R_S**3 / (final[[0, -1]] * syn.R_S**3 + cl_end * syn.R_L**3)
    assert np.all(share_end > 0.7)  # the bias, against 0.5 in the bed
    res = cap_layers(ds, final_window(ds["rotation"].values))
    assert res["cap_layer_left"] == res["cap_layer_right"] == "mixed"
    assert res["cap_s_share_bed"] == pytest.approx(0.5, abs=1e-3)
    assert analyze(ds)["band_state"] == "mixed"


def test_cap_layers_of_each_species_are_found():
    ds = syn.particle_run([[0.0, 0.2]], mixed=True, cap_layer=("S", "L"), rotation=syn.rotations(100.0, 0.5),
                          seed=22)
    result = analyze(ds)
    assert (result["cap_layer_left"], result["cap_layer_right"]) == ("S", "L")
    assert result["cap_s_share_left"] == pytest.approx(1.0) and result["cap_s_share_right"] == pytest.approx(0.0)


def test_cap_layers_absent_in_schema_v1():
    result = analyze(syn.still_bands(n_rev=10.0))
    assert result["cap_layer_left"] is None and result["radial_core_l_bands"] is None


def test_radial_core_inside_l_bands():
    """L S L with 30 % of the S density inside the L-bands, held in a disc of half the bed's
    radius: the core index in the L-bands is 1 - 1/2 = 0.5 (mean distances 2/3 of each disc's
    radius); the whole-drum index is diluted by the S-band's small beads."""
    ds = syn.particle_run([[0.0, 0.05, 0.15, 0.2]], s_first=False, core_fraction=0.3, core_radius_ratio=0.5,
                          rotation=syn.rotations(20.0, 0.5), seed=23)
    result = analyze(ds)
    assert result["radial_core_l_bands"] == pytest.approx(0.5, abs=0.05)
    per_band = result["radial_core_per_l_band"]
    assert [b["band"] for b in per_band] == [0, 2]
    assert all(b["core"] == pytest.approx(0.5, abs=0.07) for b in per_band)
    series = radial_core_series(ds)
    assert series["core_all"].mean() < result["radial_core_l_bands"] - 0.15


def test_radial_core_series_follows_a_dying_core():
    """The core shrinks from half the bed's radius to none over 40 rev: the series falls from
    0.5 to 0 (index 1 - ratio at each sample)."""
    rot = syn.rotations(40.0, 0.5)
    ratio = np.linspace(0.5, 1.0, rot.size)
    ds = syn.particle_run([[0.0, 0.05, 0.15, 0.2]], s_first=False, core_fraction=0.4, core_radius_ratio=ratio,
                          rotation=rot, seed=24)
    series = radial_core_series(ds)
    early, late = series["core_l_bands"].iloc[:10].mean(), series["core_l_bands"].iloc[-10:].mean()
    assert early == pytest.approx(1 - ratio[:10].mean(), abs=0.06)
    assert late == pytest.approx(0.0, abs=0.06)


# ---- bad input -----------------------------------------------------------------------------------


def _bad_files(tmp_path):
    good = tmp_path / "good.nc"
    syn.still_bands(n_rev=10.0).to_netcdf(good, format="NETCDF4")
    data = good.read_bytes()
    truncated = tmp_path / "truncated.nc"
    truncated.write_bytes(data[: len(data) // 2])
    text = tmp_path / "notes.nc"
    text.write_text("this is not a run file\n")
    return truncated, text


def test_bad_run_files_exit_2_with_one_line(tmp_path, capfd):
    truncated, text = _bad_files(tmp_path)
    for path, what in ((truncated, "truncated or damaged"), (text, "not a netCDF file")):
        for command in (["analyze", str(path)], ["merging", str(path), "--t0", "1"]):
            assert cli.main(command) == 2
            out, err = capfd.readouterr()
            lines = [line for line in err.splitlines() if line.strip()]
            assert len(lines) == 1 and str(path) in lines[0] and what in lines[0], err
            assert "Traceback" not in err and out == ""
    with pytest.raises(RunFileError, match="not a netCDF file"):
        open_run(text)


def test_cli_analyze_window(tmp_path, capsys):
    path = tmp_path / "run.nc"
    syn.oscillating_positions(period_rev=4.0, n_rev=60.0, seed=5).to_netcdf(path, format="NETCDF4")
    assert cli.main(["analyze", str(path), "--from", "20", "--to", "50", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert (result["window_from_rev"], result["window_to_rev"]) == (20.0, 50.0)
    assert result["oscillating"] and result["oscillation_period_rotations"] == pytest.approx(4.0, rel=0.05)


# ==== band motion, the phase of the halves, merging ==============================================


def _band_row(summary, species, at_wall=False):
    return [m for m in summary if m["species"] == species and m["at_wall"] == at_wall]


def test_band_tracks_l_band_moves_s_band_breathes():
    """S L S L S, both L-bands moving sideways by +-12 mm at constant width, in antiphase: the
    L-bands' centres oscillate by 12 mm and their widths not at all; the middle S-band (between
    them) keeps its centre while its width oscillates by 24 mm."""
    ds = syn.oscillating_positions(period_rev=8.0, amplitude_m=0.012, seed=6)
    result = analyze(ds)
    tracks, bands = band_tracks(ds)
    assert [b["species"] for b in bands] == ["S", "L", "S", "L", "S"]
    summary = band_motion_summary(tracks, 1 / 8.0)
    for band in _band_row(summary, "L"):
        assert band["centre_amplitude_m"] == pytest.approx(0.012, rel=0.08)
        assert band["width_amplitude_m"] < 0.001
    middle = summary[2]
    assert middle["width_amplitude_m"] == pytest.approx(0.024, rel=0.08) and middle["centre_amplitude_m"] < 0.001
    phase = abs((summary[1]["centre_phase_deg"] - summary[3]["centre_phase_deg"] + 180) % 360 - 180)
    assert phase > 170  # neighbouring L-bands in antiphase
    assert result["l_band_position_amplitude_m"] == pytest.approx(0.012, rel=0.08)
    assert result["l_band_width_amplitude_m"] < 0.001


def test_band_tracks_s_bands_breathe_at_fixed_position():
    ds = syn.oscillating_widths(period_rev=12.0, amplitude_m=0.008, seed=7)
    result = analyze(ds)
    assert result["s_band_width_amplitude_m"] == pytest.approx(0.008, rel=0.08)
    assert result["s_band_position_amplitude_m"] < 0.0008


@pytest.mark.parametrize("antiphase,expected", [(True, 180.0), (False, 0.0)])
def test_halves_phase(antiphase, expected):
    """Two S-bands breathing in antiphase (one in each half) make Delta_left and Delta_right
    oscillate in antiphase; breathing in phase, in phase."""
    ds = syn.oscillating_widths(period_rev=12.0, amplitude_m=0.008, seed=8, antiphase=antiphase)
    res = halves_phase(delta_seg_series(ds), 1 / 12.0)
    assert abs((res["halves_phase_deg"] - expected + 180) % 360 - 180) < 10
    assert res["halves_out_of_phase"] is antiphase
    assert (res["halves_correlation"] < -0.2) if antiphase else (res["halves_correlation"] > 0.2)
    result = analyze(ds)
    assert result["halves_out_of_phase"] is antiphase


@pytest.fixture(scope="module")
def merging_run():
    return syn.merging_snapshots()


def test_merging_shares_constructed_case(merging_run):
    """The constructed merging of bandsim.synthetic (merging_snapshots), answers known by
    construction: L2 sends 99 of its 100 grains right and 1 left; S3 disappears, 30 % left and
    70 % right."""
    res = merging_shares(merging_run, 40.0)
    assert (res["t0_rev"], res["t1_rev"]) == (40.0, 110.0)
    assert [b["species"] for b in res["bands_t0"]] == list("LSLSLSL")
    assert [b["species"] for b in res["bands_t1"]] == list("LSLSL")
    assert [round(100 * b["z_to_m"]) for b in res["bands_t1"]] == [6, 14, 26, 36, 42]
    final_l = {f["band"]: f for f in res["L"]["final"]}
    assert final_l[0]["n_grains"] == 101 and final_l[0]["origin"] == {0: pytest.approx(100 / 101),
                                                                       2: pytest.approx(1 / 101)}
    assert final_l[2]["origin"] == {2: pytest.approx(99 / 199), 4: pytest.approx(100 / 199)}
    assert final_l[4]["origin"] == {6: 1.0}
    fate = {f["band"]: f["fate"] for f in res["L"]["initial"]}
    assert fate[2] == {0: pytest.approx(0.01), 2: pytest.approx(0.99)}  # > 99 % to one side
    (gone_l,) = res["L"]["disappeared"]
    assert gone_l["band"] == 2
    assert (gone_l["to_right"], gone_l["to_left"]) == (pytest.approx(0.99), pytest.approx(0.01))
    (gone_s,) = res["S"]["disappeared"]
    assert gone_s["band"] == 3 and (gone_s["to_left"], gone_s["to_right"]) == (pytest.approx(0.3), pytest.approx(0.7))
    assert gone_s["to_other_species"] == 0.0


def test_cli_merging_json(merging_run, tmp_path, capsys):
    path = tmp_path / "merge.nc"
    merging_run.to_netcdf(path, format="NETCDF4")
    assert cli.main(["merging", str(path), "--t0", "40", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["S"]["disappeared"][0]["to_right"] == pytest.approx(0.7)
    assert out["L"]["final"][1]["origin"]["2"] == pytest.approx(99 / 199)  # JSON keys are strings
    assert cli.main(["merging", str(path), "--t0", "40"]) == 0
    text = capsys.readouterr().out
    assert "70.0 % right" in text and "band 3 at t0 disappeared" in text
    assert cli.main(["merging", str(path), "--t0", "70"]) == 2  # no snapshot there


def test_merging_without_snapshots_is_an_input_error():
    with pytest.raises(ValueError, match="snapshot_revolutions"):
        merging_shares(syn.still_bands(n_rev=10.0), 5.0)


# ---- the rates harness runs (the full tables: benchmarks/analysis_rates.py) -----------------------


def _benchmark(name):
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_rates_harness_smoke(tmp_path):
    rates = _benchmark("analysis_rates")
    size = syn.Size("small", 5800, 42, 22.0, 0.1, 0.2)
    fp = rates.false_positive_rates([size], n_trials=2, seed=1)
    assert len(fp) == len(syn.NULL_SCENARIOS) and all(r["flagged"] == 0 for r in fp)
    assert rates.false_band_rates([size], n_trials=5, seed=1, noises=("frozen",))[0]["false"] == 0
    assert rates.band_count_accuracy([size], n_trials=5, seed=1, contrasts=(1.0,))[0]["exact"] == 1.0
    doc = tmp_path / "doc.md"
    doc.write_text("a\n<!-- table: t1 -->\nold\n<!-- /table -->\nb\n<!-- table: t2 -->\nkeep\n<!-- /table -->\n")
    assert rates.render_docs(doc, {"t1": "| new |"}) == ["t1"]
    assert doc.read_text() == "a\n<!-- table: t1 -->\n| new |\n<!-- /table -->\nb\n<!-- table: t2 -->\nkeep\n<!-- /table -->\n"


def _same_record(a, b, rel=1e-12) -> bool:
    """Equal JSON records: the same keys and values, floats within ``rel`` (NaN equal to NaN)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same_record(a[k], b[k], rel) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same_record(x, y, rel) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=rel, abs=0.0)
    return type(a) is type(b) and a == b


def test_analyze_dataset_composed_of_its_measures_gives_the_earlier_record():
    """analyze_dataset is the composition of one record per measure (provenance, final state,
    windowed tests): on a kept run file it gives every key and value the single function gave
    (tests/data/analyze_L20cm_c0.50_s1.json, written by it before the split)."""
    from pathlib import Path

    from bandsim.analysis.metrics import MEASURES, AnalysisOptions

    root = Path(__file__).resolve().parents[1]
    earlier = json.loads((root / "tests" / "data" / "analyze_L20cm_c0.50_s1.json").read_text())
    now = json.loads(json.dumps(analyze_file(root / "docs" / "data" / "study_2x2" / "L20cm_c0.50_s1.nc")))
    # every key and every non-float value exactly; floats to 1e-12, because numpy picks its exp and
    # log by CPU (AVX-512 or not), which moves delta_seg_mixed's last bit between machines
    assert _same_record(now, earlier)
    assert [m.__name__ for m in MEASURES] == ["provenance", "final_state", "windowed_tests"]
    with pytest.raises(TypeError, match="colour"):
        AnalysisOptions(colour=1)
