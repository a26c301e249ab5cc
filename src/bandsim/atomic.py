"""Atomic file writes: the one helper every writer uses (run files, checkpoints, study files).

A file is written to a temporary name beside its destination (same file system), fsync'ed and
renamed onto it, then the folder is fsync'ed: a reader never sees a half-written file, and a
crash leaves either the old file or the new one. Imports nothing from bandsim.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

__all__ = ["writing", "write_bytes", "write_text", "fsync_dir"]


def fsync_dir(directory) -> None:
    """fsync a folder so that a rename in it survives a crash (best effort: not every file system can)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _temporary_beside(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; the finished file follows the umask
    return Path(tmp)


@contextlib.contextmanager
def writing(path, before_replace=None):
    """``with writing(path) as tmp:`` write ``tmp``; on success it is fsync'ed and renamed onto
    ``path`` (``before_replace()`` runs just before the rename, e.g. to keep the previous file);
    on any error the temporary file is removed and nothing appears at ``path``."""
    path = Path(path)
    tmp = _temporary_beside(path)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        if before_replace is not None:
            before_replace()
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)


def write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    with writing(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
    return Path(path)


def write_text(path, text: str) -> Path:
    return write_bytes(path, text.encode())
