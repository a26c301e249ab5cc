"""bandsim: DEM study of axial segregation in a rotating drum (Taberlet, Losert & Richard 2004).

``bandsim.simulate(config) -> xarray.Dataset`` runs one simulation (see docs/schema.md).
The engine is imported lazily so that ``bandsim.analysis`` works without it.
"""

__version__ = "0.1.0"
__all__ = ["simulate", "RunConfig", "__version__"]


def __getattr__(name):
    if name == "simulate":
        from .runner import simulate

        return simulate
    if name == "RunConfig":
        from .params import RunConfig

        return RunConfig
    raise AttributeError(f"module 'bandsim' has no attribute {name!r}")
