"""Layer 2, the inputs of a run: references, disturbances, sensors and model uncertainty."""

from .disturbances import Disturbance, FunctionDisturbance, GaussianVibration, PiecewiseConstant, Sum
from .references import ConstantReference, QuinticPath, Reference, Sinusoid
from .sensing import Sensor
from .uncertainty import point_mass_parameters, scaled_inertia, with_payload

__all__ = [
    "ConstantReference",
    "Disturbance",
    "FunctionDisturbance",
    "GaussianVibration",
    "PiecewiseConstant",
    "QuinticPath",
    "Reference",
    "Sensor",
    "Sinusoid",
    "Sum",
    "point_mass_parameters",
    "scaled_inertia",
    "with_payload",
]
