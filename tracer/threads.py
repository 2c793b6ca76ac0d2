"""Running compiled (nogil) work on a few Python threads: a list of tasks, or a range cut in pieces.

The packing and the BVH build use it (the render has its own scheduler, `tracer.render.run_kernel`).
Results never depend on the thread count: each task writes its own part of the output.
"""

from __future__ import annotations

import threading

import numba


def thread_count(threads: int | None) -> int:
    """`threads`, or Numba's thread count (which `--threads` sets) when None.

    Asking Numba for its count starts its thread pool (0.1 s wall of a warm start), which nothing here
    uses: the work runs on Python threads. Until the pool is started no one can have set the count
    (numba.set_num_threads starts it first), so it is then NUMBA_NUM_THREADS, read from the config."""
    from numba.np.ufunc import parallel
    if not threads and not getattr(parallel, "_is_initialized", True):
        return max(1, numba.config.NUMBA_NUM_THREADS)
    return max(1, threads or numba.get_num_threads())


def run_tasks(run, order, threads: int | None = None) -> None:
    """run(k) for every k in `order`, the next k taken by whichever of the threads is free (the calling
    thread is one of them); the first exception is raised here once every thread has stopped."""
    lock = threading.Lock()
    todo = list(order)[::-1]
    errors = []

    def work():
        while True:
            with lock:
                if not todo or errors:
                    return
                k = todo.pop()
            try:
                run(k)
            except BaseException as exc:     # noqa: BLE001  (re-raised in the calling thread)
                errors.append(exc)

    workers = [threading.Thread(target=work, daemon=True) for _ in range(min(thread_count(threads), len(todo)) - 1)]
    for t in workers:
        t.start()
    work()
    for t in workers:
        t.join()
    if errors:
        raise errors[0]


#: The shortest piece a range is cut into (a thread costs ~50 us to start).
MIN_PIECE = 65536
#: Pieces per thread: taken as the threads come free, so a thread that shares its core with another
#: process does less of the range instead of holding the others up.
PIECES_PER_THREAD = 4


def range_pieces(n: int, threads: int | None = None) -> list[tuple[int, int]]:
    """[0, n) cut into contiguous pieces, in order: one on one thread, else up to PIECES_PER_THREAD per
    thread, none shorter than MIN_PIECE (a short range is one piece)."""
    t = thread_count(threads)
    k = 1 if t == 1 else max(1, min(PIECES_PER_THREAD * t, n // MIN_PIECE))
    cuts = [n * i // k for i in range(k + 1)]
    return list(zip(cuts[:-1], cuts[1:]))


def run_pieces(run, n: int, threads: int | None = None) -> list:
    """run(start, end) on each piece of [0, n) (`range_pieces`), the pieces on threads; their results,
    in piece order."""
    pieces = range_pieces(n, threads)
    out = [None] * len(pieces)

    def one(k):
        out[k] = run(*pieces[k])

    run_tasks(one, range(len(pieces)), threads)
    return out
