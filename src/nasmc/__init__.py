"""nasmc: model-based trajectory-tracking control of robot manipulators on Pinocchio.

The first controller is the adaptive sliding-mode law of Mustafa, Hamarash and Crane (2020),
made to run on any URDF arm.

The subpackages are the layers, each importing only those before it (``docs/architecture.md``):
:mod:`nasmc.model`, :mod:`nasmc.signals`, :mod:`nasmc.control`, :mod:`nasmc.results`,
:mod:`nasmc.simulation`, :mod:`nasmc.studies`, :mod:`nasmc.cli`. The modules of the first, flat
layout (``nasmc.paper``, ``nasmc.scenarios``, ``nasmc.robot``, ...) remain importable under their
old names, and are loaded on first use.
"""

import importlib as _importlib

from ._aliases import MOVED_MODULES as _MOVED_MODULES
from ._aliases import install as _install_aliases
from .control import (
    CONTROLLERS,
    AdaptiveSlidingMode,
    ComputedTorque,
    Controller,
    PDGravity,
    SlidingMode,
    SlotineLi,
)
from .errors import (
    CallbackError,
    CompiledCoreWarning,
    DesignWarning,
    DimensionError,
    MimicJointError,
    ModelError,
    NasmcError,
    NasmcWarning,
    NonFiniteError,
    OutputError,
    OutputExistsError,
    ParameterError,
    ResultFileError,
    SimulationError,
    UnknownNameError,
    URDFError,
)
from .model.base_parameters import BaseParameters, base_parameters
from .model.catalog import examples
from .model.robot import PARAMETER_NAMES, JointLimits, Robot
from .model.skew import SkewReport, check_skew_symmetry, mass_matrix_derivative
from .model.structure import AmbiguousTipError, arm_structure, load_arm
from .model.urdf import InertiaWarning, MissingMeshWarning
from .results.metrics import Metrics, compute_metrics, lyapunov_function, torque_oscillation
from .results.result import Result
from .signals.disturbances import Disturbance, FunctionDisturbance, GaussianVibration, PiecewiseConstant, Sum
from .signals.references import ConstantReference, QuinticPath, Reference, Sinusoid
from .signals.sensing import Sensor
from .signals.uncertainty import point_mass_parameters, scaled_inertia, with_payload
from .simulation.simulator import JointLimitWarning, simulate

__version__ = "0.1.0"

_install_aliases()


def __getattr__(name: str) -> object:
    """Load a submodule on first attribute access (``nasmc.paper.reference()``)."""
    if name in _MOVED_MODULES:
        return _importlib.import_module(f"{__name__}.{name}")
    if name in _STUDY_NAMES:  # studies at scale load pandas and Dask only when used
        return getattr(_importlib.import_module(f"{__name__}.studies.study"), name)
    if name in _SCENARIO_NAMES:
        return getattr(_importlib.import_module(f"{__name__}.studies.scenarios"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: Names of :mod:`nasmc.studies.study` offered here: ``nasmc.study(...)`` and ``nasmc.Study``.
_STUDY_NAMES = ("Study", "study", "load_study")
#: Names of :mod:`nasmc.studies.scenarios` offered here: ``nasmc.scenario(robot)`` (a robot's
#: derived or preset scenario) and ``nasmc.Scenario``.
_SCENARIO_NAMES = ("Scenario", "scenario")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_MOVED_MODULES) | set(_STUDY_NAMES) | set(_SCENARIO_NAMES))


__all__ = [
    "CONTROLLERS",
    "PARAMETER_NAMES",
    "AdaptiveSlidingMode",
    "AmbiguousTipError",
    "BaseParameters",
    "CallbackError",
    "CompiledCoreWarning",
    "ComputedTorque",
    "ConstantReference",
    "Controller",
    "DesignWarning",
    "DimensionError",
    "Disturbance",
    "FunctionDisturbance",
    "GaussianVibration",
    "InertiaWarning",
    "JointLimitWarning",
    "JointLimits",
    "Metrics",
    "MimicJointError",
    "MissingMeshWarning",
    "ModelError",
    "NasmcError",
    "NasmcWarning",
    "NonFiniteError",
    "OutputError",
    "OutputExistsError",
    "PDGravity",
    "ParameterError",
    "PiecewiseConstant",
    "QuinticPath",
    "Reference",
    "Result",
    "ResultFileError",
    "Robot",
    "Scenario",
    "Sensor",
    "SimulationError",
    "Sinusoid",
    "SkewReport",
    "SlidingMode",
    "SlotineLi",
    "Study",
    "Sum",
    "URDFError",
    "UnknownNameError",
    "__version__",
    "arm_structure",
    "base_parameters",
    "check_skew_symmetry",
    "compute_metrics",
    "examples",
    "load_arm",
    "load_study",
    "lyapunov_function",
    "mass_matrix_derivative",
    "point_mass_parameters",
    "scaled_inertia",
    "scenario",
    "simulate",
    "study",
    "torque_oscillation",
    "with_payload",
]
