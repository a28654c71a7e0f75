"""Uniformly sampled arrays of a hop plan (what the CSV files and the GUI show)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from core.plan.params import HopParams
from core.plan.trajectory import PiecewiseTrajectory
from robot.errors import InvalidParameter

__all__ = ["MAX_SAMPLES", "PHASES", "PlanSamples", "angular_momentum_profile", "sample_plan"]

#: Most samples of one uniform sampling (2 million: 100 hops at 1 kHz need about 0.1 million).
MAX_SAMPLES = 2_000_000

#: Phase names; ``PlanSamples.phase`` holds indices into this tuple.
PHASES: tuple[str, ...] = ("rest", "startup", "support", "flight", "landing")

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PlanSamples:
    """The plan at sample times, world frame (x forward, z up, origin at the first foothold's sole centre).

    Attributes:
        t: Time [s].
        phase: Phase index into :data:`PHASES` (int8).
        hop: Hop number (1-based; hops + 1 is the landing; 0 at rest and in the start-up).
        in_contact: Whether the feet are on the ground.
        com_x, com_z: CoM position [m].
        com_vx, com_vz: CoM velocity [m/s].
        com_ax, com_az: CoM acceleration [m/s²].
        zmp_x: ZMP of eq. (1) without L̇_y [m]; NaN in flight.
        foot_x, foot_z: Sole centre of both (synchronised) feet [m].
        foot_vx, foot_vz: Sole velocity [m/s].
        foot_ax, foot_az: Sole acceleration [m/s²].
        grf_x, grf_z: Ground reaction force m·(ẍ, z̈ + g) [N].
        L_y: Designated pitch angular momentum about the CoM [kg·m²/s].
        L_y_dot: Its time derivative [N·m].
    """

    t: FloatArray
    phase: NDArray[np.int8]
    hop: NDArray[np.int16]
    in_contact: NDArray[np.bool_]
    com_x: FloatArray
    com_z: FloatArray
    com_vx: FloatArray
    com_vz: FloatArray
    com_ax: FloatArray
    com_az: FloatArray
    zmp_x: FloatArray
    foot_x: FloatArray
    foot_z: FloatArray
    foot_vx: FloatArray
    foot_vz: FloatArray
    foot_ax: FloatArray
    foot_az: FloatArray
    grf_x: FloatArray
    grf_z: FloatArray
    L_y: FloatArray
    L_y_dot: FloatArray

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def phase_names(self) -> list[str]:
        """Phase name of every sample."""
        return [PHASES[i] for i in self.phase]


def angular_momentum_profile(knots: tuple[tuple[float, float], ...], t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Designated L_y [kg·m²/s] and its rate [N·m] at ``t`` [s]: linear between knots, constant outside, 0 without."""
    if not knots:
        return np.zeros_like(t), np.zeros_like(t)
    kt, kv, slopes = _knot_arrays(knots)
    L_y = np.interp(t, kt, kv)
    seg = np.searchsorted(kt, t, side="right") - 1
    inside = (seg >= 0) & (seg < len(knots) - 1)
    L_y_dot = np.zeros_like(t)
    L_y_dot[inside] = slopes[seg[inside]]
    return L_y, L_y_dot


@lru_cache(maxsize=32)
def _knot_arrays(knots: tuple[tuple[float, float], ...]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The knots' times [s], values [kg·m²/s] and slopes [N·m], read-only (a designed profile has thousands)."""
    table = np.asarray(knots, dtype=np.float64).reshape(-1, 2)
    kt, kv = table[:, 0].copy(), table[:, 1].copy()
    slopes = np.diff(kv) / np.diff(kt) if len(knots) > 1 else np.zeros(0)
    for array in (kt, kv, slopes):
        array.flags.writeable = False
    return kt, kv, slopes


class Sampleable(Protocol):
    """What :func:`sample_plan` reads of a plan (a :class:`core.plan.HopPlan` is one)."""

    @property
    def params(self) -> HopParams:
        """The design (g [m/s²], mass [kg])."""
        ...

    @property
    def trajectory(self) -> PiecewiseTrajectory:
        """The piecewise CoM and foot trajectory."""
        ...

    @property
    def duration(self) -> float:
        """Length of the motion [s]."""
        ...

    @property
    def L_y_knots(self) -> tuple[tuple[float, float], ...]:
        """The designated L_y as (time [s], L_y [kg·m²/s]) knots."""
        ...


def sample_count(duration: float, rate_hz: float) -> int:
    """Number of samples from 0 to ``duration`` [s] inclusive at ``rate_hz`` [Hz]."""
    return math.floor(duration * rate_hz + 1e-9) + 1


def sample_plan(plan: Sampleable, rate_hz: float | None, t: FloatArray | None = None) -> PlanSamples:
    """Evaluate ``plan`` at ``t`` [s], or on a uniform grid at ``rate_hz`` [Hz] from 0 to its end.

    Raises:
        InvalidParameter: When the rate is not a positive finite number.
    """
    if t is None:
        if rate_hz is None or isinstance(rate_hz, bool) or not math.isfinite(rate_hz) or rate_hz <= 0.0:
            raise InvalidParameter(f"rate = {rate_hz!r} Hz must be a positive number")
        count = sample_count(plan.duration, rate_hz) if rate_hz <= MAX_SAMPLES else MAX_SAMPLES + 1
        if count > MAX_SAMPLES:
            raise InvalidParameter(
                f"rate = {rate_hz:.4g} Hz gives more than {MAX_SAMPLES} samples over the {plan.duration:.3f} s "
                f"of the motion; the rate must stay below {MAX_SAMPLES / plan.duration:.4g} Hz"
            )
        t = np.arange(count) / rate_hz
    traj = plan.trajectory
    pos, vel, acc, idx = traj.evaluate(t)
    segments = traj.segments
    phase = np.array([s.phase for s in segments], dtype=np.int8)[idx]
    hop = np.array([s.hop for s in segments], dtype=np.int16)[idx]
    contact = np.array([s.in_contact for s in segments], dtype=bool)[idx]
    g, m = plan.params.g, plan.params.mass
    load = acc[:, 1] + g
    with np.errstate(divide="ignore", invalid="ignore"):
        zmp = np.where(contact, pos[:, 0] - acc[:, 0] * pos[:, 1] / load, np.nan)
    L_y, L_y_dot = angular_momentum_profile(plan.L_y_knots, t)
    arrays: dict[str, np.ndarray] = {
        "t": np.array(t, dtype=float),
        "phase": phase,
        "hop": hop,
        "in_contact": contact,
        "com_x": pos[:, 0],
        "com_z": pos[:, 1],
        "com_vx": vel[:, 0],
        "com_vz": vel[:, 1],
        "com_ax": acc[:, 0],
        "com_az": acc[:, 1],
        "zmp_x": zmp,
        "foot_x": pos[:, 2],
        "foot_z": pos[:, 3],
        "foot_vx": vel[:, 2],
        "foot_vz": vel[:, 3],
        "foot_ax": acc[:, 2],
        "foot_az": acc[:, 3],
        "grf_x": m * acc[:, 0],
        "grf_z": m * load,
        "L_y": L_y,
        "L_y_dot": L_y_dot,
    }
    for array in arrays.values():
        array.flags.writeable = False
    return PlanSamples(**arrays)
