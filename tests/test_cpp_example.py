"""examples/cpp: the paper's controller from C++ (the core and Pinocchio only) prints Python's torques."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from nasmc.studies import paper

ROOT = Path(__file__).resolve().parents[1]
COMPILER = shutil.which("c++") or shutil.which("g++") or shutil.which("clang++")

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        COMPILER is None and not os.environ.get("CI"), reason="no C++ compiler (CI requires one and fails instead)"
    ),
]


def cmeel_prefix() -> str:
    """CMAKE_PREFIX_PATH for the `pin` wheel's Pinocchio and the cmeel Eigen and urdfdom-headers."""
    import cmeel

    return str(Path(cmeel.__path__[0]).with_name("cmeel.prefix"))


def cmake() -> str:
    found = shutil.which("cmake")
    if found is None:
        pytest.fail("cmake is missing; `pip install '.[test]'` installs it")
    return found


def test_the_cpp_example_prints_the_python_runs_torques(tmp_path):
    build = tmp_path / "build"
    configure = [
        cmake(),
        "-S",
        str(ROOT / "examples" / "cpp"),
        "-B",
        str(build),
        f"-DCMAKE_PREFIX_PATH={cmeel_prefix()}",
    ]
    if shutil.which("ninja"):
        configure += ["-G", "Ninja"]
    subprocess.run(configure, check=True, capture_output=True, text=True)
    built = subprocess.run(
        [cmake(), "--build", str(build), "--parallel", "2"], capture_output=True, text=True, check=False
    )
    assert built.returncode == 0, built.stdout[-4000:] + built.stderr[-4000:]
    program = build / "paper_run"
    ran = subprocess.run(
        [str(program), str(ROOT / "robots" / "two_link.urdf"), "1.0"], capture_output=True, text=True, check=True
    )
    printed = np.loadtxt(ran.stdout.splitlines())
    python = paper.run(duration=1.0, vibration=False)
    assert printed.shape == (10_000, 3)
    np.testing.assert_array_equal(printed[:, 0], python.t)
    np.testing.assert_allclose(printed[:, 1:], python.tau, rtol=0, atol=1e-12)
    assert np.abs(python.tau).max() > 1.0  # a real run, not zeros
