"""The one way agile reads YAML a user wrote: safe loader, bounded size, no alias bombs, one-line errors.

* ``yaml.safe_load`` only: no tag can construct a Python object (``!!python/object`` is an error).
* At most ``MAX_BYTES`` of file and ``MAX_NODES`` values after aliases are expanded: a
  "billion laughs" document (``&a [*a, *a, ...]`` nested) or a self-referencing alias is refused
  before anything walks it, so a hostile file costs milliseconds, not gigabytes.
* Undecodable bytes, over-deep nesting, integers too long to convert: all one-line
  :class:`~agile_core.errors.ConfigError` naming the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agile_core.errors import ConfigError

MAX_BYTES = 256 << 10  # 256 KiB: a hand-written robot or task file is a few hundred bytes
MAX_NODES = 100_000  # values after alias expansion
MAX_DEPTH = 64  # nesting levels


class _Budget(Exception):
    def __init__(self, why: str):
        self.why = why


def _walk(value: Any, budget: list[int], depth: int) -> None:
    """Count ``value``'s nodes with aliases expanded (shared objects count every time they are used)."""
    budget[0] -= 1
    if budget[0] < 0:
        raise _Budget(f"more than {MAX_NODES} values once aliases are expanded (an alias bomb?)")
    if depth > MAX_DEPTH:
        raise _Budget(f"nested deeper than {MAX_DEPTH} levels (a self-referencing alias?)")
    if isinstance(value, dict):
        for k, v in value.items():
            _walk(k, budget, depth + 1)
            _walk(v, budget, depth + 1)
    elif isinstance(value, (list, tuple, set)):
        for v in value:
            _walk(v, budget, depth + 1)


def check_bounded(value: Any, where: str) -> Any:
    """``value`` if it stays within MAX_NODES / MAX_DEPTH with aliases expanded, else a ConfigError."""
    try:
        _walk(value, [MAX_NODES], 0)
    except _Budget as exc:
        raise ConfigError(f"{where}: refused: {exc.why}") from None
    return value


def _flow_depth(text: str | bytes) -> int:
    """Deepest nesting of flow brackets ([ {) in the raw text; PyYAML's scanner is quadratic in it."""
    raw = text.encode("utf-8", "replace") if isinstance(text, str) else text
    b = np.frombuffer(raw, dtype=np.uint8)
    step = np.isin(b, (0x5B, 0x7B)).astype(np.int64) - np.isin(b, (0x5D, 0x7D)).astype(np.int64)
    return int(np.cumsum(step).max()) if len(b) else 0


def loads(text: str | bytes, where: str) -> Any:
    """Parse one YAML document with the safe loader; any problem is a one-line ConfigError naming ``where``."""
    if len(text) > MAX_BYTES:
        raise ConfigError(f"{where}: {len(text)} bytes is more than the {MAX_BYTES} a hand-written file needs; "
                          "is it the right file?")
    if _flow_depth(text) > MAX_DEPTH:
        raise ConfigError(f"{where}: refused: brackets nested deeper than {MAX_DEPTH} levels")
    try:
        data = yaml.safe_load(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = exc.problem or str(exc).splitlines()[0]
        raise ConfigError(f"{where}: malformed YAML{at}: {problem}") from None
    except yaml.YAMLError as exc:  # e.g. ReaderError: bytes that are not UTF-8/16
        raise ConfigError(f"{where}: malformed YAML: {_first_line(exc)}") from None
    except RecursionError:
        raise ConfigError(f"{where}: malformed YAML: nested too deeply") from None
    except (ValueError, OverflowError, TypeError) as exc:  # int('9' * 5000), a date like 2026-13-45, ...
        raise ConfigError(f"{where}: malformed YAML: a value cannot be read ({_first_line(exc)})") from None
    return check_bounded(data, where)


def read_mapping(path: Path, what: str) -> dict:
    """A YAML file that must hold a mapping (``what`` names its fields in the error, e.g. "robot")."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise ConfigError(f"{path}: {size} bytes is more than the {MAX_BYTES} a hand-written file needs; "
                              "is it the right file?")
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror or exc})") from None
    data = loads(raw, str(path))
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of {what} fields, got {type(data).__name__}")
    return data


def _first_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text[:200] if text else type(exc).__name__
