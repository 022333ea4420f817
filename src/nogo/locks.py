"""An exclusive lock on a file that the operating system drops when its holder dies (``flock``), so that two
writers of one map folder or one agent file never interleave and a killed one never blocks the next."""

from __future__ import annotations

import os
import socket
from pathlib import Path
from typing import IO

from nogo.errors import NogoError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock, documented
    fcntl = None


def take_lock(path: Path, what: str) -> IO[str] | None:
    """Hold ``path`` (created if missing) exclusively until the returned file is closed; a lock held by another
    process is a :class:`NogoError` naming it and ``what`` it guards."""
    if fcntl is None:
        return None
    lock = open(path, "a+")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        lock.seek(0)
        holder = lock.read().strip() or "another process"
        lock.close()
        raise NogoError(f"{what} is being written by {holder}; wait for it or choose another --out") from None
    lock.seek(0)
    lock.truncate()
    lock.write(f"process {os.getpid()} on {socket.gethostname()}")
    lock.flush()
    return lock
