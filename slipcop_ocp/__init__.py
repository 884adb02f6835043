"""slipcop_ocp: periodic walking gaits of SLIP and SLIP_COP by direct collocation.

The data flow, one module each: config -> model/gait -> transcription -> solve ->
verify -> (metrics, figures). All quantities are non-dimensional as in the paper
(lengths / L0, time / sqrt(L0/g), forces / m g) unless a name carries a unit.

The public names below are resolved on first use (PEP 562 ``__getattr__``), so that
``import slipcop_ocp.model`` (or any other leaf) loads nothing else of the package; the
layer order of the modules is held by ``tests/test_layering.py``.
"""

import importlib
import sys
import types

__version__ = "0.1.0"

#: public name -> the module that defines it
_PUBLIC = {
    "Config": "config", "ConfigError": "config", "load_config": "config",
    "GaitResult": "result", "load_result": "result",
    "ShootingSolver": "shooting", "shoot": "shooting",
    "GaitSolver": "solver", "solve": "solver",
    "sweep": "sweep",
    "verify": "verify",
}

__all__ = ["Config", "ConfigError", "GaitResult", "GaitSolver", "load_config", "load_result",
           "solve", "sweep", "verify", "__version__", "ShootingSolver", "shoot"]


def __getattr__(name: str):
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # resolved once; later look-ups do not come here
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC))


class _Package(types.ModuleType):
    """The package module, keeping the public function ``sweep`` under its name.

    Importing the subpackage ``slipcop_ocp.sweep`` makes the import system bind it as
    the attribute ``sweep`` of this package, which would hide the function
    ``slipcop_ocp.sweep`` (the subpackage stays reachable as ``slipcop_ocp.sweep.*``
    imports through ``sys.modules``). An eager ``from .sweep import sweep`` rebound it;
    the lazy package refuses that one binding instead.
    """

    def __setattr__(self, name, value):
        if name in _PUBLIC and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
