"""What the numba kernels of ``_core`` are and whether each is compiled, cached or cold.

The warm-up (:mod:`terrapath.search.warmup`, :mod:`terrapath.drive.warmup`) uses this to tell,
cheaply and before running anything, whether a call will compile (so that the CLI shows its
"compiling kernels" notice only then), and afterwards which kernels were compiled and which were
loaded from numba's on-disk cache.

* :func:`kernels` -- every numba dispatcher defined in a ``_core`` module, by ``"module.name"``
  (importing the modules compiles nothing). Functions declared ``inline="always"`` are left out:
  numba pastes them into their callers and never compiles or caches them on their own.
* :func:`cached` -- whether a kernel has an entry in numba's on-disk index that is valid for its
  current source file and this machine (reading the small index file, about 0.1 ms). A kernel
  without one compiles on its first call.
* :func:`compile_counts` -- per kernel, how many signatures this process loaded from the cache
  and how many it compiled (numba's ``Dispatcher.stats``).

Under ``NUMBA_DISABLE_JIT=1`` the kernels are plain functions: :func:`kernels` is empty and
nothing is ever cold.
"""

from __future__ import annotations

import importlib
import pkgutil
from typing import Any

from numba.core.dispatcher import Dispatcher

__all__ = ["cached", "compile_counts", "is_kernel", "jit_enabled", "kernel_name", "kernels"]

_KERNELS: dict[str, Any] | None = None


def jit_enabled() -> bool:
    """False under ``NUMBA_DISABLE_JIT=1``, where kernels run as plain Python and never compile."""
    from numba.core import config

    return not config.DISABLE_JIT


def is_kernel(obj: object) -> bool:
    """Whether ``obj`` is a numba dispatcher that is compiled (and cached) on its own."""
    if not isinstance(obj, Dispatcher):
        return False
    return obj.targetoptions.get("inline", "never") != "always"


def kernel_name(d: Any) -> str:
    """``"module.function"`` of a kernel, relative to ``terrapath._core`` (``"astar.astar_search"``)."""
    return f"{d.__module__.rsplit('.', 1)[-1]}.{d.__name__}"


def kernels() -> dict[str, Any]:
    """Every kernel of ``terrapath._core``, by :func:`kernel_name` (imports the modules once)."""
    global _KERNELS
    if _KERNELS is None:
        from . import __path__ as core_path

        found: dict[str, Any] = {}
        for info in pkgutil.iter_modules(core_path):
            mod = importlib.import_module(f"{__package__}.{info.name}")
            for obj in vars(mod).values():
                if is_kernel(obj) and obj.__module__ == mod.__name__:
                    found[kernel_name(obj)] = obj
        _KERNELS = dict(sorted(found.items()))
    return _KERNELS


def cached(d: Any) -> bool:
    """Whether kernel ``d`` has a cache entry valid for its source and this machine.

    Reads numba's index file (``<name>-<line>.py311.nbi``); the index is empty when the file is
    missing or its source stamp (the module file's modification time and size) no longer
    matches. An entry made for another CPU does not count. Anything unexpected in numba's
    internals counts as cached, so that a newer numba never makes every call look cold.
    """
    try:
        if d.signatures:  # already compiled or loaded in this process
            return True
        index = d._cache._cache_file._load_index()
        if not index:
            return False
        magic = d.targetctx.codegen().magic_tuple()
        return any(key[1] == magic for key in index)
    except Exception:
        return True


def compile_counts() -> dict[str, tuple[int, int]]:
    """``{name: (signatures loaded from the cache, signatures compiled)}`` in this process so far."""
    out: dict[str, tuple[int, int]] = {}
    for name, d in kernels().items():
        try:
            st = d.stats
            out[name] = (sum(st.cache_hits.values()), sum(st.cache_misses.values()))
        except Exception:
            out[name] = (0, len(d.signatures))
    return out
