"""Control laws: one small interface (:class:`Controller`), one law per module.

:data:`CONTROLLERS` maps each law's ``name`` (used in tables, files and on the command line) to
its class, from the simplest baseline to the paper's law.
"""

from .adaptive_sliding_mode import AdaptiveSlidingMode
from .base import Controller, gain_vector
from .computed_torque import ComputedTorque
from .pd_gravity import PDGravity
from .sliding_mode import SlidingMode
from .slotine_li import SlotineLi
from .switching import SWITCHING_FUNCTIONS, switching_function

#: Every control law by its ``name``: the baselines first, the paper's law last.
CONTROLLERS: dict[str, type[Controller]] = {
    cls.name: cls for cls in (PDGravity, ComputedTorque, SlidingMode, SlotineLi, AdaptiveSlidingMode)
}

__all__ = [
    "CONTROLLERS",
    "SWITCHING_FUNCTIONS",
    "AdaptiveSlidingMode",
    "ComputedTorque",
    "Controller",
    "PDGravity",
    "SlidingMode",
    "SlotineLi",
    "gain_vector",
    "switching_function",
]
