"""Result rows: one JSON file per episode, written atomically, with a config fingerprint."""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

NOT_HASHED = ("hydra", "trials", "frames", "experiment")
"""Keys that do not change an episode: Hydra's settings, the sweep's size and preset (its
axes are realised as the job's own keys), rendering."""


def config_hash(cfg: Any) -> str:
    """A short fingerprint of the resolved job config: equal hashes, equal episodes."""
    from omegaconf import OmegaConf

    plain = OmegaConf.to_container(cfg, resolve=True)
    for key in NOT_HASHED:
        plain.pop(key, None)
    text = json.dumps(plain, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` through a temporary file and a rename, so no reader sees half a file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_row(path: Path, row: dict[str, Any]) -> None:
    """Write ``row`` as JSON to ``path`` atomically (a crash leaves no half-written row)."""
    text = json.dumps(row, indent=2, sort_keys=True, default=_plain) + "\n"
    write_atomic(path, text.encode("utf-8"))


def _plain(value: Any) -> Any:
    """numpy scalars and arrays as JSON numbers and lists."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to a result row")


def read_row(path: Path) -> dict[str, Any]:
    """One row back from disk."""
    return json.loads(Path(path).read_text())
