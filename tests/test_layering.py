"""The module layering of the guide: no file imports a module above it.

params/threads < kernels < system/fill/observe/store/checkpoint/recorder < runner < analysis/plots/
export/render (the schema only) < study/cli/command. The engine (what a run executes) is derived from the
imports of bandsim.runner (bandsim.provenance.engine_modules), not listed here, so a new engine
module is covered at once.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import bandsim
from bandsim import provenance

PKG = Path(bandsim.__file__).parent
# level of each top-level module or package (a module may import its own level or below)
LEVELS = {
    "params": 0, "atomic": 0, "provenance": 0, "threads": 0,
    "kernels": 1,
    "system": 2, "fill": 2, "observe": 2, "store": 2, "checkpoint": 2, "recorder": 2,
    "runner": 3, "record": 3, "collide": 3, "bench": 3,
    "analysis": 4, "plots": 4, "synthetic": 4, "paper": 4, "export": 4, "render": 4,
    "study": 5, "cli": 5, "command": 5, "accuracy": 5,
}


def _modules() -> list[str]:
    out = []
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG).with_suffix("")
        parts = [p for p in rel.parts if p != "__init__"]
        if parts:
            out.append(".".join(["bandsim", *parts]))
    return out


def _level(module: str) -> int:
    return LEVELS[module.split(".")[1]]


def test_every_module_has_a_level():
    missing = sorted({m.split(".")[1] for m in _modules()} - set(LEVELS))
    assert not missing, f"give these modules a level in LEVELS: {missing}"


@pytest.mark.parametrize("module", _modules())
def test_no_module_imports_one_above_it(module):
    for imported in provenance.bandsim_imports(module):
        if imported == "bandsim":
            continue
        assert _level(imported) <= _level(module), f"{module} (level {_level(module)}) imports {imported} (level {_level(imported)})"


def test_engine_is_derived_and_complete():
    engine = set(provenance.engine_modules())
    # what a run executes, found through the imports: the kernels and every engine layer
    for name in ("bandsim.params", "bandsim.threads", "bandsim.system", "bandsim.fill", "bandsim.observe",
                 "bandsim.store", "bandsim.checkpoint", "bandsim.recorder", "bandsim.runner",
                 "bandsim.kernels.integrate"):
        assert name in engine
    assert not any(m.startswith(("bandsim.analysis", "bandsim.study", "bandsim.plots", "bandsim.cli",
                                 "bandsim.command", "bandsim.export", "bandsim.render")) for m in engine)


def test_analysis_and_plots_never_import_the_engine():
    engine = set(provenance.engine_modules())
    readers = [m for m in _modules() if m.startswith(("bandsim.analysis", "bandsim.plots", "bandsim.synthetic",
                                                      "bandsim.render"))]
    assert len(readers) >= 8
    for module in readers:
        assert not provenance.bandsim_imports(module) & engine, module
    # the export writes its files with the one atomic-write helper the engine uses too, nothing else of it
    assert provenance.bandsim_imports("bandsim.export") & engine == {"bandsim.atomic"}


def test_engine_digest_follows_the_engine_code_not_its_text(tmp_path, monkeypatch):
    """The digest changes with any engine module's code, and only with that: a new comment, a
    reworded docstring or another layout leave it as it is (they rerun nothing)."""
    before = provenance.engine_digest()
    real = provenance.module_path

    def digest_with(observe_text):
        copy = tmp_path / "observe.py"
        copy.write_text(observe_text)
        monkeypatch.setattr(provenance, "module_path",
                            lambda name: copy if name == "bandsim.observe" else real(name))
        provenance.engine_modules.cache_clear()
        try:
            return provenance.engine_digest()
        finally:
            monkeypatch.setattr(provenance, "module_path", real)
            provenance.engine_modules.cache_clear()

    text = real("bandsim.observe").read_text()
    assert digest_with(text + "\n_EDITED = 1\n") != before
    reworded = text.replace('"""', '"""Reworded. ', 1) + "\n# a new comment\n\n\n"
    assert reworded != text
    assert digest_with(reworded) == before
    assert provenance.engine_digest() == before
