"""The module names of nasmc's first, flat layout, kept importable after the move to layers.

``import nasmc.scenarios`` or ``from nasmc.robot import Robot`` load the module at its new place
(``nasmc.studies.scenarios``, ``nasmc.model.robot``) and register it under the old name too, so
both names are one module object. Nothing is imported until it is asked for.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
from types import ModuleType

#: Old name (below ``nasmc.``) -> new name (below ``nasmc.``).
MOVED_MODULES: dict[str, str] = {
    "validation": "common.validation",
    "output": "common.output",
    "kernels": "compiled",
    "robot": "model.robot",
    "urdf": "model.urdf",
    "catalog": "model.catalog",
    "base_parameters": "model.base_parameters",
    "skew": "model.skew",
    "references": "signals.references",
    "disturbances": "signals.disturbances",
    "sensing": "signals.sensing",
    "uncertainty": "signals.uncertainty",
    "controllers": "control",
    "result": "results.result",
    "metrics": "results.metrics",
    "plotting": "results.plotting",
    "animation": "results.animation",
    "simulator": "simulation.simulator",
    "paper": "studies.paper",
    "scenarios": "studies.scenarios",
    "compare": "studies.compare",
    "robustness": "studies.robustness",
    "bench": "studies.bench",
}


def new_name(fullname: str) -> str | None:
    """The current name of a module of the old layout (``nasmc.controllers.base`` → ``nasmc.control.base``)."""
    package, _, rest = fullname.partition(".")
    if package != "nasmc" or not rest:
        return None
    head, _, tail = rest.partition(".")
    if head not in MOVED_MODULES:
        return None
    return "nasmc." + MOVED_MODULES[head] + ("." + tail if tail else "")


class _AliasLoader(importlib.abc.Loader):
    """Returns the module at its new place as the module of the old name."""

    def __init__(self, target: str) -> None:
        self.target = target

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        module = importlib.import_module(self.target)
        self.own = (module.__spec__, module.__loader__)
        return module

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run: the target was executed under its own name; keep its own spec."""
        module.__spec__, module.__loader__ = self.own


class _AliasFinder(importlib.abc.MetaPathFinder):
    """Finds the old names of moved modules."""

    def find_spec(
        self, fullname: str, path: object = None, target: object = None
    ) -> importlib.machinery.ModuleSpec | None:
        moved = new_name(fullname)
        if moved is None:
            return None
        module = importlib.import_module(moved)
        spec = importlib.machinery.ModuleSpec(fullname, _AliasLoader(moved), is_package=hasattr(module, "__path__"))
        return spec


def install() -> None:
    """Put the finder of old names on ``sys.meta_path`` (once)."""
    if not any(isinstance(finder, _AliasFinder) for finder in sys.meta_path):
        sys.meta_path.insert(0, _AliasFinder())
