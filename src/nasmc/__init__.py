"""nasmc: model-based trajectory-tracking control of robot manipulators on Pinocchio.

The first controller is the adaptive sliding-mode law of Mustafa, Hamarash and Crane (2020),
made to run on any URDF arm.
"""

from .base_parameters import BaseParameters, base_parameters
from .catalog import examples
from .errors import (
    DimensionError,
    ModelError,
    NasmcError,
    NonFiniteError,
    ParameterError,
    ResultFileError,
    SimulationError,
    UnknownNameError,
    URDFError,
)
from .robot import PARAMETER_NAMES, JointLimits, Robot
from .skew import SkewReport, check_skew_symmetry, mass_matrix_derivative
from .urdf import MissingMeshWarning

__version__ = "0.1.0"

__all__ = [
    "PARAMETER_NAMES",
    "BaseParameters",
    "DimensionError",
    "JointLimits",
    "MissingMeshWarning",
    "ModelError",
    "NasmcError",
    "NonFiniteError",
    "ParameterError",
    "ResultFileError",
    "Robot",
    "SimulationError",
    "SkewReport",
    "URDFError",
    "UnknownNameError",
    "__version__",
    "base_parameters",
    "check_skew_symmetry",
    "examples",
    "mass_matrix_derivative",
]
