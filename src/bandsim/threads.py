"""The Numba thread count of a run: the SLURM job's allocation, and the check against this machine.

Numba is imported inside the functions, so that importing this module (the command line, the
study) does not start it.
"""

from __future__ import annotations

import os

from .params import ArgumentError, ConfigError


def slurm_threads() -> int | None:
    """Inside a SLURM job the thread count follows the job's CPU allocation (SLURM_CPUS_PER_TASK);
    None outside one."""
    value = os.environ.get("SLURM_CPUS_PER_TASK")
    if not value:
        return None
    try:
        return max(1, int(value))
    except ValueError:
        raise ArgumentError(f"SLURM_CPUS_PER_TASK = {value!r} is not an integer") from None


def check_threads(threads: int) -> None:
    """ConfigError (the key ``threads``) when more threads are asked than Numba can use here."""
    import numba

    available = numba.config.NUMBA_NUM_THREADS
    if not 1 <= int(threads) <= available:
        raise ConfigError(f"threads = {threads} is not available on this machine; allowed: 1 to "
                          f"{available} (NUMBA_NUM_THREADS)")


def use_threads(threads: int) -> None:
    """Check ``threads`` (check_threads), then set Numba's thread count to it."""
    import numba

    check_threads(threads)
    numba.set_num_threads(int(threads))
