"""The product speaks of what things are and what was measured: no issue numbers, no remarks on the time the work had, no paths or links outside the repository.

Searched: README.md, docs/, config/, src/, benchmarks/, tests/, workflow/, profiles/, scripts/,
the Snakefile and the Makefile (text files; data files such as CSV, JSON and netCDF are skipped).
A failure lists every hit as path:line.
"""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("docs", "config", "src", "benchmarks", "tests", "workflow", "profiles", "scripts")
FILES = ("README.md", "Snakefile", "Makefile")
TEXT = {".md", ".py", ".yaml", ".yml", ".sh", ".smk", ".rst", ".txt", ".toml", ".cfg", ".j2", ".html", ".in"}
SKIP_PARTS = {"__pycache__", ".venv", "results", ".snakemake"}

PATTERNS = {
    "an issue number or reference": re.compile(r"\bissues? ?#?\d+|\bthis issue\b|\bthe issue's\b|(?<![\w&/#])#\d{1,4}\b(?![\w-])", re.I),
    "a remark on the time the work had": re.compile(
        r"this session|the session's|to fit (?:this|the|in the) (?:session|time)|shortened to fit"
        r"|remaining time\b(?! ?(?:series|steps?|samples?))|time at hand|time (?:we|it) had|ran out of time|for lack of time"
        r"|once the lead|the lead (?:confirms|merges|will)", re.I),
    "a path outside the repository": re.compile(
        r"\.\./shared|shared/paper|NOTES\.md|/work/|taberlet-losert-richard-2004\.md"),
}

LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def _files():
    paths = [ROOT / f for f in FILES if (ROOT / f).exists()]
    for folder in FOLDERS:
        paths += [p for p in (ROOT / folder).rglob("*") if p.is_file()]
    for path in sorted(set(paths)):
        rel = path.relative_to(ROOT)
        if SKIP_PARTS & set(rel.parts) or any(part.endswith(".egg-info") for part in rel.parts):
            continue
        if path.suffix in TEXT or path.name in FILES:
            yield path


def test_no_process_words_or_outside_paths():
    me = Path(__file__).resolve()
    hits = []
    for path in _files():
        if path.resolve() == me:  # the patterns themselves
            continue
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            for what, pattern in PATTERNS.items():
                m = pattern.search(line)
                if m:
                    hits.append(f"{path.relative_to(ROOT)}:{n}: {what}: {m.group(0)!r}")
    assert not hits, f"{len(hits)} hit(s):\n" + "\n".join(hits)


def _slug(heading: str) -> str:
    """GitHub's anchor of a markdown heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def _anchors(path: Path) -> set:
    return {_slug(m.group(1)) for m in re.finditer(r"^#+ (.+)$", path.read_text(), re.M)}


def test_markdown_links_stay_inside_the_repository_and_resolve():
    bad = []
    for path in _files():
        if path.suffix != ".md":
            continue
        for n, line in enumerate(path.read_text().splitlines(), 1):
            for target in LINK.findall(line):
                if re.match(r"[a-z]+:", target) or target.startswith("#") and not target[1:]:
                    continue  # http:, https:, mailto:
                file_part, _, anchor = target.partition("#")
                dest = (path.parent / file_part).resolve() if file_part else path.resolve()
                where = f"{path.relative_to(ROOT)}:{n}: {target}"
                if ROOT not in dest.parents and dest != ROOT:
                    bad.append(f"{where}: outside the repository")
                elif not dest.exists():
                    if "results" not in dest.relative_to(ROOT).parts:  # made by a study
                        bad.append(f"{where}: no such file")
                elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
                    bad.append(f"{where}: no heading with that anchor")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("line, hit", [
    ("Throughput (issue 9)", True), ("see #12 for this", True), ("colour #1f77b4", False),
    ("shortened from 30 revolutions to 5 to fit this session", True), ("`../shared/paper/`", True),
    ("(NOTES.md: the paper's counts)", True), ("the issue of the explicit law", False),
    ("shortened from the issue's 30 revolutions", True), ("the engine before this issue", True),
    ("band #3 of the list", True), ("once the lead confirms it, flip this", True),
    ("That is a lead for the missing oscillation", False), ("the remaining time series", False),
    ("in the remaining time", True),
])
def test_the_patterns(line, hit):
    assert any(p.search(line) for p in PATTERNS.values()) == hit
