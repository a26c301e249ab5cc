"""Numba kernels: contact law, walls, neighbour list, force passes, integrator.

Kernels take and return plain arrays and scalars only (no Python objects), so they can be
compiled with ``cache=True`` and composed by :mod:`bandsim.system`.
"""
