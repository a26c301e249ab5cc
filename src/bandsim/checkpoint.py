"""Checkpoints: the full state of a run, written atomically with a checksum, for exact resume.

A checkpoint file is an ``.npz`` archive followed by a 64-byte trailer ``BANDSIM-CKPT1`` + the
SHA-256 of the archive, so truncation or corruption is detected on load. Writing goes to a
temporary file in the same folder, is fsync'ed, then renamed; the previous checkpoint is kept as
``state.prev.npz`` and used when the newest one is damaged. The state is ``System.state()``,
taken back with ``System.load_state()``: the checkpoint keeps no list of fields of its own.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from pathlib import Path

import numpy as np

from .atomic import writing

MAGIC = b"BANDSIM-CKPT1\n"
LATEST = "state.npz"
PREVIOUS = "state.prev.npz"


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be used or written; the message says what to do."""


def _write_bytes(path: Path, data: bytes) -> None:
    """Fill the temporary file (a seam for the full-disk test)."""
    with open(path, "wb") as fh:
        fh.write(data)


def save(directory, system, extra: dict, config_hash: str) -> Path:
    """Write the system's state (``System.state()``) plus ``extra`` (JSON-able values and arrays)
    atomically; the checkpoint it replaces is kept as PREVIOUS."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    arrays, meta = {}, {"config_hash": config_hash, "state_scalars": []}
    for k, v in system.state().items():
        if isinstance(v, np.ndarray):
            arrays[f"state_{k}"] = v
        else:
            meta[k] = v
            meta["state_scalars"].append(k)
    for k, v in extra.items():
        if isinstance(v, np.ndarray):
            arrays[f"extra_{k}"] = v
        else:
            meta[k] = v
    arrays["meta"] = np.frombuffer(json.dumps(meta, default=float).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    payload = buf.getvalue()
    data = payload + MAGIC + hashlib.sha256(payload).hexdigest().encode() + b"\n"
    latest, previous = directory / LATEST, directory / PREVIOUS

    def keep_previous():
        if latest.exists():
            os.replace(latest, previous)

    try:
        with writing(latest, before_replace=keep_previous) as tmp:
            _write_bytes(tmp, data)
    except OSError as exc:
        kept = f"; the last good checkpoint {latest} is intact" if latest.exists() else ""
        raise CheckpointError(f"could not write a checkpoint in {directory}: {exc.strerror or exc}{kept}") from exc
    return latest


def _read(path: Path) -> dict:
    data = path.read_bytes()
    cut = data.rfind(MAGIC)
    if cut < 0 or len(data) - cut != len(MAGIC) + 65:
        raise CheckpointError(f"{path} is truncated or not a bandsim checkpoint")
    payload, digest = data[:cut], data[cut + len(MAGIC):-1].decode()
    if hashlib.sha256(payload).hexdigest() != digest:
        raise CheckpointError(f"{path} is corrupted (checksum mismatch)")
    with np.load(io.BytesIO(payload)) as z:
        out = {k: z[k] for k in z.files}
    out["meta"] = json.loads(out["meta"].tobytes().decode())
    return out


def load(directory, config_hash: str, warn=print) -> dict | None:
    """The newest usable checkpoint in ``directory`` (None if there is none).

    A damaged newest file is reported through ``warn`` and the previous one is tried. A checkpoint
    of another configuration raises CheckpointError (resume it with its own config, or --fresh)."""
    directory = Path(directory)
    for name in (LATEST, PREVIOUS):
        path = directory / name
        if not path.exists():
            continue
        try:
            ck = _read(path)
        except CheckpointError as exc:
            warn(f"bandsim: warning: {exc}; trying the previous checkpoint")
            continue
        if ck["meta"]["config_hash"] != config_hash:
            raise CheckpointError(
                f"the checkpoint {path} belongs to a different configuration (config hash "
                f"{ck['meta']['config_hash'][:12]} != {config_hash[:12]}); run with --fresh to discard "
                f"it, or use the config it was written with")
        ck["path"] = str(path)
        return ck
    return None


def state_of(ck: dict) -> dict:
    """The System state (``System.state()``) a loaded checkpoint holds."""
    state = {k[len("state_"):]: v for k, v in ck.items() if k.startswith("state_")}
    state.update({k: ck["meta"][k] for k in ck["meta"]["state_scalars"]})
    return state


def restore(cfg, ck: dict):
    """A System of ``cfg`` continuing from a loaded checkpoint (System.from_state)."""
    from .system import System

    try:
        return System.from_state(cfg, state_of(ck))
    except (KeyError, ValueError) as exc:
        raise CheckpointError(f"checkpoint {ck.get('path', '')} does not fit this engine's state "
                              f"({exc}); run with --fresh to start over") from None


def clear(directory) -> None:
    directory = Path(directory)
    for name in (LATEST, PREVIOUS):
        (directory / name).unlink(missing_ok=True)
    for tmp in directory.glob(f".{LATEST}.*.tmp"):  # left by a kill during a write
        tmp.unlink(missing_ok=True)
