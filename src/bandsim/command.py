"""What a command that runs a simulation shares (`bandsim run`, the study's simulate job): its
exit statuses, the error each one stands for, and SIGTERM / SIGINT as a request to stop.

0 is success; any error without a status here is a bug and ends with its traceback (exit 1).
"""

from __future__ import annotations

import signal

EXIT_INPUT = 2  # a configuration or argument error, and only those
EXIT_UNPHYSICAL = 3  # the engine stopped the simulation (the samples so far in OUTPUT.partial.nc)
EXIT_FILL = 4  # the bed did not settle
EXIT_CHECKPOINT = 5  # a checkpoint could not be written, or belongs to another config
EXIT_INTERRUPTED = 75  # EX_TEMPFAIL: SIGTERM/SIGINT after a checkpoint; run again to resume


def exit_status(exc: BaseException) -> tuple[int | None, str]:
    """(exit status, message) of a run that raised ``exc``; (None, "") for an error that is a bug
    (it should end with its traceback). Only configuration and argument errors are status 2."""
    from .params import ArgumentError, ConfigError

    if isinstance(exc, (ConfigError, ArgumentError)):
        return EXIT_INPUT, f"error: {exc}"
    if isinstance(exc, FileNotFoundError):  # a path argument that does not exist
        return EXIT_INPUT, f"error: {exc.strerror or exc}: {exc.filename}"
    # the engine is imported only now: a command that needs none (analyze) starts without Numba
    from .checkpoint import CheckpointError
    from .fill import FillError
    from .runner import Interrupted, RunStopped
    from .system import SimulationError

    if isinstance(exc, RunStopped):
        return EXIT_UNPHYSICAL, f"error: simulation stopped: {exc}"
    if isinstance(exc, SimulationError):
        return EXIT_UNPHYSICAL, (f"error: simulation stopped while the bed settled: {exc}; no output was "
                                 "written (nothing was computed beyond the fill)")
    if isinstance(exc, FillError):
        return EXIT_FILL, f"error: filling failed: {exc}; no output was written"
    if isinstance(exc, CheckpointError):
        return EXIT_CHECKPOINT, f"error: {exc}; no output was written"
    if isinstance(exc, Interrupted):
        return EXIT_INTERRUPTED, str(exc)
    return None, ""


class StopOnSignal:
    """``with StopOnSignal() as stop:`` turns SIGTERM / SIGINT into a polite request: ``stop()``
    returns the reason, the run checkpoints and raises Interrupted (exit 75)."""

    SIGNALS = (signal.SIGTERM, signal.SIGINT)

    def __init__(self):
        self.reason = None
        self._old = {}

    def __call__(self):
        return self.reason

    def _handler(self, signum, frame):
        self.reason = f"interrupted by {signal.Signals(signum).name}"

    def __enter__(self):
        self._old = {s: signal.signal(s, self._handler) for s in self.SIGNALS}
        return self

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)
        return False
