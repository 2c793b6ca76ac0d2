"""The scene model and the Numba Whitted renderer. Imports nothing else of Whitted, and no USD.

Numba's on-disk cache only notices edits to the file that defines a function,
not to the modules it calls, so a cached kernel could outlive a change to
`tracer/trace.py`. The cache therefore lives in a directory named after a hash
of every tracer source file: $NUMBA_CACHE_DIR (or ~/.cache/whitted/numba)/<hash>.
Set before any kernel module is imported, since Numba picks the directory when
a function is decorated.
"""

import hashlib
import os
from pathlib import Path


def _source_hash() -> str:
    h = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def kernel_cache_dir() -> Path:
    """Where the compiled kernels of this exact tracer source are cached."""
    base = os.environ.get("NUMBA_CACHE_DIR") or Path.home() / ".cache" / "whitted" / "numba"
    return Path(base) / _source_hash()


def _use_kernel_cache_dir() -> None:
    from numba.core import config
    path = kernel_cache_dir()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return   # unwritable: Numba falls back to __pycache__ beside the sources
    config.CACHE_DIR = str(path)


_use_kernel_cache_dir()
