"""Write a stream of byte pieces to a file from a second thread, so the next pieces are formatted
while the last ones are copied into the file and flushed to disk.

The writes and the flushes (`os.fdatasync` every FLUSH_BYTES) release the GIL, as the compiled
formatting of `pov_export.rowtext` does, so on two cores a large SDL costs about the longer of
formatting and writing rather than their sum; the caller's final fsync (`tracer.atomic`) then has
little left to do. An error on either side ends both and is raised to the caller.
"""

from __future__ import annotations

import os
import queue
import threading
from collections.abc import Iterable

#: Pieces formatted ahead of the writer, at most: chunks of mesh rows are up to about 4 MB, so the
#: formatting goes on while the writer waits for a flush (memory stays bounded, at about 64 MB).
DEPTH = 16
#: Bytes written between two flushes to disk.
FLUSH_BYTES = 64 << 20

_datasync = getattr(os, "fdatasync", os.fsync)      # macOS has no fdatasync


def write_pieces(path, pieces: Iterable[bytes]) -> int:
    """Write `pieces` to `path` (created or truncated) in order; return the bytes written."""
    todo: queue.Queue = queue.Queue(maxsize=DEPTH)
    failed: list[BaseException] = []
    written = 0

    def writer(f) -> None:
        nonlocal written
        flushed = 0
        while (piece := todo.get()) is not None:
            if failed:
                continue                     # drain until the end marker: the producer never blocks
            try:
                f.write(piece)
                written += len(piece)
                if written - flushed >= FLUSH_BYTES:
                    f.flush()
                    _datasync(f.fileno())
                    flushed = written
            except BaseException as e:   # noqa: BLE001 (handed to the caller's thread)
                failed.append(e)

    with open(path, "wb") as f:
        thread = threading.Thread(target=writer, args=(f,), name="sdl-writer", daemon=True)
        thread.start()
        try:
            for piece in pieces:
                if failed:
                    break
                todo.put(piece)
        finally:
            todo.put(None)
            thread.join()
    if failed:
        raise failed[0]
    return written
