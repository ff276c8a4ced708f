"""Layer 5: a digital controller at a fixed rate driving a continuous plant."""

from .simulator import JointLimitWarning, simulate

__all__ = ["JointLimitWarning", "simulate"]
