"""Worker processes that never outlive the process that started them, and a stop that does not wait for them:
so an interrupted or killed command leaves no worker running, and no lock held by one."""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor

PR_SET_PDEATHSIG = 1
"""Linux's prctl option: the signal a process gets when its parent dies."""
GRACE_SECONDS = 3.0
"""How long :func:`stop_workers` lets interrupted workers finish what they save (a training's checkpoint)."""


def _child_of(parent: int, interruptible: bool) -> None:
    """A worker's initializer: die with ``parent`` (SIGKILL from the kernel where it can, else on the next
    check), take SIGTERM's default, and SIGINT as Ctrl-C only when ``interruptible``."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.default_int_handler if interruptible else signal.SIG_IGN)
    with contextlib.suppress(ValueError):
        signal.set_wakeup_fd(-1)


def worker_pool(workers: int, interruptible: bool = False, fresh: bool = False) -> ProcessPoolExecutor:
    """A process pool whose workers die with this process; ``interruptible``: they take Ctrl-C themselves (to
    save their work), else they ignore it and :func:`stop_workers` ends them; ``fresh``: started anew
    (spawned) rather than forked, for work that must not inherit this process's threads (torch's)."""
    context = multiprocessing.get_context("spawn") if fresh else None
    return ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_child_of,
                               initargs=(os.getpid(), interruptible))


def stop_workers(pool: ProcessPoolExecutor, interrupt: bool = False) -> None:
    """Cancel what has not started and end the workers now (``interrupt``: Ctrl-C first, then, after at most
    :data:`GRACE_SECONDS`, kill), without waiting for their tasks."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    if interrupt:
        for p in processes:
            with contextlib.suppress(OSError, ValueError):
                os.kill(p.pid, signal.SIGINT)
        deadline = time.monotonic() + GRACE_SECONDS
        for p in processes:
            p.join(max(0.0, deadline - time.monotonic()))
    for p in processes:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            if p.is_alive():
                p.kill()
    for p in processes:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            p.join(1.0)


@contextlib.contextmanager
def exit_soon_after_interrupt(seconds: float, code: int, say: str):
    """While inside: after a SIGINT or SIGTERM, a process still running ``seconds`` later (its main thread stuck
    in compiled code or a solver that does not look at signals) prints ``say`` and exits with ``code`` at
    once. The signal reaches this watch through Python's wakeup fd, written in the signal handler itself."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    r, w = os.pipe()
    os.set_blocking(w, False)
    previous = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
    done = threading.Event()

    def watch() -> None:
        while not done.is_set():
            data = os.read(r, 64)
            if done.is_set() or not data:
                return
            if signal.SIGINT in data or signal.SIGTERM in data:
                if done.wait(seconds):
                    return
                os.write(2, say.encode())
                os._exit(code)

    watcher = threading.Thread(target=watch, daemon=True, name="nogo-exit-watch")
    watcher.start()
    try:
        yield
    finally:
        done.set()
        signal.set_wakeup_fd(previous)
        with contextlib.suppress(OSError):
            os.write(w, b"\0")
        watcher.join(1.0)
        os.close(w)
        os.close(r)
