"""Executors: run a function over chunks of work, locally on a process pool (default) or on Ray.

Both return results in the order of the chunks, so a map is the same whichever ran it.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Iterable, Iterator, Protocol

from nogo.errors import NogoError


class Executor(Protocol):
    """Maps ``fn`` over ``chunks`` and yields ``(index, result)`` as each finishes."""

    def run(self, fn: Callable[[Any], Any], chunks: list[Any]) -> Iterator[tuple[int, Any]]: ...


class SerialExecutor:
    """In this process, one chunk after another (for small jobs and tests)."""

    def run(self, fn, chunks):
        for i, chunk in enumerate(chunks):
            yield i, fn(chunk)


class LocalExecutor:
    """A process pool on this machine; ``workers`` defaults to all cores."""

    def __init__(self, workers: int | None = None):
        self.workers = workers or os.cpu_count() or 1

    def run(self, fn, chunks):
        if self.workers == 1 or len(chunks) == 1:
            yield from SerialExecutor().run(fn, chunks)
            return
        from concurrent.futures import as_completed
        with ProcessPoolExecutor(max_workers=self.workers) as pool:
            futures = {pool.submit(fn, chunk): i for i, chunk in enumerate(chunks)}
            try:
                for fut in as_completed(futures):
                    yield futures[fut], fut.result()
            except BaseException:
                for fut in futures:
                    fut.cancel()
                raise


class RayExecutor:
    """Ray tasks, on a local Ray (``ray.init(num_cpus=workers)``) or a cluster at ``address``."""

    def __init__(self, workers: int | None = None, address: str | None = None):
        try:
            import ray
        except ImportError:
            raise NogoError("the ray executor needs Ray: pip install 'nogo[ray]'") from None
        self.ray = ray
        if not ray.is_initialized():
            kwargs = {"address": address} if address else {"num_cpus": workers or os.cpu_count()}
            ray.init(include_dashboard=False, log_to_driver=False, **kwargs)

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
    raise NogoError(f"unknown executor {name!r}; known: local, ray, serial")


def chunked(items: Iterable[Any], size: int) -> list[list[Any]]:
    items = list(items)
    return [items[i:i + size] for i in range(0, len(items), size)]
