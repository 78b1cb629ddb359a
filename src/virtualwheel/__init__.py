"""virtualwheel: a virtual vitrified grinding wheel."""

from pathlib import Path as _Path

from ._kernel_cache import drop_stale_kernel_caches as _drop_stale_kernel_caches

__version__ = "0.1.0"

# before any compiled kernel is loaded: numba's cache does not see a change in a
# module that a kernel calls into (see _kernel_cache.py)
_drop_stale_kernel_caches(_Path(__file__).resolve().parent)
