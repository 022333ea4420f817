"""A map's folder on disk: ``map.json`` (what it is a map of), ``map.csv`` (one row per start, appended as they
are solved) and ``map.lock`` (held while a run writes).

Guarantees: one run at a time (a second is refused, naming the holder; the lock is an ``flock``, so a killed
run leaves no stale lock); rows are written whole (one write per batch of complete lines, flushed), and a
torn last line left by a kill is dropped on resume; a malformed line anywhere else refuses the folder, naming
the line; a folder with rows but no ``map.json``, or a ``map.json`` of other settings, is refused.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from nogo.errors import NogoError
from nogo.locks import take_lock
from nogo.planners.base import METHODS, canonical


@dataclass(frozen=True)
class MapRow:
    """One grid start of a map: how its plan fared against the exact optimum for its vehicle's end."""

    ix: int
    iy: int
    x: float
    y: float
    success: bool
    reason: str
    travel_time: float
    """Seconds; nan where it failed."""
    exact_time: float
    """The reference time, seconds (:func:`nogo.reference.reference_label` names it): the exact optimum of a
    path's own vehicle to its end; for a rollout the free vehicle's to the neighbourhood (its own vehicle's
    optimum is in steps: the step-optimum map); inf where the end cannot be reached, nan where none is known."""
    gap: float
    """travel_time / exact_time - 1; nan where it failed."""
    compute_seconds: float
    steps: float = float("nan")
    """Steps of a rollout (agents, pursuit, the vehicle reference's path); nan for other planners."""
    steps_lower_bound: float = float("nan")
    """The vehicle reference: proven fewest steps to the neighbourhood (a bound where not closed)."""
    class_: str = ""
    """The vehicle reference: ``feasible``, ``infeasible`` (proven) or ``unknown``; column ``class``."""


FIELDS = tuple(f.name for f in fields(MapRow))
COLUMNS = tuple(name.rstrip("_") for name in FIELDS)
"""The header of map.csv (a field's trailing underscore, which dodges a Python keyword, left out)."""
_TYPES = {f.name: f.type for f in fields(MapRow)}


def _parse(record: dict[str, str]) -> MapRow:
    values: dict[str, Any] = {}
    for name, column in zip(FIELDS, COLUMNS, strict=False):
        text = record[column]
        kind = _TYPES[name]
        if kind == "int":
            values[name] = int(text)
        elif kind == "bool":
            if text not in ("True", "False"):
                raise ValueError(f"{name} must be True or False, got {text!r}")
            values[name] = text == "True"
        elif kind == "str":
            values[name] = text
        else:
            values[name] = float(text)
    return MapRow(**values)


def read_table(path: str | Path, drop_torn_end: bool = False) -> list[MapRow]:
    """The rows of a ``map.csv``. A malformed line is an error naming it; with ``drop_torn_end`` a last line
    without its newline (a run killed while writing) is left out instead."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise NogoError(f"{str(path)!r} is not a map table: byte {exc.start} is not UTF-8") from None
    except OSError as exc:
        raise NogoError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from None
    lines = text.splitlines(keepends=True)
    if drop_torn_end and lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]
    if not lines:
        return []
    header = next(csv.reader([lines[0]]))
    if tuple(header) != COLUMNS:
        raise NogoError(f"{str(path)!r} line 1: expected the columns {', '.join(COLUMNS)}")
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        cells = next(csv.reader([line]), [])
        try:
            if len(cells) != len(COLUMNS):
                raise ValueError(f"{len(cells)} cells, expected {len(COLUMNS)}")
            rows.append(_parse(dict(zip(COLUMNS, cells, strict=False))))
        except ValueError as exc:
            raise NogoError(f"{str(path)!r} line {number} is malformed ({exc}); remove the line or the folder") \
                from None
    return rows


def _format(rows: list[MapRow]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    for r in rows:
        writer.writerow(asdict(r).values())
    return buf.getvalue()


class MapFolder:
    """The folder of one map, locked while open: ``with MapFolder(path, meta) as folder: folder.rows ...``."""

    def __init__(self, path: str | Path, meta: dict[str, Any]):
        self.path = Path(path)
        self.meta = json.loads(json.dumps(meta))
        self._lock = None
        self._fd: int | None = None
        self.rows: list[MapRow] = []

    # ---- open / close ------------------------------------------------------------------------------------
    def __enter__(self) -> MapFolder:
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise NogoError(f"cannot make the map folder {str(self.path)!r}: {exc.strerror or exc}") from None
        self._take_lock()
        try:
            self._open_table()
        except BaseException:
            self._release()
            raise
        return self

    def __exit__(self, *exc) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        self._release()

    def append(self, rows: list[MapRow]) -> None:
        """Write ``rows`` as one write of whole lines, flushed to the file."""
        if rows:
            os.write(self._fd, _format(rows).encode("utf-8"))
            self.rows.extend(rows)

    # ---- helpers -----------------------------------------------------------------------------------------
    def _take_lock(self) -> None:
        self._lock = take_lock(self.path / "map.lock", repr(str(self.path)))

    def _release(self) -> None:
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def _open_table(self) -> None:
        meta_file, table = self.path / "map.json", self.path / "map.csv"
        if meta_file.is_file():
            try:
                saved = json.loads(meta_file.read_text(encoding="utf-8"))
            except (UnicodeDecodeError, json.JSONDecodeError) as exc:
                raise NogoError(f"{str(meta_file)!r} is corrupt ({exc}); remove the folder") from None
            if _upgraded(saved) != self.meta:
                raise NogoError(f"{str(self.path)!r} holds a map made with other arguments; choose another "
                                "--out or remove it")
            self.rows = read_table(table, drop_torn_end=True) if table.is_file() else []
        elif table.is_file() and table.stat().st_size > 0:
            raise NogoError(f"{str(self.path)!r} has a map.csv but no map.json: it is not a map folder of this "
                            "run; choose another --out or remove it")
        else:
            meta_file.write_text(json.dumps(self.meta, indent=1), encoding="utf-8")
        header = ",".join(COLUMNS) + "\n"
        fresh = table.with_name("map.csv.tmp")  # rewritten whole (drops a torn last line), replaced atomically
        fresh.write_text(header + _format(self.rows), encoding="utf-8")
        os.replace(fresh, table)
        self._fd = os.open(table, os.O_WRONLY | os.O_APPEND)


def _upgraded(meta: dict) -> dict:
    """A saved ``map.json`` as a run of the current version writes it: methods by their registered names, and
    the config's fields added since filled with their defaults (a map made before a new option resumes)."""
    meta = _canonical_methods(meta)
    config, name = meta.get("config"), meta.get("method")
    if isinstance(config, dict) and isinstance(name, str) and name in METHODS:
        defaults = {f.name: f.default for f in dataclasses.fields(METHODS[name].config_class())
                    if f.default is not dataclasses.MISSING}
        meta = dict(meta, config=json.loads(json.dumps({**defaults, **config}, default=list)))
    return meta


def _canonical_methods(meta):
    """A saved ``map.json`` with every method named by its registered name (a map made under an old name, such
    as ``vehicle``, resumes under the new one)."""
    if isinstance(meta, dict):
        return {k: canonical(v) if k == "method" and isinstance(v, str) else _canonical_methods(v)
                for k, v in meta.items()}
    if isinstance(meta, list):
        return [_canonical_methods(v) for v in meta]
    return meta
