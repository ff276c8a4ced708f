"""The compiled path (numba kernels) computes the same trajectories as the plain NumPy path."""

from __future__ import annotations

import numpy as np
import pytest

import nasmc
from conftest import load
from nasmc import kernels, paper

pytestmark = pytest.mark.skipif(not kernels.available(), reason="numba is not installed")

FIELDS = ("q", "dq", "tau", "eta", "theta_hat")


def both_paths(run):
    assert kernels.enabled()
    compiled = run()
    with kernels.plain():
        assert not kernels.enabled()
        plain = run()
    assert kernels.enabled()
    return compiled, plain


def assert_same(compiled, plain):
    for name in FIELDS:
        np.testing.assert_allclose(getattr(compiled, name), getattr(plain, name), rtol=0, atol=1e-9, err_msg=name)


def test_paper_run_is_the_same_on_both_paths():
    compiled, plain = both_paths(lambda: paper.run(duration=1.0))
    assert_same(compiled, plain)


@pytest.mark.parametrize(("switching", "boundary", "parameters"), [("tanh", 0.05, "standard"), ("sat", 0.1, "base")])
def test_switching_and_base_parameters_on_both_paths(switching, boundary, parameters):
    compiled, plain = both_paths(
        lambda: paper.run(duration=0.5, switching=switching, boundary=boundary, parameters=parameters)
    )
    assert_same(compiled, plain)


def test_leakage_and_projection_on_both_paths():
    compiled, plain = both_paths(lambda: paper.run(duration=0.5, leakage=0.5, parameter_bounds=(-0.02, 0.1)))
    assert_same(compiled, plain)
    assert compiled.theta_hat.min() >= -0.02 and compiled.theta_hat.max() <= 0.1
    assert np.isclose(compiled.theta_hat.max(), 0.1)  # the projection was active


@pytest.mark.parametrize("name", ["panda", "continuous_arm"])
def test_other_arms_on_both_paths(name):
    robot = load(name)
    q0 = robot.random_state(np.random.default_rng(1))[0]  # inside the limits
    reference = nasmc.Sinusoid(0.2, 1.0, offset=q0)

    def run():
        stiffness = 20.0 * np.diag(robot.mass_matrix(q0))  # a closed-loop rate of about 20 1/s per joint
        controller = nasmc.AdaptiveSlidingMode(robot, stiffness, 0.01, 5.0, 0.5, theta0=robot.parameters)
        return nasmc.simulate(robot, controller, reference, 0.3, 1000, substeps=2)

    compiled, plain = both_paths(run)
    assert_same(compiled, plain)


def test_step_accepts_lists_on_the_compiled_path(two_link):
    controller = paper.controller(two_link)
    tau = controller.step([0.0, 0.1], [0.0, 0.0], [0.1, 0.1], [0.0, 0.0], [0.0, 0.0], 1e-4)
    assert tau.shape == (2,) and np.all(np.isfinite(tau))
