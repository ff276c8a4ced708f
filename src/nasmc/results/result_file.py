"""Reading a saved result file without trusting it: every field is checked before it is used.

A result file is a NumPy ``.npz`` archive of named arrays plus a JSON ``meta`` string. Files come
from disks, mail and other versions, so :func:`read_result_file` refuses, with a
:class:`~nasmc.errors.ResultFileError` that names the field, anything :meth:`Result.load`'s users
(metrics, figures, the animation) could trip over: a file that is not an archive (an ``.npy``
renamed), pickled objects (never loaded), metadata that is not a JSON object, names that are not
text, a gravity or rate that is not a positive number, times that are not the control grid
(reversed, NaN, or spanning more than the rows do), arrays of the wrong shape or with NaN, and
arrays too large to hold.
"""

from __future__ import annotations

import json
import math
import stat
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ResultFileError

#: Largest array a result file may hold [bytes] (uncompressed).
MAX_ARRAY_BYTES = 8_000_000_000
#: Arrays of every result, and those a run may lack.
ARRAYS = ("t", "q", "dq", "q_des", "dq_des", "ddq_des", "tau", "disturbance")
OPTIONAL_ARRAYS = ("eta", "theta_hat")

_FIX = "pass the .npz written by a run (Result.save, nasmc run, nasmc reproduce)"


def read_result_file(
    path: object, version: int
) -> tuple[dict[str, NDArray[np.float64]], dict[str, NDArray[np.float64] | None], dict[str, Any]]:
    """The checked arrays, optional arrays and metadata of a result file.

    Args:
        path: The file.
        version: The format version this nasmc reads.

    Raises:
        ResultFileError: The file is missing or unusable; the message names the field.
    """
    path = _checked_path(path)
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ResultFileError(f"{path}: a single NumPy array (an .npy file), not a nasmc result; {_FIX}")
        with data:
            meta = _meta(path, data, version)
            missing = [name for name in ARRAYS if name not in data.files]
            if missing:
                raise ResultFileError(f"{path}: not a complete nasmc result (missing {', '.join(missing)})")
            arrays = {name: _array(path, data, name) for name in ARRAYS}
            optional = {name: _array(path, data, name) if name in data.files else None for name in OPTIONAL_ARRAYS}
    except ResultFileError:
        raise
    except MemoryError:
        raise ResultFileError(f"{path}: an array too large to load; the file is corrupt or not a result") from None
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile) as error:
        raise ResultFileError(f"{path}: corrupt or not a nasmc result ({_reason(error)}); {_FIX}") from None
    check_result_fields(path, arrays, optional, meta)
    return arrays, optional, meta


def _checked_path(path: object) -> Path:
    if isinstance(path, bytes) or not isinstance(path, str | Path) or not str(path).strip():
        raise ResultFileError(f"{path!r}: not a path to a result file; {_FIX}")
    path = Path(path)
    try:
        mode = path.stat().st_mode
    except OSError:
        raise ResultFileError(f"{path}: no such result file; {_FIX}") from None
    if not stat.S_ISREG(mode):
        kind = "a folder" if stat.S_ISDIR(mode) else "a device or a pipe, not a file"
        raise ResultFileError(f"{path}: {kind}; {_FIX}")
    return path


def _reason(error: BaseException) -> str:
    """NumPy's or zipfile's reason, without advice that does not apply (``allow_pickle``)."""
    text = str(error)
    if "pickle" in text:
        return "it holds pickled Python objects, which nasmc never loads"
    return f"{type(error).__name__}: {text.splitlines()[0] if text else ''}"


def _meta(path: Path, data: Any, version: int) -> dict[str, Any]:
    if "meta" not in data.files:
        raise ResultFileError(f"{path}: not a nasmc result (no metadata); {_FIX}")
    raw = _member(path, data, "meta")
    if raw.ndim != 0 or raw.dtype.kind not in "US":
        raise ResultFileError(f"{path}: field meta must be one JSON text, it is an array of {raw.dtype} {raw.shape}")
    try:
        meta = json.loads(str(raw))
    except (json.JSONDecodeError, RecursionError) as error:
        raise ResultFileError(f"{path}: field meta is not valid JSON ({error})") from None
    if not isinstance(meta, dict):
        raise ResultFileError(f"{path}: field meta must be a JSON object, it is {_json_kind(meta)}")
    found = meta.get("format_version")
    if found != version:
        raise ResultFileError(
            f"{path}: result format version {found}, this nasmc reads version {version}; "
            "re-run the simulation with this version"
        )
    return meta


def _member(path: Path, data: Any, name: str) -> NDArray[Any]:
    """One member of the archive, refused if it is too large or holds objects."""
    try:
        size = data.zip.getinfo(f"{name}.npy").file_size
    except (KeyError, AttributeError):
        size = 0
    if size > MAX_ARRAY_BYTES:
        raise ResultFileError(f"{path}: field {name} takes {size / 1e9:.3g} GB, more than a result may hold")
    try:
        return np.asarray(data[name])
    except ValueError as error:
        raise ResultFileError(f"{path}: field {name} is unreadable ({_reason(error)})") from None


def _array(path: Path, data: Any, name: str) -> NDArray[np.float64]:
    raw = _member(path, data, name)
    if raw.dtype.kind not in "fiu":
        raise ResultFileError(f"{path}: field {name} must hold real numbers, it holds {raw.dtype} values")
    array = np.array(raw, dtype=np.float64)
    if not np.all(np.isfinite(array)):
        raise ResultFileError(f"{path}: field {name} holds NaN or infinite values; the run is corrupt")
    return array


def _json_kind(value: object) -> str:
    if value is None:
        return "null"
    return {list: "a list", str: "text", bool: "a boolean", int: "a number", float: "a number"}.get(
        type(value), type(value).__name__
    )


def check_result_fields(
    source: object,
    arrays: dict[str, NDArray[np.float64]],
    optional: dict[str, NDArray[np.float64] | None],
    meta: dict[str, Any],
) -> None:
    """Refuse arrays and metadata that disagree (shapes, the time grid, names, numbers).

    Args:
        source: The file (or ``"the result"``), for messages.
        arrays: The arrays every result has.
        optional: ``eta`` and ``theta_hat``, each an array or None.
        meta: The metadata.

    Raises:
        ResultFileError: Naming the field.
    """
    t, q = arrays["t"], arrays["q"]
    if t.ndim != 1 or t.shape[0] < 1:
        raise ResultFileError(f"{source}: field t must be a non-empty vector of times, its shape is {t.shape}")
    if q.ndim != 2 or q.shape[0] != t.shape[0] or q.shape[1] < 1:
        raise ResultFileError(f"{source}: field q must have shape ({t.shape[0]}, ndof), it has {q.shape}")
    for name in (*ARRAYS[2:], "eta"):
        value = arrays.get(name, optional.get(name))
        if value is not None and value.shape != q.shape:
            raise ResultFileError(f"{source}: field {name} must have shape {q.shape} like q, it has {value.shape}")
    theta = optional.get("theta_hat")
    if theta is not None and (theta.ndim != 2 or theta.shape[0] != t.shape[0]):
        expected = f"({t.shape[0]}, parameters)"
        raise ResultFileError(f"{source}: field theta_hat must have shape {expected}, it has {theta.shape}")
    rate = _number(source, meta, "control_rate", required=True, positive=True)
    _check_times(source, t, rate)
    _number(source, meta, "gravity", required=False, positive=False)
    for key in ("robot", "urdf_path", "controller", "scenario"):
        if meta.get(key) is not None and not isinstance(meta[key], str):
            raise ResultFileError(f"{source}: field meta.{key} must be text or null, it is {_json_kind(meta[key])}")
    _names(source, meta, "joint_names", q.shape[1])
    _names(source, meta, "joint_kinds", q.shape[1])
    if theta is not None:
        _names(source, meta, "parameter_names", theta.shape[1])


def _number(source: object, meta: dict[str, Any], key: str, *, required: bool, positive: bool) -> float:
    value = meta.get(key)
    if value is None and not required:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ResultFileError(f"{source}: field meta.{key} must be a finite number, it is {_json_kind(value)}")
    if value < 0 or (positive and value == 0):
        raise ResultFileError(f"{source}: field meta.{key} must be {'> 0' if positive else '>= 0'}, it is {value}")
    return float(value)


def _check_times(source: object, t: NDArray[np.float64], rate: float) -> None:
    """The times must be the control grid t_k = t_0 + k / rate (increasing, one period apart)."""
    expected = t[0] + np.arange(t.shape[0]) / rate
    tolerance = 1e-6 / rate + 1e-9 * float(np.abs(expected).max())
    if t[0] < 0 or not np.all(np.abs(t - expected) <= tolerance):
        worst = int(np.argmax(np.abs(t - expected)))
        raise ResultFileError(
            f"{source}: field t is not the control grid of meta.control_rate = {rate:g} Hz (t[{worst}] = "
            f"{t[worst]:.6g} s, expected {expected[worst]:.6g} s); the file is corrupt"
        )


def _names(source: object, meta: dict[str, Any], key: str, count: int) -> None:
    names = meta.get(key)
    if names is None:
        return
    if not isinstance(names, list) or not all(isinstance(name, str) for name in names):
        raise ResultFileError(f"{source}: field meta.{key} must be a list of text, it is {_json_kind(names)}")
    if len(names) != count:
        raise ResultFileError(f"{source}: field meta.{key} has {len(names)} names for {count} columns")
