"""Checkpoints: the whole evolution state as JSON, written atomically after every generation.

JSON, never pickle: a checkpoint may come from anywhere, and loading it must not run code.
Python's float repr round-trips exactly, so a resumed run continues bit-identically. The write
goes to a temporary file in the same directory, is fsync'ed and renamed over the old file, so
a crash leaves either the previous checkpoint or the new one, never half of one.
"""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from .evolution import Evolution


class CheckpointError(ValueError):
    """A checkpoint (or other eneat_ros JSON file) that cannot be used; names the file."""


def atomic_write_json(path: str | Path, data: object) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # dumps, not dump: json.dump streams through the pure-Python encoder, 2.5x slower on a
    # checkpoint (about 110 against 45 ms for 1 MB), every generation.
    text = json.dumps(data, allow_nan=True, separators=(",", ":"))
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_json(path: str | Path, what: str) -> object:
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except OSError as exc:
        raise CheckpointError(f"{path}: cannot read {what} ({exc.strerror})") from exc
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckpointError(f"{path}: not a valid {what} (truncated or not JSON: {exc})") from exc


def save_checkpoint(evolution: Evolution, path: str | Path) -> None:
    atomic_write_json(path, evolution.state_dict())


def load_checkpoint(path: str | Path) -> Evolution:
    data = read_json(path, "checkpoint")
    try:
        return Evolution.from_state(data)
    except ValueError as exc:
        raise CheckpointError(f"{path}: {exc}") from exc
