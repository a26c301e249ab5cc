"""The engine's identity in the study: its source digest and the compiled Numba cache.

The cache marker is named by the engine's digest (bandsim.provenance): a changed engine is simply
a missing marker, which rule numba_cache makes. Nothing here writes while the Snakefile is parsed.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from ..atomic import write_text
from ..provenance import engine_digest

# A drum of 60 grains turning for 0.02 rev (~350 steps, under a second once compiled): enough to
# compile every kernel a run uses (rain, settle, the step loop, the observables).
WARM_CONFIG = dict(n_grains=60, drum_length=0.05, drum_radius=0.03, revolutions=0.02,
                   sample_every_rev=0.01, dt_fraction=10.0, seed=1)


def engine_source_digest() -> str:
    """SHA-256 over the source of the engine's modules (bandsim.provenance.engine_digest)."""
    return engine_digest()


def numba_marker(results="results", digest: str | None = None) -> str:
    """``results/.numba_cache.<digest[:16]>.done``: the marker of a cache compiled for this engine."""
    return f"{results}/.numba_cache.{(digest or engine_digest())[:16]}.done"


def warm_numba_cache(done_path, threads: int = 1) -> dict:
    """Compile (or load) every Numba kernel once, so that simulation jobs only read the cache.

    Runs one SS impact (``bandsim collide --pair SS --speed 0.5``) and a tiny drum run, then writes
    ``done_path`` (JSON: NUMBA_CACHE_DIR, digest, seconds)."""
    from ..collide import collide
    from ..runner import simulate

    t0 = time.perf_counter()
    impact = collide("SS", 0.5)
    ds = simulate({**WARM_CONFIG, "threads": threads}, progress=False)
    info = dict(numba_cache_dir=os.environ.get("NUMBA_CACHE_DIR"), engine_digest=engine_digest(),
                seconds=time.perf_counter() - t0, collide_keys=sorted(impact), warm_steps=int(ds.attrs["steps"]))
    write_text(Path(done_path), json.dumps(info, indent=2, sort_keys=True) + "\n")
    return info
