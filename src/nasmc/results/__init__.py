"""Layer 4, what a run leaves: the :class:`Result` container and the views that read it.

A result is saved and loaded here; metrics, figures and the animation read one and never run a
simulation.
"""

from .metrics import Metrics, compute_metrics, lyapunov_function, torque_oscillation
from .result import Result

__all__ = ["Metrics", "Result", "compute_metrics", "lyapunov_function", "torque_oscillation"]
