"""The measured tables of docs/analysis.md are those its scripts make from the files under docs/data/analysis."""

import importlib.util
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data" / "analysis"


def _script(path: Path):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _doc_tables() -> dict:
    text = (ROOT / "docs" / "analysis.md").read_text()
    return {m.group(1): m.group(2) for m in re.finditer(r"<!-- table: ([\w.-]+) -->\n(.*?)\n<!-- /table -->", text, re.S)}


def test_every_marked_table_is_the_scripts_rendering_of_its_csv():
    rates = _script(ROOT / "benchmarks" / "analysis_rates.py")
    calls = _script(ROOT / "docs" / "data" / "calls_old_new.py")
    made = {**rates.oscillation_tables(DATA), **rates.band_tables(DATA), **calls.doc_tables(DATA)}
    in_doc = _doc_tables()
    assert set(in_doc) == set(made), "a marked table has no script, or a script's table no marker"
    for name, table in made.items():
        assert in_doc[name] == table, f"docs/analysis.md table {name!r} differs from its CSV: rerun its script with --docs"
