"""An edit of a callee's file recompiles its callers in other files (undulate.model.numba_cache).

A two-file package stands for the time step: ``top.g`` calls ``leaf.f`` from another file, both cached
on disk.  numba alone would keep running the old ``f`` inside the cached ``g`` after ``leaf.py`` changed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"

LEAF = """
from numba import njit

@njit(cache=True)
def f(x):
    return x + {offset}
"""

TOP = """
import sys
from numba import njit
from . import leaf
from undulate.model.numba_cache import drop_stale_machine_code

@njit(cache=True)
def g(x):
    return 2.0 * leaf.f(x)

DROPPED = drop_stale_machine_code((leaf, sys.modules[__name__]), g)
"""

PROBE = "import json, pkg.top as t; v = t.g(1.0); print(json.dumps([v, t.DROPPED, sum(t.g.stats.cache_hits.values())]))"


def _run(root: Path) -> list:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), str(SRC)])}
    env.pop("NUMBA_DISABLE_JIT", None)
    cp = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, cwd=root)
    assert cp.returncode == 0, cp.stderr
    return json.loads(cp.stdout.strip().splitlines()[-1])


def test_an_edit_of_a_callee_file_recompiles_the_cached_caller(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "leaf.py").write_text(LEAF.format(offset="1.0"))
    (pkg / "top.py").write_text(TOP)
    assert _run(tmp_path) == [4.0, True, 0]  # first process: no stamp, compiles
    assert _run(tmp_path) == [4.0, False, 1]  # unchanged sources: the cached g is loaded
    (pkg / "leaf.py").write_text(LEAF.format(offset="100.0"))
    assert _run(tmp_path) == [202.0, True, 0]  # without the stamp numba would load g and print 4.0
    assert _run(tmp_path) == [202.0, False, 1]
