"""Layer 1, the model: a URDF arm in Pinocchio.

M, C, g, the dynamics and the regressor (:class:`Robot`), the URDF checks, the example robots,
base parameters and the Property 1 check.
"""

from .base_parameters import BaseParameters, base_parameters
from .catalog import examples
from .robot import PARAMETER_NAMES, JointLimits, Robot
from .skew import SkewReport, check_skew_symmetry, mass_matrix_derivative

__all__ = [
    "PARAMETER_NAMES",
    "BaseParameters",
    "JointLimits",
    "Robot",
    "SkewReport",
    "base_parameters",
    "check_skew_symmetry",
    "examples",
    "mass_matrix_derivative",
]
