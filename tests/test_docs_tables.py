"""The docs' tables of measured figures, and the values their prose quotes, are those `bandsim docs`
(bandsim.paper.docs) makes from the kept files of docs/data/; docs/ holds no code."""

from pathlib import Path

import pytest

from bandsim.paper import docs as docs_tables
from bandsim.paper import text

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tables():
    docs_tables.set_root(ROOT)
    return docs_tables


def test_docs_hold_no_code():
    code = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "docs").rglob("*.py"))
    assert not code, f"docs/ holds text, figures and kept data only; found {code}"


def test_every_doc_matches_its_data(tables):
    found = tables.run(write=False)
    assert not found, "\n".join(found) + "\nrerun: make docs"


def test_every_doc_with_tables_has_its_markers(tables):
    for doc in tables.TABLES:
        text = (ROOT / doc).read_text()
        assert tables.TABLE.search(text), f"{doc} has generated tables but no table marker"


def test_a_stale_table_is_reported_and_rewritten(tables):
    text = "intro\n<!-- table: t -->\n| a |\n| 1 |\n<!-- /table -->\nrest\n"
    made = {"t": "| a |\n| 2 |"}
    found = tables.problems("doc.md", text, made, {})
    assert found == ["doc.md: table 't' differs from its data"]
    new = tables.render(text, made, {})
    assert new == "intro\n<!-- table: t -->\n| a |\n| 2 |\n<!-- /table -->\nrest\n"
    assert tables.problems("doc.md", new, made, {}) == []


def test_a_stale_value_is_reported_and_rewritten(tables):
    text = "runs at <!-- value: speed.x -->8.6 × 10⁶<!-- /value --> particle-steps/s\n"
    found = tables.problems("doc.md", text, {}, {"speed.x": "9.1 × 10⁶"})
    assert len(found) == 1 and "speed.x" in found[0] and "9.1 × 10⁶" in found[0]
    new = tables.render(text, {}, {"speed.x": "9.1 × 10⁶"})
    assert new == "runs at <!-- value: speed.x -->9.1 × 10⁶<!-- /value --> particle-steps/s\n"


def test_a_value_marker_opening_a_line_is_reported(tables):
    text = "the drum turns at\n<!-- value: a -->2<!-- /value --> rev/s\n"
    found = tables.problems("doc.md", text, {}, {"a": "2"})
    assert found and "doc.md:2: a value marker starts the line" in found[0]
    assert tables.problems("doc.md", "the drum turns at <!-- value: a -->2<!-- /value -->\n", {}, {"a": "2"}) == []


def test_unknown_markers_and_missing_markers_are_reported(tables):
    text = "<!-- table: nobody -->\nx\n<!-- /table -->\n<!-- value: no.such -->1<!-- /value -->\n"
    found = tables.problems("doc.md", text, {"made": "| m |"}, {})
    assert any("'nobody' has no generator" in f for f in found)
    assert any("'made' is generated but has no marker" in f for f in found)
    assert any("'no.such' has no generator" in f for f in found)
    # rendering leaves what it cannot make untouched
    assert tables.render(text, {}, {}) == text


def test_number_formats():
    assert text.sci(8.6e6) == "8.6 × 10⁶"
    assert text.sci(3.98465e-5, 3) == "3.98 × 10⁻⁵"
    assert text.signed(-0.015) == "−0.015"
    assert text.band_counts(2, 1) == "2 L + 1 S" and text.band_counts(1, 0) == "1 L"
    assert text.band_counts(0, 0) == "none"


def test_adaptive_tables_give_each_round_and_each_cell_with_both_calls(tables, tmp_path):
    """The kept adaptive study's tables: reused runs are not counted as simulated; a cell called at
    one look but not by the planner's spending rule shows both calls."""
    rounds = tmp_path / "rounds"
    rounds.mkdir()
    (tmp_path / "rounds.csv").write_text(
        "round,run_id,drum_length,contrast,seed,reason,kind,estimated_core_hours\n"
        "0,L20cm_c0.50_s1,0.2,0.5,1,starting grid,start,0.5\n"
        "0,L20cm_c1.00_s1,0.2,1.0,1,starting grid,start,0.5\n"
        "1,L20cm_c0.50_s2,0.2,0.5,2,undecided,seeds,0.5\n")
    (tmp_path / "runs.csv").write_text("run_id,wall_time_s,threads\nL20cm_c0.50_s1,3600,1\n"
                                       "L20cm_c1.00_s1,1800,1\nL20cm_c0.50_s2,7200,1\n")
    (tmp_path / "reused.txt").write_text("L20cm_c0.50_s1: reused somewhere (every parameter equal)\n")
    (rounds / "round_1.yaml").write_text("round: 1\ncalled: []\nruns: []\n")
    (rounds / "round_2.yaml").write_text("round: 2\ncalled: []\nruns: []\nstop: {reason: budget, text: out of budget}\n")
    header = ("drum_length,contrast,n_seeds,seeds,is_control,ratio,ci_low,ci_high,p_value,p_adjusted,called,"
              "n_bands_mode,n_bands_min,n_bands_max\n")
    (rounds / "summary_0.csv").write_text(header + "0.2,0.5,1,1,False,9,1,20,0.5,0.5,False,3,3,3\n")
    (rounds / "summary_1.csv").write_text(header + "0.2,0.5,2,1 2,False,2.4,1.4,4.1,0.001,0.0034,True,3,3,5\n"
                                          "0.2,1,1,1,True,,,,,,False,3,3,3\n")
    made = tables.adaptive_rounds_table(tmp_path).splitlines()
    assert made[2] == "| 0 | 2 | 2 start | 1.00 | 1 | 0.50 |"   # the reused run is not simulated here
    assert made[3] == "| 1 | 1 | 1 seeds | 0.50 | 1 | 2.00 |"
    assert made[-1] == "Stopped: out of budget."
    cells = tables.adaptive_cells_table(tmp_path).splitlines()
    assert cells[2] == "| 20 | 0.5 | 0 | 2 (1 2) | 2.40 (1.40–4.10) | 0.0034 | **yes** | no | 3–5 |"  # the last round's table
    assert cells[3].startswith("| 20 | 1 | 0 | 1 (1) | control |")
