"""Paths written inside a user file (a task's CAD mesh, a robot's asset) resolve relative to that file.

A file from a colleague must not make agile read elsewhere on the machine: a
path that is absolute, climbs out with ``..`` or follows a symlink out of the
file's folder is refused, so is one that does not exist.
"""

from __future__ import annotations

from pathlib import Path

from agile_core.errors import ConfigError


def resolve_inside(owner_file: Path, value: str | Path, field: str, *, must_exist: bool = True) -> Path:
    """``value`` (as written in ``owner_file`` at ``field``) -> the absolute path inside the owner's folder.

    Raises a one-line ConfigError naming the file, the field and the value.
    """
    owner_file = Path(owner_file)
    folder = owner_file.parent.resolve()
    text = str(value)
    if not text.strip() or "\x00" in text:
        raise ConfigError(f"{owner_file}: {field}: '{text[:80]}' is not a file name")
    target = (folder / Path(text).expanduser()).resolve()  # an absolute value replaces the folder
    if not target.is_relative_to(folder):
        raise ConfigError(
            f"{owner_file}: {field}: '{text[:200]}' is outside the file's folder {folder}; "
            "put the file next to it (or in a sub-folder) and give a relative path"
        )
    if must_exist and not target.is_file():
        raise ConfigError(f"{owner_file}: {field}: '{text[:200]}': no such file in {folder}")
    return target
