"""Adaptive studies (bandsim.study.adaptive): the study file's keys, the planner on hand-made cell
tables, the round files, and a whole adaptive study on the synthetic engine against its known map."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from bandsim import study
from bandsim.study import adaptive as ad
from bandsim.study import synthetic_engine as se

ROOT = Path(__file__).resolve().parents[1]
SYNTHETIC = ROOT / "config" / "adaptive_synthetic.yaml"


def _study(tmp_path, **over):
    spec = yaml.safe_load(SYNTHETIC.read_text())
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(spec.get(key), dict):
            spec[key] = {**spec[key], **value}
        else:
            spec[key] = value
    path = tmp_path / "config" / "s.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(spec))
    return study.Study.from_file(path, root=ROOT)


# ---- the study file ----------------------------------------------------------------------------
def test_adaptive_study_expands_its_starting_grid(tmp_path):
    st = _study(tmp_path)
    assert st.design == "adaptive"
    assert len(st.runs) == 3 * 3 * 2
    assert st.phase_axes == ("drum_length", "contrast")
    assert "budget of 120 runs over at most 5 more rounds" in st.describe(2)


@pytest.mark.parametrize("over, words", [
    (dict(adaptive={"max_rounds": 0}), ["adaptive.max_rounds", "0 is less than the minimum of 1"]),
    (dict(adaptive={"seeds_per_look": 9}), ["adaptive.seeds_per_look", "9 is greater than the maximum of 4"]),
    (dict(adaptive={"call_level": 0.5}), ["adaptive.call_level", "0.5 is greater than the maximum of 0.2"]),
    (dict(adaptive={"budget": {"runs": 10, "core_hours": 2}}), ["adaptive.budget", "too many properties", "allowed: exactly 1 of runs, core_hours"]),
    (dict(adaptive={"budget": {"runs": 10}}), ["adaptive.budget.runs", "below the starting grid's 18 runs",
                                               "allowed: >= 18"]),
    (dict(adaptive={"max_seed": 3}), ["adaptive", "max_seed", "allowed keys", "max_seeds"]),
    (dict(adaptive={"max_seeds": 1}), ["adaptive.max_seeds", "1 is below the starting grid's 2 seeds", ">= 2"]),
    (dict(adaptive={"undecided_p_upper": 0.005}), ["adaptive.undecided_p_upper", "allowed: (0.01, 1]"]),
    (dict(contrasts=[0.25, 0.5]), ["contrasts", "lacks the control contrast 1.0"]),
])
def test_bad_adaptive_key_names_key_and_range(tmp_path, over, words):
    with pytest.raises(study.StudyError) as err:
        _study(tmp_path, **over)
    for word in words:
        assert word in str(err.value)


def test_adaptive_needs_its_section(tmp_path):
    spec = yaml.safe_load(SYNTHETIC.read_text())
    spec.pop("adaptive")
    with pytest.raises(study.StudyError, match="adaptive is missing"):
        study.Study.from_config(spec, ROOT)


def test_config_adaptive_is_ready(tmp_path):
    """config/adaptive.yaml: the paper's study, its first round and budget (run nothing)."""
    st = study.Study.from_file(ROOT / "config" / "adaptive.yaml")
    assert st.design == "adaptive"
    lengths = sorted({r.drum_length for r in st.runs.values()})
    assert lengths[0] == pytest.approx(0.20) and lengths[-1] == pytest.approx(0.40)
    core_hours = st.total_cost()["core_seconds"] / 3600
    assert core_hours <= st.spec["adaptive"]["budget"]["core_hours"]


# ---- the planner on hand-made tables ------------------------------------------------------------
def _settings(**over):
    s = dict(budget={"runs": 1000}, max_rounds=4, call_level=0.01, undecided_p_upper=0.2, ratio_threshold=None,
             seeds_per_look=2, max_seeds=6, min_log_contrast_step=0.1, min_length_step=0.01,
             start_seeds=[1, 2], drum_lengths=[0.2, 0.4], contrasts=[0.25, 1.0])
    s.update(over)
    return s


def _table(cells):
    """cells: (length, contrast, p_adjusted or None for a control, bands by seed)."""
    rows = []
    for length, contrast, p, bands in cells:
        ctl = p is None
        rows.append(dict(drum_length=length, contrast=contrast, n_seeds=len(bands), seeds=" ".join(
            str(i + 1) for i in range(len(bands))), is_control=ctl, ratio=math.nan if ctl else 2.0,
            ci_low=math.nan if ctl else 1.5, ci_high=math.nan if ctl else 3.0, p_value=math.nan if ctl else p,
            p_adjusted=math.nan if ctl else p, called=False if ctl else p <= 0.002,
            n_bands_mode=float(max(set(bands), key=bands.count)), n_bands_min=float(min(bands)),
            n_bands_max=float(max(bands))))
    return pd.DataFrame(rows, columns=ad.CALL_COLUMNS)


def _history(cells, seeds=(1, 2)):
    return [dict(round=0, runs=[dict(run_id=study.run_id(l, c, s), drum_length=l, contrast=c, seed=s,
                                     kind="start", reason="starting grid")
                                for l, c, *_ in cells for s in seeds])]


ONE = lambda *a: 1.0  # noqa: E731 (a run costs one run)


def test_look_level_spends_the_call_level_over_the_looks():
    s = _settings()
    assert ad.look_level(s, 1) == pytest.approx(0.005) and ad.look_level(s, 3) == pytest.approx(0.00125)
    assert sum(ad.look_level(s, j) for j in range(1, 60)) < s["call_level"]


def test_looks_count_the_rounds_that_changed_a_cell_or_its_control():
    cells = [(0.2, 0.25, 0.05, [3, 3]), (0.2, 1.0, None, [3, 3]), (0.4, 0.25, 0.05, [3, 3])]
    hist = _history(cells) + [dict(round=1, runs=[dict(drum_length=0.2, contrast=1.0, seed=3)]),
                              dict(round=2, runs=[dict(drum_length=0.4, contrast=0.25, seed=3)])]
    n = ad.looks(hist)
    assert n[ad._cell_key(0.2, 0.25)] == 2  # round 0, and its control's seed in round 1
    assert n[ad._cell_key(0.4, 0.25)] == 2  # rounds 0 and 2
    # at its second look the cell's level is 0.0025: p 0.004 is undecided, not called
    dec = ad.decisions(_table([(0.2, 0.25, 0.004, [3, 3]), (0.2, 1.0, None, [3, 3])]), _settings(), hist)
    assert dec[ad._cell_key(0.2, 0.25)]["state"] == "undecided"
    # a cell called at an earlier look stays called
    hist[-1]["called"] = [[0.2, 0.25]]
    dec = ad.decisions(_table([(0.2, 0.25, 0.5, [3, 3]), (0.2, 1.0, None, [3, 3])]), _settings(), hist)
    assert dec[ad._cell_key(0.2, 0.25)]["state"] == "called"


def test_boundary_along_length_adds_the_midpoint_and_its_control():
    cells = [(0.2, 0.25, 1e-4, [3, 3]), (0.2, 1.0, None, [3, 3]), (0.4, 0.25, 0.9, [3, 3]), (0.4, 1.0, None, [3, 3])]
    plan = ad.plan_round(_table(cells), _history(cells), _settings(), ONE, 1)
    assert plan["stop"] is None
    added = {(r["drum_length"], r["contrast"], r["seed"]): r for r in plan["runs"]}
    # the call changes along length at 0.25 and along contrast at 20 cm (the control counts as uncalled)
    assert set(added) == {(0.3, 0.25, 1), (0.3, 0.25, 2), (0.3, 1.0, 1), (0.3, 1.0, 2), (0.2, 0.5, 1), (0.2, 0.5, 2)}
    assert "oscillation called at L20cm_c0.25, not at L40cm_c0.25" in added[(0.3, 0.25, 1)]["reason"]
    assert added[(0.3, 1.0, 1)]["kind"] == "control"
    cells2 = cells[:2]
    plan2 = ad.plan_round(_table(cells2), _history(cells2), _settings(), ONE, 1)
    assert {(r["drum_length"], r["contrast"]) for r in plan2["runs"]} == {(0.2, 0.5)}


def test_no_midpoint_below_the_finest_step():
    cells = [(0.2, 0.25, 1e-4, [3, 3]), (0.2, 1.0, None, [3, 3]), (0.21, 0.25, 0.9, [3, 3]), (0.21, 1.0, None, [3, 3])]
    s = _settings(min_log_contrast_step=0.7)  # ln 4 = 1.39 < 2 x 0.7: no contrast midpoint either
    plan = ad.plan_round(_table(cells), _history(cells), s, ONE, 1)
    assert plan["runs"] == [] and plan["stop"]["reason"] == "decided"


def test_band_counts_step_along_length_add_a_midpoint():
    cells = [(0.2, 1.0, None, [3, 3]), (0.4, 1.0, None, [5, 5])]
    plan = ad.plan_round(_table(cells), _history(cells), _settings(), ONE, 1)
    assert {(r["drum_length"], r["contrast"]) for r in plan["runs"]} == {(0.3, 1.0)}
    assert "bands 3 at L20cm_c1.00, 5 at L40cm_c1.00" in plan["runs"][0]["reason"]


def test_undecided_cell_gets_seeds_and_its_control_as_many():
    cells = [(0.2, 0.25, 0.05, [3, 3]), (0.2, 1.0, None, [3, 3])]
    s = _settings(min_log_contrast_step=1.0)  # no midpoints: seeds only
    plan = ad.plan_round(_table(cells), _history(cells), s, ONE, 1)
    got = sorted((r["contrast"], r["seed"], r["kind"]) for r in plan["runs"])
    assert got == [(0.25, 3, "seeds"), (0.25, 4, "seeds"), (1.0, 3, "control seeds"), (1.0, 4, "control seeds")]
    assert "undecided: p_adjusted 0.05 in (0.005, 0.2] at look 1" in plan["runs"][0]["reason"]
    # at max_seeds nothing more is added: decided
    s2 = _settings(min_log_contrast_step=1.0, max_seeds=2)
    assert ad.plan_round(_table(cells), _history(cells), s2, ONE, 1)["stop"]["reason"] == "decided"


def test_interval_rule_and_band_counts_between_seeds():
    cells = [(0.2, 0.25, 0.9, [3, 5]), (0.2, 1.0, None, [3, 3])]
    s = _settings(min_log_contrast_step=1.0)
    plan = ad.plan_round(_table(cells), _history(cells), s, ONE, 1)
    assert [r["seed"] for r in plan["runs"]] == [3, 4]
    assert "band counts differ between seeds (3-5)" in plan["runs"][0]["reason"]
    # the ratio interval [1.5, 3] contains 2: undecided (and its control gets seeds)
    cells2 = [(0.2, 0.25, 0.9, [3, 3]), (0.2, 1.0, None, [3, 3])]
    plan2 = ad.plan_round(_table(cells2), _history(cells2), _settings(min_log_contrast_step=1.0, ratio_threshold=2.0),
                          ONE, 1)
    assert "ratio interval [1.5, 3] contains 2" in plan2["runs"][0]["reason"] and len(plan2["runs"]) == 4


def test_stops_at_max_rounds_and_budget():
    cells = [(0.2, 0.25, 1e-4, [3, 3]), (0.2, 1.0, None, [3, 3]), (0.4, 0.25, 0.9, [3, 3]), (0.4, 1.0, None, [3, 3])]
    hist = _history(cells)
    plan = ad.plan_round(_table(cells), hist, _settings(max_rounds=2), ONE, 3)
    assert plan["stop"]["reason"] == "max_rounds" and plan["runs"] == []
    # 8 runs spent; 10 allowed: the 4-run boundary group does not fit, the 2-run contrast midpoint does
    plan = ad.plan_round(_table(cells), hist, _settings(budget={"runs": 10}), ONE, 1)
    assert plan["stop"] is None and len(plan["runs"]) == 2 and plan["left_out"] == 4
    plan = ad.plan_round(_table(cells), hist, _settings(budget={"runs": 9}), ONE, 1)
    assert plan["stop"]["reason"] == "budget" and "spent 8 of 9 runs" in plan["stop"]["text"]


def test_holm_known_values():
    got = ad.holm([0.01, 0.04, 0.03, math.nan])
    np.testing.assert_allclose(got[:3], [0.03, 0.06, 0.06])
    assert math.isnan(got[3])


def test_round_file_round_trip_and_a_broken_edit(tmp_path):
    cells = [(0.2, 0.25, 1e-4, [3, 3]), (0.2, 1.0, None, [3, 3])]
    plan = ad.plan_round(_table(cells), _history(cells), _settings(), ONE, 1)
    path = tmp_path / "rounds" / "round_1.yaml"
    ad.write_round(path, plan)
    back = ad.read_round(path)
    assert [r["run_id"] for r in back["runs"]] == [r["run_id"] for r in plan["runs"]]
    text = path.read_text().replace("seed: 1", "seed: -3", 1)
    path.write_text(text)
    with pytest.raises(study.StudyError, match=r"round_1.yaml: runs\[0\]: .*seed -3"):
        ad.read_round(path)


def test_round_files_end_at_the_first_stop(tmp_path):
    stop = dict(round=2, runs=[], stop={"reason": "budget", "text": "t"})
    for k, plan in ((1, dict(round=1, runs=[], stop=None)), (2, stop), (3, dict(round=3, runs=[], stop=None))):
        ad.write_round(ad.round_path(tmp_path, k), plan)
    assert [p.name for p in ad.round_files(tmp_path)] == ["round_1.yaml", "round_2.yaml"]


def test_study_sees_the_runs_of_its_round_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    st = _study(tmp_path)
    n0 = len(st.runs)
    plan = dict(round=1, runs=[dict(run_id="x", drum_length=0.35, contrast=0.6, seed=7, kind="boundary", reason="r")],
                stop=None)
    ad.write_round(ad.round_path(st.results, 1), plan)
    runs = st.runs
    assert len(runs) == n0 + 1 and "L35cm_c0.60_s7" in runs
    assert runs["L35cm_c0.60_s7"].config["mu_ss"] == pytest.approx(0.36)


# ---- a whole adaptive study on the synthetic engine ----------------------------------------------
def test_synthetic_study_finds_the_boundaries_with_half_the_runs(tmp_path):
    """On the known map of config/adaptive_synthetic.yaml (the band power and the map's band
    counts as each run's metrics): every oscillation boundary within one refinement step (the
    finest log-contrast step) of c*(l), every band boundary within one length step of its l*, with
    at most half the runs of the fixed grid of the same final resolution and seeds."""
    st = _study(tmp_path)
    m = se.phase_map(st.spec["synthetic_engine"])
    res = se.run_adaptive(st, lambda ds: se.light_metrics(ds, m))
    a = se.assess(res, st)
    assert a["oscillation"], a
    for b in a["oscillation"]:
        assert b["log_error"] <= a["finest_log_contrast_step"] * (1 + 1e-9), b
    assert len(a["bands"]) == 2  # both l* bracketed
    for b in a["bands"]:
        assert b["error"] <= a["finest_length_step"] + 1e-9, b
    assert a["runs"] <= 0.5 * a["fixed_grid_runs"], a
    rounds = ad.rounds_table(res["plans"])
    assert len(rounds) == a["runs"] and set(rounds["round"]) == set(range(a["rounds"]))


def test_rounds_section_lists_the_planners_calls_and_the_stop():
    plans = [{"round": 0, "runs": [{"kind": "start"}] * 2, "called": []},
             {"round": 1, "runs": [{"kind": "seeds"}], "called": [[0.4, 0.5], [0.2, 0.25]]},
             {"round": 2, "runs": [], "called": [[0.4, 0.5], [0.2, 0.25], [0.4, 0.707]],
              "stop": {"reason": "budget", "text": "stopped before round 2: out of budget"}}]
    text = ad.rounds_markdown(plans)
    assert "| 0 | 2 | 2 start |" in text and "| 1 | 1 | 1 seeds |" in text and "\n| 2 |" not in text
    assert "Called by the planner (the spending rule over looks; the table's `called` tests each cell once): " \
           "L40cm_c0.50, L20cm_c0.25, L40cm_c0.707." in text
    assert text.rstrip().endswith("Stop: stopped before round 2: out of budget.")
    assert "once): none." in ad.rounds_markdown([{"round": 0, "runs": [], "called": []}])
