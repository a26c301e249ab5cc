"""bandsim.paper: the reproduction's measures from run files, and the kept records against today's code."""

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from bandsim.paper import explicit_slice, reproduction, run_a
from bandsim.paper.experiments import find_run
from bandsim.paper.make import make
from bandsim.paper.text import band_counts, pct, sci, signed, signed_span, span

ROOT = Path(__file__).resolve().parents[1]
KEPT = ROOT / "docs" / "data"


def _counts(rows):
    return pd.DataFrame(rows, columns=["rotation", "n_l_paper", "n_s_paper"])


def test_first_and_last_pattern():
    c = _counts([(1, 1, 0), (3, 3, 2), (5, 3, 2), (7, 2, 1), (9, 3, 2), (11, 2, 1)])
    assert reproduction.first_pattern(c, 3, 2) == 3.0 and reproduction.last_pattern(c, 3, 2) == 9.0
    assert reproduction.first_pattern(c, 2, 1, after=8.0) == 11.0
    assert reproduction.first_pattern(c, 4, 3) is None and reproduction.last_pattern(c, 4, 3) is None
    assert reproduction.patterns(c) == dict(first_3L2S_rev=3.0, first_2L1S_after_rev=7.0)
    assert reproduction.patterns(_counts([(1, 2, 1)])) == dict(first_3L2S_rev=None, first_2L1S_after_rev=None)


def test_one_signed_formatter():
    assert signed(-0.015) == "−0.015" and signed(0.01) == "+0.01"
    assert signed(-27.2, ".0f") == "−27" and signed(4.2, ".0f") == "4"  # phases: a sign only when negative
    assert signed(0.1234, "+.3f") == "+0.123"
    assert signed_span([-0.013, 0.031]) == "−0.01 to +0.03" and signed_span([-0.121, -0.124]) == "−0.12"
    assert sci(8.6e6) == "8.6 × 10⁶" and pct(0.375, ".1f") == "37.5 %" and span([2.0, 6.94], ".2g") == "2–6.9"
    assert band_counts(2, 1) == "2 L + 1 S" and band_counts(0, 0) == "none"


def test_find_run_takes_the_first_folder_that_holds_it(tmp_path):
    study, kept = tmp_path / "results", tmp_path / "kept"
    (study / "runs" / "B").mkdir(parents=True)
    kept.mkdir()
    (kept / "B.nc").write_bytes(b"")
    (kept / "C.nc").write_bytes(b"")
    assert find_run("B", [kept, study]) == kept / "B.nc"
    (study / "runs" / "B" / "cs.nc").write_bytes(b"")
    assert find_run("B", [study, kept]) == study / "runs" / "B" / "cs.nc"
    assert find_run("C", [study, kept]) == kept / "C.nc" and find_run("A", [study, kept]) is None


def test_integrated_time_and_the_remaining_effect():
    """AR(1) with coefficient phi: tau = (1 + phi)/(1 - phi) samples (3 for phi = 0.5); white noise: 1."""
    rng = np.random.default_rng(1)
    e = rng.standard_normal(200_000)
    x = np.empty_like(e)
    x[0] = e[0]
    for k in range(1, x.size):
        x[k] = 0.5 * x[k - 1] + e[k]
    assert explicit_slice.integrated_time(x) == pytest.approx(3.0, rel=0.05)
    assert explicit_slice.integrated_time(e) == pytest.approx(1.0, abs=0.05)
    fades = explicit_slice.remaining(x30=0.3, x100=0.1, x_ref=0.0, se30=0.1)
    assert fades["has_effect"] and fades["remaining"] == pytest.approx(1 / 3) and fades["verdict"] == "fades: numerical"
    assert explicit_slice.remaining(0.3, 0.25, 0.0, 0.1)["verdict"] == "persists"
    assert explicit_slice.remaining(0.1, 0.0, 0.0, 0.1)["verdict"].startswith("no effect")


def _same(a, b, path="claims"):
    """Equal records: the same keys, strings and counts; floats to 1e-9 relative."""
    if isinstance(a, dict):
        assert set(a) == set(b), f"{path}: keys {sorted(set(a) ^ set(b))} differ"
        for k in a:
            _same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), f"{path}: {len(a)} against {len(b)} items"
        for k, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{path}[{k}]")
    elif isinstance(a, float) and isinstance(b, (int, float)) and not isinstance(b, bool):
        assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-9, abs=1e-12), f"{path}: {a} != {b}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"


@pytest.fixture(scope="module")
def claims_today(tmp_path_factory):
    """The claims of runs B and C, computed from the kept run files with today's code (no figures)."""
    out = tmp_path_factory.mktemp("claims")
    return make("claims", [KEPT / "reproduce"], out, figures=False), out


def test_kept_claims_are_todays(claims_today):
    """The committed claims.json is what today's code makes of the kept run files, and the claims
    table (merging rows from the kept merging shares) is rendered from it."""
    record, out = claims_today
    kept = json.loads((KEPT / "reproduce" / "claims.json").read_text())
    _same(json.loads((out / "claims.json").read_text()), kept)
    merging = {r: json.loads((KEPT / "reproduce" / f"merging_{r}.json").read_text()) for r in reproduction.RUNS}
    table = reproduction.claims_table(kept, merging)
    assert (out / "claims.md").read_text().strip().endswith(table)
    assert "| 5a |" in table and not list(out.glob("merging_*.json"))  # kept files have no snapshots


def test_kept_a_claims_are_todays():
    """claims_A.json is what today's code makes of run A's kept record (no snapshots: its merging
    events are kept apart, in merging_A.json, as B's and C's shares are)."""
    folder = KEPT / "reproduce_A"
    with xr.open_dataset(folder / "A.nc") as ds:
        a = run_a.a_claims(ds)
    assert a.pop("merging") == []
    _same(a, json.loads((folder / "claims_A.json").read_text()), "claims_A")


def test_verdicts_follow_the_measures(claims_today):
    record, _ = claims_today
    merging = {r: json.loads((KEPT / "reproduce" / f"merging_{r}.json").read_text()) for r in reproduction.RUNS}
    v = reproduction.verdicts(record, merging)
    # C is not called by the 1 % test but by the comparative test against B (its halves)
    assert not record["C"]["oscillating"] and record["C"]["against_B"]["combined"]["significant"]
    assert (v["3"], v["4"], v["5a_B"], v["5a_C"], v["5c_translation"], v["6"]) == (True, False, True, True, False, True)
    assert "by the paper's comparison, not by the 1 % test" in reproduction.claims_table(record, merging)
    uncalled = {**record, "C": {**record["C"], "against_B": {**record["C"]["against_B"],
                                                             "combined": {"p_value": 0.5, "significant": False,
                                                                          "component": None}}}}
    assert not reproduction.verdicts(uncalled, merging)["5a_C"]
    flipped = {**record, "C": {**record["C"], "oscillating": True, "cap_layer_left": "S"}}
    v2 = reproduction.verdicts(flipped, merging)
    assert v2["5a_C"] and not v2["4"]  # one S cap layer is not both
    assert "**B agrees; C agrees**" in reproduction.claims_table(flipped, merging)


def test_bad_kind_and_missing_runs_name_them(tmp_path):
    with pytest.raises(ValueError, match="kind = 'A'; allowed: claims"):
        make("A", [tmp_path], tmp_path / "out")
    with pytest.raises(FileNotFoundError, match="no run file of 'B'"):
        make("claims", [tmp_path], tmp_path / "out")
    from bandsim.cli import main

    assert main(["paper", "claims", "--runs", str(tmp_path), "--out", str(tmp_path / "out")]) == 2
    assert main(["docs", "--check", "--root", str(ROOT)]) == 0  # the docs command, passed its arguments


@pytest.mark.slow
@pytest.mark.parametrize("kind, name", [("experiments", "reproduce_explicit/experiments.json"),
                                        ("slice", "explicit_slice/slice.json")])
def test_kept_records_are_todays(kind, name, tmp_path):
    """The experiments' and the slice's records from the kept files (several minutes each):
    pytest -m slow tests/test_paper.py."""
    folders = [KEPT / d for d in ("reproduce", "reproduce_explicit", "reproduce_seeds", "reproduce_core",
                                  "explicit_slice")]
    make(kind, folders, tmp_path, figures=False)
    _same(json.loads((tmp_path / Path(name).name).read_text()), json.loads((KEPT / name).read_text()), kind)
