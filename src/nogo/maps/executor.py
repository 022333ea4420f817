"""Executors: run a function over chunks of work, locally on a process pool (default) or on Ray.

Results carry their chunk's index, so a map is the same whichever ran it. Executors are context managers:
``with make_executor("ray") as ex: ...`` shuts down what they started (a local Ray) when done.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import as_completed
from typing import Any, Protocol

from nogo.errors import NogoError
from nogo.processes import stop_workers, worker_pool
from nogo.validation import check_whole


class Executor(Protocol):
    """Maps ``fn`` over ``chunks`` and yields ``(index, result)`` as each finishes."""

    def run(self, fn: Callable[[Any], Any], chunks: list[Any]) -> Iterator[tuple[int, Any]]: ...


EXECUTORS = ("local", "ray", "serial")


class _Closing:
    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Release what the executor started (nothing, by default)."""


class SerialExecutor(_Closing):
    """In this process, one chunk after another (for small jobs and tests)."""

    def run(self, fn, chunks):
        for i, chunk in enumerate(chunks):
            yield i, fn(chunk)


class LocalExecutor(_Closing):
    """A process pool on this machine; ``workers`` defaults to all cores."""

    def __init__(self, workers: int | None = None):
        if workers is not None:
            check_whole("workers", workers)
        self.workers = workers or os.cpu_count() or 1

    def run(self, fn, chunks):
        if self.workers == 1 or len(chunks) == 1:
            yield from SerialExecutor().run(fn, chunks)
            return
        pool = worker_pool(self.workers)
        try:
            futures = {pool.submit(fn, chunk): i for i, chunk in enumerate(chunks)}
            for fut in as_completed(futures):
                yield futures[fut], fut.result()
        except BaseException:  # Ctrl-C, or a worker's error: stop now, wait neither for the queue nor the workers
            stop_workers(pool)
            raise
        pool.shutdown()


class RayExecutor(_Closing):
    """Ray tasks, on a local Ray (``ray.init(num_cpus=workers)``) or a cluster at ``address``; ``close()``
    shuts Ray down if this executor started it."""

    def __init__(self, workers: int | None = None, address: str | None = None, connect_timeout_s: float = 60.0):
        try:
            import ray  # heavy and optional: only with --executor ray
        except ImportError:
            raise NogoError("the ray executor needs Ray: pip install 'nogo[ray]'") from None
        self.ray = ray
        self.started = not ray.is_initialized()
        if self.started:
            kwargs = {"address": address} if address else {"num_cpus": workers or os.cpu_count()}
            self._init(kwargs, address, connect_timeout_s)

    def _init(self, kwargs: dict, address: str | None, timeout_s: float) -> None:
        """ray.init: a local Ray in this thread (Ray installs its handlers in the main thread, and one started
        from another thread takes the process down with it); a cluster given at most ``timeout_s`` in a helper
        thread (Ray itself waits long for a cluster that does not answer)."""
        if address is None:
            try:
                self.ray.init(include_dashboard=False, log_to_driver=False, **kwargs)
            except Exception as exc:  # Ray raises many kinds
                raise NogoError(f"cannot start Ray: {type(exc).__name__}: {exc}") from None
            return
        failure: list[BaseException] = []

        def connect():
            try:
                self.ray.init(include_dashboard=False, log_to_driver=False, **kwargs)
            except BaseException as exc:  # reported below, in the caller's thread
                failure.append(exc)

        worker = threading.Thread(target=connect, daemon=True)
        worker.start()
        worker.join(timeout_s)
        where = f" at {address}" if address else ""
        if worker.is_alive():
            raise NogoError(f"no Ray cluster answered{where} within {timeout_s:g} s")
        if failure:
            raise NogoError(f"cannot start or reach Ray{where}: {type(failure[0]).__name__}: {failure[0]}")

    def close(self) -> None:
        if self.started and self.ray.is_initialized():
            self.ray.shutdown()
        self.started = False

    def run(self, fn, chunks):
        remote = self.ray.remote(_apply)
        fn_ref = self.ray.put(fn)
        refs = {remote.remote(fn_ref, chunk): i for i, chunk in enumerate(chunks)}
        pending = list(refs)
        while pending:
            done, pending = self.ray.wait(pending, num_returns=1)
            yield refs[done[0]], self.ray.get(done[0])


def _apply(fn, chunk):
    return fn(chunk)


def make_executor(name: str, workers: int | None = None, address: str | None = None) -> Executor:
    """``local`` (process pool), ``ray`` or ``serial``."""
    if name == "local":
        return LocalExecutor(workers)
    if name == "ray":
        return RayExecutor(workers, address)
    if name == "serial":
        return SerialExecutor()
    raise NogoError(f"unknown executor {name!r}; known: {', '.join(EXECUTORS)}")


def chunked(items: Iterable[Any], size: int) -> list[list[Any]]:
    items = list(items)
    return [items[i:i + size] for i in range(0, len(items), size)]
