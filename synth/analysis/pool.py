"""Long runs that stop cleanly at Ctrl-C: local process pools and the :class:`Interrupted` exception.

A terminal's Ctrl-C sends SIGINT to the whole process group. The worker processes of
:func:`process_pool` ignore it (they are started with SIGINT ignored, and their initializer
ignores it), so only the parent sees it, as :class:`KeyboardInterrupt`; leaving the ``with`` block
with an exception terminates the workers (SIGTERM, then SIGKILL after a short wait) instead of
waiting for their running tasks. The parent then keeps what finished and raises
:class:`Interrupted`, which carries it.

:func:`deferred_sigint` delays a Ctrl-C over a few statements that must not be cut in two (writing
a record and counting it).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any


class Interrupted(KeyboardInterrupt):  # noqa: N818 - it is a KeyboardInterrupt, named for what happened
    """A long run stopped by Ctrl-C (SIGINT) after ``done`` of ``total`` units; ``result`` holds
    what finished (e.g. a partial :class:`synth.analysis.sweep.SweepResult`)."""

    def __init__(self, result: Any, done: int, total: int, what: str = "samples") -> None:
        super().__init__(f"interrupted: {done} of {total} {what} finished")
        self.result = result
        self.done = done
        self.total = total
        self.what = what


def ignore_sigint() -> None:
    """Worker initializer: leave SIGINT to the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def sigint_ignored() -> Iterator[None]:
    """SIGINT ignored inside the block (processes forked there inherit it); a no-op off the main thread."""
    if not _in_main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


@contextlib.contextmanager
def deferred_sigint() -> Iterator[None]:
    """A SIGINT arriving inside the block is raised (as :class:`KeyboardInterrupt`) when it ends."""
    if not _in_main_thread() or signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield
        return
    pending: list[int] = []

    def handler(signum: int, frame: Any) -> None:
        pending.append(signum)

    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if pending:
        raise KeyboardInterrupt


def _stop(ex: ProcessPoolExecutor) -> None:
    """Cancel what has not started and terminate the workers now."""
    procs = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    if hasattr(ex, "terminate_workers"):  # Python >= 3.14
        with contextlib.suppress(Exception):
            ex.terminate_workers()
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(timeout=2.0)
            if p.is_alive():
                p.kill()
                p.join(timeout=1.0)


class Pool:
    """A process pool (see :func:`process_pool`) that keeps a bounded number of tasks in flight."""

    def __init__(self, ex: ProcessPoolExecutor, workers: int) -> None:
        self.ex = ex
        self.workers = workers
        self._started = False

    def _submit(self, fn: Callable[..., Any], item: Any) -> Future[Any]:
        if self._started:
            return self.ex.submit(fn, item)
        # the first submit starts the worker processes (all of them for 'fork'): they inherit SIG_IGN
        with sigint_ignored():
            fut = self.ex.submit(fn, item)
        self._started = True
        return fut

    def imap_unordered(self, fn: Callable[[Any], Any], items: Iterable[Any],
                       in_flight: int | None = None) -> Iterator[tuple[Any, Future[Any]]]:
        """``(item, future)`` pairs as the calls ``fn(item)`` finish, at most ``in_flight`` (default
        twice the workers) submitted at a time; ``future.result()`` gives the value or raises."""
        limit = max(1, 2 * self.workers if in_flight is None else in_flight)
        it = iter(items)
        pending: dict[Future[Any], Any] = {}

        def fill() -> None:
            while len(pending) < limit:
                try:
                    item = next(it)
                except StopIteration:
                    return
                pending[self._submit(fn, item)] = item

        fill()
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                item = pending.pop(fut)
                yield item, fut
            fill()


@contextlib.contextmanager
def process_pool(workers: int, mp_context: Any = None) -> Iterator[Pool]:
    """A pool of ``workers`` processes that stops at once when the block is left by an exception.

    ``with process_pool(k) as pool: for item, fut in pool.imap_unordered(fn, items): ...``.
    Workers ignore SIGINT; leaving the block by an exception (a Ctrl-C in the parent) terminates
    them at once, a normal exit waits for them.
    """
    ex = ProcessPoolExecutor(max_workers=workers, mp_context=mp_context, initializer=ignore_sigint)
    try:
        yield Pool(ex, workers)
    except BaseException:
        _stop(ex)
        raise
    ex.shutdown(wait=True)
