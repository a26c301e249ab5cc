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
