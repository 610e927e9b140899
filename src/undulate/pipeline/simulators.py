"""The simulators a config may name: a registry of names, never an import path.

The simulator is chosen by name from :data:`SIMULATORS`: ``undulate.model.solver:simulate_batch``
(the default), or another name registered with :func:`register_simulator` (the tests' fake solver
registers itself).  A config string is only ever looked up, never imported: a name that is not
registered is refused before anything runs.  Modules that register simulators are imported only
when the operator names them in the environment variable ``UNDULATE_PLUGINS`` (comma-separated).
"""

from __future__ import annotations

import importlib
import os
from typing import Any, Callable

from ..model.parameters import Parameters

__all__ = [
    "DEFAULT_SIMULATOR",
    "SIMULATORS",
    "PLUGIN_ENV",
    "UnknownSimulator",
    "register_simulator",
    "check_simulator",
    "load_simulate_batch",
]

DEFAULT_SIMULATOR = "undulate.model.solver:simulate_batch"
#: registered simulators by name; None = the package's own solver, imported on first use
SIMULATORS: dict[str, Callable[[list[Parameters]], list[Any]] | None] = {DEFAULT_SIMULATOR: None}
#: environment variable naming modules (comma-separated) that register simulators when imported
PLUGIN_ENV = "UNDULATE_PLUGINS"


class UnknownSimulator(ValueError):
    """A config names a simulator nobody registered (nothing was imported)."""


def register_simulator(name: str, function: Callable[[list[Parameters]], list[Any]]) -> None:
    """Make ``function`` (the signature of ``simulate_batch``) choosable as config ``simulator: name``."""
    SIMULATORS[name] = function


def _import_plugins() -> None:
    for module in filter(None, (m.strip() for m in os.environ.get(PLUGIN_ENV, "").split(","))):
        importlib.import_module(module)


def check_simulator(name: str | None) -> str:
    """The simulator name a config chose, if registered; :class:`UnknownSimulator` otherwise."""
    name = name or DEFAULT_SIMULATOR
    if name not in SIMULATORS:
        _import_plugins()
    if name not in SIMULATORS:
        raise UnknownSimulator(
            f"config key simulator: {name!r} is not a registered simulator (registered: "
            f"{sorted(SIMULATORS)}); a config names a simulator, it never imports one"
        )
    return name


def load_simulate_batch(simulator: str | None = None) -> Callable[[list[Parameters]], list[Any]]:
    """The simulator registered as ``simulator`` (default: the real solver)."""
    function = SIMULATORS[check_simulator(simulator)]
    if function is None:
        from ..model.solver import simulate_batch

        function = simulate_batch
    return function
