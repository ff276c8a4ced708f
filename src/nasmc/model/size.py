"""How much memory a model needs, estimated before Pinocchio allocates it, and refused if it won't fit.

Pinocchio's ``Data`` for a chain of n one-degree-of-freedom joints holds matrices of n×n and
per-joint blocks of 6×n and n×n entries, so it grows faster than n². Measured on this project's
machine (Pinocchio 4.1, serial chains of revolute joints): 7 MB at 50 joints, 45 MB at 100,
250 MB at 200, 900 MB at 300. :func:`data_bytes` fits 1700·n² + 28·n³ bytes to these (it
slightly overestimates), which gives about 4 GB at 500 joints and 30 GB at 1000. A study holds
several copies (the robot, the plant, the controller's model, the compiled core's), so a model is
refused when :data:`COPIES` of its data would not fit in the memory available.
"""

from __future__ import annotations

import os

from ..errors import ModelError

#: Copies of Pinocchio's data one robot's study holds at once (robot, plant, controller, core).
COPIES = 4
#: Models needing less than this [bytes] are never refused (:data:`COPIES` of a 7-joint arm's
#: data take 0.4 MB, of a 20-joint one 3.6 MB): no machine that runs Python lacks it, and a study
#: builds two plants per run, each of which would otherwise read /proc/meminfo.
ALWAYS_FITS = 4e6


def data_bytes(nv: int) -> float:
    """Estimated size of one Pinocchio ``Data`` of a model with ``nv`` degrees of freedom [bytes]."""
    return 1700.0 * nv**2 + 28.0 * nv**3


def available_bytes() -> float | None:
    """The memory the system can give this process now [bytes] (MemAvailable), or None if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def check_model_size(nv: int, name: object) -> None:
    """Refuse a model whose data would not fit in memory, with the estimate and the limit.

    Args:
        nv: Degrees of freedom of the model.
        name: The robot or file, for the message.

    Raises:
        ModelError: ``COPIES`` × :func:`data_bytes` exceeds the memory available (checked only
            above :data:`ALWAYS_FITS`).
    """
    needed = COPIES * data_bytes(nv)
    if needed < ALWAYS_FITS:
        return
    available = available_bytes()
    if available is None:
        return
    if needed > available:
        raise ModelError(
            f"{name}: an arm of {nv} joints needs about {needed / 1e9:.3g} GB for Pinocchio's data "
            f"({COPIES} copies of {data_bytes(nv) / 1e9:.3g} GB), more than the {available / 1e9:.3g} GB of memory "
            "available; use an arm with fewer joints (lock some with locked_joints=) or a machine with more memory"
        )
