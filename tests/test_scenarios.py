"""Scenarios: presets, and defaults derived from any robot that respect its limits and the stated rules."""

from __future__ import annotations

import numpy as np
import pytest

import nasmc
from conftest import ROBOT_NAMES, load
from nasmc import paper
from nasmc.controllers import CONTROLLERS
from nasmc.scenarios import (
    MODE_PERIOD_BUDGET,
    adaptation_gains,
    derive_scenario,
    derived_reference,
    feedback_gains,
    nominal,
    scenario,
)


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_derived_reference_stays_inside_position_and_velocity_limits(name):
    robot = load(name)
    reference = derived_reference(robot)
    q, dq, _ = reference.evaluate(np.linspace(0.0, 20.0, 4001))
    limits = robot.limits
    assert np.all(q >= limits.lower) and np.all(q <= limits.upper)
    assert np.all(np.abs(dq) <= 0.5 * limits.velocity + 1e-12)
    np.testing.assert_allclose(dq[0], 0.0, atol=1e-12)  # starts at rest
    assert np.all(np.ptp(q, axis=0) > 0.05)  # every joint moves


def test_derived_reference_centre_is_the_middle_of_each_range():
    robot = load("panda")
    reference = derived_reference(robot)
    limits = robot.limits
    np.testing.assert_allclose(reference.offset, 0.5 * (limits.lower + limits.upper))
    assert np.all(reference.amplitude <= 0.25 * 0.5 * (limits.upper - limits.lower) + 1e-12)


def test_derived_reference_rejects_a_centre_outside_the_limits():
    robot = load("panda")
    centre = np.zeros(7)  # joint 4 of the Panda ranges over [−3.07, −0.07]
    with pytest.raises(nasmc.ParameterError, match="centre"):
        derived_reference(robot, centre=centre)


def test_feedback_gains_follow_the_stated_rules():
    robot = load("ur5")
    reference = derived_reference(robot, centre=(0.0, -1.3, 1.5, -1.8, -1.57, 0.0), amplitude=0.2)
    gains, notes = feedback_gains(robot, reference, 2000.0, bandwidth=4.0)
    omega = 2 * np.pi * 4.0
    d = gains["inertia"]
    positions = reference.evaluate(np.linspace(0, 8, 100))[0]
    np.testing.assert_allclose(d, np.diag(robot.mass_matrix(positions.mean(axis=0))))
    assert gains["bandwidth_hz"] == pytest.approx(4.0)  # within the budget at 2 kHz: not lowered
    np.testing.assert_allclose(gains["Kp"], omega**2 * d)
    np.testing.assert_allclose(gains["Kd"], 2 * omega * d)
    np.testing.assert_allclose(gains["computed_torque_Kp"], omega**2)
    np.testing.assert_allclose(gains["computed_torque_Kd"], 2 * omega)
    np.testing.assert_allclose(gains["sigma"], omega / 2)
    # The sliding family's K1 η = K1 Δq̇ + K1 σ Δq is the same feedback as PD's.
    np.testing.assert_allclose(gains["K1"], gains["Kd"])
    np.testing.assert_allclose(gains["K1"] * gains["sigma"], gains["Kp"])
    assert any("coupling" in note for note in notes)


def test_bandwidth_above_a_fiftieth_of_the_rate_is_refused():
    robot = load("two_link")
    with pytest.raises(nasmc.ParameterError, match="rate / 50"):
        feedback_gains(robot, derived_reference(robot), 1000.0, bandwidth=25.0)


@pytest.mark.parametrize("name", ["panda", "ur5", "kinova"])
def test_coupled_arms_get_a_lower_bandwidth_whose_fastest_mode_fits_the_budget(name):
    # Middle-of-range poses of these arms couple the joints: diagonal gains from M_ii would make a
    # mode far faster than the design; the rule lowers ω until it fits.
    robot = load(name)
    chosen = scenario(robot, derived=True, duration=2.0)
    assert chosen.bandwidth_hz < 10.0
    controller = chosen.controller("sliding_mode")
    positions = chosen.reference.evaluate(np.linspace(0, 8, 100))[0]
    fastest = max(controller.closed_loop_rate(q) for q in positions)
    assert fastest / chosen.control_rate <= MODE_PERIOD_BUDGET * (1 + 1e-9)
    assert fastest / chosen.control_rate > 0.9 * MODE_PERIOD_BUDGET  # lowered just enough


def test_adaptation_gains_normalise_each_parameter_to_the_same_decay_rate():
    robot = load("two_link")
    reference = derived_reference(robot)
    k1 = np.array([5.0, 2.0])
    gains = adaptation_gains(robot, reference, k1, 3.0, duration=8.0)
    base = robot.base_parameters()
    times = np.linspace(0.0, 8.0, 200)
    q, dq, ddq = reference.evaluate(times)
    energy = np.mean(
        [
            np.sum(base.reduce_regressor(robot.regressor(a, b, b, c)) ** 2 / k1[:, None], axis=0)
            for a, b, c in zip(q, dq, ddq, strict=True)
        ],
        axis=0,
    )
    unfloored = energy >= 0.01 * energy.max()
    np.testing.assert_allclose(gains[unfloored] * energy[unfloored], 3.0)
    np.testing.assert_allclose(gains[~unfloored], 3.0 / (0.01 * energy.max()))


def test_two_link_preset_is_the_papers_study():
    chosen = scenario(load("two_link"))
    assert chosen.control_rate == paper.CONTROL_RATE and chosen.duration == paper.DURATION
    for key in ("K1", "K2", "sigma", "Lambda"):
        assert chosen.gains["adaptive_sliding_mode"][key] == paper.GAINS[key]
    for ours, papers in zip(
        chosen.reference.evaluate(np.linspace(0, 5, 11)), paper.reference().evaluate(np.linspace(0, 5, 11)), strict=True
    ):
        np.testing.assert_allclose(ours, papers)
    t = np.linspace(0, 12, 1201)
    np.testing.assert_allclose(chosen.disturbance.torque(t), paper.disturbance(seed=0).torque(t))
    # The baselines get the paper's linear feedback: Kp = σ K1, Kd = K1.
    np.testing.assert_allclose(chosen.gains["pd_gravity"]["Kp"], np.multiply(paper.GAINS["sigma"], paper.GAINS["K1"]))
    assert set(chosen.controller_names) == set(CONTROLLERS)


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_presets_of_the_industrial_arms(name):
    robot = load(name)
    chosen = scenario(robot)
    assert chosen.name == f"{name} preset"
    assert chosen.control_rate == 1000.0 and chosen.torque_limit == "urdf"
    assert chosen.payload is not None and chosen.payload.mass > 0
    assert chosen.mass_factor == pytest.approx(1.2)
    np.testing.assert_allclose(chosen.plant.parameters, 1.2 * robot.parameters, rtol=1e-12, atol=1e-15)
    # The ideal torque of the reference, with the payload on, fits within the effort limits.
    loaded = chosen.plant_changes[0][1]
    q, dq, ddq = chosen.reference.evaluate(np.linspace(0, chosen.duration, 201))
    ideal = np.array([loaded.inverse_dynamics(a, b, c) for a, b, c in zip(q, dq, ddq, strict=True)])
    assert np.all(np.abs(ideal).max(axis=0) < 0.6 * robot.limits.effort)
    assert np.all(q >= robot.limits.lower) and np.all(q <= robot.limits.upper)


def test_a_urdf_path_without_preset_gets_derived_defaults():
    from pathlib import Path

    robot = nasmc.Robot.from_urdf(Path(__file__).parent / "data" / "prismatic_arm.urdf")  # no preset
    chosen = scenario(robot)
    assert "derived" in chosen.name
    assert chosen.control_rate == 1000.0 and chosen.duration == 10.0


def test_payload_times_scale_with_the_duration():
    chosen = scenario(load("ur5"), duration=2.0)
    assert (chosen.payload.start, chosen.payload.end) == pytest.approx((0.6, 1.4))
    changes = chosen.plant_changes
    assert [time for time, _ in changes] == pytest.approx([0.6, 1.4])
    assert changes[1][1] is chosen.plant and chosen.final_plant is chosen.plant
    shorter = chosen.with_options(duration=1.0)
    assert (shorter.payload.start, shorter.payload.end) == pytest.approx((0.3, 0.7))


def test_nominal_scenario_has_no_uncertainty():
    base = scenario(load("two_link"), duration=1.0)
    exact = nominal(base)
    assert exact.plant is exact.model and exact.payload is None and exact.disturbance is None
    assert exact.plant_changes == [] and exact.gains == base.gains
    assert scenario(load("two_link"), kind="nominal", duration=1.0).plant is exact.model


def test_describe_prints_every_default():
    chosen = derive_scenario(load("prismatic_arm"), duration=3.0)
    text = chosen.describe()
    for name in CONTROLLERS:
        assert name in text
    for word in ("bandwidth", "payload", "vibration", "K1=", "Kp=", "sigma=", "Lambda="):
        assert word in text
    assert chosen.torque_limit in (None, "urdf")


def test_bad_scenario_requests_raise():
    robot = load("two_link")
    with pytest.raises(nasmc.ParameterError, match="kind"):
        scenario(robot, kind="windy")
    with pytest.raises(nasmc.ParameterError, match="duration"):
        scenario(robot, duration=-1.0)
    with pytest.raises(nasmc.UnknownNameError, match="pid"):
        scenario(robot).controller("pid")


def test_an_example_loaded_from_its_urdf_path_gets_its_preset():
    from nasmc.catalog import example_urdf
    from nasmc.scenarios import scenario

    by_path = nasmc.Robot.from_urdf(example_urdf("ur5"))
    assert by_path.name == "ur5_robot"
    assert scenario(by_path).name == "ur5 preset"
    with_fingers = nasmc.Robot.from_urdf(example_urdf("panda"))  # 9 joints: not the 7-joint preset
    assert "derived" in scenario(with_fingers).name
