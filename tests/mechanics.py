"""Mechanical energy of a System at the synchronised time, for energy checks in the tests: the one
definition, benchmarks/soak.py's (the soak checks the same energy at rest)."""

import importlib.util
from pathlib import Path

_spec = importlib.util.spec_from_file_location("_soak", Path(__file__).parents[1] / "benchmarks" / "soak.py")
_soak = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_soak)

mechanical_energy = _soak.mechanical_energy
