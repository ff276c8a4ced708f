"""nasmc: model-based trajectory-tracking control of robot manipulators on Pinocchio.

The first controller is the adaptive sliding-mode law of Mustafa, Hamarash and Crane (2020),
made to run on any URDF arm.
"""

from .base_parameters import BaseParameters, base_parameters
from .catalog import examples
from .controllers import (
    CONTROLLERS,
    AdaptiveSlidingMode,
    ComputedTorque,
    Controller,
    PDGravity,
    SlidingMode,
    SlotineLi,
)
from .disturbances import Disturbance, FunctionDisturbance, GaussianVibration, PiecewiseConstant, Sum
from .errors import (
    DimensionError,
    ModelError,
    NasmcError,
    NasmcWarning,
    NonFiniteError,
    ParameterError,
    ResultFileError,
    SimulationError,
    UnknownNameError,
    URDFError,
)
from .metrics import Metrics, compute_metrics, lyapunov_function, torque_oscillation
from .references import ConstantReference, QuinticPath, Reference, Sinusoid
from .result import Result
from .robot import PARAMETER_NAMES, JointLimits, Robot
from .sensing import Sensor
from .simulator import JointLimitWarning, simulate
from .skew import SkewReport, check_skew_symmetry, mass_matrix_derivative
from .uncertainty import point_mass_parameters, scaled_inertia, with_payload
from .urdf import InertiaWarning, MissingMeshWarning

__version__ = "0.1.0"

__all__ = [
    "CONTROLLERS",
    "PARAMETER_NAMES",
    "AdaptiveSlidingMode",
    "BaseParameters",
    "ComputedTorque",
    "ConstantReference",
    "Controller",
    "DimensionError",
    "Disturbance",
    "FunctionDisturbance",
    "GaussianVibration",
    "InertiaWarning",
    "JointLimitWarning",
    "JointLimits",
    "Metrics",
    "MissingMeshWarning",
    "ModelError",
    "NasmcError",
    "NasmcWarning",
    "NonFiniteError",
    "PDGravity",
    "ParameterError",
    "PiecewiseConstant",
    "QuinticPath",
    "Reference",
    "Result",
    "ResultFileError",
    "Robot",
    "Sensor",
    "SimulationError",
    "Sinusoid",
    "SkewReport",
    "SlidingMode",
    "SlotineLi",
    "Sum",
    "URDFError",
    "UnknownNameError",
    "__version__",
    "base_parameters",
    "check_skew_symmetry",
    "compute_metrics",
    "examples",
    "lyapunov_function",
    "mass_matrix_derivative",
    "point_mass_parameters",
    "scaled_inertia",
    "simulate",
    "torque_oscillation",
    "with_payload",
]
