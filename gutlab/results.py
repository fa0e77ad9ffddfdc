"""Result rows: one JSON file per episode, written atomically, with a config fingerprint.

A sweep leaves one ``result*.json`` per episode under its directory. :func:`row_problem` says
why a row cannot be trusted (a missing key, a wrong type, an impossible value, another gutlab
version); :func:`load_rows` reads every trustworthy row under a directory into a pandas
DataFrame for one's own analysis, for example the mean HP cost per method of E1::

    from gutlab.results import load_rows

    rows = load_rows("results/runs/interaction")      # rows left out: rows.attrs["problems"]
    rows["won"] = rows["outcome"] == "win"
    print(rows.groupby(["scenario", "method"])[["won", "system_hp_cost"]].mean())
    print(rows["timing.wall_seconds"].sum(), "s of episodes")

The frame has one column per top-level key of the rows, nested objects flattened with dots
(``timing.wall_seconds``, ``errors.boundary``), a key a row lacks is NaN, and a ``path``
column holds each row's file relative to the directory read.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import secrets
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gutlab import __version__

if TYPE_CHECKING:
    import pandas

NOT_HASHED = ("hydra", "trials", "frames", "experiment")
"""Keys that do not change an episode: Hydra's settings, the sweep's size and preset (its
axes are realised as the job's own keys), rendering."""

OUTCOMES = ("win", "loss", "timeout", "stalemate")
"""How an episode can end; a timeout or a stalemate (nothing could move any more) is not a
win."""

REQUIRED = ("scenario", "method", "seed", "outcome")
"""Keys every finished episode's row has (besides ``experiment``): a row without them is a job
that did not finish."""

COUNTS = ("seed", "steps", "n_explorers", "n_aliens", "explorers_lost", "lost_explorers",
          "explorers_dead", "explorers_retreated", "explorers_depleted", "aliens_killed",
          "aliens_dead", "aliens_retreated", "communication_rounds", "explorer_attacks",
          "alien_attacks")
"""Keys holding a count: a whole number, zero or more."""

AMOUNTS = ("system_energy_cost", "system_hp_cost", "energy_cost", "hp_cost",
           "alien_system_energy_cost", "alien_system_hp_cost", "seconds", "time")
"""Keys holding a cost or a duration: a finite number, zero or more (energy and HP only fall)."""

RATIOS = ("explorer_avg_energy_cost", "explorer_avg_hp_cost", "explorers_lost_per_alien_killed",
          "hp_cost_per_alien_killed", "energy_cost_per_alien_killed")
"""Keys holding a ratio: like an amount, or null where its denominator is zero."""

TEXTS = ("scenario", "method", "game", "verdict")
"""Keys holding a name or a sentence."""

PATH_COLUMN = "path"
"""The column (and row key) :func:`load_rows` adds: the row's file, relative to the root read."""

ROW_BYTES_LIMIT = 1 << 20
"""Largest row file read (1 MiB): a row is about 2 KB, so a bigger file is not a row and is
reported instead of being parsed."""

TEMPORARY_NAME_ATTEMPTS = 100
"""Random temporary names :func:`write_atomic` tries before giving up; with 64 random bits
per name a second attempt is already never needed."""

RERUN = "run its job again"
"""The remedy of every problem :func:`row_problem` reports: rerunning the job rewrites the row."""


def config_hash(cfg: Any) -> str:
    """A short fingerprint of the resolved job config: equal hashes, equal episodes. ``cfg``
    is an OmegaConf config or the plain mapping it resolves to (one resolution can then serve
    every seed of a configuration, see :func:`gutlab.jobs.row_hashes`)."""
    from omegaconf import OmegaConf

    plain = (OmegaConf.to_container(cfg, resolve=True) if OmegaConf.is_config(cfg)
             else dict(cfg))
    for key in NOT_HASHED:
        plain.pop(key, None)
    text = json.dumps(plain, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` through a temporary file and a rename, so no reader sees half a file.

    The temporary file sits in the target's directory (``os.replace`` is atomic only within
    one file system) and is created with mode 0666 less the umask, as ``open()`` would create
    the file: ``tempfile.mkstemp`` would leave every output readable by its owner alone.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(TEMPORARY_NAME_ATTEMPTS):
        temporary = path.parent / f".{path.name}.{secrets.token_hex(8)}.tmp"
        try:
            handle = os.open(temporary, flags, 0o666)
            break
        except FileExistsError:
            continue
    else:
        raise FileExistsError(f"no free temporary name next to {path}")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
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


# --- checking rows ------------------------------------------------------------------------

def experiment_of(row: Mapping[str, Any]) -> str | None:
    """The experiment a row belongs to (``experiment``, or the config's ``experiment_name``)."""
    value = row.get("experiment")
    if value is None:
        value = row.get("experiment_name")
    return value if isinstance(value, str) else None


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


MAX_COUNT = 2**63 - 1
"""Largest count a row may hold (seeds included): a bigger one is not from gutlab."""


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _value_problem(key: str, value: Any) -> str | None:
    """Why ``value`` cannot be the value of ``key``, or None."""
    if key in COUNTS:
        if (isinstance(value, bool) or not isinstance(value, int) or value < 0
                or value > MAX_COUNT):
            return f"{key} is {_short(value)}, not a count (a whole number >= 0)"
    elif key in AMOUNTS or key in RATIOS:
        if value is None and key in RATIOS:
            return None
        try:
            sound = _is_number(value) and math.isfinite(value) and value >= 0
        except OverflowError:  # an integer too large for a float
            sound = False
        if not sound:
            return f"{key} is {_short(value)}, not a finite number >= 0"
    elif key in TEXTS:
        if not isinstance(value, str):
            return f"{key} is {value!r}, not a string"
    return None


def row_problem(row: Mapping[str, Any]) -> str | None:
    """Why a row cannot be trusted, or None when it can; every problem ends in the remedy.

    A row is trusted when it has the keys of a finished episode (:data:`REQUIRED` and an
    ``experiment`` key, which a single ``gutlab run`` sets to null), every known metric has a
    sensible type and value (:data:`COUNTS`, :data:`AMOUNTS`, :data:`RATIOS`, :data:`TEXTS`,
    ``outcome`` in :data:`OUTCOMES`, ``won`` agreeing with it), and it was written by this
    gutlab version (a row without ``gutlab_version`` is taken as current: rows made in
    memory). A sweep should rerun the job of any row with a problem: the new row replaces it.
    """
    missing = [key for key in REQUIRED if key not in row]
    if "experiment" not in row and "experiment_name" not in row:
        missing.insert(0, "experiment")
    if missing:
        return (f"missing key {', '.join(repr(k) for k in missing)} (an unfinished job: "
                f"{RERUN})")
    if PATH_COLUMN in row and not isinstance(row[PATH_COLUMN], str):
        return f"key {PATH_COLUMN!r} is reserved for the row's file ({RERUN})"
    for key in ("experiment", "experiment_name", "information"):
        if row.get(key) is not None and not isinstance(row[key], str):
            return f"{key} is {row[key]!r}, not a name ({RERUN})"
    if row["outcome"] not in OUTCOMES:
        return f"unknown outcome {row['outcome']!r} (expected one of {OUTCOMES}; {RERUN})"
    if "won" in row and row["won"] is not (row["outcome"] == "win"):
        return f"won is {row['won']!r} but outcome is {row['outcome']!r} ({RERUN})"
    for key, value in row.items():
        why = _value_problem(key, value)
        if why:
            return f"{why} ({RERUN})"
    version = row.get("gutlab_version", __version__)
    if version != __version__:
        return f"made by gutlab {version!r}, this is {__version__!r} ({RERUN} to remake it)"
    return None


# --- reading rows -------------------------------------------------------------------------

@dataclass
class RowScan:
    """The trusted rows under a directory and one line per row file left out, with why.

    ``rows`` are in path order, each with :data:`PATH_COLUMN` set to its file relative to the
    root; ``problems`` read ``<path>: <why>``.
    """

    rows: list[dict[str, Any]] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    @property
    def left_out(self) -> int:
        """How many row files were left out."""
        return len(self.problems)


def scan_rows(root: Path, *, only: str | None = None,
              expected_hashes: Mapping[str, str] | None = None) -> RowScan:
    """Every ``result*.json`` under ``root`` (or its subfolder ``only``), past bad files.

    A sweep interrupted mid-write or a crashed job must not stop aggregation of the others, so
    a file that is too big, not valid JSON, not an object, or has a :func:`row_problem` is
    reported instead of raising. ``expected_hashes`` maps a row's path relative to ``root``
    (``interaction/explore_25v25/gut_fc/seed0/result.json``) to the ``config_hash`` its job
    has now; a row with another hash was made with an older config and is left out. A missing
    folder yields no rows and no problem: the caller says what it expected there.
    """
    root = Path(root)
    scan = RowScan()
    folder = root / only if only else root
    if not folder.is_dir():
        return scan
    for path in sorted(folder.rglob("result*.json")):
        if not path.is_file():
            continue
        name = path.relative_to(root).as_posix()
        why, row = _read(path)
        if row is not None and PATH_COLUMN in row:
            why = f"key {PATH_COLUMN!r} is reserved for the row's file ({RERUN})"
        elif row is not None:
            why = row_problem(row) or _hash_problem(row, expected_hashes, name)
        if why:
            scan.problems.append(f"{name}: {why}")
            continue
        row[PATH_COLUMN] = name
        scan.rows.append(row)
    return scan


def _read(path: Path) -> tuple[str | None, dict[str, Any] | None]:
    """A row file's object, or why it is none."""
    try:
        size = path.stat().st_size
        if size > ROW_BYTES_LIMIT:
            return f"{size} bytes, more than a row's limit of {ROW_BYTES_LIMIT}", None
        row = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, OverflowError, RecursionError) as exc:  # JSON errors are
        # ValueErrors, as is a number past Python's digit limit
        return f"unreadable ({type(exc).__name__}: {str(exc)[:80]}; {RERUN})", None
    if not isinstance(row, dict):
        return f"not a JSON object ({RERUN})", None
    return None, row


def _hash_problem(row: Mapping[str, Any], expected: Mapping[str, str] | None,
                  name: str) -> str | None:
    if not expected or name not in expected or row.get("config_hash") == expected[name]:
        return None
    return (f"config_hash {row.get('config_hash')!r} is not its config's {expected[name]!r} "
            f"(the config changed since: {RERUN})")


def rows_frame(rows: Iterable[Mapping[str, Any]]) -> pandas.DataFrame:
    """Rows as a DataFrame: one column per top-level key, nested objects flattened with dots."""
    import pandas

    rows = list(rows)
    if not rows:
        return pandas.DataFrame({PATH_COLUMN: pandas.Series([], dtype=object)})
    return pandas.json_normalize(rows, sep=".")


def load_rows(root: Path | str, *,
              expected_hashes: Mapping[str, str] | None = None) -> pandas.DataFrame:
    """Every trusted row under ``root`` as a DataFrame (see the module docstring).

    Rows left out are listed in ``frame.attrs["problems"]`` and summed up in one warning, so
    an analysis never quietly rests on fewer rows than the directory holds.
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no such directory of result rows")
    scan = scan_rows(root, expected_hashes=expected_hashes)
    frame = rows_frame(scan.rows)
    frame.attrs["problems"] = list(scan.problems)
    if scan.problems:
        warnings.warn(f"{root}: {scan.left_out} row file(s) left out, first "
                      f"{scan.problems[0]}; all in frame.attrs['problems']", stacklevel=2)
    return frame
