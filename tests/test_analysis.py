"""Tests of bandsim.analysis on synthetic fields with known answers (tests/synthetic.py)."""

import ast
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.stats import binom

import bandsim
import synthetic as syn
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
    false_positive_rate,
    final_profile,
    oscillation_from_dataset,
    phase_bands,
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
    """Slice "S" only when count > N_s / #slices (a count equal to the mean is "L")."""
    result = count_bands(np.array([3.0, 3.0, 1.0, 1.0, 2.0, 2.0]))  # mean 2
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


def test_false_positive_rate_below_bound():
    rate = false_positive_rate(n_trials=100, seed=2024)
    assert rate <= FPR_BOUND


def test_false_positive_rate_worst_case_noise():
    """One slice of white noise (two degrees of freedom per bin, the case K is set for): ~alpha."""

    def one_slice(rng):
        return rng.normal(100.0, 10.0, size=(300, 1)), 0.5 * np.arange(300)

    assert false_positive_rate(n_trials=150, seed=7, field_factory=one_slice) <= FPR_BOUND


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
    table = phase_bands(_runs_table()).set_index(["drum_length", "contrast"])
    row = table.loc[(0.8, 1.0)]
    assert (row["n_s_bands_min"], row["n_s_bands_median"], row["n_s_bands_max"]) == (3, 3.5, 4)
    assert (row["n_l_bands_min"], row["n_l_bands_max"], row["n_seeds"]) == (1, 2, 4)


def test_runs_frame_from_analyze():
    records = [analyze(syn.still_bands(n_rev=40.0, seed=s)) for s in range(2)]
    df = runs_frame(records)
    assert {"drum_length", "contrast", "seed", "oscillating", "n_s_bands", "params.mu_ss"} <= set(df.columns)
    table = phase_oscillation(df)
    assert len(table) == 1 and table["n_seeds"].iloc[0] == 2
