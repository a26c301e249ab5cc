"""Numba kernels: contact law, walls, neighbour list, the step's passes, integrator.

Kernels take and return plain arrays and scalars only (no Python objects), so they can be
compiled with ``cache=True`` and composed by :mod:`bandsim.system`.

Numba checks a cached function against its own source file only: a kernel that inlines another
module's function (the step inlines the contact law, the walls, the integrator) would keep its
stale machine code after that other file changed. So the cache lives in a folder named by a
digest of every kernel source, ``$NUMBA_CACHE_DIR/bandsim-<digest>`` (``NUMBA_CACHE_DIR``
defaulting to ``~/.cache/bandsim``, or ``$XDG_CACHE_HOME/bandsim``): a changed kernel is simply
compiled afresh. This must run before any kernel module is imported.
"""

import hashlib
import os
from pathlib import Path

import numba


def _kernel_digest() -> str:
    h = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    h.update(numba.__version__.encode())
    return h.hexdigest()[:16]


def _cache_dir() -> str:
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "bandsim")
    return os.path.join(base, f"bandsim-{_kernel_digest()}")


numba.config.CACHE_DIR = _cache_dir()
