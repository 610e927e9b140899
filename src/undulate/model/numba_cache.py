"""numba's machine code on disk, kept consistent across the files of the compiled time step.

numba reuses the cached machine code of a function as long as the function's own file is unchanged,
and that machine code contains the functions it calls from other files, compiled into it.  So after
an edit of a callee's file the old callee would keep running inside its callers, and a caller
recompiled alone calls the cached callees instead of inlining them (the time step then ran 3 %
slower, measured on the showcase).  :func:`drop_stale_machine_code` makes a group of files recompile
together whenever any of them changed (docs/CHOICES.md, "Compiled time step").
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from numba.core.registry import CPUDispatcher

__all__ = ["drop_stale_machine_code"]


def drop_stale_machine_code(modules, anchor) -> bool:
    """Empty the on-disk caches of every compiled function of ``modules`` unless the group's sources
    are those the caches were written for (a stamp in the cache directory of ``anchor``, a compiled
    function of the group).  Returns whether the caches were emptied.

    Call it at the end of the module that imports the others, before any compiled function runs.
    """
    digest = hashlib.sha256()
    for module in modules:
        digest.update(Path(module.__file__).read_bytes())
    sources = digest.hexdigest()
    cache_dir = anchor._cache.cache_path
    if cache_dir is None:  # caching is off
        return False
    stamp = Path(cache_dir) / f"{modules[-1].__name__}.sources"
    try:
        if stamp.read_text() == sources:
            return False
    except OSError:
        pass  # no stamp yet: caches of unknown sources
    for module in modules:
        for value in vars(module).values():
            if isinstance(value, CPUDispatcher) and value.py_func.__module__ == module.__name__:
                value._cache.flush()
    try:
        stamp.write_text(sources)
    except OSError:
        pass  # an unwritable cache directory: the next process checks again
    return True
