"""Which engine wrote a result: the engine's modules and a digest of their source.

The engine is everything a run executes: ``bandsim.runner`` and every bandsim module it imports,
directly or not (found by reading the import statements, so a new engine module is included
without a list to keep). The digest is taken over their code, not their text: comments,
docstrings and layout are left out (the syntax tree of each module, docstrings removed), so a
corrected comment does not make a new engine. It is stamped into every run file
(``engine_digest``) and names the study's Numba-cache marker, so any change of code reruns every
simulation. Imports nothing from bandsim (it reads the source, it does not import it).
"""

from __future__ import annotations

import ast
import functools
import hashlib
from importlib.util import find_spec
from pathlib import Path

__all__ = ["ENGINE_ROOT", "package_dir", "module_path", "bandsim_imports", "engine_modules", "code_of",
           "engine_digest"]

ENGINE_ROOT = "bandsim.runner"  # the entry point of a run; the engine is its import closure


def package_dir() -> Path:
    return Path(find_spec("bandsim").origin).parent


def module_path(name: str) -> Path:
    """Source file of a bandsim module (``bandsim.kernels`` -> kernels/__init__.py)."""
    rel = Path(*name.split(".")[1:])
    base = package_dir() / rel
    return base / "__init__.py" if base.is_dir() else base.with_suffix(".py")


def _resolve(module: str, level: int, current: str, is_package: bool) -> str:
    if level == 0:
        return module
    parts = current.split(".")
    base = parts if is_package else parts[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def bandsim_imports(name: str) -> set[str]:
    """bandsim modules imported anywhere in module ``name`` (top level or inside functions)."""
    path = module_path(name)
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.name == "__init__.py"
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "bandsim")
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(node.module or "", node.level, name, is_package)
            if target.split(".")[0] != "bandsim":
                continue
            for alias in node.names:  # `from . import checkpoint` names a module
                sub = f"{target}.{alias.name}"
                out.add(sub if module_path(sub).exists() else target)
    return {m for m in out if module_path(m).exists()} - {name}


@functools.lru_cache(maxsize=None)
def engine_modules(root: str = ENGINE_ROOT) -> tuple[str, ...]:
    """The import closure of ``root`` inside bandsim (``bandsim`` itself excluded), sorted."""
    seen, todo = set(), [root]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        todo.extend(bandsim_imports(m) - seen)
    seen.discard("bandsim")
    return tuple(sorted(seen))


def code_of(path: Path) -> str:
    """The module's syntax tree without docstrings, as text: what the code is, whatever its comments,
    docstrings and layout."""
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree, include_attributes=False)


def engine_digest() -> str:
    """SHA-256 (hex) over the names and code (``code_of``) of the engine modules."""
    h = hashlib.sha256()
    for m in engine_modules():
        h.update(m.encode() + b"\0" + code_of(module_path(m)).encode() + b"\0")
    return h.hexdigest()
