"""Output files that are complete or absent: written to a hidden temporary file beside the target, then renamed.

``rename`` is atomic on one filesystem, so a reader (or a killed writer) never
sees a half-written ``FILE``. On any error, KeyboardInterrupt or SIGTERM (turned
into an exception while the file is written) the temporary file is removed.
Only SIGKILL, which no process can catch, can leave one behind: a hidden
``.FILE.<random>.tmp`` next to the target, never the target itself.
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from pathlib import Path
from typing import Iterator


class _Terminated(BaseException):
    """SIGTERM arrived while an output file was being written."""


def _raise_terminated(signum, frame):  # noqa: ARG001 - signal handler signature
    raise _Terminated()


def temp_path_for(path: Path) -> str:
    """A fresh hidden temporary file name in ``path``'s folder (the file is created, empty)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent if str(path.parent) else ".")
    os.close(fd)
    umask = os.umask(0o022)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # the permissions a plain open() would give, not mkstemp's 0600
    return tmp


@contextlib.contextmanager
def atomic_output(path: Path) -> Iterator[str]:
    """``with atomic_output(p) as tmp: write(tmp)`` -> ``p`` appears only once ``write`` returned."""
    path = Path(path)
    previous = None
    main = threading.current_thread() is threading.main_thread()
    if main:
        previous = signal.signal(signal.SIGTERM, _raise_terminated)  # before the temporary exists
    tmp = None
    try:
        # Ctrl-C or SIGTERM while the temporary is being created would otherwise strike between its
        # creation and ``tmp`` knowing its name: hold them until it is known, so cleanup can find it.
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM}) if main else None
        try:
            tmp = temp_path_for(path)
        finally:
            if mask is not None:
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        yield tmp
        os.replace(tmp, path)
    except _Terminated:
        _remove(tmp)
        raise SystemExit(128 + signal.SIGTERM) from None
    except BaseException:
        _remove(tmp)
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _remove(tmp: str | None) -> None:
    if tmp is None:
        return
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)
