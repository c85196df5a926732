"""One BLAS / OpenMP thread per process for synth's small matrices.

synth's linear algebra is on 3x3 to ~100x100 matrices: a multi-threaded BLAS (OpenBLAS starts one thread per
core) only adds synchronization, and in a process pool its threads fight the other workers for the cores (a QP
build was 8x slower in wall time than with one thread on the project's 2-core machine). :func:`pin_threads` limits
every BLAS and OpenMP library to one thread: the ones already loaded through threadpoolctl, and, through the usual
environment variables (when not set by the user), the ones loaded later and those of child processes.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator

#: The environment variables read by OpenBLAS, MKL, BLIS and OpenMP when they load.
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS", "BLIS_NUM_THREADS")

_pinned: list[bool] = [False]


def pin_threads() -> None:
    """Limit BLAS and OpenMP to one thread in this process (and its future children); idempotent.

    A variable the user set (e.g. ``OPENBLAS_NUM_THREADS=2``) is kept, and so are the libraries' limits then.
    Before numpy is imported (the CLI pins first) the variables suffice and threadpoolctl is not imported.
    """
    if _pinned[0]:
        return
    _pinned[0] = True
    chosen = [v for v in THREAD_VARIABLES if v in os.environ]
    for v in THREAD_VARIABLES:
        os.environ.setdefault(v, "1")
    if chosen:
        return  # the user chose the threads of the libraries already loaded
    if "numpy" not in sys.modules:
        return  # no BLAS is loaded yet (synth's come with numpy): the variables set above limit them when they load
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def in_worker() -> bool:
    """Whether this process is a worker started by :mod:`multiprocessing` (a local pool's, or a Dask nanny's)."""
    import multiprocessing

    return multiprocessing.parent_process() is not None


@contextlib.contextmanager
def one_thread() -> Iterator[None]:
    """BLAS and OpenMP on one thread inside the block: for good (:func:`pin_threads`) in a worker process or once
    pinned, else (a user's process) only for the block."""
    if _pinned[0] or in_worker():
        pin_threads()
        yield
        return
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        yield
