"""The record of one simulation run: arrays, metadata, save/load, CSV and metrics.

A :class:`Result` holds data only; its views (figures, animation) read it and never re-run it.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..common.output import atomic_write
from ..errors import ResultFileError

if TYPE_CHECKING:
    from .metrics import Metrics

#: Version of the saved-file layout; :meth:`Result.load` refuses other versions.
FORMAT_VERSION = 1

_ARRAYS = ("t", "q", "dq", "q_des", "dq_des", "ddq_des", "tau", "disturbance")
_OPTIONAL_ARRAYS = ("eta", "theta_hat")


@dataclass
class Result:
    """One run, one row per control step k (time t_k = k / control_rate).

    Row k holds the measured state at t_k, the reference at t_k, the torque computed from them
    and held over [t_k, t_k+1), the disturbance applied at t_k, and the controller's η and the
    estimate θ̂_k it used.

    Attributes:
        t: Times, shape (N,) [s].
        q: Joint positions, shape (N, ndof) [rad or m].
        dq: Joint velocities, shape (N, ndof) [rad/s or m/s].
        q_des: Desired positions, shape (N, ndof).
        dq_des: Desired velocities, shape (N, ndof).
        ddq_des: Desired accelerations, shape (N, ndof).
        tau: Controller torques, shape (N, ndof) [N·m or N].
        disturbance: Disturbance torque τ_d (the plant gets τ − τ_d), shape (N, ndof) [N·m].
        eta: Sliding variable η = Δq̇ + σΔq, shape (N, ndof) [rad/s], or None.
        theta_hat: Parameter estimate θ̂ used at each step, shape (N, parameters), or None.
        meta: Robot, controller, rates, timing and scenario, as JSON-ready values.
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    dq: NDArray[np.float64]
    q_des: NDArray[np.float64]
    dq_des: NDArray[np.float64]
    ddq_des: NDArray[np.float64]
    tau: NDArray[np.float64]
    disturbance: NDArray[np.float64]
    eta: NDArray[np.float64] | None = None
    theta_hat: NDArray[np.float64] | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    # ------------------------------------------------------------------ derived
    @property
    def steps(self) -> int:
        """Number of control steps N."""
        return int(self.t.shape[0])

    @property
    def ndof(self) -> int:
        """Number of degrees of freedom."""
        return int(self.q.shape[1])

    @property
    def error(self) -> NDArray[np.float64]:
        """Tracking error Δq = q_d − q, shape (N, ndof) [rad or m]."""
        return self.q_des - self.q

    @property
    def joint_names(self) -> list[str]:
        """Joint names, from the metadata (or joint1, joint2, ...)."""
        return list(self.meta.get("joint_names") or [f"joint{i + 1}" for i in range(self.ndof)])

    @property
    def control_rate(self) -> float:
        """Controller rate [Hz]."""
        return float(self.meta["control_rate"])

    def metrics(self, **options: Any) -> Metrics:
        """The paper's metrics of this run (Tables 2–4); see :func:`nasmc.metrics.compute_metrics`."""
        from .metrics import compute_metrics

        return compute_metrics(self, **options)

    def plot(self, kind: str = "tracking", **options: Any) -> Any:
        """A matplotlib figure of this run; see :mod:`nasmc.plotting`."""
        from . import plotting

        return plotting.plot(self, kind, **options)

    def animate(self, path: str | Path, **options: Any) -> Path:
        """Write this run as one self-contained HTML 3D animation; see :func:`nasmc.animation.animate`.

        Returns:
            The path written.
        """
        from .animation import animate

        return animate(self, path, **options)

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> Path:
        """Save to a compressed ``.npz`` file, atomically (a temporary name, then renamed).

        Returns:
            The path written.
        """
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        for name in _OPTIONAL_ARRAYS:
            if getattr(self, name) is not None:
                arrays[name] = getattr(self, name)
        meta = dict(self.meta, format_version=FORMAT_VERSION)
        arrays["meta"] = np.array(json.dumps(meta))
        atomic_write(path, lambda handle: np.savez_compressed(handle, **arrays))
        return path

    @classmethod
    def load(cls, path: str | Path) -> Result:
        """Load a result saved by :meth:`save`.

        Raises:
            ResultFileError: The file is missing, not a result, corrupt, or of another format version.
        """
        path = Path(path)
        if not path.is_file():
            raise ResultFileError(f"{path}: no such result file; pass the .npz written by a run")
        try:
            with np.load(path, allow_pickle=False) as data:
                if "meta" not in data.files:
                    raise ResultFileError(f"{path}: not a nasmc result (no metadata); pass the .npz written by a run")
                meta = json.loads(str(data["meta"]))
                version = meta.get("format_version")
                if version != FORMAT_VERSION:
                    raise ResultFileError(
                        f"{path}: result format version {version}, this nasmc reads version {FORMAT_VERSION}; "
                        "re-run the simulation with this version"
                    )
                missing = [name for name in _ARRAYS if name not in data.files]
                if missing:
                    raise ResultFileError(f"{path}: not a complete nasmc result (missing {', '.join(missing)})")
                arrays = {name: np.array(data[name], dtype=float) for name in _ARRAYS}
                optional = {
                    name: np.array(data[name], dtype=float) if name in data.files else None for name in _OPTIONAL_ARRAYS
                }
        except ResultFileError:
            raise
        except (OSError, ValueError, KeyError, zipfile.BadZipFile, json.JSONDecodeError, EOFError) as error:
            raise ResultFileError(f"{path}: corrupt or not a nasmc result ({type(error).__name__}: {error})") from None
        result = cls(**arrays, **optional, meta=meta)
        result._check_shapes(path)
        return result

    def _check_shapes(self, source: object) -> None:
        n, ndof = self.q.shape if self.q.ndim == 2 else (-1, -1)
        for name in _ARRAYS[1:]:
            if getattr(self, name).shape != (n, ndof) or self.t.shape != (n,):
                raise ResultFileError(f"{source}: inconsistent array shapes ({name}); the file is corrupt")

    def to_csv(self, path: str | Path) -> Path:
        """Write the per-step arrays as CSV (one row per control step, a header of column names).

        Returns:
            The path written.
        """
        path = Path(path)
        columns = [self.t[:, None]]
        header = ["t"]
        for name in (*_ARRAYS[1:], *_OPTIONAL_ARRAYS):
            values = getattr(self, name)
            if values is None:
                continue
            columns.append(values)
            if name == "theta_hat":
                labels = self.meta.get("parameter_names") or [str(i) for i in range(values.shape[1])]
            else:
                labels = self.joint_names
            header += [f"{name}[{label}]" for label in labels]
        table = np.hstack(columns)
        atomic_write(
            path,
            lambda handle: np.savetxt(handle, table, delimiter=",", header=",".join(header), comments="", fmt="%.10g"),
        )
        return path
