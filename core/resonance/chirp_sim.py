"""A simulated chirp experiment (§III-A): the clamped robot shaken vertically, logged like the real one.

The soles are clamped to a rigid platform that the test bench accelerates vertically with a chirp
a(t) = A sin(2π ∫ f dt), f sweeping from 0.25 Hz to 8 Hz (the paper's band). In the platform's
frame this is an added uniform gravity g₀ + a(t), which loads the springs in proportion to the
gravity torque they carry. The log holds ``time``, ``frequency`` (the instantaneous f(t)),
``excitation`` (a(t) as an accelerometer on the platform would read it [m/s²]) and the spring
deflection of every compliant joint [rad], both with white Gaussian sensor noise.

Two simulators share the experiment:

- ``"full"``: :class:`core.resonance.clamped.ClampedDynamics`, the full floating-base Pinocchio
  model with the soles and locked motors as constraints (nonlinear, a few seconds per log);
- ``"linear"``: the linearised reduced model M θ̈ + C θ̇ + (K − G) θ = −(a/g₀) ∂V_g/∂θ, solved
  exactly by :func:`scipy.signal.lsim` (milliseconds; the tests use it, cross-checked once against
  ``"full"``).

Damping is modal: every mode gets the damping ratio ``damping`` (C = M Φ diag(2ζωᵢ) Φᵀ M).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from core.resonance.chirp_log import MAX_LOG_SAMPLES, ChirpLog
from core.resonance.clamped import ClampedDynamics
from core.resonance.model import ReducedModel, reduced_model
from robot.errors import InvalidParameter

if TYPE_CHECKING:
    from robot._robot import Robot

__all__ = [
    "ChirpExperiment",
    "chirp_signal",
    "modal_damping",
    "simulate_chirp",
    "simulate_chirp_linear",
]


@dataclass(frozen=True)
class ChirpExperiment:
    """Parameters of a chirp test on the clamped robot.

    Attributes:
        f_start: Start frequency [Hz].
        f_stop: End frequency [Hz]; below ``f_start`` for a down-sweep.
        duration: Sweep (and log) duration [s].
        sweep: ``"logarithmic"`` (constant octaves per second) or ``"linear"`` (constant Hz/s).
        amplitude: Platform acceleration amplitude A [m/s²].
        damping: Damping ratio of every mode [-].
        noise: Standard deviation of the deflection sensor noise [rad].
        excitation_noise: Standard deviation of the accelerometer noise [m/s²].
        sample_rate: Logging rate [Hz].
        seed: Seed of the noise generator.
    """

    f_start: float = 0.25
    f_stop: float = 8.0
    duration: float = 30.0
    sweep: Literal["logarithmic", "linear"] = "logarithmic"
    amplitude: float = 1.0
    damping: float = 0.05
    noise: float = 2e-4
    excitation_noise: float = 0.01
    sample_rate: float = 200.0
    seed: int = 0

    def __post_init__(self) -> None:
        """Refuse non-physical parameters."""
        for name in ("duration", "amplitude", "sample_rate"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise InvalidParameter(f"{name} must be finite and > 0, got {value!r}")
        if not (0.0 < self.f_start and 0.0 < self.f_stop and self.f_start != self.f_stop):
            raise InvalidParameter(
                "chirp band must satisfy 0 < f_start, 0 < f_stop and f_start != f_stop, "
                f"got {self.f_start} Hz to {self.f_stop} Hz"
            )
        samples = self.duration * self.sample_rate
        if not samples <= MAX_LOG_SAMPLES:
            raise InvalidParameter(
                f"{self.duration:g} s at {self.sample_rate:g} Hz is {samples:.4g} samples, more than the "
                f"{MAX_LOG_SAMPLES} a chirp log may have; shorten the sweep or lower the sample rate"
            )
        top = max(self.f_start, self.f_stop)
        if not top < 0.5 * self.sample_rate:
            raise InvalidParameter(
                f"the highest chirp frequency {top} Hz must lie below the Nyquist frequency {0.5 * self.sample_rate} Hz"
            )
        if self.sweep not in ("logarithmic", "linear"):
            raise InvalidParameter(f"sweep must be 'logarithmic' or 'linear', got {self.sweep!r}")
        if not 0.0 < self.damping < 1.0:
            raise InvalidParameter(f"damping ratio must lie in (0, 1), got {self.damping!r}")
        for name in ("noise", "excitation_noise"):
            if not getattr(self, name) >= 0.0:
                raise InvalidParameter(f"{name} must be >= 0, got {getattr(self, name)!r}")

    @property
    def time(self) -> NDArray[np.float64]:
        """Sample times [s], shape (N,)."""
        return np.arange(round(self.duration * self.sample_rate) + 1) / self.sample_rate


def chirp_signal(experiment: ChirpExperiment, time: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Return (instantaneous frequency [Hz], platform acceleration [m/s²]) at ``time`` [s].

    Up-sweeps (f_start < f_stop) and down-sweeps alike.
    """
    e = experiment
    t = np.asarray(time, dtype=float)
    if e.sweep == "linear":
        frequency = e.f_start + (e.f_stop - e.f_start) * t / e.duration
        phase = 2.0 * np.pi * (e.f_start * t + 0.5 * (e.f_stop - e.f_start) * t**2 / e.duration)
    else:
        rate = np.log(e.f_stop / e.f_start) / e.duration
        frequency = e.f_start * np.exp(rate * t)
        phase = 2.0 * np.pi * e.f_start * np.expm1(rate * t) / rate
    return frequency, e.amplitude * np.sin(phase)


def modal_damping(model: ReducedModel, ratio: float) -> NDArray[np.float64]:
    """Reduced damping matrix C (n, n) [N m s/rad] giving every mode the damping ratio ``ratio``."""
    eigenvalues, vectors = scipy.linalg.eigh(model.stiffness - model.gravity_stiffness, model.mass)
    left = model.mass @ vectors
    return left @ np.diag(2.0 * ratio * np.sqrt(np.abs(eigenvalues))) @ left.T


def _log(
    experiment: ChirpExperiment,
    frequency: NDArray[np.float64],
    platform: NDArray[np.float64],
    deflections: NDArray[np.float64],
    names: list[str],
) -> ChirpLog:
    rng = np.random.default_rng(experiment.seed)
    noisy = deflections + experiment.noise * rng.standard_normal(deflections.shape)
    measured = platform + experiment.excitation_noise * rng.standard_normal(platform.shape)
    return ChirpLog(experiment.time, frequency, noisy, tuple(names), measured)


def _joint_names(model: ReducedModel) -> list[str]:
    return [joint for joints in model.joints for joint in joints]


def simulate_chirp_linear(model: ReducedModel, experiment: ChirpExperiment) -> ChirpLog:
    """Simulate the chirp test on the linearised reduced model (exact LTI solution).

    Args:
        model: The reduced model at the test posture.
        experiment: The test.

    Returns:
        The log, deflections including the static deflection under gravity.
    """
    n = model.mass.shape[0]
    minv = np.linalg.inv(model.mass)
    damping = modal_damping(model, experiment.damping)
    a = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-minv @ (model.stiffness - model.gravity_stiffness), -minv @ damping]]
    )
    b = np.concatenate([np.zeros(n), -minv @ model.gravity_torque / model.gravity])[:, None]
    from scipy import signal  # about 0.6 s to import: only the chirp needs it

    system = signal.StateSpace(a, b, np.hstack([np.eye(n), np.zeros((n, n))]), np.zeros((n, 1)))
    t = experiment.time
    frequency, platform = chirp_signal(experiment, t)
    _, theta, _ = signal.lsim(system, platform, t)
    theta = np.asarray(theta).reshape(t.size, n)
    columns = []
    for i in range(n):
        for sign, k in zip(model.signs[i], model.stiffnesses[i], strict=True):
            preload = sign * (sign**2 * k / model.stiffness[i, i]) * model.gravity_torque[i]
            columns.append(sign * theta[:, i] - preload / k)
    return _log(experiment, frequency, platform, np.column_stack(columns), _joint_names(model))


def simulate_chirp(
    robot: Robot,
    q_sag: NDArray[np.float64],
    experiment: ChirpExperiment,
    simulator: Literal["full", "linear"] = "full",
) -> ChirpLog:
    """Simulate the chirp test of the clamped robot standing at ``q_sag``.

    Args:
        robot: The robot (from :func:`robot.load`).
        q_sag: Posture (ankle, knee, hip) [rad].
        experiment: The test.
        simulator: ``"full"`` (Pinocchio constrained forward dynamics) or ``"linear"``.

    Returns:
        The log in the format of :mod:`core.resonance.chirp_log`.
    """
    model = reduced_model(robot, q_sag)
    if simulator == "linear":
        return simulate_chirp_linear(model, experiment)
    if simulator != "full":
        raise InvalidParameter(f"simulator must be 'full' or 'linear', got {simulator!r}")
    dynamics = ClampedDynamics(robot, model, modal_damping(model, experiment.damping))
    t = experiment.time
    frequency, platform = chirp_signal(experiment, t)
    e = experiment

    def acceleration(time: float) -> float:
        return float(chirp_signal(e, np.array([time]))[1][0])

    deflections = dynamics.simulate(t, acceleration)
    return _log(experiment, frequency, platform, deflections, dynamics.joint_names)
