"""Runtime and memory of one simulation, estimated from grains x steps / throughput.

The estimate's settings are defined once, in RESOURCES (the ``resources:`` section of a study
file; its schema and defaults are generated from this table).
"""

from __future__ import annotations

import dataclasses
import math

from ..params import Param, RunConfig, param


def _setting(name, default, unit, doc, allowed) -> Param:
    """A Param of the same table builder as the run parameters."""
    return dataclasses.replace(param(default, unit, doc, allowed).metadata["param"], name=name)


RESOURCES: dict[str, Param] = {p.name: p for p in (
    _setting("throughput_per_thread", 6.0e6, "particle-steps/s", "engine throughput assumed per thread", "(0, inf)"),
    _setting("safety_factor", 2.0, "1", "runtime = safety_factor x estimated seconds", "[1, inf)"),
    _setting("settle_time_s", 2.0, "s", "simulated settling time assumed before rotation starts", "[0, inf)"),
    _setting("min_runtime_min", 10, "min", "floor of the runtime estimate", "[1, inf)"),
    _setting("mem_base_mb", 1000, "MB", "memory of the Python + Numba process without grains", "[100, inf)"),
    _setting("mem_per_grain_kb", 4.0, "kB", "memory per grain: neighbour lists, friction memory, state", "(0, inf)"),
)}
RESOURCE_DEFAULTS = {name: p.default for name, p in RESOURCES.items()}
GHOST_KB_PER_GRAIN_THREAD = 0.1  # per-thread force buffers (10 float64 per grain), rounded up


def schema_properties() -> dict:
    """JSON-schema ``properties`` of the resources section (with their defaults)."""
    out = {}
    for name, p in RESOURCES.items():
        s = p.json_schema()
        s["default"] = p.default
        out[name] = s
    return out


def estimate_resources(config: dict, threads: int = 1, resources: dict | None = None) -> dict:
    """Runtime and memory of one simulation from grains x steps / throughput.

    particle_steps = N x (rotating steps + settle_time_s / dt); rotating steps = revolutions /
    rotation_rate / dt. runtime_min = max(min_runtime_min, ceil(safety_factor x particle_steps /
    (throughput_per_thread x threads) / 60)). mem_mb = ceil(mem_base_mb + N x (mem_per_grain_kb +
    0.1 x threads) / 1024). Returns n_grains, steps, settle_steps, particle_steps, seconds
    (expected, without the safety factor), runtime_min, mem_mb."""
    res = {**RESOURCE_DEFAULTS, **(resources or {})}
    cfg = RunConfig.from_dict(config)
    n = cfg.n_small + cfg.n_large
    steps = math.ceil(cfg.revolutions / cfg.rotation_rate / cfg.dt)
    settle = math.ceil(res["settle_time_s"] / cfg.dt)
    particle_steps = n * (steps + settle)
    seconds = particle_steps / (res["throughput_per_thread"] * max(1, int(threads)))
    runtime = max(int(res["min_runtime_min"]), math.ceil(res["safety_factor"] * seconds / 60.0))
    mem = math.ceil(res["mem_base_mb"] + n * (res["mem_per_grain_kb"] + GHOST_KB_PER_GRAIN_THREAD * threads) / 1024)
    return dict(n_grains=n, steps=steps, settle_steps=settle, particle_steps=particle_steps,
                seconds=seconds, runtime_min=runtime, mem_mb=mem)
