"""Run A's rows (bandsim.paper.run_a) on constructed runs whose answers are known."""

import numpy as np
import pytest

from bandsim import synthetic
from bandsim.analysis import delta_seg_series
from bandsim.paper import run_a

ROT = np.arange(0.0, 200.0 + 1e-9, 0.5)


def test_arrest_of_analytic_shapes():
    # a linear rise to 1 at 100 rev, then flat: half at 50 rev, 90 % at 90 rev, sharpness 0.44
    g = run_a.growth_arrest(ROT, np.minimum(1.0, ROT / 100.0))
    assert g["half_rise_rev"] == pytest.approx(50.0, abs=1.0)
    assert g["arrest_rev"] == pytest.approx(90.0, abs=1.0)
    assert g["sharpness"] == pytest.approx(0.44, abs=0.02) and g["sharpness"] < run_a.SHARP
    # 1 - exp(-t/30): half at 30 ln 2 = 21 rev, 90 % at 30 ln 10 = 69 rev, sharpness 0.70
    g = run_a.growth_arrest(ROT, 1.0 - np.exp(-ROT / 30.0))
    assert g["half_rise_rev"] == pytest.approx(21.0, abs=1.0)
    assert g["arrest_rev"] == pytest.approx(69.0, abs=1.5)
    assert g["sharpness"] == pytest.approx(0.70, abs=0.02) and g["sharpness"] > run_a.SHARP


def test_arrest_of_constructed_runs():
    # still bands whose contrast rises linearly to 1 at 70 rev: Delta_seg stops at 70 rev
    s = delta_seg_series(synthetic.growth_then_plateau(t_plateau=70.0, seed=3))
    g = run_a.growth_arrest(s.rotation, s.delta_seg)
    assert 60.0 <= g["arrest_rev"] <= 72.0 and g["sharpness"] < run_a.SHARP
    # contrast 1 - exp(-t/30): no corner
    ds = synthetic.evolving_bands(synthetic.equal_boundaries(5), s_first=False,
                                  contrast=lambda r: 1.0 - np.exp(-r / 30.0), seed=4)
    s = delta_seg_series(ds)
    g = run_a.growth_arrest(s.rotation, s.delta_seg)
    assert g["sharpness"] > run_a.SHARP and g["arrest_rev"] > 72.0


def test_no_rise_no_arrest():
    g = run_a.growth_arrest(ROT, np.full(ROT.size, 0.3))
    assert g["arrest_rev"] is None and g["sharpness"] is None


def test_core_death_at_a_known_revolution():
    index = np.where(ROT < 80.0, 0.3, 0.0)
    life = run_a.core_death(ROT, index)
    assert life["formed"] and life["peak"] == pytest.approx(0.3)
    # the smoothed index falls below 10 % of its peak within half a smoothing window after 80 rev
    assert 80.0 <= life["death_rev"] <= 80.0 + run_a.SMOOTH_REV / 2


def test_core_that_comes_back_is_not_dead_and_a_missing_core_never_formed():
    back = np.where((ROT < 80.0) | (ROT > 150.0), 0.3, 0.0)
    assert run_a.core_death(ROT, back)["death_rev"] is None
    flat = run_a.core_death(ROT, np.full(ROT.size, 0.01))
    assert flat["formed"] is False and flat["death_rev"] is None
    # NaN (an L-band with no small bead) is no core
    gone = run_a.core_death(ROT, np.where(ROT < 50.0, 0.2, np.nan))
    assert 50.0 <= gone["death_rev"] <= 50.0 + run_a.SMOOTH_REV / 2


def test_coincide():
    assert run_a.coincide(63.0, 70.0) is True
    assert run_a.coincide(150.0, 135.5) is True  # 10 % of 150 rev is 15 rev
    assert run_a.coincide(63.0, 150.0) is False
    assert run_a.coincide(None, 70.0) is None and run_a.coincide(63.0, None) is None


def test_merging_events_of_the_constructed_merging():
    # synthetic.merging_snapshots: S3 vanishes 30 % to the left, 70 % to the right; L2 sends 99 of its
    # 100 large grains to the right (into L24'), 1 to the left
    events = run_a.merging_events(synthetic.merging_snapshots())
    assert len(events) == 1
    e = events[0]
    assert (e["t0_rev"], e["t1_rev"], e["bands_t0"], e["bands_t1"]) == (40.0, 110.0, 7, 5)
    (s,) = e["s_vanished"]
    assert s["band"] == 3 and s["interior"] and s["feeds_both"]
    assert s["to_left"] == pytest.approx(0.3) and s["to_right"] == pytest.approx(0.7)
    (ell,) = e["l_vanished"]
    assert ell["band"] == 2 and ell["one_side_share"] == pytest.approx(0.99) and ell["one_side"]


def _a_like_run(core_until: float):
    """Still L S L S L whose contrast rises to 0.8 at 70 rev (small beads stay in the L-bands), with
    a core index 0.3 there until ``core_until`` rev (r_mean_s = 0.7 r_mean_l), then none."""
    ds = synthetic.evolving_bands(synthetic.equal_boundaries(5), s_first=False,
                                  contrast=lambda r: 0.8 * np.minimum(1.0, r / 70.0), seed=5)
    rot = ds["rotation"].values
    n_z = ds.sizes["z"]
    r_l = np.full((rot.size, n_z), 0.03)
    r_s = np.where((rot < core_until)[:, None], 0.7, 1.0) * r_l
    return synthetic.to_v2(ds, r_mean_s=r_s, r_mean_l=r_l)


def test_claims_of_an_a_like_run():
    a = run_a.a_claims(_a_like_run(core_until=66.0))
    assert (a["n_l_bands_paper"], a["n_s_bands_paper"]) == (3, 2)
    assert a["core"]["formed"] and a["coincide"] is True
    v = run_a.verdicts(a)
    assert v["A1"] is False  # 3 L + 2 S, not 5 L + 4 S
    assert v["A4"] is True and v["A5"] is True
    assert v["A6"] is None  # no snapshots: no merging to follow
    table = run_a.claims_table(a)
    assert table.count("\n| A") == 6 and "**disagrees**" in table and "**agrees**" in table

    late = run_a.a_claims(_a_like_run(core_until=160.0))
    assert late["coincide"] is False and run_a.verdicts(late)["A5"] is False


def test_the_claims_reproduction_adds_a_where_its_file_is(tmp_path):
    import json
    from pathlib import Path

    from bandsim.paper.make import make

    kept = Path(__file__).resolve().parents[1] / "docs" / "data" / "reproduce"
    _a_like_run(core_until=66.0).to_netcdf(tmp_path / "A.nc")
    out = tmp_path / "out"
    record = make("claims", [tmp_path, kept], out, figures=False)
    assert record["A"]["n_l_bands_paper"] == 3 and (out / "claims_A.json").exists()
    text = (out / "claims.md").read_text()
    assert "# Run A" in text and text.count("\n| A") == 6
    assert set(json.loads((out / "claims.json").read_text())) == {"B", "C"}  # A's claims have their own file


def test_a_partial_record_is_judged_so_far():
    # the same run stopped at 80 of 200 rev (complete = 0): A1-A3 "so far", A4 and A5 not judged,
    # though the complete file's A4 and A5 agree
    ds = _a_like_run(core_until=66.0)
    ds = ds.isel(time=ds.rotation.values <= 80.0)
    ds.attrs["complete"] = 0
    a = run_a.a_claims(ds)
    assert a["complete"] is False and a["revolutions"] <= 80.0
    v = run_a.verdicts(a)
    assert v["A4"] is None and v["A5"] is None and v["A1"] is False
    table = run_a.claims_table(a)
    assert table.startswith("A partial record") and "**disagrees** so far" in table
    assert run_a.verdicts(run_a.a_claims(_a_like_run(core_until=66.0)))["A5"] is True


def test_figures_of_a(tmp_path):
    ds = _a_like_run(core_until=66.0)
    run_a.figures_of(ds, run_a.a_claims(ds), tmp_path)
    assert {p.name for p in tmp_path.iterdir()} == {"repro_spacetime_A.png", "repro_delta_seg_A.png"}
