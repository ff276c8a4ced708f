"""Scenarios: one robot, one plant, one reference, one disturbance and the gains of every controller.

A :class:`Scenario` is everything a run needs besides the control law, so that every controller
can be compared on the same problem. :func:`scenario` gives the hand-checked preset of an example
robot ("two_link", "ur5", "panda"), or derives defaults from any other robot with the rules below.

Rules for a robot without a preset (:func:`derive_scenario`):

- **Reference** (:func:`derived_reference`): per joint a sinusoid
  q_d,i = c_i − A_i cos(ω_i t), which starts at rest at c_i − A_i. The amplitude is a quarter of
  the half-range (at most 1 rad), cut so that the peak speed A_i ω_i is at most half the URDF
  velocity limit and c_i ± A_i stays inside the position limits; the periods are
  8 s / (1 + i/4) for joint i = 0, 1, ..., so the joints move at different frequencies and excite
  the dynamics for adaptation. The centre c (:func:`decoupled_centre`) is the middle of each
  range, or, if it couples the joints less, one of 32 seeded positions in the central half of
  the ranges (the middle often lines joints up: the Panda's joints 1 and 3 at q2 = 0).
- **Bandwidth** (:func:`feedback_gains`): a closed-loop bandwidth f = rate / 100 by default
  (10 Hz at 1 kHz, ω = 2π f), at most rate / 50: a digital loop needs some 50–100 samples per
  closed-loop period to behave like its continuous design. Per joint the inertia scale is
  d_i = M_ii at the reference's mean position (the nominal model). Diagonal gains cannot
  decouple a mass matrix with strong off-diagonal terms: the fastest closed-loop mode is then κ
  times faster than designed, with κ = max over the reference of the largest eigenvalue of
  M(q)⁻¹ diag(d) (:func:`coupling`). The bandwidth is lowered until that mode, 2ωκ [1/s], stays
  below half the control rate (mode × period ≤ 0.5: the sampled loop's pole 1 − λT stays in
  [0.5, 1), a factor 4 from instability at 2), and the printout says so.
- **Gains**, all giving the same critically damped linear feedback (ζ = 1, a double pole at −ω
  on a decoupled joint), so that the comparison shows what the model, the adaptation and the
  switching add: PD + gravity Kp = ω² d, Kd = 2ω d; computed torque Kp = ω², Kd = 2ω (per unit
  inertia); the sliding-mode family σ = ω/2, K1 = 2ω d (K1 η = K1 Δq̇ + K1 σ Δq = Kd Δq̇ + Kp Δq).
- **Disturbance**: a Gaussian vibration (held 10 ms, seeded) whose standard deviation is 2 % of
  each joint's peak ideal torque M q̈_d + C q̇_d + g along the reference (at least 1 mN·m).
- **Switching gain** K2 = 3 × that standard deviation, which bounds the vibration 99.7 % of the
  time (the paper's Eq. 19 asks K2 to dominate the disturbance), so K2 is small next to the
  gravity torques; but at most d_i · 0.002 rad/s / T, the relay that changes a joint's speed by
  0.002 rad/s per control period. A stronger relay makes η chatter at the control rate, and
  the adaptation law θ̂̇ = Λ Yᵀ η, whose regressor contains σ Δq̇, integrates σ η² > 0: the
  inertia estimates of light joints then drift until the loop goes unstable (seen on the test
  arms at 1 kHz with K2 ten times this cap).
- **Adaptation** (:func:`adaptation_gains`): base parameters, θ̂(0) from the nominal model, and
  per base parameter Λ_j = γ / s_j with s_j = mean over the reference of Σ_i Y_ij² / K1_i: in the
  quasi-static loop η ≈ K1⁻¹ Y θ̃, each parameter error then decays at about γ = ω / 10 [1/s],
  ten times slower than the tracking loop. s_j is floored at 1 % of the largest so that barely
  excited parameters do not get huge gains.
- **Uncertainty**: the plant is the model with every body 20 % heavier
  (:func:`nasmc.uncertainty.scaled_inertia`), and carries a payload of 10 % of the arm's mass at
  the last body's centre of mass from 30 % to 70 % of the run
  (:func:`nasmc.uncertainty.with_payload`). Torques saturate at the URDF's effort limits where it
  gives them. Control at 1 kHz for 10 s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from ..common.validation import per_joint, positive_number
from ..control import CONTROLLERS, Controller
from ..errors import ParameterError, UnknownNameError
from ..model.catalog import example_urdf, load_example
from ..model.robot import Robot
from ..signals.disturbances import Disturbance, GaussianVibration
from ..signals.references import Reference, Sinusoid
from ..signals.uncertainty import scaled_inertia, with_payload
from . import paper

#: Scenario kinds: ``"uncertain"`` (mass error, payload, vibration) or ``"nominal"`` (the plant
#: is the model, nothing disturbs it).
KINDS = ("uncertain", "nominal")
#: Robots with a hand-checked preset.
PRESETS = ("panda", "two_link", "ur5")
#: Damping ratio ζ of every derived linear feedback (critical damping).
DAMPING_RATIO = 1.0
#: Default closed-loop bandwidth as a fraction of the control rate, and the largest allowed.
BANDWIDTH_FRACTION = 1.0 / 100.0
MAX_BANDWIDTH_FRACTION = 1.0 / 50.0
#: Largest (fastest closed-loop mode [1/s]) × (control period [s]) the derived gains allow.
MODE_PERIOD_BUDGET = 0.5
#: Adaptation rate γ as a fraction of the closed-loop bandwidth ω.
ADAPTATION_FRACTION = 1.0 / 10.0
#: Gravity-free fallbacks of the rules, see the module docstring.
VIBRATION_TORQUE_FRACTION = 0.02
VIBRATION_FLOOR = 1e-3
VIBRATION_SAMPLE_TIME = 0.01
SWITCHING_SIGMAS = 3.0
#: Largest change of joint velocity the switching term K2 sgn(η) may cause in one control period,
#: K2 T / d [rad/s]: a larger relay makes η chatter so much that the adaptation drifts.
RELAY_VELOCITY_STEP = 0.002


@dataclass(frozen=True)
class Payload:
    """A point mass the plant carries on its last link for part of the run.

    Attributes:
        mass: The payload [kg].
        offset: Its position in the last joint's frame, shape (3,) [m].
        start: When it is picked up [s].
        end: When it is put down [s].
    """

    mass: float
    offset: tuple[float, float, float]
    start: float
    end: float


@dataclass(frozen=True)
class Scenario:
    """One problem every controller is run on.

    Attributes:
        name: A short description (e.g. ``"ur5 preset"``).
        model: The nominal model the controllers believe in.
        plant: The simulated robot at t = 0 (the model with a mass error, or the model itself).
        reference: The desired trajectory.
        duration: Simulated time [s].
        control_rate: Controller rate [Hz].
        gains: Keyword arguments of each controller class, by controller name.
        disturbance: External torque τ_d(t) [N·m], or None.
        payload: The payload carried mid-run, or None.
        mass_factor: The plant's inertias divided by the model's (1 + δ).
        torque_limit: ``"urdf"`` to saturate at the URDF's effort limits, or None.
        bandwidth_hz: The closed-loop bandwidth the gains were designed for [Hz], if any.
        notes: How each default was chosen, one sentence each.

    Every run starts at rest at q_d(0).
    """

    name: str
    model: Robot
    plant: Robot
    reference: Reference
    duration: float
    control_rate: float
    gains: Mapping[str, Mapping[str, Any]]
    disturbance: Disturbance | None = None
    payload: Payload | None = None
    mass_factor: float = 1.0
    torque_limit: str | None = None
    bandwidth_hz: float | None = None
    notes: tuple[str, ...] = ()

    @property
    def controller_names(self) -> list[str]:
        """The controllers this scenario has gains for, baselines first."""
        return [name for name in CONTROLLERS if name in self.gains]

    @property
    def plant_changes(self) -> list[tuple[float, Robot]]:
        """(time [s], robot) pairs for :func:`nasmc.simulate`: the payload on, then off."""
        if self.payload is None:
            return []
        payload = self.payload
        loaded = with_payload(self.plant, payload.mass, payload.offset)
        changes = [(payload.start, loaded)]
        if payload.end < self.duration:
            changes.append((payload.end, self.plant))
        return changes

    @property
    def final_plant(self) -> Robot:
        """The plant at the end of the run (with the payload if it is still on)."""
        changes = [change for change in self.plant_changes if change[0] < self.duration]
        return changes[-1][1] if changes else self.plant

    def controller(self, name: str) -> Controller:
        """A controller of this scenario, built on the nominal model with the scenario's gains.

        Raises:
            UnknownNameError: The scenario has no gains for ``name``.
        """
        if name not in self.gains:
            raise UnknownNameError("controller", name, self.controller_names)
        return CONTROLLERS[name](self.model, **self.gains[name])

    def with_options(self, *, duration: float | None = None, control_rate: float | None = None) -> Scenario:
        """The same scenario with another duration or control rate (the gains are kept)."""
        changes: dict[str, Any] = {}
        if duration is not None:
            changes["duration"] = positive_number("duration", duration)
        if control_rate is not None:
            changes["control_rate"] = positive_number("control_rate", control_rate)
        return _replace(self, **changes)

    def describe(self) -> str:
        """The defaults used, as text a user can start from."""
        lines = [
            f"Scenario: {self.name}",
            f"  robot            {self.model.name} ({self.model.ndof} DOF: {', '.join(self.model.joint_names)})",
            f"  control          {self.control_rate:g} Hz for {self.duration:g} s"
            + (f", designed closed-loop bandwidth {self.bandwidth_hz:.3g} Hz" if self.bandwidth_hz else ""),
            f"  plant            model inertias × {self.mass_factor:g}"
            + (
                f", payload {self.payload.mass:.4g} kg at {_round(self.payload.offset)} m in the last joint's frame "
                f"from {self.payload.start:g} s to {self.payload.end:g} s"
                if self.payload is not None
                else ", no payload"
            ),
            f"  torque limit     {'URDF effort limits' if self.torque_limit == 'urdf' else 'none'}",
            f"  reference        {_describe_reference(self.reference)}",
            f"  disturbance      {_describe_disturbance(self.disturbance)}",
            "  gains:",
        ]
        for name in self.controller_names:
            lines.append(f"    {name:22s} {_format_gains(self.gains[name])}")
        lines.append("    (every value: nasmc.scenarios.scenario(robot).gains)")
        if self.notes:
            lines.append("  how they were chosen:")
            lines += [f"    - {note}" for note in self.notes]
        return "\n".join(lines)


def scenario(
    robot: Robot,
    *,
    kind: str = "uncertain",
    derived: bool = False,
    duration: float | None = None,
    control_rate: float | None = None,
) -> Scenario:
    """The scenario for a robot: its preset if it has one, else defaults derived from it.

    Args:
        robot: The nominal model (e.g. from :func:`nasmc.catalog.resolve_robot`).
        kind: ``"uncertain"`` (mass error, payload and vibration) or ``"nominal"`` (the plant is the
            model and nothing disturbs it).
        derived: Derive the defaults from the robot even if it has a preset.
        duration: Simulated time [s]; default the preset's, or 10 s. Payload times scale with it.
        control_rate: Controller rate [Hz]; default the preset's, or 1 kHz. Derived gains are
            designed for it; the two-link preset keeps the paper's gains.

    Returns:
        The scenario.

    Raises:
        ParameterError: An unknown kind, or a non-positive duration or rate.
    """
    if kind not in KINDS:
        raise ParameterError("kind", kind, f"use one of {', '.join(KINDS)}")
    name = _preset_name(robot) if not derived else None
    if name == "two_link":
        result = paper_scenario(robot, duration=duration, control_rate=control_rate)
    elif name == "ur5":
        result = ur5_scenario(robot, duration=duration, control_rate=control_rate)
    elif name == "panda":
        result = panda_scenario(robot, duration=duration, control_rate=control_rate)
    else:
        result = derive_scenario(robot, duration=duration, control_rate=control_rate)
    return nominal(result) if kind == "nominal" else result


def nominal(base: Scenario) -> Scenario:
    """The same scenario without uncertainty: the plant is the model, no payload, no disturbance."""
    return _replace(
        base,
        name=f"{base.name}, nominal (exact model, no payload, no disturbance)",
        plant=base.model,
        payload=None,
        disturbance=None,
        mass_factor=1.0,
        notes=(*(note for note in base.notes if not note.startswith("plant:")), "nominal: the plant is the model"),
    )


# ---------------------------------------------------------------------------------------- presets
def paper_scenario(
    robot: Robot | None = None, *, duration: float | None = None, control_rate: float | None = None
) -> Scenario:
    """The paper's two-link study (:mod:`nasmc.paper`) with a model error added.

    The paper's reference (Eq. 21), vibration τ_v and payload torque τ_l, its gains
    (K1 = diag(80, 60), K2 = diag(2, 1.5), σ = 5, Λ = 1 on the standard parameters), 20 s at
    10 kHz. On top of that the plant is 20 % heavier than the model and carries 0.2 kg at the tip
    of link 2 from 60 % to 80 % of the run. Unlike the paper, the adaptive laws start from the
    nominal model (θ̂(0) = θ_model, not 0), the information every baseline gets. The baselines get
    the same linear feedback as the paper's law: Kp = σ K1 and Kd = K1 for PD + gravity, and those
    divided by M_ii at q = 0 (0.664 and 0.1 kg·m²) for computed torque.
    """
    model = robot if robot is not None else paper.robot()
    duration = paper.DURATION if duration is None else positive_number("duration", duration)
    rate = paper.CONTROL_RATE if control_rate is None else positive_number("control_rate", control_rate)
    k1 = np.array(paper.GAINS["K1"])
    k2 = np.array(paper.GAINS["K2"])
    sigma = np.array(paper.GAINS["sigma"])
    lam = float(paper.GAINS["Lambda"])
    inertia = np.diag(model.mass_matrix(np.zeros(model.ndof)))
    theta = model.parameters.tolist()
    gains = {
        "pd_gravity": {"Kp": (sigma * k1).tolist(), "Kd": k1.tolist()},
        "computed_torque": {"Kp": (sigma * k1 / inertia).tolist(), "Kd": (k1 / inertia).tolist()},
        "sliding_mode": {"K1": k1.tolist(), "K2": k2.tolist(), "sigma": sigma.tolist()},
        "slotine_li": {"K1": k1.tolist(), "sigma": sigma.tolist(), "Lambda": lam, "theta0": theta},
        "adaptive_sliding_mode": {
            "K1": k1.tolist(),
            "K2": k2.tolist(),
            "sigma": sigma.tolist(),
            "Lambda": lam,
            "theta0": theta,
        },
    }
    tip = (0.5, 0.0, 0.0)  # the point mass of link 2 (robots/two_link.urdf)
    notes = (
        "reference, vibration, payload torque τ_l and the adaptive sliding mode's gains are the paper's (Section 4)",
        "θ̂(0) is the nominal model for both adaptive laws (the paper starts from 0)",
        "baselines get the paper's linear feedback: Kp = σ·K1, Kd = K1 (computed torque: divided by M_ii at q = 0)",
        "10 kHz: the paper's gains are unstable at 1 kHz on this light arm (time constant M22 / K1 ≈ 1.7 ms)",
        "no torque saturation (the paper has none); the peak column compares with the URDF's 20 N·m",
    )
    return Scenario(
        name="two_link preset (the paper's study, plus a model error and a physical payload)",
        model=model,
        plant=scaled_inertia(model, 1.2),
        reference=paper.reference(),
        duration=duration,
        control_rate=rate,
        gains=gains,
        disturbance=paper.disturbance(seed=0),
        payload=Payload(0.2, tip, 0.6 * duration, 0.8 * duration),
        mass_factor=1.2,
        torque_limit=None,
        bandwidth_hz=None,
        notes=notes,
    )


#: The UR5 preset's reference: an elbow-up pose with the upper arm near vertical, amplitudes that
#: keep the shoulder away from full extension, and the derived rule's periods.
UR5_CENTRE = (0.0, -1.3, 1.5, -1.8, -1.57, 0.0)
UR5_AMPLITUDE = (0.6, 0.35, 0.45, 0.5, 0.5, 0.8)
#: The Panda preset's reference: around Franka's "ready" pose, joint 2 kept below −0.5 rad so
#: that joints 1 and 3 never line up (there M couples them strongly and diagonal gains fail).
PANDA_CENTRE = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
PANDA_AMPLITUDE = (0.5, 0.25, 0.5, 0.3, 0.5, 0.3, 0.6)


def ur5_scenario(
    robot: Robot | None = None, *, duration: float | None = None, control_rate: float | None = None
) -> Scenario:
    """The UR5 preset: 2 kg held 5 cm beyond the tool flange, every link 20 % heavier, 10 Hz loop at 1 kHz.

    The reference moves every joint around an elbow-up pose (:data:`UR5_CENTRE`, amplitudes
    :data:`UR5_AMPLITUDE` rad); the gains follow the derived rules at that pose.
    """
    model = robot if robot is not None else Robot.example("ur5")
    reference = derived_reference(model, centre=UR5_CENTRE, amplitude=UR5_AMPLITUDE)
    return derive_scenario(
        model,
        reference=reference,
        duration=duration,
        control_rate=control_rate,
        payload_mass=2.0,
        payload_offset=(0.0, 0.0823 + 0.05, 0.0),  # tool0 is 0.0823 m along y of wrist_3_link
        name="ur5 preset",
    )


def panda_scenario(
    robot: Robot | None = None, *, duration: float | None = None, control_rate: float | None = None
) -> Scenario:
    """The Panda preset: 1 kg at the hand's TCP, every link 20 % heavier, 10 Hz loop at 1 kHz.

    The reference moves every joint around the ready pose (:data:`PANDA_CENTRE`, amplitudes
    :data:`PANDA_AMPLITUDE` rad); the gains follow the derived rules at that pose.
    """
    model = robot if robot is not None else Robot.example("panda")
    reference = derived_reference(model, centre=PANDA_CENTRE, amplitude=PANDA_AMPLITUDE)
    return derive_scenario(
        model,
        reference=reference,
        duration=duration,
        control_rate=control_rate,
        payload_mass=1.0,
        payload_offset=(0.0, 0.0, 0.2104),  # panda_hand_tcp in panda_joint7's frame
        name="panda preset",
    )


# ---------------------------------------------------------------------------------------- rules
def derive_scenario(
    robot: Robot,
    *,
    reference: Reference | None = None,
    duration: float | None = None,
    control_rate: float | None = None,
    bandwidth: float | None = None,
    mass_factor: float = 1.2,
    payload_mass: float | None = None,
    payload_offset: npt.ArrayLike | None = None,
    seed: int = 0,
    name: str | None = None,
) -> Scenario:
    """A scenario for any robot, with defaults derived from the robot (rules in the module docstring).

    Args:
        robot: The nominal model.
        reference: The desired trajectory; default :func:`derived_reference`.
        duration: Simulated time [s]; default 10 s.
        control_rate: Controller rate [Hz]; default 1 kHz.
        bandwidth: Designed closed-loop bandwidth [Hz]; default rate / 100, at most rate / 50.
        mass_factor: The plant's inertias over the model's, 1 + δ.
        payload_mass: Payload [kg]; default 10 % of the arm's mass.
        payload_offset: Its position in the last joint's frame [m]; default the last body's
            centre of mass.
        seed: Seed of the vibration.
        name: A name for the scenario.

    Returns:
        The scenario.
    """
    duration = 10.0 if duration is None else positive_number("duration", duration)
    rate = 1000.0 if control_rate is None else positive_number("control_rate", control_rate)
    reference = derived_reference(robot, centre=decoupled_centre(robot)) if reference is None else reference
    feedback, notes = feedback_gains(robot, reference, rate, bandwidth=bandwidth, duration=max(duration, 8.0))
    omega = 2.0 * np.pi * feedback["bandwidth_hz"]
    std = _vibration_std(robot, reference, max(duration, 8.0))
    switching = np.minimum(SWITCHING_SIGMAS * std, feedback["inertia"] * RELAY_VELOCITY_STEP * rate)
    base = robot.base_parameters()
    theta0 = base.from_standard(robot.parameters)
    adaptation = adaptation_gains(robot, reference, feedback["K1"], ADAPTATION_FRACTION * omega, duration=duration)
    k1, sigma = feedback["K1"].tolist(), feedback["sigma"].tolist()
    gains = {
        "pd_gravity": {"Kp": feedback["Kp"].tolist(), "Kd": feedback["Kd"].tolist()},
        "computed_torque": {
            "Kp": feedback["computed_torque_Kp"].tolist(),
            "Kd": feedback["computed_torque_Kd"].tolist(),
        },
        "sliding_mode": {"K1": k1, "K2": switching.tolist(), "sigma": sigma},
        "slotine_li": {
            "K1": k1,
            "sigma": sigma,
            "Lambda": adaptation.tolist(),
            "theta0": theta0.tolist(),
            "parameters": "base",
        },
        "adaptive_sliding_mode": {
            "K1": k1,
            "K2": switching.tolist(),
            "sigma": sigma,
            "Lambda": adaptation.tolist(),
            "theta0": theta0.tolist(),
            "parameters": "base",
        },
    }
    masses = robot.parameters[0::10]
    mass = 0.1 * float(masses.sum()) if payload_mass is None else float(payload_mass)
    if payload_offset is None:
        last = robot.parameters[-10:]
        offset = tuple(float(x) for x in (last[1:4] / last[0] if last[0] > 0 else np.zeros(3)))
    else:
        offset = tuple(float(x) for x in np.asarray(payload_offset, dtype=float))
    limits = robot.limits.effort
    limited = bool(np.all(np.isfinite(limits)))
    notes = (
        *notes,
        f"vibration: standard deviation {100 * VIBRATION_TORQUE_FRACTION:g} % of each joint's peak ideal torque "
        "along the reference; K2 = 3 × that, at most the relay that changes a joint's speed by "
        f"{RELAY_VELOCITY_STEP:g} rad/s per period (K2 ≤ {RELAY_VELOCITY_STEP:g} · d / T)",
        f"adaptation on the {base.rank} base parameters from the nominal model, Λ_j = γ / s_j with "
        f"γ = ω/10 = {ADAPTATION_FRACTION * omega:.3g} 1/s",
        f"plant: every body × {mass_factor:g}; payload {mass:.3g} kg from 30 % to 70 % of the run",
    )
    return Scenario(
        name=name or f"{robot.name}, defaults derived from the robot",
        model=robot,
        plant=scaled_inertia(robot, mass_factor),
        reference=reference,
        duration=duration,
        control_rate=rate,
        gains=gains,
        disturbance=GaussianVibration(std**2, VIBRATION_SAMPLE_TIME, seed=seed),
        payload=Payload(mass, offset, 0.3 * duration, 0.7 * duration),  # type: ignore[arg-type]
        mass_factor=float(mass_factor),
        torque_limit="urdf" if limited else None,
        bandwidth_hz=feedback["bandwidth_hz"],
        notes=notes,
    )


def derived_reference(
    robot: Robot, *, centre: npt.ArrayLike | None = None, amplitude: npt.ArrayLike | None = None
) -> Sinusoid:
    """Sinusoids inside the joint and velocity limits: q_d,i = c_i − A_i cos(ω_i t).

    Each joint starts at rest at c_i − A_i and swings to c_i + A_i; ω_i = 2π / 8 s · (1 + i/4).

    Args:
        robot: The robot.
        centre: c per joint [rad]; default the middle of each range (0 where unbounded).
        amplitude: A per joint [rad]; default a quarter of the half-range, at most 1 rad.
            Either way it is cut so that A_i ω_i ≤ half the velocity limit, and so that
            c_i ± A_i stays inside the position limits.

    Returns:
        The reference.
    """
    limits = robot.limits
    n = robot.ndof
    bounded = np.isfinite(limits.lower) & np.isfinite(limits.upper)
    lower, upper = np.where(bounded, limits.lower, -np.pi), np.where(bounded, limits.upper, np.pi)
    middle = np.where(bounded, 0.5 * (lower + upper), 0.0)
    half_range = 0.5 * (upper - lower)
    c = middle if centre is None else per_joint("centre", centre, n)
    if np.any(bounded & ((c < limits.lower) | (c > limits.upper))):
        raise ParameterError("centre", c.tolist(), "the reference's centre must lie inside the joint limits")
    a = np.minimum(0.25 * half_range, 1.0) if amplitude is None else np.abs(per_joint("amplitude", amplitude, n))
    frequency = 2.0 * np.pi / 8.0 * (1.0 + 0.25 * np.arange(n))
    a = np.minimum(a, 0.5 * limits.velocity / frequency)
    room = np.where(bounded, np.minimum(c - limits.lower, limits.upper - c), np.inf)
    a = np.minimum(a, 0.95 * room)
    return Sinusoid(amplitude=a, angular_frequency=frequency, phase=-0.5 * np.pi, offset=c)


def coupling(robot: Robot, positions: npt.ArrayLike, inertia: npt.ArrayLike | None = None) -> float:
    """κ: how much faster than designed the fastest mode of diagonal gains is along some positions.

    κ = max over the positions of the largest eigenvalue of M(q)⁻¹ diag(d), with d = M_ii at the
    positions' mean unless given. κ = 1 for a diagonal, constant M; it grows where joints line up.

    Args:
        robot: The robot.
        positions: Joint positions, shape (N, ndof) [rad].
        inertia: The inertia scale d per joint [kg·m²]; default M_ii at the mean position.

    Returns:
        κ (≥ 1 up to rounding for d = M_ii at one of the positions).
    """
    points = np.atleast_2d(np.asarray(positions, dtype=float))
    scale = np.diag(robot.mass_matrix(points.mean(axis=0))) if inertia is None else np.asarray(inertia, dtype=float)
    return max(
        float(np.max(np.real(np.linalg.eigvals(np.linalg.solve(robot.mass_matrix(q), np.diag(scale)))))) for q in points
    )


def decoupled_centre(robot: Robot, candidates: int = 32, seed: int = 0) -> NDArray[np.float64]:
    """A centre for :func:`derived_reference` where diagonal gains work: the least coupled of a few.

    The candidates are the middle of each range and ``candidates`` seeded random positions in the
    central half of each range; those whose gravity torque exceeds half an effort limit are left
    out. The one whose reference has the smallest :func:`coupling` κ is chosen: the middle of the
    ranges often lines joints up (the Panda's joints 1 and 3 at q2 = 0), which no diagonal gain
    can decouple.

    Args:
        robot: The robot.
        candidates: Number of random candidates besides the middle.
        seed: Seed of the candidates.

    Returns:
        The centre, shape (ndof,) [rad].
    """
    limits = robot.limits
    bounded = np.isfinite(limits.lower) & np.isfinite(limits.upper)
    lower, upper = np.where(bounded, limits.lower, -np.pi), np.where(bounded, limits.upper, np.pi)
    middle = np.where(bounded, 0.5 * (lower + upper), 0.0)
    rng = np.random.default_rng(seed)
    options = [middle, *(middle + 0.25 * (upper - lower) * rng.uniform(-1, 1, robot.ndof) for _ in range(candidates))]
    best, best_coupling = middle, np.inf
    for centre in options:
        if np.any(np.abs(robot.gravity(centre)) > 0.5 * limits.effort):
            continue
        positions = _reference_samples(derived_reference(robot, centre=centre), 8.0)[::4]
        value = coupling(robot, positions)
        if value < best_coupling:
            best, best_coupling = centre, value
    return best


def feedback_gains(
    robot: Robot,
    reference: Reference,
    control_rate: float,
    *,
    bandwidth: float | None = None,
    duration: float = 8.0,
) -> tuple[dict[str, Any], tuple[str, ...]]:
    """Linear feedback gains for a closed-loop bandwidth, from the robot's mass matrix.

    See the module docstring for the rules. The inertia scale d_i is M_ii at the reference's mean
    position; κ = max over the reference of the largest eigenvalue of M(q)⁻¹ diag(d).

    Args:
        robot: The nominal model.
        reference: The desired trajectory (its positions set the inertia scale and κ).
        control_rate: Controller rate [Hz].
        bandwidth: Designed bandwidth f [Hz]; default rate / 100.
        duration: Time span of the reference that is sampled [s].

    Returns:
        ``({"bandwidth_hz", "inertia", "coupling", "Kp", "Kd", "computed_torque_Kp",
        "computed_torque_Kd", "K1", "sigma"}, notes)``: Kp [N·m/rad], Kd [N·m·s/rad], the
        computed torque's [1/s², 1/s], K1 [N·m·s/rad], σ [1/s], and one note per rule applied.

    Raises:
        ParameterError: A bandwidth above rate / 50 or not positive.
    """
    rate = positive_number("control_rate", control_rate)
    requested = BANDWIDTH_FRACTION * rate if bandwidth is None else positive_number("bandwidth", bandwidth)
    if requested > MAX_BANDWIDTH_FRACTION * rate * (1 + 1e-12):
        raise ParameterError(
            "bandwidth",
            requested,
            f"at most rate / 50 = {MAX_BANDWIDTH_FRACTION * rate:g} Hz for a {rate:g} Hz controller; "
            "lower the bandwidth or raise the control rate",
        )
    positions = _reference_samples(reference, duration)
    inertia = np.diag(robot.mass_matrix(positions.mean(axis=0)))
    kappa = coupling(robot, positions, inertia)
    zeta = DAMPING_RATIO
    omega = 2.0 * np.pi * requested
    notes = [
        f"bandwidth {requested:.3g} Hz ({'rate / 100' if bandwidth is None else 'requested'}); "
        f"inertia scale d = M_ii at the reference's mean position",
    ]
    fastest = 2.0 * zeta * omega * kappa
    if fastest / rate > MODE_PERIOD_BUDGET:
        omega = MODE_PERIOD_BUDGET * rate / (2.0 * zeta * kappa)
        notes.append(
            f"bandwidth lowered to {omega / (2 * np.pi):.3g} Hz: M couples the joints (κ = {kappa:.3g}), so the "
            f"fastest mode 2ωκ must stay below {MODE_PERIOD_BUDGET:g} × rate"
        )
    else:
        notes.append(
            f"coupling κ = {kappa:.3g}: the fastest mode 2ωκ = {fastest:.3g} 1/s, "
            f"{fastest / rate:.2f} × rate (≤ {MODE_PERIOD_BUDGET:g} allowed)"
        )
    notes.append("ζ = 1: Kp = ω²d, Kd = 2ωd; computed torque ω², 2ω; sliding family σ = ω/2, K1 = 2ωd")
    gains = {
        "bandwidth_hz": omega / (2.0 * np.pi),
        "inertia": inertia,
        "coupling": kappa,
        "Kp": omega**2 * inertia,
        "Kd": 2.0 * zeta * omega * inertia,
        "computed_torque_Kp": np.full(robot.ndof, omega**2),
        "computed_torque_Kd": np.full(robot.ndof, 2.0 * zeta * omega),
        "K1": 2.0 * zeta * omega * inertia,
        "sigma": np.full(robot.ndof, omega / (2.0 * zeta)),
    }
    return gains, tuple(notes)


def adaptation_gains(
    robot: Robot, reference: Reference, K1: npt.ArrayLike, rate: float, *, duration: float = 8.0
) -> NDArray[np.float64]:
    """Per-base-parameter adaptation gains Λ_j = γ / s_j, for a parameter-error decay rate γ.

    s_j = mean over the reference of Σ_i Y_ij² / K1_i, with Y the base-parameter regressor at
    exact tracking (q = q_d, q̇_r = q̇_d, q̈_r = q̈_d), floored at 1 % of the largest s_j.

    Args:
        robot: The nominal model.
        reference: The desired trajectory.
        K1: Feedback gain per joint [N·m·s/rad].
        rate: γ [1/s].
        duration: Time span of the reference that is sampled [s].

    Returns:
        Λ, one value per base parameter.
    """
    k1 = np.asarray(K1, dtype=float)
    base = robot.base_parameters()
    times = np.linspace(0.0, duration, 200)
    positions, velocities, accelerations = reference.evaluate(times)
    energy = np.zeros(base.rank)
    for q, dq, ddq in zip(positions, velocities, accelerations, strict=True):
        regressor = base.reduce_regressor(robot.regressor(q, dq, dq, ddq))  # (ndof, rank)
        energy += np.sum(regressor**2 / k1[:, None], axis=0)
    energy /= times.shape[0]
    energy = np.maximum(energy, 0.01 * energy.max())
    return positive_number("rate", rate) / energy


# ---------------------------------------------------------------------------------------- helpers
def _preset_name(robot: Robot) -> str | None:
    """The preset for this robot, or None.

    A robot has a preset when it is an example with one (by name, or loaded from that example's
    URDF file) and its joints are the example's.
    """
    for name in PRESETS:
        same_file = robot.urdf_path is not None and Path(robot.urdf_path) == example_urdf(name).resolve()
        if robot.name == name or same_file:
            return name if load_example(name).joint_names == robot.joint_names else None
    return None


def _reference_samples(reference: Reference, duration: float) -> NDArray[np.float64]:
    return reference.evaluate(np.linspace(0.0, duration, 100))[0]


def _vibration_std(robot: Robot, reference: Reference, duration: float) -> NDArray[np.float64]:
    """VIBRATION_TORQUE_FRACTION of each joint's peak ideal torque along the reference [N·m]."""
    q, dq, ddq = reference.evaluate(np.linspace(0.0, duration, 200))
    ideal = np.array([robot.inverse_dynamics(a, b, c) for a, b, c in zip(q, dq, ddq, strict=True)])
    return np.maximum(VIBRATION_TORQUE_FRACTION * np.abs(ideal).max(axis=0), VIBRATION_FLOOR)


def _replace(base: Scenario, **changes: Any) -> Scenario:
    from dataclasses import replace

    if "duration" in changes and base.payload is not None:
        scale = changes["duration"] / base.duration
        payload = base.payload
        changes["payload"] = Payload(payload.mass, payload.offset, payload.start * scale, payload.end * scale)
    return replace(base, **changes)


def _describe_reference(reference: Reference) -> str:
    if isinstance(reference, Sinusoid):
        return (
            f"sinusoids, offset {_round(reference.offset)} rad, amplitude {_round(reference.amplitude)} rad, "
            f"ω {_round(reference.angular_frequency)} rad/s, phase {_round(reference.phase)} rad"
            + (f", decay {_round(reference.decay)} 1/s" if np.any(reference.decay) else "")
        )
    return type(reference).__name__


def _describe_disturbance(disturbance: Disturbance | None) -> str:
    if disturbance is None:
        return "none"
    from ..signals.disturbances import PiecewiseConstant, Sum

    parts = disturbance.parts if isinstance(disturbance, Sum) else (disturbance,)
    texts = []
    for part in parts:
        if isinstance(part, GaussianVibration):
            texts.append(
                f"Gaussian vibration, std {_round(np.sqrt(part.variance))} N·m held {part.sample_time:g} s "
                f"(seed {part.seed})"
            )
        elif isinstance(part, PiecewiseConstant):
            texts.append(
                "piecewise-constant torque "
                + ", ".join(f"{start:g}–{end:g} s: {_round(value)} N·m" for start, end, value in part.intervals)
            )
        else:
            texts.append(type(part).__name__)
    return " + ".join(texts)


def _format_gains(gains: Mapping[str, Any]) -> str:
    shown = []
    for key, value in gains.items():
        if key == "theta0":
            shown.append("theta0=<nominal model>")
        elif isinstance(value, Sequence) and not isinstance(value, str):
            shown.append(f"{key}={_round(value)}")
        else:
            shown.append(f"{key}={value!r}")
    return ", ".join(shown)


def _round(values: npt.ArrayLike) -> str:
    array = np.atleast_1d(np.asarray(values, dtype=float))
    if array.size > 1 and np.all(array == array[0]):
        return f"{array[0]:.4g} (each of {array.size})"
    if array.size > 12:
        return f"{array.size} values in [{array.min():.3g}, {array.max():.3g}]"
    return "[" + ", ".join(f"{v:.4g}" for v in array) + "]"
