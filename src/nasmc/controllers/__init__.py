"""Control laws: one small interface (:class:`Controller`), one law per module."""

from .adaptive_sliding_mode import SWITCHING_FUNCTIONS, AdaptiveSlidingMode
from .base import Controller, gain_vector

__all__ = ["SWITCHING_FUNCTIONS", "AdaptiveSlidingMode", "Controller", "gain_vector"]
